"""Activation dynamics in the muscle-driven spatial pitch: MuscleTorque(activation="drive_smoothed").

The NLP's activation rows against the drive form written out here (numpy), its dynamic rows
driven by the activation *states*, compiled = interpreted, the re-simulation of the activations
against scipy, the default guess's activations, a small pitch, input validation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ocp.codegen import compilation_enabled
from ocp.errors import FieldError
from ocp.model.spatial_dynamics import spatial_symbolic
from ocp.optimal.collocation import scheme
from ocp.spatial.generators import RotationGenerators, muscle_torque
from ocp.spatial.muscle_torque import MuscleTorque
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_nlp import interval_functions
from ocp.spatial.pitch_problem import PitchProblem
from ocp.spatial.rnea import rnea
from ocp.spatial.simulate_torque import simulate_torque_model, simulate_torque_states
from tests.test_spatial_sim import _arm

PROB = PitchProblem()
NQ = PROB.chain.nq


def _rate(v, a, ta, td, b):
    """The drive form of the smoothed activation dynamics, written out (docs/activation_drive.md)."""
    def R(e):
        d = e - a
        s = 0.5 * (1 + np.tanh(d / b))
        return d * (s / ta + (1 - s) / td)
    return v * R(1.0) + (1 - v) * R(0.0)


def _arm_generators(chain):
    """Generators for the 5-rotation test arm: distinct numbers per generator (so a slot read
    for another generator changes the result), a torque-angle factor on two rotations."""
    n = chain.nq
    k = np.arange(2 * n).reshape(2, n).T  # (n, 2), generator index
    nan = np.full((n, 2), np.nan)
    opt, width = nan.copy(), nan.copy()
    opt[3], width[3] = (1.2, 0.9), (1.1, 1.4)
    return RotationGenerators(tuple(chain.coordinate_names), 20.0 + 3.0 * k, 10.0 + 1.5 * k, 2.0 + 0.1 * k,
                              1.4 + 0.01 * k, 0.012 + 0.001 * k, 0.05 + 0.004 * k, angle_opt=opt,
                              angle_width=width, act_smoothing=0.05)


def _inputs(chain, model, d, rng):
    nq = chain.nq
    na, nu = model.n_states(nq), model.n_controls(nq)
    nx = 2 * nq + na
    X = np.vstack([rng.normal(size=(nq, d + 1)), rng.uniform(-15, 15, (nq, d + 1)),
                   rng.uniform(0, 1, (na, d + 1))])
    u = rng.uniform(0, 1, nu)
    T = 0.25
    N = 7.0
    sx = np.concatenate([rng.uniform(0.5, 2.0, 2 * nq), np.ones(na)])
    su, sT = np.ones(nu), np.array([0.3])
    sr = rng.uniform(0.5, 50.0, nx)
    z = np.concatenate([(X / sx[:, None]).T.ravel(), u / su, [T / sT[0]]])
    pT = np.concatenate([chain.param_vector(), [N], sx, su, sT, sr, _params(model.generators)])
    return z, pT, (X, u, T / N, sr)


@pytest.fixture(scope="module")
def arm_model():
    chain = _arm()
    g = _arm_generators(chain)
    return chain, g, MuscleTorque(g, activation="drive_smoothed")


def _params(g):
    """The activation model's parameters of the generators ``g`` (layout of MuscleTorque.params)."""
    return np.concatenate([MuscleTorque.params_of(g), g.tau_act.T.ravel(), g.tau_deact.T.ravel(),
                           np.full(2 * g.nq, g.act_smoothing)])


