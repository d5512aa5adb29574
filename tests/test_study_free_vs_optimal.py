"""The free_vs_optimal study in --quick mode writes every output of the contract."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ocp.scenarios import canonical_scenarios
from ocp.trajectory import CONTRACT_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_COLUMNS = ["scenario", "tau_s_max", "tau_e_max", "rom", "horizon_s", "cm_speed_final",
                    "cm_speed_resim", "hand_speed_final", "gain_vs_free_pct", "resim_rel_error",
                    "mesh_intervals", "degree", "iterations", "solve_time_s", "starts",
                    "starts_converged", "status"]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    out = tmp_path_factory.mktemp("fvo") / "free_vs_optimal"
    subprocess.run([sys.executable, str(ROOT / "studies" / "free_vs_optimal.py"), "--quick",
                    "--out", str(out)], check=True, env=dict(os.environ, MPLBACKEND="Agg"),
                   cwd=ROOT)
    return out


def test_scenarios_table(out):
    df = pd.read_csv(out / "scenarios.csv")
    assert set(SCENARIO_COLUMNS) <= set(df.columns)
    assert list(df["scenario"]) == [s.name for s in canonical_scenarios()]
    free = df.set_index("scenario").loc["free"]
    assert free["gain_vs_free_pct"] == 0.0
    # gains are computed from the speeds (0.01 % rounding slack)
    gain = 100 * (df["cm_speed_final"] / free["cm_speed_final"] - 1)
    np.testing.assert_allclose(df["gain_vs_free_pct"], gain, atol=1e-6)
    opt = df[df["scenario"].str.startswith("opt_")]
    assert (opt["starts"] >= 1).all() and (opt["mesh_intervals"] > 0).all()
    assert np.isfinite(opt["resim_rel_error"]).all()


def test_trajectory_and_interaction_files(out):
    names = [s.name for s in canonical_scenarios()]
    for name in names:
        tr = pd.read_csv(out / "trajectories" / f"{name}.csv")
        assert list(tr.columns) == CONTRACT_COLUMNS
        assert np.all(np.diff(tr["t"]) > 0)
        en = pd.read_csv(out / "energy" / f"{name}.csv")
        assert {"power_shoulder", "power_elbow", "power_transfer_to_forearm"} <= set(en.columns)
        ia = pd.read_csv(out / "interaction" / f"{name}.csv")
        for seg in ("alpha", "beta"):
            cols = [f"{seg}_ddot_{p}" for p in ("total", "applied", "motion", "gravity")]
            assert set(cols) <= set(ia.columns)
            parts = ia[cols[1]] + ia[cols[2]] + ia[cols[3]]
            assert np.abs(parts - ia[cols[0]]).max() < 1e-6 * (1 + np.abs(ia[cols[0]]).max())


def test_figures_and_report(out):
    for f in ("histories.png", "histories_rom.png", "torques.png", "sticks.png",
              "speed_bars.png", "interaction.png", "report.md", "summary.json"):
        assert (out / f).stat().st_size > 0, f
    text = (out / "report.md").read_text()
    for heading in ("How much faster", "Sequence and shoulder reversal", "What decelerates",
                    "Whip or control", "local optima", "range of motion costs"):
        assert heading in text
