"""Strike tasks beyond the canonical ones: directed speed, terminal angle bounds, minimum
time to reach a speed, ranges of motion per joint on three segments."""

import numpy as np
import pytest

from ocp import Chain, StrikeOCP, StrikeProblem, multistart, paper_arm

T = 0.356


def hand_velocity(q, qd, L):
    """Hand velocity of an n-segment chain, by hand: sum of L_i q_i' (sin q_i, cos q_i)."""
    return np.array([np.sum(L * np.sin(q) * qd), np.sum(L * np.cos(q) * qd)])


@pytest.fixture(scope="module")
def ocp2():
    return StrikeOCP(N=30)


def test_directed_strike_maximises_the_velocity_component(ocp2):
    """Forward (+x) hand velocity at T: verified; the CVODES final state's hand velocity,
    computed by hand, has that component (1e-6: integrator agreement); it cannot exceed
    the speed optimum (a component is at most the speed; 1 % verification slack)."""
    base = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 15), objective="hand_speed")
    fwd = multistart(ocp2, base.replace(direction=(2.0, 0.0)), n_starts=4, seed=1)
    speed = multistart(ocp2, base, n_starts=4, seed=1)
    assert fwd.success and speed.success
    assert fwd.problem.direction == (1.0, 0.0)
    sim = fwd.resim
    v = hand_velocity(sim.q[-1], sim.qd[-1], np.array([1.0, 1.0]))
    assert fwd.verification.speed_resim == pytest.approx(v[0], rel=1e-6)
    assert fwd.verification.speed == "hand·direction"
    assert fwd.speed_final <= speed.speed_final * 1.01
    assert fwd.speed_final > 0  # it does strike forward


def test_terminal_angle_bound_holds_and_costs_speed(ocp2):
    """The shoulder may not pass alpha = 1.0 rad at the end: the optimum ends at or below
    it (1e-6 rad, IPOPT's feasibility) although the unbounded optimum from the default guess
    ends beyond it. The bounded problem is solved by a 4-start search, not from the unbounded
    optimum alone: that one start's path depends on the last bits of the factorisation (with
    the BLAS on two threads it verified, on one it ran 739 iterations to a point that fails
    verification), and the bound, not that start, is what is tested."""
    free = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 10))
    r0 = ocp2.solve(free)
    assert r0.success and r0.trajectory.q[-1, 0] > 1.0
    r = multistart(ocp2, free.replace(terminal_bounds={"alpha": (-np.inf, 1.0)}), n_starts=4, seed=1)
    assert r.success
    assert r.trajectory.q[-1, 0] <= 1.0 + 1e-6
    assert r.resim.q[-1, 0] <= 1.0 + 0.01  # the re-simulation too, within verification



def test_minimum_time_to_reach_a_hand_speed(ocp2):
    """Minimum time for the hand to reach 20 m/s: the final speed constraint holds (1e-6 m/s),
    the result is verified, and the maximal hand speed at that final time is at least
    20 m/s (the minimum-time strike is a feasible point of it; 1 % verification slack)."""
    prob = StrikeProblem(paper_arm(), horizon=(0.05, 1.0), tau_max=(30, 15),
                         objective="min_time", final_speed=20.0)
    r = ocp2.solve(prob)
    assert r.success, r.message
    assert r.hand_speed_final >= 20.0 - 1e-6 and r.speed_final == pytest.approx(r.hand_speed_final)
    assert 0.05 < r.horizon < 1.0
    fixed = StrikeProblem(paper_arm(), horizon=r.horizon, tau_max=(30, 15), objective="hand_speed")
    best = ocp2.solve(fixed, guess=r)
    assert best.success and best.hand_speed_final >= 20.0 * 0.99


def test_three_segments_with_ranges_of_motion_per_joint():
    """A three-segment arm (upper arm, forearm, hand), elbow and wrist ranges of motion: the
    optimum is verified, its joint angles stay within both ranges at every collocation
    point (1e-6 rad) and in the re-simulation (0.02 rad: the verification's 1 % of the
    angles' range), and without the wrist's range the optimum leaves it (the range binds)."""
    ch = Chain.from_arrays([0.3, 0.27, 0.09], [2.0, 1.2, 0.45], [0.013, 0.0075, 0.0009],
                           coms=[0.17, 0.12, 0.07])
    rom = {"elbow": (0.0, 2.5), "wrist": (-1.0, 1.2)}
    prob = StrikeProblem(ch, horizon=0.25, tau_max=(60, 40, 10), objective="hand_speed",
                         x0=(np.pi / 4, 0.2, 0.0, 0, 0, 0), rom=rom)
    ocp3 = StrikeOCP(n_segments=3, N=30)
    r = ocp3.solve(prob)
    assert r.success, r.message
    for tr, tol in ((r.trajectory, 1e-6), (r.resim, 0.02)):
        elbow = tr.q[:, 0] - tr.q[:, 1]
        wrist = tr.q[:, 1] - tr.q[:, 2]
        assert elbow.min() >= -tol and elbow.max() <= 2.5 + tol
        assert wrist.min() >= -1.0 - tol and wrist.max() <= 1.2 + tol
    v = hand_velocity(r.resim.q[-1], r.resim.qd[-1], ch.lengths)
    assert r.verification.speed_resim == pytest.approx(np.linalg.norm(v), rel=1e-6)
    # without the wrist's range the wrist leaves it (the range binds): the bound is the cause
    loose = ocp3.solve(prob.replace(rom={"elbow": (0.0, 2.5)}), guess=r, N=r.N)
    wrist = loose.trajectory.q[:, 1] - loose.trajectory.q[:, 2]
    assert loose.success and (wrist.min() < -1.0 - 1e-3 or wrist.max() > 1.2 + 1e-3)


def test_minimum_effort_to_reach_a_hand_speed(ocp2):
    """Minimum integral of squared torques for the hand to reach 15 m/s at T: the speed
    constraint is active (reaching more costs effort; 1e-5 m/s), the effort is below that of
    the maximal-speed strike, which is feasible for it (it reaches more than 15 m/s), and the
    result is verified."""
    fast = ocp2.solve(StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 15), objective="hand_speed"))
    assert fast.success and fast.hand_speed_final > 15.0
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 15), objective="min_effort",
                         final_speed=15.0)
    r = ocp2.solve(prob, guess=fast)
    assert r.success, r.message
    assert r.hand_speed_final == pytest.approx(15.0, abs=1e-5)

    def effort(res):
        h = res.horizon / res.N
        return float(np.sum(res.torques ** 2) * h)  # piecewise-constant controls: exact
    assert effort(r) < effort(fast)