@pytest.mark.unit
def test_activation_and_dynamic_rows_equal_the_formulas_at_random_nodes(arm_model):
    """At random node states, drives and row scales on the 5-rotation arm, the NLP's rows per
    Radau root are (Xdot_a - a'(v, a)) / s_r with a' the drive form written out in numpy, and the
    dynamic rows ID(q, q', q'') - tau(a, q, q') with the torque of the activation *states* at the
    root (generators.muscle_torque, numbers embedded), to 1e-10 relative (round-off). Catches the
    torque driven by the controls instead of the states, an activation time constant read for the
    other generator or swapped with the deactivation one, a drive of the wrong generator, and the
    rows scaled by the wrong slot."""
    chain, g, model = arm_model
    d, nq = 3, chain.nq
    fn = interval_functions(chain.structure, d, model, compiled=False)
    sc = scheme("radau", d)
    inverse = rnea(chain.structure)
    ta, td = g.tau_act.T.ravel(), g.tau_deact.T.ravel()
    rng = np.random.default_rng(20)
    for _ in range(5):
        z, pT, (X, u, h, sr) = _inputs(chain, model, d, rng)
        got = np.asarray(fn["G"](z, pT)).reshape(d, -1).T  # (nx, d)
        Xdot = X @ sc.C / h
        for j in range(d):
            q, qd, a = X[:nq, j + 1], X[nq:2 * nq, j + 1], X[2 * nq:, j + 1]
            ref_a = (Xdot[2 * nq:, j] - _rate(u, a, ta, td, g.act_smoothing)) / sr[2 * nq:]
            assert np.allclose(got[2 * nq:, j], ref_a, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref_a)))
            tau = np.asarray(muscle_torque(a, q, qd, g)).ravel()
            qdd = Xdot[nq:2 * nq, j]
            ref_d = (np.asarray(inverse(q, qd, qdd, chain.param_vector())).ravel() - tau) / sr[nq:2 * nq]
            assert np.allclose(got[nq:2 * nq, j], ref_d, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref_d)))
            ref_k = (Xdot[:nq, j] - qd) / sr[:nq]
            assert np.allclose(got[:nq, j], ref_k, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref_k)))


@pytest.mark.unit
@pytest.mark.skipif(not compilation_enabled(), reason="no C compiler (or OCP_COMPILE=0)")
def test_compiled_activation_interval_equals_the_interpreted_one(arm_model):
    """Residuals, Jacobian and Hessian nonzeros of the compiled activation-dynamics interval agree
    with the interpreted ones to 1e-12 relative (no floating-point contraction, ocp.codegen): a
    stale library of the stateless muscle model (the same structure, another key) or inputs in
    the wrong order fail by O(1)."""
    chain, _, model = arm_model
    d = 2
    a = interval_functions(chain.structure, d, model, compiled=False)
    b = interval_functions(chain.structure, d, model, compiled=True)
    assert b["compiled"] and not a["compiled"]
    assert a["nz"] == (2 * chain.nq + 2 * chain.nq) * (d + 1) + 2 * chain.nq + 1
    rng = np.random.default_rng(3)
    z, pT, _ = _inputs(chain, model, d, rng)
    lam = rng.normal(size=a["nr"])
    for x, y in [(a["G"](z, pT), b["G"](z, pT)), (a["Jf"](z, pT)[1], b["Jf"](z, pT)[1]),
                 (a["Hf"](z, pT, lam), b["Hf"](z, pT, lam))]:
        x, y = np.asarray(x).ravel(), np.asarray(y).ravel()
        assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(x)))


@pytest.mark.unit
def test_resimulation_integrates_the_activations():
    """simulate_torque_states on 3 intervals of random drives from rest (activations 0.2) against
    scipy's DOP853 on the same ODE (activations by the drive form written out, the torque of the
    current activations): final angles, rates and activations agree to 1e-7 (both at 1e-10
    tolerance; rad, rad/s, activation units), and the reported torque at the end is the model's
    at the end state. Catches the activations not integrated (torque of the drives), drives of the
    wrong interval, and the start activations ignored."""
    model, rng = MuscleTorque(activation="drive_smoothed"), np.random.default_rng(11)
    gens, par = model.generators_for(PROB), PROB.chain.param_vector()
    ta, td, b = gens.tau_act.T.ravel(), gens.tau_deact.T.ravel(), gens.act_smoothing
    fwd = spatial_symbolic(PROB.chain.structure).forward
    a_s, q_s, qd_s = ca.SX.sym("a", 2 * NQ), ca.SX.sym("q", NQ), ca.SX.sym("qd", NQ)
    acc = ca.Function("acc", [a_s, q_s, qd_s], [fwd(q_s, qd_s, muscle_torque(a_s, q_s, qd_s, gens), par)])
    breaks = np.array([0.0, 0.02, 0.04, 0.06])
    V = rng.uniform(0, 1, (3, 2 * NQ))
    a0 = np.full(2 * NQ, 0.2)
    traj, A = simulate_torque_states(PROB.chain, breaks, V, PROB.start, model, model.params(PROB),
                                     per_interval=4, a0=a0)
    y = np.r_[PROB.start, np.zeros(NQ), a0]
    for k in range(3):
        def rhs(t, y, v=V[k]):
            q, qd, a = y[:NQ], y[NQ:2 * NQ], y[2 * NQ:]
            return np.r_[qd, np.asarray(acc(a, q, qd)).ravel(), _rate(v, a, ta, td, b)]
        y = solve_ivp(rhs, breaks[k:k + 2], y, method="DOP853", rtol=1e-10, atol=1e-10).y[:, -1]
    assert A.shape == (13, 2 * NQ)
    assert np.max(np.abs(np.r_[traj.q[-1], traj.qd[-1], A[-1]] - y)) < 1e-7
    tau_end = np.asarray(muscle_torque(A[-1], traj.q[-1], traj.qd[-1], gens)).ravel()
    assert np.allclose(traj.tau[-1], tau_end, rtol=1e-12, atol=1e-9)
    # the same drives read as activations (the stateless model) give another motion
    plain = MuscleTorque()
    other = simulate_torque_model(PROB.chain, breaks, V, PROB.start, plain, plain.params(PROB), per_interval=4)
    assert np.max(np.abs(np.r_[other.q[-1], other.qd[-1]] - y[:2 * NQ])) > 1e-3


