"""The pitching study's verification rule and the report's labels (no solve: stand-in results)."""

from types import SimpleNamespace

import numpy as np
import pytest

from ocp.tasks.pitching_report import fmt, write_report
from ocp.tasks.pitching_study import RATE_TOL, REL_TOL, ROM_TOL, ROWS, comparison_table, pitch_status


def _result(success=True, rel=0.1 * REL_TOL, rom=0.1 * ROM_TOL, rate=0.1 * RATE_TOL):
    check = SimpleNamespace(relative_difference=rel, rom_violation=rom, rate_violation=rate,
                            release_velocity=30.0)
    status = "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded"
    return SimpleNamespace(success=success, status=status, check=check, release_velocity=30.0, T=0.25,
                           iterations=50)


@pytest.mark.parametrize("change, words", [
    ({}, None), ({"success": False}, "IPOPT did not converge"),
    ({"rel": 2 * REL_TOL}, "re-simulated release velocity"), ({"rom": 2 * ROM_TOL}, "ranges of motion"),
    ({"rate": 2 * RATE_TOL}, "rate guard")])
def test_pitch_status_names_every_failed_check(change, words):
    """Each tolerance fails on its own just above it and passes just below (a comparison the
    wrong way round, or a check left out, fails here)."""
    ok, why = pitch_status(_result(**change))
    assert ok is (words is None)
    assert why == "verified" if words is None else words in why
    ok_below, _ = pitch_status(_result(rel=0.99 * REL_TOL, rom=0.99 * ROM_TOL, rate=0.99 * RATE_TOL))
    assert ok_below


def _table():
    rng = np.random.default_rng(1)
    pitch = {k: float(rng.uniform(1, 100)) for k, *_ in ROWS}
    arm = {k: float(rng.uniform(1, 100)) for k, *_ in ROWS}
    planar = {k: float(rng.uniform(1, 100)) for k, *_ in ROWS}
    return comparison_table(pitch, planar, arm), pitch


@pytest.mark.parametrize("pitch_ok, arm_ok", [(True, True), (True, False), (False, True)])
def test_report_labels_unverified_results_only(tmp_path, pitch_ok, arm_ok):
    """The pitch's numbers are labelled UNVERIFIED exactly when it is not verified, the arm
    on a fixed trunk likewise, independently; the table's numbers are the table's."""
    table, pitch = _table()
    run = SimpleNamespace(result=_result(rel=0.1 * REL_TOL if pitch_ok else 0.5), N=40, n_variables=1,
                          n_constraints=1, problem=SimpleNamespace(rate_limit=100.0))
    arm = SimpleNamespace(result=_result(), N=40, n_variables=1, n_constraints=1)
    planar = SimpleNamespace(status="verified", message="verified")
    path = tmp_path / "report.md"
    write_report(path, table, run, planar, pitch_status(run.result), {"planar_N": 24, "planar_max_N": 120},
                 quick=False, arm=arm, arm_status=(arm_ok, "verified" if arm_ok else "re-simulation differs"))
    text = path.read_text()
    assert ("Every number of the spatial pitch below is UNVERIFIED" in text) is (not pitch_ok)
    assert ("full pitch" in text and f"{fmt(pitch['ball_speed'])} m/s (UNVERIFIED)" in text) is (not pitch_ok)
    assert ("`arm_only`) are UNVERIFIED" in text) is (not arm_ok)
    assert "QUICK RUN" not in text
    assert f"| ball_speed | m/s | {fmt(pitch['ball_speed'])} |" in text


