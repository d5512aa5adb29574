"""The shipped pitching summary: its computation, its provenance, and (when the source data
are present) that it equals what the code computes from them.

The source data (The OpenBiomechanics Project, CC BY-NC-SA 4.0 with an additional
restriction) are not part of the package: set ``OCP_PITCHING_DATA`` to a copy of
``baseball_pitching/data`` of drivelineresearch/openbiomechanics to run the comparison.
"""

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ocp.tasks import pitching_data as pd_mod
from ocp.tasks.pitching_data import (
    COLUMNS,
    RESTRICTION,
    load_provenance,
    load_summary,
    summarise,
    summary_value,
)

DATA = os.environ.get("OCP_PITCHING_DATA")
needs_data = pytest.mark.skipif(
    not (DATA and (Path(DATA) / "poi_metrics.csv").is_file()),
    reason="the OpenBiomechanics pitching data are not here: set OCP_PITCHING_DATA to its "
           "baseball_pitching/data folder to compare the shipped summary with the data")


def _synthetic(tmp_path, n=5):
    """A tiny folder in the source's layout: known values, metadata rows in another order."""
    poi = {"session_pitch": [f"s_{i}" for i in range(n)]}
    for k, (_, col, _, _, _) in enumerate(COLUMNS):
        if col.startswith("session_"):
            continue
        poi[col] = [10.0 * (k + 1) + i for i in range(n)]
    meta = pd.DataFrame({"session_pitch": [f"s_{i}" for i in range(n)][::-1],
                         "user": [1, 1, 2, 3, 3][::-1][:n],
                         "session_height_m": [1.8 + 0.01 * i for i in range(n)][::-1],
                         "session_mass_kg": [80.0 + i for i in range(n)][::-1]})
    pd.DataFrame(poi).to_csv(tmp_path / "poi_metrics.csv", index=False)
    meta.to_csv(tmp_path / "metadata.csv", index=False)
    return tmp_path


def test_summarise_converts_units_and_joins_on_session_pitch(tmp_path):
    """mph -> m/s (0.44704), deg/s -> rad/s, the median and quartiles of 5 values, and the
    metadata joined by session_pitch (not by row order: the metadata rows are reversed)."""
    summary, prov = summarise(_synthetic(tmp_path))
    s = summary.set_index("quantity")
    speed = np.array([10.0, 11, 12, 13, 14])  # pitch_speed_mph, the first column
    assert np.isclose(s.loc["ball_speed", "median"], 12.0 * 0.44704, rtol=1e-15)
    assert np.isclose(s.loc["ball_speed", "q1"], np.percentile(speed, 25) * 0.44704, rtol=1e-15)
    assert np.isclose(s.loc["peak_pelvis_rotation_velocity", "q3"], 23.0 * np.pi / 180, rtol=1e-15)
    assert np.isclose(s.loc["ball_speed", "min"], 10.0 * 0.44704, rtol=1e-15)  # the slowest pitch
    assert np.isclose(s.loc["ball_speed", "max"], 14.0 * 0.44704, rtol=1e-15)  # the fastest
    assert np.isclose(s.loc["height", "median"], 1.82) and np.isclose(s.loc["mass", "q1"], 81.0)
    assert (s["n"] == 5).all() and (s["n_pitchers"] == 3).all()
    assert prov["files"]["poi_metrics.csv"]["sha256"] == pd_mod._sha256(tmp_path / "poi_metrics.csv")
    assert prov["source_commit"] is None  # no SOURCE.md: not invented


def test_summarise_names_a_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="metadata.csv"):
        (tmp_path / "poi_metrics.csv").write_text("session_pitch\n")
        summarise(tmp_path)


def test_shipped_summary_and_provenance_are_there():
    table = load_summary()
    assert list(table.index) == [name for name, *_ in COLUMNS]
    assert (table["q1"] <= table["median"]).all() and (table["median"] <= table["q3"]).all()
    assert (table["min"] <= table["q1"]).all() and (table["q3"] <= table["max"]).all()
    prov = load_provenance()
    assert "CC BY-NC-SA 4.0" in prov["licence"]
    assert prov["additional_restriction"] == RESTRICTION
    assert re.fullmatch(r"[0-9a-f]{40}", prov["source_commit"])
    assert prov["source_repository"].endswith("drivelineresearch/openbiomechanics")
    assert set(prov["files"]) == {"poi_metrics.csv", "metadata.csv"}
    with pytest.raises(KeyError, match="known"):
        summary_value("bat_speed")


@needs_data
def test_shipped_summary_equals_what_the_code_computes_from_the_data():
    """Every number of the shipped table to its 10 written significant digits (relative
    1e-9), the counts exactly, and the provenance's sha256 and commit those of the data."""
    summary, prov = summarise(DATA)
    shipped = load_summary().reset_index()
    assert list(summary["quantity"]) == list(shipped["quantity"])
    assert (summary["n"].to_numpy() == shipped["n"].to_numpy()).all()
    assert (summary["n_pitchers"].to_numpy() == shipped["n_pitchers"].to_numpy()).all()
    for stat in ("q1", "median", "q3", "min", "max"):
        assert np.allclose(summary[stat], shipped[stat], rtol=1e-9, atol=0)
    assert prov == load_provenance()
    licence_text = " ".join((Path(DATA) / "LICENSE-DATA.md").read_text().replace(">", " ").split())
    assert RESTRICTION.replace("*", "") in licence_text.replace("*", "")


def test_the_issue_claim_about_the_elbow():
    """The issue's claim: the elbow's muscles generate a median 4 J while 337 J cross the
    elbow as transfer (foot plant to release). The data's medians round to those."""
    assert round(summary_value("elbow_generation")) == 4
    assert round(summary_value("elbow_transfer")) == 337
