"""Parameter validation: bad input raises at once, naming the field."""

import math

import pytest

from ocp.model import Chain, Segment, de_leva_arm, paper_arm


def test_paper_preset_is_table_1():
    ch = paper_arm()
    assert ch.coordinate_names == ("alpha", "beta")
    assert list(ch.lengths) == [1.0, 1.0] and list(ch.masses) == [0.5, 0.5]
    assert list(ch.inertias) == [0.02, 0.02] and list(ch.coms) == [0.5, 0.5]
    assert ch.g == 9.81


def test_de_leva_arm_is_realistic():
    ch = de_leva_arm(73.0)
    assert ch.lengths[0] == pytest.approx(0.2817)
    assert ch.masses[0] == pytest.approx(0.0271 * 73)
    # forearm+hand: CM between the elbow and the hand's end, inertia positive
    assert 0 < ch.coms[1] < ch.lengths[1] and ch.inertias[1] > 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(length=0.0, mass=1, com=0, inertia=0), r"upper\.length must be > 0 m"),
        (dict(length=-1.0, mass=1, com=0, inertia=0), r"upper\.length must be > 0 m"),
        (dict(length=1.0, mass=0.0, com=0.5, inertia=0), r"upper\.mass must be > 0 kg"),
        (dict(length=1.0, mass=1, com=1.2, inertia=0), r"upper\.com must lie on the segment"),
        (dict(length=1.0, mass=1, com=-0.1, inertia=0), r"upper\.com must lie on the segment"),
        (dict(length=1.0, mass=1, com=0.5, inertia=-0.01), r"upper\.inertia must be >= 0"),
        (dict(length=math.nan, mass=1, com=0.5, inertia=0), r"upper\.length must be finite"),
        (dict(length=1.0, mass="heavy", com=0.5, inertia=0), r"upper\.mass must be a real number"),
    ],
)
def test_segment_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Segment(name="upper", **kwargs)


def test_chain_validation():
    s = Segment(1, 1, 0.5, 0.1, name="a")
    with pytest.raises(ValueError, match="at least 2 segments"):
        Chain((s,))
    with pytest.raises(ValueError, match=r"g must be >= 0"):
        Chain((s, s), g=-9.81)
    with pytest.raises(ValueError, match="masses: expected 2 values"):
        Chain.from_arrays([1, 1], [1], [0.1, 0.1])
    with pytest.raises(ValueError, match="inertias: expected 3 values"):
        Chain.from_arrays([1, 1, 1], [1, 1, 1], [0.1, 0.1])
    with pytest.raises(ValueError, match="coordinate_names: expected 2 names"):
        Chain((s, s), coordinate_names=("a",))
    with pytest.raises(TypeError, match="expected Segment"):
        Chain((s, (1, 1, 0.5, 0.1)))
    with pytest.raises(ValueError, match="segment2.com must lie"):
        Chain.from_arrays([1, 1], [1, 1], [0.1, 0.1], coms=[0.5, 1.5])
