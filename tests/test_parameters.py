"""Named parameters of strike problems (ocp.optimal.parameters): names, values, units, errors."""

import numpy as np
import pytest

from ocp import StrikeProblem, paper_arm
from ocp.actuators import ArmActuators, IdealTorque, default_arm_actuators
from ocp.model import Chain, PointMass, Segment, de_leva_arm
from ocp.optimal.parameters import (
    ParameterError,
    get_parameter,
    parameter_names,
    parameter_table,
    parameter_unit,
    set_parameter,
    set_parameters,
)


def paper_problem(**kw):
    return StrikeProblem(paper_arm(), horizon=0.356, tau_max=(30.0, 15.0), rom=(0.0, 2.6), **kw)


def human_problem():
    base = de_leva_arm("male")
    arm = Chain(base.segments, g=base.g,
                point_masses=(PointMass(1, float(base.lengths[1]), 0.145, "ball"),))
    return StrikeProblem(arm, horizon=(0.15, 0.4), actuators=default_arm_actuators("male"),
                         objective="point_speed", point="ball", direction=(1.0, 0.0),
                         x0=(np.pi / 2, np.pi / 2 - 2.0, 0.0, 0.0))


def test_paper_arm_names_follow_the_convention():
    names = parameter_names(paper_problem())
    seg = [f"chain.{s}.{f}" for s in ("upper_arm", "forearm_hand")
           for f in ("length_m", "mass_kg", "com_m", "inertia_kgm2")]
    assert names == seg + ["chain.g_m_s2", "tau_max.shoulder", "tau_max.elbow", "horizon_s"]


def test_human_arm_names_have_point_masses_actuators_and_strengths_and_no_free_horizon():
    p = human_problem()
    names = parameter_names(p)
    assert "chain.ball.mass_kg" in names and "chain.ball.distance_m" in names
    assert [f"actuators.{n}" for n in p.actuators.param_names] == \
        [n for n in names if n.startswith("actuators.") and not n.endswith(".strength")]
    assert names[-2:] == ["actuators.shoulder.strength", "actuators.elbow.strength"]
    assert "horizon_s" not in names and not any(n.startswith("tau_max.") for n in names)


def test_every_parameter_round_trips_and_changes_only_itself():
    """Set each parameter (x 1.1) and read every parameter back: a wrong index in the
    name -> field mapping would change another parameter or leave this one as it was."""
    for problem in (paper_problem(), human_problem()):
        names = parameter_names(problem)
        before = {n: get_parameter(problem, n) for n in names}
        for name in names:
            if name.endswith(".com_m"):
                new = 0.9 * before[name]  # the CM must stay on its segment
            elif name.endswith(".distance_m"):
                new = 0.9 * before[name]  # the ball must stay on its segment
            elif name.endswith(".smoothing"):
                new = 0.9 * before[name]
            else:
                new = 1.1 * before[name]
            q = set_parameter(problem, name, new)
            after = {n: get_parameter(q, n) for n in names}
            for n in names:
                if n == name:
                    expect = 1.0 if n.endswith(".strength") else new
                    assert after[n] == pytest.approx(expect, rel=1e-12), n
                elif name.endswith(".strength") and n.startswith(name.rsplit(".", 1)[0] + ".") \
                        and n.endswith(".tau_iso"):
                    assert after[n] == pytest.approx(1.1 * before[n], rel=1e-12), (name, n)
                else:
                    assert after[n] == before[n], (name, n)


def test_chain_changes_reach_the_dynamics_and_point_masses_are_lumped():
    p = human_problem()
    q = set_parameter(p, "chain.ball.mass_kg", 0.3)
    m0, m1 = p.chain.lumped_masses[1], q.chain.lumped_masses[1]
    assert m1 - m0 == pytest.approx(0.3 - 0.145, rel=1e-12)
    assert q.model_params()[3] == pytest.approx(m1)   # p = [L1 L2 m1 m2 ...]: index 3 is m2
    r = set_parameter(paper_problem(), "chain.g_m_s2", 1.62)
    assert r.chain.g == 1.62 and r.model_params()[8] == 1.62


def test_strength_scales_both_directions_and_composes_after_explicit_values():
    p = human_problem()
    ext = get_parameter(p, "actuators.elbow.extension.tau_iso")
    flex = get_parameter(p, "actuators.elbow.flexion.tau_iso")
    q = set_parameters(p, {"actuators.elbow.strength": 0.5, "actuators.elbow.extension.tau_iso": 40.0})
    assert get_parameter(q, "actuators.elbow.extension.tau_iso") == pytest.approx(20.0)
    assert get_parameter(q, "actuators.elbow.flexion.tau_iso") == pytest.approx(0.5 * flex)
    assert get_parameter(q, "actuators.shoulder.flexion.tau_iso") == \
        get_parameter(p, "actuators.shoulder.flexion.tau_iso")
    assert ext != 40.0
    assert q.actuators.same_structure(p.actuators)  # one NLP serves both


def test_strength_zero_is_refused_for_muscles_and_allowed_for_ideal_torques():
    with pytest.raises(ValueError, match=r"actuators\.elbow\.strength = 0 is refused.*tau_iso > 0"):
        set_parameter(human_problem(), "actuators.elbow.strength", 0.0)
    act = ArmActuators([IdealTorque("shoulder", 30.0), IdealTorque("elbow", 15.0)])
    p = StrikeProblem(paper_arm(), horizon=0.356, actuators=act)
    q = set_parameter(p, "actuators.elbow.strength", 0.0)
    assert q.actuators.joint("elbow").tau_max_pos == 0.0
    with pytest.raises(ValueError, match=r"actuators\.elbow\.strength must be a factor >= 0"):
        set_parameter(p, "actuators.elbow.strength", -1.0)


