"""The muscle-driven spatial pitch: MuscleTorque (ocp.spatial.muscle_torque) against the generators,
its flat-curve limit, its guess inversion, the re-simulation of a state-dependent torque
(ocp.spatial.simulate_torque) against scipy, a small muscle-driven pitch, input validation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ocp.errors import FieldError
from ocp.model.spatial_dynamics import spatial_symbolic
from ocp.spatial.generators import RotationGenerators, default_generators, muscle_torque
from ocp.spatial.muscle_torque import MuscleTorque
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_problem import PitchProblem
from ocp.spatial.simulate import simulate_spatial
from ocp.spatial.simulate_torque import simulate_torque_model
from ocp.spatial.torque import IdealTorque

PROB = PitchProblem()
NQ = PROB.chain.nq


def _tau(model, prob, a, q, qd) -> np.ndarray:
    return np.asarray(model.function(NQ)(a, q, qd, model.params(prob))).ravel()


def _random_state(rng):
    """Activations in [0, 1], angles within +-2 rad, rates within +-60 rad/s (beyond most w_max,
    so both Hill branches and the plateau above w_max are visited)."""
    return rng.uniform(0, 1, 2 * NQ), rng.uniform(-2, 2, NQ), rng.uniform(-60, 60, NQ)


def test_muscle_torque_equals_the_generators_at_random_states():
    """The NLP's torque (symbolic strength parameters) equals generators.muscle_torque (numbers
    embedded) at random states to 1e-12 relative (round-off of two expression orders). Catches a
    parameter slot read in the wrong order (tau_iso for w_max, positive for negative), the sign of
    q' of the negative generator, and the torque-angle factor lost or applied where the table has
    none (the elbow and wrist have one, the others not)."""
    model, rng = MuscleTorque(), np.random.default_rng(20)
    gens = model.generators_for(PROB)
    assert np.array_equal(gens.tau_iso, np.column_stack([PROB.tau_bounds[:, 1], -PROB.tau_bounds[:, 0]]))
    for _ in range(20):
        a, q, qd = _random_state(rng)
        ref = np.asarray(muscle_torque(a, q, qd, gens)).ravel()
        got = _tau(model, PROB, a, q, qd)
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


def test_strengths_are_read_from_the_problem_at_solve_time():
    """One built torque function serves every strength table: halving the problem's tau_bounds
    halves the torque at any state (to 1e-12), the speeds and curves unchanged, and a given
    RotationGenerators is used as it is, whatever the problem's bounds. Catches strengths baked
    into the expression or taken from the table instead of the problem."""
    model, rng = MuscleTorque(), np.random.default_rng(8)
    half = PROB.replace(tau_bounds=0.5 * PROB.tau_bounds)
    p, ph = model.params(PROB), model.params(half)
    assert np.array_equal(ph[:2 * NQ], 0.5 * p[:2 * NQ]) and np.array_equal(ph[2 * NQ:], p[2 * NQ:])
    for _ in range(5):
        a, q, qd = _random_state(rng)
        full = _tau(model, PROB, a, q, qd)
        tol = 1e-12 * np.max(np.abs(full))
        assert np.allclose(_tau(model, half, a, q, qd), 0.5 * full, rtol=1e-12, atol=tol)
    fixed = MuscleTorque(model.generators_for(PROB))
    assert np.array_equal(fixed.params(half), p)


def test_flat_torque_velocity_gives_the_ideal_bounds():
    """With w_max = 1e12 rad/s and no torque-angle factor the generators are constant: full
    positive activation gives IdealTorque's upper bound, full negative its lower bound, whatever
    the state (|q'| <= 100 rad/s: |f_v - 1| <= (1 + G) |q'| / w_max ~ 5e-10, tolerance 1e-8
    relative). Catches a torque-velocity factor applied to the wrong rate or a torque-angle factor
    not switched off by its zero inverse width."""
    prob = PROB.replace(tau_max=PROB.tau_max)  # symmetric: (-tau_max, tau_max)
    g = default_generators(prob.chain.coordinate_names)
    nan = np.full((NQ, 2), np.nan)
    flat = RotationGenerators(g.names, np.column_stack([prob.tau_max, prob.tau_max]), np.full((NQ, 2), 1e12),
                              g.curvature, g.ecc_plateau, g.tau_act, g.tau_deact,
                              angle_opt=nan, angle_width=nan)
    model, rng = MuscleTorque(flat), np.random.default_rng(3)
    lo, hi = IdealTorque().control_bounds(prob)
    up, down = np.r_[np.ones(NQ), np.zeros(NQ)], np.r_[np.zeros(NQ), np.ones(NQ)]
    for _ in range(10):
        q, qd = rng.uniform(-2, 2, NQ), rng.uniform(-100, 100, NQ)
        assert np.allclose(_tau(model, prob, up, q, qd), hi, rtol=1e-8, atol=0)
        assert np.allclose(_tau(model, prob, down, q, qd), lo, rtol=1e-8, atol=0)


def test_controls_for_inverts_the_generators_and_clips_at_capacity():
    """A torque within the capacity at (q, q') is reproduced to 1e-12 by the activations of
    controls_for (one generator active per rotation); one beyond it gives full activation of that
    direction's generator. Catches the inverse divided by the wrong direction's capacity."""
    model, rng = MuscleTorque(), np.random.default_rng(5)
    for _ in range(10):
        _, q, qd = _random_state(rng)
        cap = model.capacity(PROB, q, qd)
        tau = np.where(rng.uniform(size=NQ) < 0.5, 1.0, -1.0) * rng.uniform(0, 1, NQ)
        tau = np.where(tau >= 0, tau * cap[:NQ], tau * cap[NQ:])
        a = model.controls_for(PROB, tau, q, qd)
        assert np.all((a >= 0) & (a <= 1)) and np.all(np.minimum(a[:NQ], a[NQ:]) == 0)
        assert np.allclose(_tau(model, PROB, a, q, qd), tau, rtol=1e-12, atol=1e-12 * np.max(cap))
        big = model.controls_for(PROB, 2.0 * np.where(tau >= 0, cap[:NQ], -cap[NQ:]), q, qd)
        assert np.array_equal(big, np.where(np.r_[tau >= 0, tau < 0], 1.0, 0.0))


def test_resimulation_evaluates_the_torque_inside_the_ode():
    """simulate_torque_model on 3 intervals of random activations against scipy's DOP853 on the
    same ODE, the torque from generators.muscle_torque at the current state: the final states
    agree to 1e-7 (rad, rad/s; measured 6e-10; both integrators at 1e-10 relative and absolute
    tolerance over a motion of ~1 rad and ~30 rad/s). The same controls with the torques frozen
    at each interval's start (what simulate_spatial integrates) land more than 1e-3 away
    (measured 39 rad/s): the test tells the two systems apart. Catches the torque evaluated once
    per interval, controls of the wrong interval and the torque parameters in the wrong slot."""
    model, rng = MuscleTorque(), np.random.default_rng(11)
    gens, par = model.generators_for(PROB), PROB.chain.param_vector()
    fwd = spatial_symbolic(PROB.chain.structure).forward
    a_s, q_s, qd_s = ca.SX.sym("a", 2 * NQ), ca.SX.sym("q", NQ), ca.SX.sym("qd", NQ)
    acc = ca.Function("acc", [a_s, q_s, qd_s], [fwd(q_s, qd_s, muscle_torque(a_s, q_s, qd_s, gens), par)])
    breaks = np.array([0.0, 0.02, 0.04, 0.06])
    U = rng.uniform(0, 1, (3, 2 * NQ))
    traj = simulate_torque_model(PROB.chain, breaks, U, PROB.start, model, model.params(PROB), per_interval=4)
    x = np.r_[PROB.start, np.zeros(NQ)]
    frozen = []
    for k in range(3):
        def rhs(t, y, u=U[k]):
            return np.r_[y[NQ:], np.asarray(acc(u, y[:NQ], y[NQ:])).ravel()]
        frozen.append(np.asarray(muscle_torque(U[k], x[:NQ], x[NQ:], gens)).ravel())
        x = solve_ivp(rhs, breaks[k:k + 2], x, method="DOP853", rtol=1e-10, atol=1e-10).y[:, -1]
    end = np.r_[traj.q[-1], traj.qd[-1]]
    assert np.max(np.abs(end - x)) < 1e-7
    assert traj.t.size == 13 and np.isclose(traj.t[-1], 0.06)
    tau_end = np.asarray(muscle_torque(U[-1], traj.q[-1], traj.qd[-1], gens)).ravel()
    assert np.allclose(traj.tau[-1], tau_end, rtol=1e-12, atol=1e-9)
    pw = simulate_spatial(PROB.chain, breaks, np.array(frozen), PROB.start, per_interval=4)
    assert np.max(np.abs(np.r_[pw.q[-1], pw.qd[-1]] - x)) > 1e-3


@pytest.mark.parametrize("change, field", [
    (dict(u=np.zeros((3, 2 * NQ))), "u"),
    (dict(u=np.full((2, 2 * NQ), np.nan)), "u"),
    (dict(params=np.zeros(5)), "params"),
    (dict(torque="muscle"), "torque"),
    (dict(breaks=[0.0, 0.0, 0.1]), "breaks"),
    (dict(q0=np.zeros(3)), "q0"),
])
def test_resimulation_refuses_bad_input_naming_the_field(change, field):
    model = MuscleTorque()
    args = dict(chain=PROB.chain, breaks=[0.0, 0.01, 0.02], u=np.zeros((2, 2 * NQ)), q0=PROB.start,
                torque=model, params=model.params(PROB)) | change
    with pytest.raises(FieldError, match=field) as exc:
        simulate_torque_model(**args)
    assert exc.value.field == field


def test_muscle_torque_refuses_bad_input_naming_the_field():
    with pytest.raises(FieldError, match="generators") as exc:
        MuscleTorque("table")
    assert exc.value.field == "generators"
    three = RotationGenerators(("a", "b", "c"), *([np.ones((3, 2))] * 6))
    with pytest.raises(FieldError, match="generators: 3 rotations") as exc:
        MuscleTorque(three).params(PROB)
    assert exc.value.field == "generators"
    one_sided = PROB.tau_bounds.copy()
    one_sided[7, 0] = 0.0
    with pytest.raises(FieldError, match="pronation") as exc:
        MuscleTorque().params(PROB.replace(tau_bounds=one_sided))
    assert exc.value.field == "tau_bounds"
    with pytest.raises(FieldError, match="tau must have 9") as exc:
        MuscleTorque().controls_for(PROB, np.zeros(3), PROB.start, np.zeros(NQ))
    assert exc.value.field == "tau"


@pytest.mark.e2e
def test_small_muscle_driven_pitch_solves_and_verifies():
    """A muscle-driven pitch at N = 10 from the default guess, the strengths 0.3 x the sourced
    table (a solve-time parameter of the built NLP): IPOPT succeeds, the activations stay in
    [0, 1], the reported torques are the model's at each interval's start node, and the
    re-simulation (the torque evaluated inside the ODE) gives the collocated release velocity
    within 1 % (the study's tolerance; measured 0.14 %). Re-simulating instead the torques frozen
    at each interval's start (piecewise constant, as for ideal torques) lands more than 10 % away
    (measured 141 %): the verification tells the systems apart. Catches a verification of the
    wrong system, NLP strengths baked in at build time rather than read from the problem, and
    activations outside their bounds. (At the full strengths N = 10 is too coarse: rates reach
    the 100 rad/s guard within 30 ms intervals and the re-simulation is 32 % apart, measured; the
    N = 40 pitch is in benchmarks/pitch_muscle.py and docs/spatial_pitch.md.)"""
    prob = PROB.replace(tau_bounds=0.3 * PROB.tau_bounds)
    model = MuscleTorque()
    pitch = SpatialPitch(prob.chain, N=10, torque=model)
    r = pitch.solve(prob)
    assert r.success, r.status
    assert r.u.shape == (10, 2 * NQ)
    # IPOPT relaxes every bound by bound_relax_factor = 1e-8: allow 1e-7
    assert np.all(r.u >= -1e-7) and np.all(r.u <= 1 + 1e-7)
    starts = r.X[::pitch.degree][:-1]
    for k in (0, 5, 9):
        assert np.allclose(r.tau[k], _tau(model, prob, r.u[k], starts[k, :NQ], starts[k, NQ:]), rtol=1e-12,
                           atol=1e-9)
    assert r.release_velocity > 0
    assert r.check.relative_difference < 1e-2, r.check
    frozen = simulate_spatial(prob.chain, np.linspace(0.0, r.T, 11), r.tau, prob.start, per_interval=20)
    v = float(prob.direction @ frozen.point_velocity("ball")[-1])
    assert abs(v - r.release_velocity) > 0.1 * r.release_velocity
