"""The paper_forward study in --quick mode: output schema and invariants."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ocp.simulation.trajectory import CONTRACT_COLUMNS

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    out = tmp_path_factory.mktemp("pf") / "paper_forward"
    env = dict(os.environ, MPLBACKEND="Agg")
    subprocess.run([sys.executable, str(ROOT / "studies" / "paper_forward.py"), "--quick",
                    "--out", str(out)], check=True, env=env, cwd=ROOT)
    return out


def test_every_output_written(out):
    for name in ("trajectory.csv", "summary.json", "report.md", "fig2_stick.png",
                 "fig3_panels.png", "fig4_joint_angle.png", "long_run.csv",
                 "joint_angle_extrema.csv"):
        assert (out / name).stat().st_size > 0, name
    assert not any(p.name.startswith(".tmp") for p in out.parent.iterdir())


def test_trajectory_schema_and_invariants(out):
    df = pd.read_csv(out / "trajectory.csv")
    assert list(df.columns) == CONTRACT_COLUMNS + ["cm_vx", "cm_vy", "hand_vx", "hand_vy"]
    assert len(df) >= 1001 and df["t"].iloc[-1] == pytest.approx(1.0)
    assert np.all(np.diff(df["t"]) > 0)
    # work-energy balance, relative to the work done (1e-7: integrator at rtol 1e-10)
    res = df["kinetic"] + df["potential"] - df["kinetic"][0] - df["potential"][0] - df["work"]
    assert np.abs(res).max() < 1e-7 * np.abs(df["work"]).max()
    assert np.allclose(df["tau_s"], 30.0) and np.allclose(df["tau_e"], 0.0)


def test_summary_contract(out):
    s = json.loads((out / "summary.json").read_text())
    for key in ("t_first_straight", "cm_speed_at_first_straight", "t_peak_alpha_dot",
                "t_peak_beta_dot", "joint_angle_extrema", "max_work_energy_residual",
                "parameters", "initial_state", "integrator", "versions"):
        assert key in s, key
    df = pd.read_csv(out / "trajectory.csv")
    t_star = s["t_first_straight"]
    # the straight instant is where alpha - beta changes sign on the grid
    rel = (df["alpha"] - df["beta"]).to_numpy()
    k = np.searchsorted(df["t"], t_star)
    assert rel[k - 1] > 0 >= rel[k]
    # and the CM speed there lies between its neighbouring samples' speeds (+- 0.05 m/s)
    lo, hi = sorted(df["cm_speed"].iloc[k - 1:k + 1])
    assert lo - 0.05 <= s["cm_speed_at_first_straight"] <= hi + 0.05
    ex = np.array(s["joint_angle_extrema"])
    assert ex.shape[1] == 2 and np.all(np.diff(ex[:, 0]) > 0)
    assert s["t_peak_alpha_dot"] < s["t_peak_beta_dot"]
    assert s["max_work_energy_residual"] < 1e-3


def test_report_checks_each_claim(out):
    text = (out / "report.md").read_text()
    for heading in ("Claim 1", "Claim 2", "Claim 3", "other reading", "Hyperextension"):
        assert heading in text
