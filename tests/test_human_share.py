"""The human study's share bounds as a table, report sentences and figure (synthetic tables).

Every sentence of :func:`ocp.tasks.human_share_report.interval_claims` is checked against a
table whose intervals were chosen so that each claim's verdict is known by construction.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.text import Text  # noqa: E402

from ocp.errors import FieldError  # noqa: E402
from ocp.tasks.human_figures import share_bounds_figure  # noqa: E402
from ocp.tasks.human_share import (  # noqa: E402
    _verified_or_nan,
    bounds_columns,
    check_eps,
    column_prefix,
    share_bounds_table,
)
from ocp.tasks.human_share_report import (  # noqa: E402
    interval_claims,
    share_bounds_section,
    summary_bullet,
)

NAN = float("nan")


def _row(group, kind, split, low, opt, high, joint=2, status="verified"):
    case = f"{group}_optimised" + ("_ideal" if kind == "ideal" else "")
    return dict(case=case, group=group, segments=2, actuators=kind,
                strategy="optimised" + ("_ideal" if kind == "ideal" else ""), joint=joint,
                joint_name="elbow" if joint == 2 else "wrist", split=split, eps=0.01, share_low=low,
                share_optimum=opt, share_high=high, status=status)


def _bounds():
    """Group a: muscles [0.6, 0.8] above ideal [0.2, 0.4] (disjoint) in the segment-power split;
    group b: muscles [0.45, 0.7] overlapping ideal [0.3, 1.2]; joint power above segment power
    beyond the intervals for a's muscles only; b's muscle joint-power bound did not converge."""
    return pd.DataFrame([
        _row("a", "muscle", "segment_power", 0.60, 0.70, 0.80),
        _row("a", "muscle", "joint_power", 0.85, 0.88, 0.90),
        _row("a", "ideal", "segment_power", 0.20, 0.30, 0.40),
        _row("a", "ideal", "joint_power", 0.25, 0.35, 0.45),
        _row("b", "muscle", "segment_power", 0.45, 0.55, 0.70),
        _row("b", "muscle", "joint_power", NAN, 0.75, NAN, status="low: solver_failed; high: verified"),
        _row("b", "ideal", "segment_power", 0.30, 0.50, 1.20),
        _row("b", "ideal", "joint_power", -0.10, 0.40, 0.60),
    ])


def _table(bounds, physical=None):
    cases = list(dict.fromkeys(bounds["case"]))
    physical = physical or {}
    return pd.DataFrame(dict(case=cases, arm="male", segments=2, task="hand", base_strategy="optimised",
                             physical=[physical.get(c, True) for c in cases],
                             share_bounds_status="verified"))


def test_claims_are_computed_from_the_intervals():
    L = "\n".join(interval_claims(_bounds()))
    # segment power, muscles: a [0.6, 0.8] > 0.5; b [0.45, 0.7] contains 0.5; both optima > 0.5
    assert ("Segment-power split, muscles: the optima's own shares say more than half is whip in 2 of 2; "
            "the intervals keep 'more than half' in 1 of 2 bounded optima and 'less than half' in 0 of 2; "
            "in 1 the interval contains 50 %, so it cannot say which (the intervals span 45 % to 80 %).") in L
    # ideal, segment power: a [0.2, 0.4] < 0.5, b contains it; optima 0.3 and 0.5 (not > 0.5)
    assert "ideal torques: the optima's own shares say more than half is whip in 0 of 2; the intervals " \
           "keep 'more than half' in 0 of 2 bounded optima and 'less than half' in 1 of 2" in L
    # joint power, muscles: b's bound is NaN: one bounded optimum, one not
    assert "Joint-power split, muscles: the optima's own shares say more than half is whip in 2 of 2; the " \
           "intervals keep 'more than half' in 1 of 1 bounded optima" in L
    assert "(1 not bounded: no converged, verified interval.)" in L
    # muscles vs ideal, segment power: a disjoint (0.6 > 0.4), b overlaps (0.45 < 1.2)
    assert ("Muscles against ideal torques (segment-power split): the optima's shares put the muscles above "
            "the ideal torques in 2 of 2 arm-task-joint pairs; 'muscles whip more' survives in 1 of 2 pairs; "
            "the intervals overlap in 1.") in L
    # joint power: a disjoint (0.85 > 0.45); b not bounded (muscle NaN)
    assert "'muscles whip more' survives in 1 of 2 pairs; the intervals overlap in 0, and 1 are not " \
           "bounded" in L
    # splits: jp > sp at every optimum's own share (0.88 > 0.7, 0.35 > 0.3, 0.75 > 0.55; b ideal 0.4 < 0.5)
    # beyond the intervals only a muscle (0.85 > 0.8); a ideal [0.25, 0.45] vs [0.2, 0.4] overlaps;
    # b ideal [-0.1, 0.6] vs [0.3, 1.2] overlaps; b muscle not bounded
    assert ("joint-power split counts more whip than the segment-power split in 3 of 4 optima; beyond the "
            "intervals it does in 1 of 4 and less in 0 of 4; in 2 the intervals overlap") in L
    # outside [0, 1]: b ideal segment power to 1.2, b ideal joint power to -0.1 (7 bounded intervals)
    assert "Of 7 bounded intervals, 1 reach above 100 % (to 120 %" in L
    assert "1 reach below 0 % (to -10 %" in L


def test_summary_bullet_spans_the_converged_intervals():
    (line,) = summary_bullet(_bounds())
    # muscles: segment power a [0.6, 0.8], b [0.45, 0.7]; joint power a [0.85, 0.9] (b NaN, left out)
    assert "with muscles 45 % to 80 % (segment-power split) and 85 % to 90 % (joint-power split)" in line
    assert ("with ideal torques 20 % to 120 % (segment-power split) and -10 % to 60 % (joint-power "
            "split)") in line
    assert "within 1 % of each optimum's speed" in line
    assert summary_bullet(_bounds().iloc[:0]) == []


def test_claims_when_every_interval_is_inside_and_disjoint():
    b = _bounds().iloc[[0, 2]]  # a: muscles [0.6, 0.8], ideal [0.2, 0.4], segment power only
    L = "\n".join(interval_claims(b))
    assert "'muscles whip more' survives the intervals in every pair." in L
    assert "Every interval lies within [0, 1]." in L
    assert interval_claims(b.iloc[:0]) == []


def test_section_table_marks_nan_bounds_and_non_physical_rows():
    b = _bounds()
    T = _table(b, physical={"b_optimised_ideal": False})
    L = share_bounds_section(T, b, 0.01)
    text = "\n".join(L)
    assert "at least 99 % of its speed (eps = 0.01)" in text
    row = next(x for x in L if x.startswith("| male (2) | hand | muscle | elbow | joint power | n/a"))
    assert "| 75 % | n/a | n/a |" in row and "low: solver_failed; high: verified" in row
    ideal_b = [x for x in L if "| ideal | elbow | segment power | 30 % | 50 % | 120 % | 90 |" in x]
    assert len(ideal_b) == 1 and "NON-PHYSICAL" in ideal_b[0]
    assert "Not converged or not verified (reported as n/a, never as a number): b_optimised elbow joint " \
           "power (low: solver_failed; high: verified)" in text
    assert share_bounds_section(T, b, 0.0) == ["## How much is whip: the share as an interval", "",
                                               "Not computed (`--share-eps 0`).", ""]


def test_section_lists_what_was_left_out():
    b = _bounds()
    why = "not bounded (--share-segments 2)"
    T = pd.concat([_table(b), pd.DataFrame(dict(case=["c_optimised"], arm="male", segments=3, task="hand",
                                                base_strategy="optimised", physical=True,
                                                share_bounds_status=why, share_bounds_status_joint3=why))])
    text = "\n".join(share_bounds_section(T, b, 0.01))
    assert "Left out: 2 optimised sub-chains were not bounded (c_optimised: not bounded (--share-segments " \
           "2); c_optimised (wrist): not bounded (--share-segments 2))" in text


def test_a_bound_that_failed_is_nan_never_a_number():
    row = dict(share_low=0.4, share_high=0.9, share_low_resim=0.41, share_high_resim=0.89,
               status="low: verification_failed; high: verified")
    out = _verified_or_nan(dict(row))
    assert math.isnan(out["share_low"]) and math.isnan(out["share_low_resim"])
    assert out["share_high"] == 0.9 and out["share_high_resim"] == 0.89
    both = _verified_or_nan(dict(row, status="error: re-solve failed"))
    assert math.isnan(both["share_low"]) and math.isnan(both["share_high"])
    assert _verified_or_nan(dict(row, status="verified"))["share_low"] == 0.4


def test_bounds_columns_map_split_and_joint():
    b = pd.DataFrame([
        _row("a", "muscle", "segment_power", 0.6, 0.7, 0.8),
        _row("a", "muscle", "joint_power", 0.85, 0.88, 0.9, status="low: verified; high: solver_failed"),
        _row("a", "muscle", "segment_power", 0.1, 0.2, 0.3, joint=3),
        _row("a", "muscle", "joint_power", 0.11, 0.21, 0.31, joint=3),
    ])
    b.loc[1, "share_high"] = NAN
    T = pd.DataFrame(dict(case=["a_free_whip", "a_optimised", "z_optimised"], segments=[3, 3, 2],
                          base_strategy=["free_whip", "optimised", "optimised"]))
    out = bounds_columns(T, b, "not bounded (--share-segments 3)").set_index("case")
    assert column_prefix("joint_power", 3) == "whip_share_joint_power_joint3"
    r = out.loc["a_optimised"]
    assert (r["whip_share_segment_power_low"], r["whip_share_segment_power_high"]) == (0.6, 0.8)
    assert r["whip_share_joint_power_low"] == 0.85 and math.isnan(r["whip_share_joint_power_high"])
    assert (r["whip_share_segment_power_joint3_low"], r["whip_share_joint_power_joint3_high"]) == (0.1, 0.31)
    assert r["share_bounds_status"] == ("segment_power: verified; joint_power: low: verified; "
                                        "high: solver_failed")
    assert r["share_bounds_status_joint3"] == "verified"
    assert out.loc["a_free_whip", "share_bounds_status"] == "forward strategy"
    assert np.isnan(out.loc["a_free_whip", "whip_share_segment_power_low"])
    assert out.loc["z_optimised", "share_bounds_status"] == "not bounded (--share-segments 3)"
    assert out.loc["z_optimised", "share_bounds_status_joint3"] == ""  # a two-segment arm has no wrist


@pytest.mark.parametrize("eps", [-0.1, 1.0, float("nan"), "0.01", True])
def test_bad_eps_names_the_field(eps):
    with pytest.raises(FieldError, match="eps must be a fraction") as e:
        check_eps(eps)
    assert e.value.field == "eps"


def test_eps_zero_bounds_nothing():
    assert check_eps(0) == 0.0
    assert share_bounds_table([], {}, 0.0).empty


def _texts(fig):
    return [t.get_text() for t in fig.findobj(Text)]


def test_figure_clips_to_zero_one_and_labels():
    b = _bounds()
    T = _table(b, physical={"a_optimised": False})
    fig = share_bounds_figure(T, b)
    try:
        texts = _texts(fig)
        axs = fig.axes
        assert len(axs) == 2 and all(ax.get_ylim() == (-0.02, 1.02) for ax in axs)
        assert "to 1.20" in texts and "to -0.10" in texts  # b ideal, clipped at 1 and at 0
        # a's muscle optimum is non-physical in both splits; b's muscle joint-power bound is NaN
        assert texts.count("non-physical") == 2 and texts.count("bounds not converged") == 1
        assert "elbow sub-chain, segment power split" in texts
    finally:
        plt.close(fig)


def test_section_with_nothing_bounded():
    """No optimum of the bounded arms (``--segments 3`` with the default ``--share-segments 2``):
    the empty table (object columns, as a DataFrame built from no rows) gives the "(none
    bounded)" row and the left-out list, no error (the study crashed here writing its report)."""
    b = _bounds().iloc[:0].astype(object)
    why = "not bounded (--share-segments 2)"
    T = pd.DataFrame(dict(case=["c_optimised"], arm="male", segments=3, task="hand",
                          base_strategy="optimised", physical=True, share_bounds_status=why,
                          share_bounds_status_joint3=why))
    text = "\n".join(share_bounds_section(T, b, 0.01))
    assert "| (none bounded) |" in text
    assert "c_optimised: not bounded (--share-segments 2)" in text
