"""ocp.strategies: the release rule, the forward strategies and the delay search.

The release rule on constructed motions whose best release is known in closed form; each
forward strategy on a small arm with ideal torque sources against an independent
integration (tests/reference.py's hand-derived equations, scipy) or, for the locked
joint, the rigid body's closed form; the delay search on a constructed function.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from reference import paper_rhs
from scipy.integrate import solve_ivp

from ocp.actuators import ArmActuators, IdealTorque
from ocp.model import Chain, Segment
from ocp.optimal.problem import StrikeProblem
from ocp.strategies import (
    agonist_index,
    agonist_vector,
    delay_search,
    forward_outcome,
    grid_then_brent,
    joint_angles,
    objective_speed,
    onsets_of,
    release,
    rom_exit,
    run_forward,
)

L1, L2, C1, C2, M1, M2, I1, I2 = 1.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.02, 0.02
TAU1, TAU2 = 30.0, 15.0


def _chain(g=0.0):
    return Chain((Segment(L1, M1, C1, I1, "upper_arm"), Segment(L2, M2, C2, I2, "forearm")), g=g)


def _problem(rom=None, direction=(1.0, 0.0), horizon=(0.05, 0.4), q0=0.0, actuators=None, g=0.0):
    act = actuators or ArmActuators([IdealTorque("shoulder", TAU1, TAU1), IdealTorque("elbow", TAU2, TAU2)])
    return StrikeProblem(_chain(g), horizon=horizon, actuators=act, objective="hand_speed",
                         direction=direction, x0=(q0, q0, 0.0, 0.0), rom=rom,
                         terminal_bounds={"alpha": (-np.inf, math.pi)})


class _Motion:
    """A constructed 'simulation': q1 = w1 t, q2 = w2 t (rad), exact at every instant."""

    def __init__(self, w1, w2, t_end=0.4, n=401):
        self.w = np.array([w1, w2])
        self.t = np.linspace(0.0, t_end, n)
        self.q = np.outer(self.t, self.w)
        self.qd = np.tile(self.w, (n, 1))

    def state_at(self, t):
        return np.r_[self.w * t, self.w]


def _vx(m, t):
    """Forward (+x) hand velocity by hand: sum L_i q_i' sin q_i (e(q) = (-cos q, sin q))."""
    q = m.w * t
    return L1 * m.w[0] * math.sin(q[0]) + L2 * m.w[1] * math.sin(q[1])


# ------------------------------------------------------------------ the release rule
def test_release_interior_maximum():
    """A rigid rotation at 10 rad/s: v_x = (L1 + L2) w sin(w t), largest at w t = pi/2."""
    m, p = _Motion(10.0, 10.0), _problem()
    r = release(m, p)
    assert r["bound"] == "interior maximum"
    assert r["t"] == pytest.approx(math.pi / 20, abs=1e-7)
    assert r["speed"] == pytest.approx((L1 + L2) * 10.0, rel=1e-12)


def test_release_terminal_and_horizon_bounds():
    """Downward velocity -v_y = -(L1 + L2) w cos(w t) grows until alpha = pi (t = pi / w):
    the terminal bound decides; a slow rotation is released at the horizon's end."""
    r = release(_Motion(10.0, 10.0), _problem(direction=(0.0, -1.0)))
    assert r["bound"] == "terminal bound (alpha <= pi)"
    assert r["t"] == pytest.approx(math.pi / 10, abs=1e-10)
    assert r["speed"] == pytest.approx((L1 + L2) * 10.0, rel=1e-9)
    m = _Motion(2.0, 2.0, t_end=0.5, n=501)  # simulated beyond the horizon's end
    r = release(m, _problem())
    assert r["bound"] == "horizon upper bound" and r["t"] == pytest.approx(0.4, abs=1e-12)
    assert r["speed"] == pytest.approx(_vx(m, 0.4), rel=1e-12)


