"""ocp.errors.FieldError: the field a validation error is about, the message unchanged."""

import pickle

import numpy as np
import pytest

from ocp.errors import FieldError
from ocp.model import Chain, PointMass, Segment, paper_arm
from ocp.optimal.problem import StrikeProblem


def test_field_error_is_a_value_error_with_its_message_and_field():
    exc = FieldError("horizon", "horizon must be > 0 s, got -1")
    assert isinstance(exc, ValueError)
    assert str(exc) == "horizon must be > 0 s, got -1"
    assert exc.field == "horizon"
    back = pickle.loads(pickle.dumps(exc))
    assert (type(back), str(back), back.field) == (FieldError, str(exc), "horizon")


@pytest.mark.parametrize("kw, field, start", [
    (dict(horizon=-1.0), "horizon", "horizon must be > 0 s"),
    (dict(horizon=(0.1, "b")), "horizon", "horizon[1] must be a real number"),
    (dict(tau_max=(-1.0, 1.0)), "tau_max", "tau_max: tau_s_max must be"),
    (dict(tau_max=None), "tau_max", "tau_max, actuators: give exactly one"),
    (dict(a0=(0.1,)), "a0", "a0: initial activations need actuators"),
    (dict(objective="fast"), "objective", "objective must be one of"),
    (dict(x0=(100.0, 0.0, 0.0, 0.0)), "x0", "x0: angles"),
    (dict(x0=(0.7, 0.0, 500.0, 0.0)), "x0", "x0: initial angular velocities exceed"),
    (dict(rate_limit=-1.0), "rate_limit", "rate_limit must be > 0"),
    (dict(rom={"knee": (0.0, 1.0)}), "rom", "rom: unknown joint 'knee'"),
    (dict(rom={"elbow": (0.0,)}), "rom", "rom['elbow']: expected 2 values"),
    (dict(terminal_bounds={"alpha": (2.0, 1.0)}), "terminal_bounds", "terminal_bounds['alpha']"),
    (dict(point="ball"), "point", "point: 'ball' is not a point mass"),
    (dict(direction=(0.0, 0.0)), "direction", "direction: must be a non-zero vector"),
    (dict(final_speed=-1.0), "final_speed", "final_speed must be >= 0"),
    (dict(hand_target=(5.0, 5.0)), "hand_target", "hand_target at 7.071 m"),
    (dict(objective="min_time"), "objective", "objective 'min_time' minimises"),
    (dict(regularisation=-1.0), "regularisation", "regularisation must be >= 0"),
])
def test_strike_problem_names_the_field(kw, field, start):
    args = dict(horizon=0.3, tau_max=(30.0, 15.0)) | kw
    with pytest.raises(FieldError) as info:
        StrikeProblem(paper_arm(), **args)
    assert info.value.field == field
    assert str(info.value).startswith(start)


@pytest.mark.parametrize("make, field", [
    (lambda: Segment(-1.0, 1.0, 0.5, 0.1), "length"),
    (lambda: Segment(1.0, 1.0, 2.0, 0.1), "com"),
    (lambda: PointMass(0, 0.5, -1.0), "mass"),
    (lambda: Chain((Segment(1.0, 1.0, 0.5, 0.1),)), "segments"),
    (lambda: Chain((Segment(1.0, 1.0, 0.5, 0.1),) * 2, g=-1.0), "g"),
    (lambda: Chain((Segment(1.0, 1.0, 0.5, 0.1),) * 2, point_masses=(PointMass(5, 0.5, 1.0),)),
     "point_masses"),
    (lambda: Segment(np.nan, 1.0, 0.5, 0.1), "length"),
])
def test_chain_validation_names_the_field(make, field):
    with pytest.raises(FieldError) as info:
        make()
    assert info.value.field == field