@pytest.mark.unit
def test_model_declares_its_states_and_refuses_bad_input():
    """The stateless model keeps its layout (no states, 14 nq parameters, key "muscle": the
    torque-driven and stateless NLPs unchanged); the activation model has 2 nq states in [0, 1]
    starting at 0, 20 nq parameters whose last fields are the table's time constants, residual
    scales 1 / tau_act, and its own compiled-library key. Bad input names its field."""
    plain, act = MuscleTorque(), MuscleTorque(activation="drive_smoothed")
    assert (plain.n_states(NQ), plain.n_params(NQ), plain.key) == (0, 14 * NQ, "muscle")
    assert (act.n_states(NQ), act.n_params(NQ)) == (2 * NQ, 20 * NQ) and act.key != plain.key
    g = act.generators_for(PROB)
    p = act.params(PROB)
    assert np.array_equal(p[:14 * NQ], plain.params(PROB))
    assert np.array_equal(p[14 * NQ:16 * NQ], g.tau_act.T.ravel())
    assert np.array_equal(p[16 * NQ:18 * NQ], g.tau_deact.T.ravel())
    lo, hi = act.state_bounds(PROB)
    assert np.all(lo == 0) and np.all(hi == 1) and np.all(act.state_start(PROB) == 0)
    assert np.allclose(act.state_rate_scale(PROB), 1.0 / g.tau_act.T.ravel())
    with pytest.raises(FieldError, match="activation") as exc:
        MuscleTorque(activation="dynamics")
    assert exc.value.field == "activation"
    with pytest.raises(FieldError, match="a0") as exc:
        simulate_torque_model(PROB.chain, [0.0, 0.01], np.zeros((1, 2 * NQ)), PROB.start, act, p,
                              a0=np.zeros(3))
    assert exc.value.field == "a0"


@pytest.fixture(scope="module")
def pitch20():
    return SpatialPitch(PROB.chain, N=20, torque=MuscleTorque(activation="drive_smoothed"), compiled=False)


@pytest.mark.unit
def test_default_guess_activations_satisfy_their_dynamics(pitch20):
    """The default guess's activations start at 0 and are integrated (Runge-Kutta) under its
    drives, so the NLP's activation rows at the guess are the collocation error only: below 1e-2
    (a row is the rate error over the rate scale 1/tau_act; at N = 20 measured 1.5e-3, largest
    where an activation leaves 0 within a few ms, 1e-5 elsewhere), where activations held at
    each interval's drive (no dynamics) give rows above 1 (measured 6). Catches the states
    written to the wrong nodes, the drives of another interval, and a start other than 0."""
    pitch = pitch20
    w = pitch.default_guess(PROB)
    T, U, X, A = pitch._unpack(w)
    assert np.all(A[0] == 0) and np.all(U >= 0) and np.all(U <= 1) and np.all((A >= 0) & (A <= 1))
    r = pitch.constraints(PROB, w).reshape(pitch.N, pitch.degree, pitch.nx)
    act_rows = r[:, :, 2 * NQ:]
    assert np.max(np.abs(act_rows)) < 1e-2, np.max(np.abs(act_rows))
    held = w.copy()
    targets = np.vstack([U[:1], np.repeat(U, pitch.degree, axis=0)])  # each interval's nodes at its drive
    held[1 + pitch.nu * pitch.N:] = np.hstack([X, targets]).ravel()
    r_held = pitch.constraints(PROB, held).reshape(pitch.N, pitch.degree, pitch.nx)[:, :, 2 * NQ:]
    assert np.max(np.abs(r_held)) > 1.0


