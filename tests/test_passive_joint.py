"""PassiveJoint (ocp/actuators/passive.py): a joint spring and damper, tau = -k (theta - theta_0) - c theta'.

The actuator type added through the protocol alone: its torque against the hand formula, the
work-energy balance of a forward simulation with it, an optimal strike with a passive elbow,
validation, metadata and the registry. Every tolerance is stated with the reason for its size.
"""

import json

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from ocp import StrikeOCP, StrikeProblem, de_leva_arm, simulate
from ocp.actuators import (
    ACTUATOR_TYPES,
    Actuator,
    ArmActuators,
    IdealTorque,
    PassiveJoint,
    default_arm_actuators,
)
from ocp.actuators.registry import build_actuator
from ocp.optimal.parameters import parameter_unit, set_parameters

RNG_SEED = 20260522
X0 = (np.pi / 4, 0.5, 0.0, 0.0)


def _hand(k, c, theta0, theta, theta_dot):
    return -k * (theta - theta0) - c * theta_dot


def test_torque_is_the_hand_formula_at_random_states():
    """ArmActuators' torque Function (parameters as its input p) and the type's own
    torque_function give -k (theta - theta_0) - c theta' at random states and parameters
    (1e-12 relative: two multiplications and two subtractions, rounding only); the passive
    joint adds no control, state or generator."""
    rng = np.random.default_rng(RNG_SEED)
    act = ArmActuators([IdealTorque("shoulder", 30.0), PassiveJoint("elbow", 2.0, 0.1, 0.5)])
    assert act.control_names == ("shoulder.tau",) and act.n_states == 0
    assert act.param_names[2:] == ("elbow.stiffness", "elbow.damping", "elbow.rest_angle")
    assert act.generator_names == ()
    f = PassiveJoint("elbow", 1.0).torque_function()
    for _ in range(200):
        k, c = rng.uniform(0, 50), rng.uniform(0, 5)
        th0, th, thd = rng.uniform(-3, 3), rng.uniform(-3, 3, 2), rng.uniform(-30, 30, 2)
        u = rng.uniform(-30, 30)
        p = act.pack({"elbow.stiffness": k, "elbow.damping": c, "elbow.rest_angle": th0})
        tau = np.asarray(act.torque([], [u], th, thd, p)).ravel()
        want = _hand(k, c, th0, th[1], thd[1])
        assert tau[0] == u
        assert abs(tau[1] - want) <= 1e-12 * max(1.0, abs(want))
        alone = float(f(th[1], thd[1], [], [], [k, c, th0]))
        assert abs(alone - want) <= 1e-12 * max(1.0, abs(want))
        assert abs(PassiveJoint("e", k, c, th0).torque(th[1], thd[1]) - want) <= 1e-12 * max(1.0, abs(want))


@pytest.mark.parametrize("damping", [0.0, 0.8])
def test_simulation_obeys_the_work_energy_balance(damping):
    """De Leva arm under gravity, shoulder an ideal torque held at 0, elbow a passive joint:
    the only work is the element's. Its work from the trajectory's own joint angles,
    W = -k/2 [(theta - theta_0)^2 - (theta(0) - theta_0)^2] - c int theta'^2 dt, equals the change
    of mechanical energy E(t) - E(0) to 1e-7 of the energy exchanged (CVODES at rtol = atol =
    1e-10; measured 3e-9 with and without damping, whose integral is by Simpson's rule on 4001
    samples: the trapezoidal rule's 1.4e-6 would not do) and the integrator's exact work W(t)
    to the same."""
    arm = de_leva_arm()
    k, th0 = 12.0, 0.3
    act = ArmActuators([IdealTorque("shoulder", 10.0), PassiveJoint("elbow", k, damping, th0)])
    t = np.linspace(0.0, 0.6, 4001)
    sim = simulate(arm, t, np.zeros(1), X0[:2], [0.0, 2.0], actuators=act, events=())
    th, thd = act.joint_coordinates(sim.q, sim.qd)
    th, thd = th[:, 1], thd[:, 1]
    spring = -0.5 * k * ((th - th0) ** 2 - (th[0] - th0) ** 2)
    dissipated = cumulative_simpson(thd ** 2, x=t, initial=0.0)
    w_passive = spring - damping * dissipated
    dE = sim.energy - sim.energy[0]
    scale = max(np.abs(dE).max(), np.abs(spring).max())
    assert scale > 1.0  # the element really exchanges energy (J)
    assert np.abs(w_passive - dE).max() < 1e-7 * scale
    assert np.abs(sim.work - w_passive).max() < 1e-7 * scale
    if damping:
        assert dE[-1] < spring[-1]  # the damper only removes energy


