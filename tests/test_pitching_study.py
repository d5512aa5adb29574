"""The pitching validation study (studies/pitching.py) in --quick mode: its files, the data's
licence, the report's numbers equal to comparison.csv's, every data number traceable to
the shipped summary, and the model's peak rates equal to its own trajectory's."""

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ocp.tasks.pitching_data import RESTRICTION, load_summary
from ocp.tasks.pitching_study import QUICK_N, ROWS

pytestmark = pytest.mark.e2e

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "studies" / "pitching.py"
FILES = ("report.md", "comparison.csv", "pitch_trajectory.csv", "pitch_joint_power.csv", "summary.json",
         "timings.json", "figures/rates.png", "figures/energy.png", "figures/pitch_3d.png")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    out = tmp_path_factory.mktemp("pitching") / "pitching"
    subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(out)], check=True,
                   env=dict(os.environ, MPLBACKEND="Agg"), cwd=ROOT, timeout=600)
    return out


def test_files_and_timings_apart(out):
    for f in FILES:
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    summary = json.loads((out / "summary.json").read_text())
    assert summary["quick"] is True and summary["settings"]["N"] == QUICK_N
    assert "solve_time_s" not in summary["pitch"] and "build_time_s" not in summary["pitch"]
    timings = json.loads((out / "timings.json").read_text())
    assert timings["run"]["wall_time_s"] > 0
    assert timings["files"]["summary.json"]["pitch"]["solve_time_s"] > 0
    assert {"ocp", "casadi", "numpy"} <= set(summary["versions"])
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["quantity"]) == [r[0] for r in ROWS]


def test_licence_is_named_wherever_data_are_written(out):
    report = (out / "report.md").read_text()
    assert "CC BY-NC-SA 4.0" in report and RESTRICTION in report and "OpenBiomechanics" in report
    table = pd.read_csv(out / "comparison.csv", keep_default_na=False)
    has_data = table["data_column"] != ""
    assert has_data.sum() >= 14
    assert (table.loc[has_data, "data_licence"].str.contains("CC BY-NC-SA 4.0")).all()
    assert (table.loc[~has_data, "data_licence"] == "").all()
    summary = json.loads((out / "summary.json").read_text())
    assert "CC BY-NC-SA 4.0" in summary["data"]["licence_line"]


def _report_table(report: str) -> dict:
    lines = [ln for ln in report.splitlines() if ln.startswith("| ")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = {}
    for ln in lines[1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0]] = dict(zip(header, cells))
    return rows


def test_report_numbers_equal_the_csv(out):
    """Every number of the report's table is the CSV's to its 4 significant digits (relative
    5e-4: the rounding), n/a exactly where the CSV has NaN; the verdict lines quote the same
    values. A report written from other numbers than the table (a stale variable, another
    column) fails."""
    report = (out / "report.md").read_text()
    rows = _report_table(report)
    table = pd.read_csv(out / "comparison.csv")
    assert set(rows) == set(table["quantity"])
    n_numbers = 0
    for _, r in table.iterrows():
        cells = rows[r["quantity"]]
        for col in ("model_pitch", "muscle_pitch", "arm_only", "planar_arm", "data_q1", "data_median",
                    "data_q3"):
            v = float(r[col])
            if math.isnan(v):
                assert cells[col] == "n/a", (r["quantity"], col)
            else:
                assert float(cells[col]) == pytest.approx(v, rel=5e-4, abs=1e-12), (r["quantity"], col)
                n_numbers += 1
    assert n_numbers > 40
    for line in re.findall(r"^\* ([a-z_]+): (\S+) \S+ against a median of (\S+) ", report, re.M):
        r = table.set_index("quantity").loc[line[0]]
        assert float(line[1]) == pytest.approx(r["model_pitch"], rel=5e-4)
        assert float(line[2]) == pytest.approx(r["data_median"], rel=5e-4)


def test_data_numbers_trace_to_the_shipped_summary(out):
    """Each data cell equals the named quantity of ocp/tasks/data/pitching_summary.csv (the
    yes/no row: its sign), and the named source column is that quantity's."""
    summary = load_summary()
    table = pd.read_csv(out / "comparison.csv", keep_default_na=False)
    for _, r in table[table["data_column"] != ""].iterrows():
        key, src = re.fullmatch(r"(\w+) \(source column (\w+)\)", r["data_column"]).groups()
        assert summary.loc[key, "source_column"] == src
        for stat in ("q1", "median", "q3"):
            expected = float(summary.loc[key, stat])
            if r["unit"] == "1 = yes":
                expected = float(expected > 0)
            assert float(r[f"data_{stat}"]) == pytest.approx(expected, rel=1e-9)


