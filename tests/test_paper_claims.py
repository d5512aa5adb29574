"""The paper's claims, tested on the physics itself (ocp.simulation.forward), not through a study.

The paper's case: Table 1 arm, moment tau_1 = 30 N m on the upper arm, free elbow
(tau_2 = 0, "segment" convention), start at rest with alpha0 = pi/4, beta0 = 0.
Event times come from the package's root finding; each one is cross-checked
against scipy's solve_ivp events on the hand-written right-hand side
tests/reference.paper_rhs, and every quantity a claim is judged on (speeds, angles,
accelerations) is recomputed from the state with the hand formulas of
tests/reference.py. The first straight instant T* itself is already cross-checked
against scipy in tests/test_simulate.py::test_first_straight_instant.
"""

import numpy as np
import pytest
from reference import arm_closed_form, chain_points, paper_rhs
from scipy.integrate import solve_ivp

from ocp.analysis import amplitude_trend, induced_accelerations, states_at
from ocp.model import paper_arm
from ocp.simulation.forward import simulate

Q0 = [np.pi / 4, 0.0]
TAU = [30.0, 0.0]
PARAMS = (1.0, 0.5, 0.5, 0.5, 0.5, 0.02, 0.02, 9.81)  # L1, c1, c2, m1, m2, I1, I2, g (Table 1)
RHS = paper_rhs(Q=TAU)
# Window for "at the straight instant": 5 ms is 1.4 % of T* (~0.36 s, the stroke's time
# scale) and half the ~0.01 s resolution at which the paper's Fig. 3 can be read; a peak
# within it is "at" T* for the paper's purposes, one further before T* is a distinct
# earlier maximum.
AT_STRAIGHT_S = 5e-3
# Package events vs scipy events: both integrate at rtol <= 1e-10 and locate roots to
# <= 1e-10 s; 1e-8 s leaves the measured ~5e-11 s difference two orders of margin.
EVENT_AGREEMENT_S = 1e-8


def _points(y):
    """Hand kinematics and accelerations at one state y = (a, b, a', b')."""
    y = np.asarray(y, dtype=float)
    qdd = np.asarray(RHS(0.0, y))[2:]
    return chain_points(y[:2], y[2:], qdd, [1.0, 1.0], [0.5, 0.5]), qdd


def cm_speed(y):
    return float(np.linalg.norm(_points(y)[0]["cm_vel"][1]))


def hand_speed(y):
    return float(np.linalg.norm(_points(y)[0]["joint_vel"][2]))


def cm_speed_rate(t, y):
    """d/dt |v_cm2|^2 / 2 = v . a, by hand: zero at an extremum of the forearm CM speed."""
    p, _ = _points(y)
    return float(p["cm_vel"][1] @ p["cm_acc"][1])


def hand_speed_rate(t, y):
    p, _ = _points(y)
    return float(p["joint_vel"][2] @ p["joint_acc"][2])


def alpha_ddot(t, y):
    return RHS(t, y)[2]


def beta_ddot(t, y):
    return RHS(t, y)[3]


def straight(t, y):
    return y[0] - y[1]


for _f in (cm_speed_rate, hand_speed_rate, alpha_ddot, beta_ddot):
    _f.direction = -1  # maxima only: the rate crosses zero downward


@pytest.fixture(scope="module")
def strike():
    t = np.linspace(0.0, 0.5, 501)
    return simulate(paper_arm(), t, TAU, Q0, convention="segment",
                    events=("straight", "q1_dot_peak", "q2_dot_peak", "cm_speed_peak",
                            "joint_extremum"), rtol=1e-10, atol=1e-10)


@pytest.fixture(scope="module")
def scipy_events():
    fns = (straight, alpha_ddot, beta_ddot, cm_speed_rate, hand_speed_rate)
    r = solve_ivp(RHS, (0.0, 0.5), [Q0[0], Q0[1], 0.0, 0.0], method="DOP853", rtol=1e-12,
                  atol=1e-12, events=fns)
    assert r.success
    return dict(zip(("straight", "q1_dot_peak", "q2_dot_peak", "cm_speed_peak", "hand_peak"),
                    r.t_events))


@pytest.fixture(scope="module")
def long_run():
    t = np.linspace(0.0, 4.0, 4001)
    return simulate(paper_arm(), t, TAU, Q0, convention="segment", events=("joint_extremum",),
                    rtol=1e-10, atol=1e-10)


