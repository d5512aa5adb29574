"""The release window's price and a re-solve at a longer window (ocp.tasks.release_window).

A de Leva arm with the default Hill-type actuators (the human study's kind), hand velocity
along +x from rest, the final time free in [0.10, 0.15] s: too short for the arm, so the
optimum releases at 0.15 s. Tolerances: ``REL = 1e-5`` for the multiplier against central
finite differences of the bound (as tests/test_active_bounds.py: 200 times the largest error
measured there). The window re-solve one step ``H`` out is a forward difference:
``(v(T_ub + H) - v*) / H = v' + v'' H / 2``; measured on this arm ``6.807 - 375 H`` m/s per s
(H = 1e-5, 1e-4, 2e-4 s), so at ``H = 1e-5`` s it is 5e-4 below the price; ``FIRST_ORDER = 2e-3``
relative is 4 times that (a sign error, the lower bound's price -- 0 -- or a price per ms instead
of per s would be O(1) or more).
"""

import dataclasses

import numpy as np
import pytest

from ocp import StrikeOCP, StrikeProblem, de_leva_arm
from ocp.actuators import default_arm_actuators
from ocp.analysis.active_bounds import active_bounds, fd_derivative
from ocp.errors import FieldError
from ocp.model import human_rom
from ocp.optimal.verification import VerifyOptions
from ocp.tasks.bounds_report import bounds_section
from ocp.tasks.release_window import (
    STARTS,
    WINDOW_COLUMNS,
    _continued,
    window_lines,
    window_resolve,
    window_row,
)

TIGHT = {"tol": 1e-11, "acceptable_tol": 1e-9, "max_iter": 3000}
N = 20
WINDOW = (0.10, 0.15)
REL = 1e-5
H, FIRST_ORDER = 1e-5, 2e-3   # see the module docstring


@pytest.fixture(scope="module")
def cut():
    act = default_arm_actuators()
    prob = StrikeProblem(de_leva_arm(), horizon=WINDOW, actuators=act, objective="hand_speed",
                         direction=(1.0, 0.0), x0=(np.pi / 2, np.pi / 2 - 2.0, 0.0, 0.0),
                         rom={"elbow": human_rom(2)[1]})
    ocp = StrikeOCP(N=N, actuators=act, solver_options=TIGHT)
    res = ocp.solve(prob, N=N)
    assert res.success, res.message
    assert res.horizon == pytest.approx(WINDOW[1], abs=1e-8), "the window must cut the optimum"
    return ocp, res, active_bounds(ocp, res)


def test_the_window_price_is_what_a_re_solve_at_a_longer_window_gives(cut):
    ocp, res, df = cut
    up = df.set_index("bound").loc["horizon.upper"]
    assert up.active and up.derivative > 0
    # the multiplier against central differences of the bound (two warm re-solves)
    assert up.derivative == pytest.approx(fd_derivative(ocp, res, df, "horizon.upper")[0], rel=REL)
    # and against window_resolve itself, the report's re-solve, one step H out
    row = window_resolve(ocp, res, up.derivative, WINDOW[1] + H, label="cut",
                         verify=VerifyOptions(refine=False))
    assert row["status"] == "success", row["status"]
    assert row["release_new_s"] == pytest.approx(WINDOW[1] + H, abs=1e-8)
    assert (row["speed_new_m_s"] - row["speed_m_s"]) / H == pytest.approx(up.derivative,
                                                                         rel=FIRST_ORDER)


def test_a_longer_window_is_faster_and_its_shares_are_reported(cut):
    ocp, res, df = cut
    price = df.set_index("bound").loc["horizon.upper", "derivative"]
    row = window_resolve(ocp, res, price, 0.2, label="cut")
    assert tuple(row) == WINDOW_COLUMNS
    assert row["status"] == "success", row["status"]
    # a wider window keeps the optimum feasible: never slower (IPOPT's tolerance), faster here
    assert row["speed_new_m_s"] > row["speed_m_s"] + 0.5 * price * 1e-3
    assert row["release_new_s"] > WINDOW[1]
    for k in ("share_segment_power", "share_joint_power", "share_segment_power_new",
              "share_joint_power_new"):
        assert np.isfinite(row[k]), k
    line = window_lines([row])[2]
    assert f"{row['speed_new_m_s']:.3f} m/s" in line and f"{price:+.3g} m/s per s" in line


