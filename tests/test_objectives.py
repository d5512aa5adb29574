"""Objectives against independent computations from the optimum's own outputs.

Each test recomputes what an objective measures from the result's torques and
trajectory with formulas written here, not through the transcription, so a wrong
quadrature weight or a wrong objective point fails:
- the minimum-effort cost is ``w * integral of |u|^2 dt`` with ``w = 1e-2`` (the
  documented weight of :attr:`StrikeProblem.weights`); with piecewise-constant
  controls the integral is exact: ``sum(u_k^2) * T / N``;
- the distal-CM objective is the speed of the *lumped* distal CM: forearm and a ball
  in the hand together, at ``(m c + m_b d_b) / (m + m_b)`` from the elbow.
"""

import numpy as np
import pytest

from ocp import StrikeOCP, StrikeProblem, paper_arm
from ocp.model import Chain, PointMass

T_STAR = 0.3561142300819919  # the paper's first straight-arm instant, s


def _effort(res) -> float:
    h = res.horizon / res.N
    return float(np.sum(np.asarray(res.torques) ** 2) * h)


@pytest.mark.parametrize("free", [False, True], ids=["fixed_horizon", "free_horizon"])
def test_min_effort_cost_is_the_effort_integral(free):
    """Tolerance 1e-9 relative: the cost and the sum are the same floating-point terms
    summed in another order. Without the time step the cost would be N / T times larger
    (a factor 34 here); a wrong weight changes it by the weight's ratio."""
    fast = StrikeOCP(N=12).solve(StrikeProblem(paper_arm(), horizon=T_STAR, tau_max=(30, 15),
                                               objective="hand_speed"))
    prob = StrikeProblem(paper_arm(), horizon=(0.3, 0.4) if free else T_STAR, tau_max=(30, 15),
                         objective="min_effort", final_speed=0.8 * fast.hand_speed_final)
    r = StrikeOCP(N=12).solve(prob, guess=fast)
    assert r.converged, r.message
    assert prob.weights[3] == 1e-2 and prob.regularisation == 0
    assert r.cost == pytest.approx(1e-2 * _effort(r), rel=1e-9)


def _lumped_cm_speed(chain: Chain, q, qd) -> float:
    """Speed of the distal segment's CM lumped with its point masses, by hand."""
    L = [s.length for s in chain.segments]
    seg = chain.segments[-1]
    balls = [p for p in chain.point_masses if p.segment == len(L) - 1]
    m = seg.mass + sum(p.mass for p in balls)
    c = (seg.mass * seg.com + sum(p.mass * p.distance for p in balls)) / m
    # a segment of angle q points along e(q) = (-cos q, sin q); its velocity is qd * (sin q, cos q)
    v = np.zeros(2)
    for i in range(len(L) - 1):
        v += L[i] * qd[i] * np.array([np.sin(q[i]), np.cos(q[i])])
    v += c * qd[-1] * np.array([np.sin(q[-1]), np.cos(q[-1])])
    return float(np.linalg.norm(v))


def test_distal_cm_objective_is_the_lumped_cm_with_the_ball():
    """A 0.4 kg ball at the hand moves the forearm's CM from 0.5 m to 0.72 m from the elbow;
    the optimum's objective must be that point's speed (tolerance 1e-6 relative: the
    collocation state and the trajectory's last row are the same numbers; the objective's
    own CM would differ by tens of percent)."""
    arm = paper_arm()
    chain = Chain(arm.segments, g=arm.g, point_masses=(PointMass(1, 1.0, 0.4, "ball"),))
    prob = StrikeProblem(chain, horizon=T_STAR, tau_max=(30, 15), objective="cm_speed")
    k, d = prob.speed_point()
    assert k == 1 and d == pytest.approx((0.5 * 0.5 + 0.4 * 1.0) / 0.9, rel=1e-12)
    r = StrikeOCP(N=16).solve(prob)
    assert r.converged, r.message
    tr = r.trajectory
    expected = _lumped_cm_speed(chain, tr.q[-1], tr.qd[-1])
    own_cm = _lumped_cm_speed(arm, tr.q[-1], tr.qd[-1])
    assert abs(expected - own_cm) > 0.05 * expected  # the test can tell the two points apart
    assert r.speed_final == pytest.approx(expected, rel=1e-6)
    assert r.cm_speed_final == pytest.approx(expected, rel=1e-6)