def _first_stroke_end(sim):
    t_star = sim.first("straight")
    ext = sim.events["joint_extremum"]
    return float(ext[ext > t_star][0])


def test_events_agree_with_scipy(strike, scipy_events):
    """Angular-velocity peaks and CM-speed peaks: package roots equal scipy's events."""
    for name in ("straight", "q1_dot_peak", "q2_dot_peak", "cm_speed_peak"):
        ours, ref = strike.events[name], scipy_events[name]
        assert len(ours) == len(ref) and len(ours) > 0, name
        np.testing.assert_allclose(ours, ref, rtol=0, atol=EVENT_AGREEMENT_S, err_msg=name)


def test_proximal_velocity_peaks_before_distal(strike):
    """Claim 1: in the first stroke alpha' peaks first, beta' later (proximal to distal).

    The event instants are genuine maxima: there alpha'' (resp. beta'') from the
    hand-written RHS vanishes to 1e-7 of its range (Newton stops at 1e-12 s), and
    they are the largest sampled angular velocities of the stroke, to one 1 ms step.
    """
    end = _first_stroke_end(strike)
    t_a, t_b = strike.first("q1_dot_peak"), strike.first("q2_dot_peak")
    assert 0 < t_a < t_b <= end
    assert t_b - t_a > 10 * (strike.t[1] - strike.t[0])  # clearly resolved, not a tie
    stroke = strike.t <= end
    for i, tk in ((0, t_a), (1, t_b)):
        y = strike.state_at(tk)
        acc_range = np.abs(strike.qdd[stroke, i]).max()
        assert abs(RHS(tk, y)[2 + i]) < 1e-7 * acc_range
        k = int(np.argmax(strike.qd[stroke, i]))
        assert abs(strike.t[k] - tk) <= strike.t[1] - strike.t[0]
        assert y[2 + i] >= strike.qd[stroke, i].max()  # the event state is the peak


def test_cm_speed_peaks_before_straight_but_hand_speed_at_it(strike, scipy_events):
    """Claim 2 revisited: the forearm CM speed has a local maximum BEFORE the first straight
    instant T*, more than the 5 ms window earlier, and is lower at T*; the hand's speed
    peaks within the window of T*. Speeds from the hand kinematics of the state.
    """
    t_star = strike.first("straight")
    peaks = strike.events["cm_speed_peak"]
    before = peaks[peaks < t_star]
    assert before.size, "no CM-speed maximum before T*"
    t_cm = float(before[-1])
    assert t_star - t_cm > AT_STRAIGHT_S
    assert np.all(np.abs(peaks - t_star) > AT_STRAIGHT_S)  # no CM maximum at T* itself
    y_cm, y_star = strike.state_at(t_cm), strike.state_at(t_star)
    # a true local maximum: rate zero (to 1e-7 of v^2 / T*) and lower 1 ms on either side
    assert abs(cm_speed_rate(t_cm, y_cm)) < 1e-7 * cm_speed(y_cm) ** 2 / t_star
    for dt in (-1e-3, 1e-3):
        assert cm_speed(strike.state_at(t_cm + dt)) < cm_speed(y_cm)
    # at T* the CM is slower than at its peak, by far more than the 1e-8 state error
    assert cm_speed(y_star) < (1 - 1e-4) * cm_speed(y_cm)
    # the package's own speed column at the event agrees with the hand value (1e-9 m/s)
    at = states_at(strike, [t_cm, t_star])
    np.testing.assert_allclose(at["cm_speed"], [cm_speed(y_cm), cm_speed(y_star)], atol=1e-9)
    # hand speed: its maximum nearest T*, from scipy's event on the reference RHS, and
    # confirmed on the package's states (rate changes sign across it)
    hand = scipy_events["hand_peak"]
    assert hand.size
    t_h = float(hand[np.argmin(np.abs(hand - t_star))])
    assert abs(t_h - t_star) < AT_STRAIGHT_S
    r_lo = hand_speed_rate(0, strike.state_at(t_h - 1e-4))
    r_hi = hand_speed_rate(0, strike.state_at(t_h + 1e-4))
    assert r_lo > 0 > r_hi
    assert hand_speed(strike.state_at(t_h)) > hand_speed(strike.state_at(t_cm))