def test_optimal_strike_with_a_relaxed_elbow():
    """StrikeOCP(N=20) solves a small hand-speed strike with Hill-type shoulder actuators and a
    passive elbow (no elbow controls): converged, verified by re-simulation within 1 %, and the
    elbow torque along the optimum is the element's (1e-9 N m: the same Function)."""
    arm = de_leva_arm()
    act = default_arm_actuators(activation="direct").with_joint(PassiveJoint("elbow", 5.0, 0.2, 0.5))
    assert act.control_names == ("shoulder.extension.a", "shoulder.flexion.a")
    prob = StrikeProblem(arm, horizon=0.25, actuators=act, objective="hand_speed", x0=X0)
    r = StrikeOCP(N=20, actuators=act).solve(prob)
    assert r.success, r.message
    assert r.speed_final > 0
    assert r.verification.resim_rel_error < 0.01
    tr = r.trajectory
    th, thd = act.joint_coordinates(tr.q, tr.qd)
    np.testing.assert_allclose(tr.tau[:, 1], _hand(5.0, 0.2, 0.5, th[:, 1], thd[:, 1]), atol=1e-9)


@pytest.mark.parametrize("kwargs, message", [
    (dict(stiffness=-1.0), "PassiveJoint 'elbow': stiffness must be >= 0 N m/rad, got -1.0"),
    (dict(stiffness=1.0, damping=-0.5), "PassiveJoint 'elbow': damping must be >= 0 N m s/rad, got -0.5"),
    (dict(stiffness=float("nan")), "PassiveJoint 'elbow': stiffness must be finite, got nan"),
    (dict(stiffness=1.0, damping=float("nan")), "PassiveJoint 'elbow': damping must be finite, got nan"),
    (dict(stiffness=1.0, rest_angle=float("inf")), "PassiveJoint 'elbow': rest_angle must be finite, got inf"),
    (dict(stiffness="stiff"), "PassiveJoint 'elbow': stiffness must be a real number, got 'stiff'"),
])
def test_bad_parameters_raise_at_once_naming_the_field(kwargs, message):
    with pytest.raises(ValueError) as exc:
        PassiveJoint("elbow", **kwargs)
    assert str(exc.value) == message


def test_bad_parameters_are_refused_in_the_parameter_vector_too():
    act = ArmActuators([IdealTorque("shoulder", 30.0), PassiveJoint("elbow", 2.0)])
    with pytest.raises(ValueError, match=r"parameter 'elbow.stiffness': stiffness must be >= 0 N m/rad"):
        act.pack({"elbow.stiffness": -2.0})
    with pytest.raises(ValueError, match=r"parameter 'elbow.damping': damping must be finite"):
        act.with_params({"elbow.damping": np.nan})


def test_metadata_registry_strength_and_units():
    """to_dict/from_dict (through JSON) and the registry rebuild it; a strength factor scales k
    and c (0 allowed: a free joint); units of its parameter names."""
    assert ACTUATOR_TYPES["PassiveJoint"] is PassiveJoint
    pj = PassiveJoint("elbow", 2.0, 0.1, 0.5, source="assumed")
    assert isinstance(pj, Actuator)
    act = default_arm_actuators().with_joint(pj)
    back = ArmActuators.from_dict(json.loads(json.dumps(act.to_dict())))
    assert back == act and back.joint("elbow").source == "assumed"
    assert build_actuator("PassiveJoint", "elbow", {"stiffness": 2.0, "damping": 0.1, "rest_angle": 0.5}) == pj
    with pytest.raises(ValueError, match="PassiveJoint 'elbow'"):
        build_actuator("PassiveJoint", "elbow", {"stifness": 2.0})
    half = act.scaled("elbow", 0.5).joint("elbow")
    assert (half.stiffness, half.damping, half.rest_angle) == (1.0, 0.05, 0.5)
    free = act.scaled("elbow", 0.0).joint("elbow")
    assert (free.stiffness, free.damping) == (0.0, 0.0)
    assert parameter_unit("actuators.elbow.stiffness") == "N m/rad"
    assert parameter_unit("actuators.elbow.damping") == "N m s/rad"
    assert parameter_unit("actuators.elbow.rest_angle") == "rad"
    prob = StrikeProblem(de_leva_arm(), horizon=0.25, actuators=act, x0=X0)
    zero = set_parameters(prob, {"actuators.elbow.strength": 0.0}).actuators.joint("elbow")
    assert zero.stiffness == 0.0 and zero.damping == 0.0