@pytest.mark.unit
def test_guess_from_a_stateless_result_keeps_its_motion_and_drives_towards_its_activations(pitch20):
    """guess_from_stateless copies the result's release time and node states exactly, starts the
    activations at 0 and integrates them (activation rows below 1e-2, as the default guess's),
    and with the result's activations held at 1 on one generator drives its activation up
    (above 0.5 after the first 60 ms, 4 activation time constants): catches the result's
    controls ignored or read for another generator. A result of another mesh names the field."""
    from types import SimpleNamespace

    from ocp.spatial.pitch_guess import guess_from_stateless

    pitch = pitch20
    T, _, X, _ = pitch._unpack(pitch.default_guess(PROB))
    u = np.zeros((pitch.N, pitch.nu))
    u[:, 4] = 1.0
    w = guess_from_stateless(pitch, PROB, SimpleNamespace(T=T, u=u, X=X))
    T2, V, X2, A = pitch._unpack(w)
    assert T2 == T and np.array_equal(X2, X) and np.all(A[0] == 0)
    r = pitch.constraints(PROB, w).reshape(pitch.N, pitch.degree, pitch.nx)[:, :, 2 * NQ:]
    assert np.max(np.abs(r)) < 1e-2
    t = pitch.node_times(T)
    assert np.all(A[t >= 0.06, 4] > 0.5) and np.max(np.abs(np.delete(A, 4, axis=1))) < 1e-12
    with pytest.raises(FieldError, match="result") as exc:
        guess_from_stateless(pitch, PROB, SimpleNamespace(T=T, u=u[:5], X=X))
    assert exc.value.field == "result"


@pytest.mark.e2e
def test_small_pitch_with_activation_dynamics_solves_and_verifies():
    """A pitch with activation dynamics at N = 10 from the default guess, strengths 0.3 x the
    sourced table (as tests/test_spatial_muscle.py): IPOPT succeeds; drives and activations in
    [0, 1] (to IPOPT's bound relaxation), activations 0 at the start; the reported torques are the
    model's of the start nodes' activations; the re-simulation (activations integrated by CVODES)
    gives the collocated release velocity within 1 % (the study's tolerance) and the collocated
    activations at the interval ends within 0.02 (the collocation error of N = 10). Catches a
    verification that ignores the activation states, a start activation not enforced, and
    activations out of their bounds."""
    prob = PROB.replace(tau_bounds=0.3 * PROB.tau_bounds)
    model = MuscleTorque(activation="drive_smoothed")
    pitch = SpatialPitch(prob.chain, N=10, torque=model)
    r = pitch.solve(prob)
    assert r.success, r.status
    assert r.u.shape == (10, 2 * NQ) and r.a.shape == (31, 2 * NQ) and r.X.shape == (31, 2 * NQ)
    assert np.all(r.u >= -1e-7) and np.all(r.u <= 1 + 1e-7)
    assert np.all(r.a >= -1e-7) and np.all(r.a <= 1 + 1e-7) and np.all(np.abs(r.a[0]) <= 1e-7)
    starts, a0 = r.X[::pitch.degree][:-1], r.a[::pitch.degree][:-1]
    for k in (0, 5, 9):
        ref = np.asarray(model.function(NQ)(a0[k], starts[k, :NQ], starts[k, NQ:], model.params(prob))).ravel()
        assert np.allclose(r.tau[k], ref, rtol=1e-12, atol=1e-9)
    assert r.release_velocity > 0
    assert r.check.relative_difference < 1e-2, r.check
    traj, A = simulate_torque_states(prob.chain, np.linspace(0.0, r.T, 11), r.u, prob.start, model,
                                     model.params(prob), per_interval=20, a0=np.zeros(2 * NQ))
    assert np.max(np.abs(A[::20] - r.a[::pitch.degree])) < 0.02