def test_unknown_names_are_value_and_key_errors_listing_the_names():
    p = paper_problem()
    with pytest.raises(ParameterError) as info:
        set_parameter(p, "tau_max.elbw", 3.0)
    msg = str(info.value)
    assert isinstance(info.value, ValueError) and isinstance(info.value, KeyError)
    assert "unknown parameter 'tau_max.elbw'" in msg and "did you mean 'tau_max.elbow'" in msg
    assert "chain.forearm_hand.mass_kg" in msg  # lists this problem's names
    with pytest.raises(ValueError, match="final time is free"):
        get_parameter(human_problem(), "horizon_s")
    with pytest.raises(ValueError, match="has actuators, not ideal tau_max"):
        get_parameter(human_problem(), "tau_max.elbow")
    with pytest.raises(ValueError, match="has ideal torque limits, not actuators"):
        get_parameter(p, "actuators.elbow.strength")


def test_bad_values_name_the_parameter():
    p = paper_problem()
    with pytest.raises(ValueError, match=r"chain\.forearm_hand\.mass_kg = -1.*mass must be > 0 kg"):
        set_parameter(p, "chain.forearm_hand.mass_kg", -1)
    with pytest.raises(ValueError, match=r"tau_max\.elbow: value must be finite"):
        set_parameter(p, "tau_max.elbow", float("nan"))
    with pytest.raises(ValueError, match=r"tau_max\.elbow: expected a real number"):
        set_parameter(p, "tau_max.elbow", True)
    with pytest.raises(ValueError, match=r"tau_max\.elbow = -2.*>= 0 N m"):
        set_parameter(p, "tau_max.elbow", -2)
    with pytest.raises(ValueError, match=r"chain\.upper_arm\.com_m = 1.5.*must lie on the segment"):
        set_parameter(p, "chain.upper_arm.com_m", 1.5)
    with pytest.raises(ValueError, match=r"horizon_s = 300.*milliseconds"):
        set_parameter(p, "horizon_s", 300)
    with pytest.raises(ValueError, match=r"actuators\.elbow\.extension\.w_max = 0.*> 0 rad/s"):
        set_parameter(human_problem(), "actuators.elbow.extension.w_max", 0.0)
    # changed together, a longer segment takes a CM beyond its old length
    q = set_parameters(p, {"chain.upper_arm.length_m": 2.0, "chain.upper_arm.com_m": 1.5})
    assert q.chain.segments[0].com == 1.5


def test_ambiguous_segment_names_are_left_out_and_refused():
    segs = (Segment(1.0, 0.5, 0.5, 0.02, name="seg"), Segment(1.0, 0.5, 0.5, 0.02, name="seg"))
    p = StrikeProblem(Chain(segs), horizon=0.3, tau_max=(30.0, 15.0))
    assert not any(n.startswith("chain.seg.") for n in parameter_names(p))
    with pytest.raises(ValueError, match="ambiguous"):
        set_parameter(p, "chain.seg.mass_kg", 1.0)


def test_units():
    expect = {"chain.upper_arm.length_m": "m", "chain.hand.mass_kg": "kg", "chain.x.com_m": "m",
              "chain.x.inertia_kgm2": "kg m^2", "chain.g_m_s2": "m/s^2", "chain.ball.distance_m": "m",
              "tau_max.wrist": "N m", "actuators.elbow.extension.tau_iso": "N m",
              "actuators.elbow.extension.w_max": "rad/s", "actuators.elbow.flexion.tau_act": "s",
              "actuators.elbow.extension.curvature": "1", "actuators.elbow.strength": "1",
              "actuators.elbow.tau_max_pos": "N m", "horizon_s": "s", "final_speed_m_s": "m/s"}
    for name, unit in expect.items():
        assert parameter_unit(name) == unit, name
    with pytest.raises(ParameterError, match="not a parameter name"):
        parameter_unit("chain.upper_arm.length_mm")
    table = parameter_table(paper_problem())
    assert list(table.columns) == ["parameter", "value", "unit"]
    assert table.set_index("parameter").loc["tau_max.elbow", "value"] == 15.0


def test_final_speed_parameter_only_when_bounded():
    p = paper_problem()
    q = StrikeProblem(paper_arm(), horizon=(0.1, 0.5), tau_max=(30.0, 15.0), objective="min_time",
                      final_speed=10.0)
    assert "final_speed_m_s" not in parameter_names(p)
    assert get_parameter(q, "final_speed_m_s") == 10.0
    assert set_parameter(q, "final_speed_m_s", 12.0).final_speed == 12.0
    with pytest.raises(ValueError, match="no final_speed bound"):
        set_parameter(p, "final_speed_m_s", 1.0)


def test_min_time_needs_a_free_horizon_and_something_to_reach():
    """A minimum-time problem with a fixed final time, or with no terminal requirement, has a
    trivial answer (the given time, or the lower bound): refused at once with the field named."""
    arm = paper_arm()
    with pytest.raises(ValueError, match=r"'min_time'.*horizon as bounds"):
        StrikeProblem(arm, horizon=0.3, tau_max=(30.0, 15.0), objective="min_time", final_speed=5.0)
    with pytest.raises(ValueError, match=r"'min_time' needs something to reach.*lower bound 0.1 s"):
        StrikeProblem(arm, horizon=(0.1, 0.5), tau_max=(30.0, 15.0), objective="min_time")
    for req in (dict(final_speed=5.0), dict(straight=True), dict(hand_target=(1.0, 0.5)),
                dict(terminal_bounds={"alpha": (-np.inf, np.pi)})):
        StrikeProblem(arm, horizon=(0.1, 0.5), tau_max=(30.0, 15.0), objective="min_time", **req)