def test_the_report_re_solves_only_optima_at_the_bound(cut):
    ocp, res, _ = cut
    text = "\n".join(bounds_section([("cut", ocp, res)], window_upper=0.2))
    assert "### Release window" in text and "| cut | 0.15 s | 0.150 s |" in text
    assert window_lines([]) == ["No optimum with a free release time.", ""]
    # a table that says the window does not bind (this arm's optimum reaches any window's end,
    # so the table is edited): its price 0, no re-solve (the re-solve columns NaN)
    df = cut[2].copy()
    df.loc[df.bound == "horizon.upper", ["active", "derivative"]] = (False, 0.0)
    row = window_row(ocp, res, df, 0.5, label="inside")
    assert row["price_m_s_per_s"] == 0.0 and row["status"] == "inside the window: not re-solved"
    assert np.isnan(row["speed_new_m_s"]) and np.isfinite(row["share_joint_power"])
    assert "| inside | 0.15 s |" in window_lines([row])[2] and "inside the window |" in \
        window_lines([row])[2]
    assert "### Release window" not in "\n".join(bounds_section([("cut", ocp, res)],
                                                                window_upper=None))


def test_bad_windows_are_refused_with_the_field_named(cut):
    ocp, res, _ = cut
    with pytest.raises(FieldError, match="upper: expected a window's upper bound beyond") as e:
        window_resolve(ocp, res, 1.0, 0.15)
    assert e.value.field == "upper"
    fixed = dataclasses.replace(res, problem=res.problem.replace(horizon=0.15))
    with pytest.raises(FieldError, match="fixed final time") as e:
        window_resolve(ocp, fixed, 1.0, 0.2)
    assert e.value.field == "horizon"


def test_the_warm_re_solve_continues_the_optimum_in_fewer_iterations(cut):
    # start="warm" follows the optimum from its own decision vector: a verified optimum of the
    # longer window, never slower than the optimum it starts from (which stays feasible; to
    # IPOPT's tolerance, tol 1e-11), released after the old bound, in fewer IPOPT iterations
    # than the cold solve (a warm start that silently fell back to the cold one, or dropped the
    # decision vector, would take the cold solve's iterations). It need not reach the cold
    # solve's optimum: on this arm it stays at a nearer, poorer one (docs/activation_drive.md)
    ocp, res, df = cut
    price = df.set_index("bound").loc["horizon.upper", "derivative"]
    longer = res.problem.replace(horizon=(WINDOW[0], 0.2))
    warm = _continued(ocp, res, longer, VerifyOptions())
    cold = ocp.solve(longer, guess=res, N=res.N)
    assert warm is not None and warm.success and cold.success, (warm and warm.message, cold.message)
    assert warm.speed_final >= res.speed_final - 1e-9
    assert WINDOW[1] < warm.horizon <= 0.2 + 1e-8
    assert warm.iterations < cold.iterations
    rows = {s: window_resolve(ocp, res, price, 0.2, label="cut", start=s) for s in STARTS}
    assert rows["cold"]["speed_new_m_s"] == pytest.approx(cold.speed_final, rel=1e-9)  # the default
    assert rows["warm"]["speed_new_m_s"] == pytest.approx(warm.speed_final, rel=1e-9)
    assert window_resolve(ocp, res, price, 0.2)["speed_new_m_s"] == rows["cold"]["speed_new_m_s"]
    text = "\n".join(bounds_section([("cut", ocp, res)], window_upper=0.2, window_start="warm"))
    assert "the optimum continued, warm-started at it" in text
    assert f"{warm.speed_final:.3f} m/s" in text


def test_an_unknown_start_is_refused_with_the_field_named(cut):
    ocp, res, _ = cut
    with pytest.raises(FieldError, match=r"start: expected one of \('cold', 'warm'\)") as e:
        window_resolve(ocp, res, 1.0, 0.2, start="hot")
    assert e.value.field == "start"
    with pytest.raises(FieldError, match=r"window_start: expected one of") as e:
        bounds_section([("cut", ocp, res)], window_start="hot")
    assert e.value.field == "window_start"