def test_release_range_of_motion():
    """The elbow flexes at 5 rad/s (joint angle q1 - q2 = 5 t) in a range of 0..0.5 rad: it
    leaves the range at t = 0.1 s, before the unconstrained maximum; ignoring the range
    gives the interior maximum; a range left before the earliest release admits none."""
    m = _Motion(10.0, 5.0)
    r = release(m, _problem(rom={"elbow": (0.0, 0.5)}))
    assert r["bound"] == "range of motion"
    assert r["t"] == pytest.approx(0.1, abs=1e-10)
    assert r["speed"] == pytest.approx(_vx(m, 0.1), rel=1e-9)
    free = release(m, _problem(rom={"elbow": (0.0, 0.5)}), respect_rom=False)
    assert free["bound"] == "interior maximum" and free["t"] > 0.1
    assert free["speed"] >= r["speed"]
    none = release(m, _problem(rom={"elbow": (0.0, 0.1)}))  # leaves at 0.02 s < 0.05 s
    assert none["bound"] == "no admissible release" and math.isnan(none["speed"])
    ex = rom_exit(m, _problem(rom={"elbow": (0.0, 0.5)}))
    assert ex["joint"] == "elbow" and ex["side"] == "beyond full flexion"
    assert 0.1 <= ex["t"] <= 0.1 + 1e-3
    assert ex["worst_deg"] == pytest.approx(math.degrees(5.0 * 0.4 - 0.5))


def test_joint_angles_and_objective_speed():
    q = np.array([[0.3, 0.1], [1.0, 1.5]])
    np.testing.assert_allclose(joint_angles(q), [[0.3, 0.2], [1.0, -0.5]])
    qd = np.array([[2.0, 3.0], [1.0, -1.0]])
    v = objective_speed(_problem(), q, qd)
    np.testing.assert_allclose(v, L1 * qd[:, 0] * np.sin(q[:, 0]) + L2 * qd[:, 1] * np.sin(q[:, 1]),
                               rtol=1e-12)


# ------------------------------------------------------------------ the strategies
def _reference(Q, y0, t0, t1):
    """The hand-derived two-segment equations (tests/reference.py), scipy at rtol 1e-12;
    Q = generalised forces on the segment angles (tau_s - tau_e, tau_e)."""
    rhs = paper_rhs(Q=Q, L1=L1, c1=C1, c2=C2, m1=M1, m2=M2, I1=I1, I2=I2, g=0.0)
    return solve_ivp(rhs, (t0, t1), y0, rtol=1e-12, atol=1e-12).y[:, -1]


def test_agonists_and_onsets():
    act = _problem().actuators
    assert agonist_index(act) == [0, 1]
    np.testing.assert_allclose(agonist_vector(act, [0]), [TAU1, 0.0])
    np.testing.assert_allclose(agonist_vector(act, [0, 1]), [TAU1, TAU2])
    assert onsets_of("free_whip", 3) == [0.0, math.inf, math.inf]
    assert onsets_of("simultaneous", 2) == [0.0, 0.0]
    assert onsets_of("delay", 3, 0.1) == [0.0, 0.1, 0.1]


@pytest.mark.parametrize("strategy, Q", [("free_whip", (TAU1, 0.0)),
                                         ("simultaneous", (TAU1 - TAU2, TAU2))])
def test_free_whip_and_simultaneous_against_reference(strategy, Q):
    p = _problem()
    sim = run_forward(p, onsets_of(strategy, 2), 0.0, 0.3, 31)
    ref = _reference(Q, [0.0, 0.0, 0.0, 0.0], 0.0, 0.3)
    np.testing.assert_allclose(np.r_[sim.q[-1], sim.qd[-1]], ref, rtol=1e-7, atol=1e-8)