def test_joint_angle_extrema_alternate_and_tend_to_straight(long_run):
    """Claim 3 over 4 s: joint-angle extrema alternate flexion / extension, each series
    moves monotonically toward straight (180 deg).

    Angles from the state (180 - degrees(alpha - beta)); each event is a genuine
    extremum (alpha' - beta' ~ 0 to 1e-6 of the velocity scale), and the list is
    complete: alpha' - beta' changes sign on the 1 ms grid exactly once per event.
    """
    ext = long_run.events["joint_extremum"]
    assert ext.size >= 20
    X = np.array([long_run.state_at(t) for t in ext])
    vscale = np.abs(long_run.qd).max()
    assert np.abs(X[:, 2] - X[:, 3]).max() < 1e-6 * vscale
    rel = (long_run.qd[:, 0] - long_run.qd[:, 1])[1:]  # t = 0 (rest, rel = 0) left out
    assert np.count_nonzero(np.sign(rel[1:]) != np.sign(rel[:-1])) == ext.size
    angle = 180.0 - np.degrees(X[:, 0] - X[:, 1])
    side = np.sign(angle - 180.0)
    assert side[0] < 0  # the first extremum is the flexion of the first stroke
    assert np.all(side != 0) and np.all(side[1:] == -side[:-1])  # strictly alternating
    flex, extn = angle[side < 0], angle[side > 0]
    assert np.all(np.diff(flex) > 0) and np.all(flex < 180)
    assert np.all(np.diff(extn) < 0) and np.all(extn > 180)
    # consistency of the package's summary with this independent reading
    trend = amplitude_trend(states_at(long_run, ext))
    assert trend["flexion_monotone"] and trend["extension_monotone"]
    np.testing.assert_allclose(trend["flexion_peaks_deg"], flex, atol=1e-8)


def test_upper_arm_deceleration_is_passive(strike):
    """After alpha' peaks, the upper arm decelerates while the applied moment keeps pushing
    it forward: the applied part of alpha'' stays positive, the motion-dependent part
    is negative and the largest, and alone exceeds the whole deceleration.

    Decomposition by hand from arm_closed_form (M^-1 Q, -M^-1 c, -M^-1 G) on the
    sampled states, and the package's induced_accelerations agrees with it (1e-9 of the
    largest acceleration, round-off).
    """
    t = strike.t
    t_a = strike.first("q1_dot_peak")
    qdd_ref = np.array([RHS(0, np.r_[q, qd])[2:] for q, qd in zip(strike.q, strike.qd)])
    after = np.flatnonzero(t > t_a)
    stop = after[np.argmax(qdd_ref[after, 0] >= 0)]  # first sample accelerating again
    decel = slice(after[0], stop)
    assert stop - after[0] >= 20  # a deceleration phase of >= 20 ms, not a blip
    assert np.all(qdd_ref[decel, 0] < 0)
    assert strike.qd[stop, 0] < strike.qd[after[0], 0]  # the upper arm really slowed down
    parts = {"applied": [], "motion": [], "gravity": []}
    for q, qd in zip(strike.q[decel], strike.qd[decel]):
        M, c, G = arm_closed_form(q, qd, *PARAMS)
        parts["applied"].append(np.linalg.solve(M, np.array(TAU))[0])
        parts["motion"].append(np.linalg.solve(M, -c)[0])
        parts["gravity"].append(np.linalg.solve(M, -G)[0])
    ap, mo, gr = (np.array(parts[k]) for k in ("applied", "motion", "gravity"))
    total = qdd_ref[decel, 0]
    np.testing.assert_allclose(ap + mo + gr, total, rtol=0, atol=1e-9 * np.abs(total).max())
    assert np.all(ap > 0)  # the moment never brakes the upper arm
    assert np.all(mo < 0) and np.all(mo < total)  # motion terms alone exceed the braking
    assert np.all(np.abs(mo) > np.maximum(np.abs(ap), np.abs(gr)))  # and dominate
    ia = induced_accelerations(strike).iloc[decel]
    scale = np.abs(total).max()
    for key, ref in (("applied", ap), ("motion", mo), ("gravity", gr)):
        np.testing.assert_allclose(ia[f"alpha_ddot_{key}"], ref, rtol=0, atol=1e-9 * scale)
