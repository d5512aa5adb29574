"""The sweeps study in --quick mode: every output written, tables consistent with the sweeps."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    out = tmp_path_factory.mktemp("sw") / "sweeps"
    env = dict(os.environ, MPLBACKEND="Agg")
    subprocess.run([sys.executable, str(ROOT / "studies" / "sweeps.py"), "--quick", "--out", str(out),
                    "--workers", "2"], check=True, env=env, cwd=ROOT, capture_output=True)
    return out


def test_every_output_written(out):
    for name in ("sweeps.png", "summary.json", "report.md"):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["sweeps"]) == {"paper_elbow", "paper_mass", "human_strength"}
    for name, s in summary["sweeps"].items():
        table = pd.read_csv(out / name / "sweep.csv")
        assert len(table) == s["points"] == len(list((out / name / "points").glob("point_*.json")))
        assert int(table["success"].sum()) == s["verified"]
        for png in ("speed.png", "whip_share.png"):
            assert (out / name / png).stat().st_size > 0
    assert not any(p.name.startswith(".tmp") for p in out.parent.iterdir())


def test_swept_values_are_the_stated_ranges(out):
    elbow = pd.read_csv(out / "paper_elbow" / "sweep.csv")
    assert elbow["tau_max.elbow"].min() == 0.0 and elbow["tau_max.elbow"].max() == pytest.approx(22.5)
    strength = pd.read_csv(out / "human_strength" / "sweep.csv")
    assert strength["actuators.elbow.strength"].tolist() == pytest.approx([0.1, 0.8, 1.5])
    mass = pd.read_csv(out / "paper_mass" / "sweep.csv")
    # inertia scaled with the mass: the same radius of gyration, I / m = 0.02 / 0.5 m^2
    ratio = mass["chain.forearm_hand.inertia_kgm2"] / mass["chain.forearm_hand.mass_kg"]
    assert ratio.tolist() == pytest.approx([0.04] * len(mass), rel=1e-12)
