"""The drive form of activation dynamics (``TorqueGenerator(activation="drive")``).

``a' = v (a_max - a)/tau_act - (1 - v)(a - a_min)/tau_deact``: the sharp first-order model's
rates for excitations in [a_min, a_max], exactly (docs/activation_drive.md). The rates are read
through the wired path (``ArmActuators.state_derivative``), with activation bounds away from 0
and 1 and unequal time constants, so that a formula ignoring a bound or swapping the constants
fails.
"""

import numpy as np
import pytest

from ocp.actuators import (
    ArmActuators,
    JointActuator,
    activation_rate_sharp,
    default_arm_actuators,
    default_joint_actuator,
    drive_excitation,
    equivalent_excitation,
    excitation_drive,
    trajectory_excitation,
    with_activation,
)
from ocp.model import de_leva_arm, human_rom
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.strike import StrikeOCP

TA, TD, LO, HI = 0.015, 0.060, 0.1, 0.9
#: Rates are sums of two terms of at most (HI - LO)/TA = 53 1/s: float rounding ~1e-14 1/s.
ATOL = 1e-11


def _acts(mode="drive"):
    return ArmActuators([default_joint_actuator("elbow", activation=mode, tau_act=TA, tau_deact=TD,
                                                a_min=LO, a_max=HI)])


def _rates(acts, a, ctrl):
    """``state_derivative`` at activations ``a`` and controls ``ctrl``, each (n_t, 2)."""
    n_t = a.shape[0]
    p = np.repeat(acts.default_params()[:, None], n_t, 1)
    return np.asarray(acts.state_derivative.map(n_t)(a.T, ctrl.T, p)).T


def test_drive_bounds_give_the_sharp_rates_of_the_excitation_bounds():
    """v = 1 is u = a_max and v = 0 is u = a_min for every activation in [a_min, a_max].
    Catches swapped time constants, a sign error, a bound ignored (a_min = 0 or a_max = 1 assumed)."""
    acts = _acts()
    a = np.column_stack([np.linspace(LO, HI, 41), np.linspace(HI, LO, 41)])
    for v, u in ((1.0, HI), (0.0, LO)):
        np.testing.assert_allclose(_rates(acts, a, np.full_like(a, v)),
                                   activation_rate_sharp(u, a, TA, TD), rtol=0, atol=ATOL)