def test_locked_joint_is_a_rigid_body_then_delay_against_reference():
    """Delay strategy: until d the elbow is locked straight and the arm turns as one rigid
    body, q = 1/2 (tau_s / I_O) t^2 with I_O its inertia about the shoulder; from d both
    agonists are on (the reference equations from the state at d)."""
    d, T = 0.1, 0.25
    p = _problem()
    sim = run_forward(p, onsets_of("delay", 2, d), d, T, 251)
    I_O = I1 + M1 * C1**2 + I2 + M2 * (L1 + C2) ** 2
    acc = TAU1 / I_O
    pre = sim.t <= d - 1e-12
    np.testing.assert_allclose(sim.q[pre, 0], 0.5 * acc * sim.t[pre] ** 2, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(sim.q[pre, 1], sim.q[pre, 0], atol=1e-9)  # locked straight
    y_d = [0.5 * acc * d**2, 0.5 * acc * d**2, acc * d, acc * d]
    ref = _reference((TAU1 - TAU2, TAU2), y_d, d, T)
    np.testing.assert_allclose(np.r_[sim.q[-1], sim.qd[-1]], ref, rtol=1e-6, atol=1e-7)


def _case(problem):
    return SimpleNamespace(n=2, group="test_arm", problems={"ideal": problem})


def test_forward_outcome_released_by_the_rule_and_verified():
    p = _problem(rom={"elbow": (-0.5, 2.5)})
    o = forward_outcome(_case(p), "ideal", "free_whip", 0.0, search_points=201, n_out=101)
    assert o.status == "verified", o.message
    assert o.name == "free_whip_ideal" and o.label == "test_arm_free_whip_ideal"
    lo, hi = p.horizon_bounds
    assert lo <= o.t_release <= hi and o.traj.t[-1] == pytest.approx(o.t_release)
    assert math.isnan(o.delay) and o.lock_until == 0.0
    ref = _reference((TAU1, 0.0), [0.0, 0.0, 0.0, 0.0], 0.0, o.t_release)
    assert o.speed == pytest.approx(L1 * ref[2] * math.sin(ref[0]) + L2 * ref[3] * math.sin(ref[1]),
                                    rel=1e-7)


def test_delay_search_contains_simultaneous_and_is_not_below_it():
    """d = 0 is a grid point and is simultaneous activation without a lock: the delay
    strategy's table has that speed and its optimum is not below it."""
    p = _problem(rom={"elbow": (-0.5, 2.5)})
    case = _case(p)
    sim = forward_outcome(case, "ideal", "simultaneous", 0.0, search_points=201, n_out=51)
    o = delay_search(case, "ideal", grid_points=5, maxiter=6, search_points=201, n_out=51)
    tab = o.search
    assert list(tab["delay_s"]) == sorted(tab["delay_s"]) and tab["delay_s"].iloc[0] == 0.0
    assert set(tab["phase"]) <= {"grid", "refine"} and (tab["phase"] == "grid").sum() == 5
    assert tab["speed_m_s"].iloc[0] == pytest.approx(sim.speed, rel=1e-9)
    assert o.speed >= sim.speed * (1 - 1e-9) and o.delay == tab.loc[tab["speed_m_s"].idxmax(), "delay_s"]
    assert o.lock_until == o.delay


# ------------------------------------------------------------------ the delay search
def test_grid_then_brent_finds_a_known_optimum():
    f = lambda d: 2.0 - (d - 0.1234) ** 2  # noqa: E731
    r = grid_then_brent(f, np.linspace(0.0, 1.0, 11), xatol=1e-9)
    assert r.best == pytest.approx(0.1234, abs=1e-7) and r.converged
    assert r.seen[r.best] == max(r.seen.values())
    assert all(float(g) in r.seen for g in np.linspace(0.0, 1.0, 11))


def test_grid_then_brent_optimum_at_the_edge_and_iteration_limit():
    r = grid_then_brent(lambda d: -d, np.linspace(0.0, 1.0, 5), xatol=1e-6)
    assert r.best == 0.0 and len(r.seen) > 5  # Brent looked inside (0, 0.25) and found less
    r = grid_then_brent(lambda d: -(d - 0.3) ** 2, np.linspace(0.0, 1.0, 5), xatol=1e-12, maxiter=2)
    assert not r.converged and len(r.seen) <= 5 + 3
    assert r.seen[r.best] >= r.seen[0.25]