def test_model_peaks_are_the_trajectory_s(out):
    """The peak elbow extension and shoulder internal rotation rates (and their times) are the
    largest signed rates of the written trajectory (not thinned at the quick mesh); the
    pitch's report labels it unverified exactly when summary.json does."""
    tr = pd.read_csv(out / "pitch_trajectory.csv")
    summary = json.loads((out / "summary.json").read_text())
    s = summary["settings"]
    assert len(tr) == s["N"] * s["per_interval"] + 1
    table = pd.read_csv(out / "comparison.csv").set_index("quantity")
    for quantity, col in (("elbow_extension", "qd_elbow_flexion"),
                          ("shoulder_internal_rotation", "qd_shoulder_rotation"),
                          ("pelvis_rotation", "qd_pelvis_rotation")):
        k = int(np.argmax(tr[col].to_numpy()))
        assert table.loc[f"peak_{quantity}_velocity", "model_pitch"] == pytest.approx(tr[col][k], rel=1e-9)
        assert table.loc[f"time_peak_{quantity}", "model_pitch"] == pytest.approx(tr["t"][k], rel=1e-9)
    report = (out / "report.md").read_text()
    assert ("* Pitch: **NOT VERIFIED**" in report) == (not summary["pitch"]["verified"])
    assert "QUICK RUN" in report


def test_the_muscle_driven_pitch_is_reported_with_its_verification(out):
    """The muscle-driven pitch has its column (every row a number: the quick mesh's model has
    each quantity), its start record, and its report section, labelled UNVERIFIED exactly when
    summary.json says it is not verified (the report's table equals the CSV's muscle column:
    test_report_numbers_equal_the_csv)."""
    summary = json.loads((out / "summary.json").read_text())
    m = summary["muscle_pitch"]
    assert [s["start"] for s in m["starts"]] == [0] and m["best_start"] == 0
    assert m["verified"] == m["starts"][0]["verified"]
    table = pd.read_csv(out / "comparison.csv").set_index("quantity")
    assert np.isfinite(table["muscle_pitch"].to_numpy(float)).all()
    report = (out / "report.md").read_text()
    assert "## The muscle-driven pitch" in report
    assert ("Every number of the muscle-driven pitch is UNVERIFIED" in report) == (not m["verified"])
    assert ("Muscle-driven pitch: **NOT VERIFIED**" in report) == (not m["verified"])


def test_refuses_a_foreign_output_before_computing(tmp_path):
    """An --out holding files the study did not write is refused at once (exit 2), untouched."""
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    p = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(foreign)], capture_output=True,
                       text=True, env=dict(os.environ, MPLBACKEND="Agg"), cwd=ROOT, timeout=120)
    assert p.returncode == 2
    assert (foreign / "notes.txt").read_text() == "keep" and sorted(os.listdir(foreign)) == ["notes.txt"]


def test_a_bad_muscle_start_count_is_a_usage_error(tmp_path):
    """--muscle-starts 0 is refused before any computing (exit 2, the option named, nothing
    written)."""
    out = tmp_path / "p"
    p = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--muscle-starts", "0", "--out", str(out)],
                       capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"), cwd=ROOT,
                       timeout=120)
    assert p.returncode == 2 and "--muscle-starts" in p.stderr and not out.exists()


def test_the_default_pitch_and_the_arm_on_a_fixed_trunk_verify():
    """The study's pitch at its defaults (N = DEFAULT_N, degree DEGREE, two stages; about 25 s)
    and the same for the arm on a fixed trunk
    verifies by the study's rule (IPOPT converged, the re-simulated release velocity within
    REL_TOL, the motion within the ranges to ROM_TOL and the rate guard to RATE_TOL on the
    dense grid), at the first mesh, while its first stage (bounds at the nodes only) leaves
    the rate guard between the nodes by more than RATE_TOL: the second stage is what holds
    the bounds on the whole motion. Dropping it, a degree-3 mesh, or interior rows with the
    wrong offsets fail here (measured: degree 3 re-simulates 1.2 % apart; the first stage
    exceeds the guard by 6.7 rad/s)."""
    from ocp.spatial.pitch import SpatialPitch
    from ocp.tasks import pitching_study as ps

    run = ps.solve_pitch()
    ok, why = ps.pitch_status(run.result)
    assert ok, why
    assert [m[0] for m in run.meshes] == [ps.DEFAULT_N]
    first = SpatialPitch(run.problem.chain, N=run.N, degree=ps.DEGREE).verify(run.problem, run.first_stage)
    assert first.rate_violation > ps.RATE_TOL
    arm = ps.solve_pitch(problem=ps.arm_only_problem(run.problem))
    ok, why = ps.pitch_status(arm.result)
    assert ok, why
