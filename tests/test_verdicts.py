"""Verdicts the reports state, on cases whose answer is known without the package."""

import numpy as np
import pytest

from ocp import paper_arm, simulate
from ocp.analysis import deceleration_causes, strike_metrics

T = 0.356


def test_free_strike_deceleration_is_passive():
    """Constant tau_s = 30 N m, free elbow: M^-1 is positive definite and Q = (30, 0), so the
    applied part of alpha'' is > 0 throughout; what slows the upper arm is the forearm
    (motion-dependent terms): the verdict must be 'passive'."""
    sim = simulate(paper_arm(), np.linspace(0, T, 357), [30.0, 0.0], [np.pi / 4, 0.0], events=())
    d = deceleration_causes(sim)
    assert d["mean"]["applied"] > 0 > d["mean"]["motion"]
    assert d["verdict"] == "passive"


def test_braking_torque_deceleration_is_active():
    """A shoulder torque that reverses to -30 N m at 0.15 s (elbow free) decelerates the
    upper arm actively until it stops (0.24 s, before it swings back): the applied part
    opposes its motion on average, so the verdict is not 'passive'."""
    from ocp.simulation.inputs import Piecewise

    t = np.linspace(0, 0.24, 241)
    sim = simulate(paper_arm(), t, Piecewise([0.0, 0.15, 0.24], [[30.0, 0.0], [-30.0, 0.0]]),
                   [np.pi / 4, 0.0], events=())
    assert sim.qd[-1, 0] > 0  # still moving forward, slowing down
    d = deceleration_causes(sim)
    assert d["mean"]["applied"] < 0
    assert d["verdict"] in ("active", "mixed")


def test_shoulder_reversal_is_the_first_negative_sample():
    """tau_s = 30 (1 - t / 0.2005) crosses zero between the samples at 0.200 and 0.201 s of
    a 1 ms grid: the reversal time is the first negative sample, 0.201 s."""
    t = np.linspace(0, T, 357)
    tau = np.column_stack([30.0 * (1 - t / 0.2005), np.zeros_like(t)])
    sim = simulate(paper_arm(), t, tau, [np.pi / 4, 0.0], events=())
    m = strike_metrics(sim)
    assert m["t_shoulder_reversal"] == pytest.approx(0.201, abs=1e-12)