def test_drive_is_the_sharp_model_for_random_activations_and_excitations():
    """For random (a, u) in the bounds: the drive v = excitation_drive(u, a) is in [0, 1], gives
    the sharp model's rate, and drive_excitation / equivalent_excitation recover u. Catches the
    wrong time constant on either side of u = a and a wrong inverse."""
    rng = np.random.default_rng(19)
    a = rng.uniform(LO, HI, (500, 2))
    u = rng.uniform(LO, HI, (500, 2))
    u[:20] = a[:20]  # u = a: rate 0, at the switch
    v = excitation_drive(u, a, TA, TD, LO, HI)
    assert np.all((v >= -1e-12) & (v <= 1 + 1e-12))
    acts = _acts()
    rate = _rates(acts, a, v)
    np.testing.assert_allclose(rate, activation_rate_sharp(u, a, TA, TD), rtol=0, atol=ATOL)
    # u - a = tau rate: the recovered excitation to rounding of a rate times tau (~1e-13)
    np.testing.assert_allclose(drive_excitation(a, rate, TA, TD), u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(equivalent_excitation(acts, a, v), u, rtol=0, atol=1e-12)


def test_drive_rate_is_affine_in_the_drive_and_keeps_the_bounds():
    """rate(v) = (1 - v) rate(0) + v rate(1) exactly (no switch, no smoothing), with a constant
    slope; at a = a_max the rate is <= 0 and at a = a_min >= 0 for every v (the state stays in
    its bounds). Catches a nonlinearity in v and a drift out of [a_min, a_max]."""
    acts = _acts()
    rng = np.random.default_rng(5)
    a = rng.uniform(LO, HI, (200, 2))
    v = rng.uniform(0, 1, (200, 2))
    r0, r1, rv = _rates(acts, a, 0 * v), _rates(acts, a, 0 * v + 1), _rates(acts, a, v)
    np.testing.assert_allclose(rv, (1 - v) * r0 + v * r1, rtol=0, atol=ATOL)
    vv = np.linspace(0, 1, 11)[:, None].repeat(2, 1)
    assert np.all(_rates(acts, np.full_like(vv, HI), vv) <= 1e-12)
    assert np.all(_rates(acts, np.full_like(vv, LO), vv) >= -1e-12)


def test_drive_structure_and_round_trip():
    """Controls ``<label>.v`` in [0, 1] (whatever a_min, a_max), states ``<label>.a`` in
    [a_min, a_max], parameters tau_act and tau_deact without act_smoothing; to_dict / from_dict
    keep the mode; with_activation switches every generator and back."""
    acts = _acts()
    assert acts.control_names == ("elbow.extension.v", "elbow.flexion.v")
    assert acts.state_names == ("elbow.extension.a", "elbow.flexion.a")
    lb, ub = acts.control_bounds()
    assert lb.tolist() == [0.0, 0.0] and ub.tolist() == [1.0, 1.0]
    assert [b.tolist() for b in acts.state_bounds()] == [[LO, LO], [HI, HI]]
    names = acts.param_names
    assert "elbow.extension.tau_deact" in names and not any(n.endswith("act_smoothing") for n in names)
    assert ArmActuators.from_dict(acts.to_dict()) == acts
    today = _acts("dynamics")
    assert today.with_activation("drive") == acts and with_activation(acts, "dynamics") == today
    arm = default_arm_actuators(segments=3, activation="drive", ideal={"shoulder": 50.0})
    assert [j.name for j in arm.joints if isinstance(j, JointActuator)] == ["elbow", "wrist"]
    assert all(c.endswith(".v") for c in arm.control_names[1:])


@pytest.mark.parametrize("make", [
    lambda: default_joint_actuator("elbow", activation="drvie"),
    lambda: default_arm_actuators(activation="Drive"),
    lambda: with_activation(default_arm_actuators(), "excitation"),
])
def test_unknown_activation_mode_raises_naming_the_field(make):
    with pytest.raises(ValueError,
                       match=r"activation must be one of \('dynamics', 'direct', 'drive', 'drive_smoothed'\)"):
        make()


def test_two_segment_drive_strike_solves_and_verifies():
    """The two-segment strike of benchmarks/actuated.py in the drive form (N = 30): IPOPT
    converges and the optimum passes verification (CVODES re-simulation of the same dynamics,
    1 %); its equivalent excitation is in [a_min, a_max] = [0, 1] and equals 1 where the drive
    is 1. Catches a drive form that the transcription, the simulation or the verification
    does not carry (control names, state derivative, bounds)."""
    act = default_arm_actuators(activation="drive")
    prob = StrikeProblem(de_leva_arm(), horizon=0.25, actuators=act, objective="hand_speed",
                         x0=(np.pi / 4, 0.5, 0.0, 0.0), rom={"elbow": human_rom(2)[1]})
    ocp = StrikeOCP(N=30, n_segments=2, actuators=act, solver_options={"max_iter": 1000})
    res = ocp.solve(prob)
    assert res.status == "verified", res.message
    assert res.speed_final > 5.0  # a strike, not the rest state (about 11 m/s)
    u = trajectory_excitation(res.trajectory, act)
    assert sorted(u) == sorted(nm[:-2] + ".u" for nm in act.state_names)
    n_full = 0
    for nm, col in u.items():
        # IPOPT relaxes every bound by bound_relax_factor = 1e-8 (v and a may be 1e-8 outside
        # [0, 1]); u = a + tau a' then by a few 1e-8: tolerance 1e-7
        assert np.all((col >= -1e-7) & (col <= 1 + 1e-7)), nm
        full = res.trajectory.extra[nm[:-2] + ".v"] >= 1 - 1e-8
        n_full += full.sum()
        np.testing.assert_allclose(col[full], 1.0, atol=1e-7)
    assert n_full > 0  # the strike drives some generator fully
