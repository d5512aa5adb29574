"""ocp.analysis.whip_share and energy_split: the one definition of the whip share.

whip_share_j = (transfer_j + lock work_j) / gain_j, on budgets computed by hand; on a
relaxed elbow (all whip); on an arm whose elbow is locked throughout (the lock's holding
moment brings all the forearm's energy, which equals the rigid body's closed form); and
equal, number for number, to energy_budget's transfer_share (the sweep's whip share).
"""

import math

import numpy as np
import pytest

from ocp.actuators import ArmActuators, IdealTorque
from ocp.analysis import energy_budget, energy_split, whip_share
from ocp.model import Chain, Segment
from ocp.optimal.problem import StrikeProblem
from ocp.simulation.forward import simulate
from ocp.strategies import onsets_of, run_forward

L1, L2, C1, C2, M1, M2, I1, I2 = 1.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.02, 0.02


def _chain(n=2, g=9.81):
    segs = [Segment(L1, M1, C1, I1, "upper_arm"), Segment(L2, M2, C2, I2, "forearm"),
            Segment(0.2, 0.3, 0.1, 0.002, "hand")][:n]
    return Chain(segs, g=g)


def test_whip_share_by_hand():
    b = {"work_joint1_J": 10.0, "work_joint2_J": 1.0, "transfer_joint1_J": 0.0,
         "subchain1_energy_gain_J": 11.0, "transfer_joint2_J": 3.0, "subchain2_energy_gain_J": 4.0}
    assert whip_share(b) == 0.75 and whip_share(b, 2) == 0.75
    assert whip_share(b, 2, lock_work=0.5) == 0.875
    assert whip_share(b, 1) == 0.0
    arm = {"transfer_to_forearm_J": 3.0, "forearm_energy_gain_J": 4.0}
    assert whip_share(arm) == 0.75 and whip_share(arm, 2, lock_work=-1.0) == 0.5
    assert math.isnan(whip_share({"transfer_to_forearm_J": 1.0, "forearm_energy_gain_J": 0.0}))
    three = dict(b, work_joint3_J=0.5, transfer_joint3_J=-0.2, subchain3_energy_gain_J=0.8)
    assert whip_share(three) == pytest.approx(-0.25)  # default: the distal joint
    with pytest.raises(ValueError):
        whip_share(b, 3)
    with pytest.raises(ValueError):
        whip_share({"x": 1.0})


@pytest.mark.parametrize("n", [2, 3])
def test_relaxed_distal_joints_are_all_whip_and_equal_the_transfer_share(n):
    """No torque at the distal joints: the distal sub-chain gains its energy only through the
    joint force (share 1 to the trapezoidal rule's error); and whip_share is, number for
    number, energy_budget's transfer_share (what ocp.sweep reports)."""
    ch = _chain(n)
    t = np.linspace(0.0, 0.3, 3001)
    q0 = [0.8] * n
    sim = simulate(ch, t, [40.0] + [0.0] * (n - 1), q0, convention="joint", events=())
    b = energy_budget(sim, per_joint=True)
    assert whip_share(sim) == pytest.approx(1.0, abs=1e-4)
    assert whip_share(b, n) == b[f"transfer_share_joint{n}"]
    if n == 2:
        arm = energy_budget(sim)
        assert whip_share(arm) == arm["transfer_share"]


def test_locked_elbow_energy_arrives_through_the_lock():
    """The delay strategy with d beyond the end: the elbow locked straight throughout, its
    agonist off. No gravity: the arm turns as one rigid body, the forearm's energy gain is
    1/2 (I2 + m2 (L1 + c2)^2) w^2; the actuators do no work on the forearm, the lock's
    holding moment and the joint force bring all of it: whip share 1."""
    act = ArmActuators([IdealTorque("shoulder", 30.0), IdealTorque("elbow", 15.0)])
    p = StrikeProblem(_chain(2, g=0.0), horizon=(0.05, 0.4), actuators=act, objective="hand_speed",
                      x0=(0.0, 0.0, 0.0, 0.0))
    T = 0.2
    traj = run_forward(p, onsets_of("delay", 2, 1.0), 1.0, T, 2001)
    frame, bud = energy_split(traj, act)
    w = traj.qd[-1, 0]
    gain = 0.5 * (I2 + M2 * (L1 + C2) ** 2) * w**2
    assert bud["subchain2_energy_gain_J"] == pytest.approx(gain, rel=1e-8)
    assert abs(bud["actuator_work_on_subchain2_J"]) <= 1e-12
    assert bud["lock_work_on_subchain2_J"] != 0.0
    assert bud["whip_share_joint2"] == whip_share(bud, 2, lock_work=bud["lock_work_on_subchain2_J"])
    assert bud["whip_share_joint2"] == pytest.approx(1.0, abs=1e-5)
    assert abs(bud["balance_residual_joint2_J"]) <= 1e-5 * gain
    assert frame["cum_actuators_on_subchain2_J"].abs().max() <= 1e-12
    np.testing.assert_allclose(frame["cum_transfer_joint2_J"] + frame["cum_lock_on_subchain2_J"],
                               frame["subchain2_energy_gain_J"], atol=1e-5 * gain)