def test_a_peak_rate_at_the_rate_guard_is_said_to_be_set_by_it(tmp_path):
    """A model peak rate at >= 95 % of the rate guard is reported as set by the guard; one
    below it is not."""
    table, _ = _table()
    i = table.index[table["quantity"] == "peak_shoulder_internal_rotation_velocity"][0]
    j = table.index[table["quantity"] == "peak_elbow_extension_velocity"][0]
    table.loc[i, "model_pitch"], table.loc[j, "model_pitch"] = 99.0, 90.0
    run = SimpleNamespace(result=_result(), N=40, n_variables=1, n_constraints=1,
                          problem=SimpleNamespace(rate_limit=100.0))
    write_report(tmp_path / "r.md", table, run, SimpleNamespace(status="verified", message="verified"),
                 (True, "verified"), {"planar_N": 24, "planar_max_N": 120}, quick=False,
                 arm=run, arm_status=(True, "verified"))
    lines = (tmp_path / "r.md").read_text().splitlines()
    ir = next(ln for ln in lines if ln.startswith("* peak_shoulder_internal_rotation_velocity:"))
    el = next(ln for ln in lines if ln.startswith("* peak_elbow_extension_velocity:"))
    assert "rate guard" in ir and "rate guard" not in el
    assert "the guard, not the model, sets it" in ir
    # far above the guard (an unverified optimum whose re-simulation left it): not "set by it"
    table.loc[i, "model_pitch"] = 192.6
    write_report(tmp_path / "r2.md", table, run, SimpleNamespace(status="verified", message="verified"),
                 (True, "verified"), {"planar_N": 24, "planar_max_N": 120}, quick=False,
                 arm=run, arm_status=(True, "verified"))
    ir = next(ln for ln in (tmp_path / "r2.md").read_text().splitlines()
              if ln.startswith("* peak_shoulder_internal_rotation_velocity:"))
    assert "above the 100 rad/s rate guard" in ir and "sets it" not in ir


def test_speeds_and_rates_beyond_the_fastest_pitch_are_labelled_non_physical():
    """A model ball speed above the data's fastest pitch (data_max) makes that model
    NON-PHYSICAL, named with the quantity; just below it, physical; an energy beyond the data
    alone does not (the labels are for what a human body can do: speeds and rates). Catches
    the comparison the wrong way round, the wrong column, energies counted."""
    from ocp.tasks.pitching_report import beyond_data, physical_lines
    from ocp.tasks.pitching_study import ROWS, comparison_table

    table0 = comparison_table({k: np.nan for k, *_ in ROWS}, {}, {})
    fastest = float(table0.set_index("quantity").loc["ball_speed", "data_max"])
    joules = float(table0.set_index("quantity").loc["elbow_generation", "data_max"])
    over = comparison_table({"ball_speed": 1.01 * fastest}, {"ball_speed": 0.99 * fastest,
                                                              "elbow_generation": 2 * joules}, {})
    assert beyond_data(over, "model_pitch") == [f"ball_speed {fmt(1.01 * fastest)} m/s (fastest pitch "
                                                 f"{fmt(fastest)})"]
    assert beyond_data(over, "planar_arm") == [] and beyond_data(over, "arm_only") == []
    lines = physical_lines(over)
    assert "NON-PHYSICAL" in lines[0] and "ball_speed" in lines[0]
    assert all("NON-PHYSICAL" not in ln for ln in lines[1:])


def test_the_muscle_driven_pitch_is_labelled_by_its_own_column():
    """A muscle-driven ball speed beyond the fastest pitch labels the muscle-driven pitch
    NON-PHYSICAL, and only it; models not run (all-NaN columns) get no line. Catches the muscle
    line reading another column, and a line claiming 'physical' for a model that was not run."""
    from ocp.tasks.pitching_report import physical_lines
    from ocp.tasks.pitching_study import comparison_table

    fastest = float(comparison_table({}, {}).set_index("quantity").loc["ball_speed", "data_max"])
    lines = physical_lines(comparison_table({}, {}, None, {"ball_speed": 1.01 * fastest}))
    assert len(lines) == 1 and lines[0].startswith("* Muscle-driven pitch: **NON-PHYSICAL**")
    lines = physical_lines(comparison_table({"ball_speed": 1.01 * fastest}, {}, None, {"ball_speed": 20.0}))
    assert [ln.split(":")[0] for ln in lines] == ["* Pitch", "* Muscle-driven pitch"]
    assert "NON-PHYSICAL" in lines[0] and "NON-PHYSICAL" not in lines[1]
    assert "only the upper side is checked" in lines[1]  # a slow model is not called "within" the data
