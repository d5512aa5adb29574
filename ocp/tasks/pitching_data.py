"""Summary statistics of baseball pitching (fastballs), the validation targets of a throw.

The package ships only a derived table, ``ocp/tasks/data/pitching_summary.csv`` (median,
quartiles and counts of the columns a pitching model is checked against), and its
provenance, ``ocp/tasks/data/pitching_summary_provenance.json``. Both are computed by
:func:`summarise` (run as ``python tools/derive_pitching_stats.py DATA_FOLDER``) from the
point-of-interest data of The OpenBiomechanics Project (Driveline Baseball Research &
Development, openbiomechanics.org; repository drivelineresearch/openbiomechanics, folder
``baseball_pitching/data``: ``poi_metrics.csv`` joined with ``metadata.csv`` on
``session_pitch``; 411 fastballs by 100 pitchers).

**Licence.** The data, and anything derived from them (this table included), are under
CC BY-NC-SA 4.0 with an additional restriction (:data:`RESTRICTION`, quoted in the
provenance file): non-commercial use, credit to the project, derived works under the
same licence. The code of this module is the package's (MIT); the shipped table and its
provenance file carry the data's licence.

Statistics are per pitch (each pitcher threw 1 to several fastballs; ``n_pitchers`` gives
the number of distinct pitchers); quartiles by linear interpolation between order
statistics (numpy's default). Marker data were low-pass filtered at 20 Hz by the source,
which lowers peak angular velocities somewhat. The one timing column of the source's
point-of-interest table is the time from the peak pelvis to the peak torso rotation
velocity (the timings of the elbow and shoulder peaks need the full-signal tables, not
used here); it is negative for some pitches (the torso peaks first).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["COLUMNS", "RESTRICTION", "LICENCE", "SOURCE_REPOSITORY", "summarise", "load_summary",
           "load_provenance", "summary_value", "SUMMARY_PATH", "PROVENANCE_PATH", "write_summary"]

DATA_DIR = Path(__file__).resolve().parent / "data"
SUMMARY_PATH = DATA_DIR / "pitching_summary.csv"
PROVENANCE_PATH = DATA_DIR / "pitching_summary_provenance.json"

SOURCE_REPOSITORY = "https://github.com/drivelineresearch/openbiomechanics"
LICENCE = "CC BY-NC-SA 4.0 (https://creativecommons.org/licenses/by-nc-sa/4.0/)"
#: The additional restriction of the data licence, verbatim (LICENSE-DATA.md of the source).
RESTRICTION = ("Any employee or contractor employed by, associated with, or a significant shareholder "
               "of a professional sports organization or financial analysis firm is forbidden to use "
               "The OpenBiomechanics Project data for any use whatsoever.")

MPH = 0.44704  # m/s per mile per hour (exact)
DEG = math.pi / 180.0

#: (name in the summary, source column, factor to the summary's unit, unit, meaning).
COLUMNS = (
    ("ball_speed", "pitch_speed_mph", MPH, "m/s", "ball speed at release"),
    ("peak_pelvis_rotation_velocity", "max_pelvis_rotational_velo", DEG, "rad/s",
     "peak pelvis axial rotation angular velocity"),
    ("peak_torso_rotation_velocity", "max_torso_rotational_velo", DEG, "rad/s",
     "peak torso axial rotation angular velocity"),
    ("peak_elbow_extension_velocity", "max_elbow_extension_velo", DEG, "rad/s",
     "peak elbow extension angular velocity"),
    ("peak_shoulder_internal_rotation_velocity", "max_shoulder_internal_rotational_velo", DEG, "rad/s",
     "peak shoulder internal rotation angular velocity"),
    ("time_peak_pelvis_to_peak_torso", "timing_peak_torso_to_peak_pelvis_rot_velo", 1.0, "s",
     "time from the peak pelvis to the peak torso rotation velocity"),
    ("elbow_transfer", "elbow_transfer_fp_br", 1.0, "J",
     "energy transfer across the throwing elbow, foot plant to ball release"),
    ("elbow_generation", "elbow_generation_fp_br", 1.0, "J",
     "energy generation at the throwing elbow, foot plant to ball release"),
    ("elbow_absorption", "elbow_absorption_fp_br", 1.0, "J",
     "energy absorption at the throwing elbow, foot plant to ball release"),
    ("shoulder_transfer", "shoulder_transfer_fp_br", 1.0, "J",
     "energy transfer across the throwing shoulder, foot plant to ball release"),
    ("shoulder_generation", "shoulder_generation_fp_br", 1.0, "J",
     "energy generation at the throwing shoulder, foot plant to ball release"),
    ("shoulder_absorption", "shoulder_absorption_fp_br", 1.0, "J",
     "energy absorption at the throwing shoulder, foot plant to ball release"),
    ("thorax_distal_transfer", "thorax_distal_transfer_fp_br", 1.0, "J",
     "energy transfer out of the trunk towards the throwing shoulder, foot plant to ball release"),
    ("height", "session_height_m", 1.0, "m", "pitcher's stature (metadata)"),
    ("mass", "session_mass_kg", 1.0, "kg", "pitcher's body mass (metadata)"),
)

_FILES = ("poi_metrics.csv", "metadata.csv")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _source_commit(folder: Path) -> str | None:
    """The source commit of poi_metrics.csv and metadata.csv stated in SOURCE.md (40 hex)."""
    src = folder / "SOURCE.md"
    if not src.is_file():
        return None
    found = re.search(r"commit ([0-9a-f]{40}) for\s+`poi_metrics\.csv`", src.read_text())
    return found.group(1) if found else None


def _table(folder: Path) -> pd.DataFrame:
    poi = pd.read_csv(folder / "poi_metrics.csv")
    meta = pd.read_csv(folder / "metadata.csv")
    for name, df in (("poi_metrics.csv", poi), ("metadata.csv", meta)):
        if not df["session_pitch"].is_unique:
            raise ValueError(f"{name}: session_pitch is not unique; cannot join one row per pitch")
    meta = meta[["session_pitch", "user", "session_height_m", "session_mass_kg"]]
    return poi.merge(meta, on="session_pitch", how="left", validate="one_to_one")


def summarise(folder) -> tuple[pd.DataFrame, dict]:
    """The summary table and its provenance, computed from the data folder.

    Parameters
    ----------
    folder : path
        Holds ``poi_metrics.csv`` and ``metadata.csv`` of the source (and its SOURCE.md
        naming the commit, when copied with it).

    Returns
    -------
    summary : DataFrame
        One row per quantity of :data:`COLUMNS`: ``quantity, unit, source_column, n,
        n_pitchers, q1, median, q3, min, max, meaning`` (values in the stated unit; missing
        values left out of the counts; ``min`` and ``max`` the smallest and largest pitch).
    provenance : dict
        Source repository, commit, files with their sha256, licence and restriction.
    """
    folder = Path(folder)
    missing = [f for f in _FILES if not (folder / f).is_file()]
    if missing:
        raise FileNotFoundError(f"{folder}: missing {missing}; give the folder baseball_pitching/data "
                                f"of {SOURCE_REPOSITORY}")
    table = _table(folder)
    rows = []
    for name, col, factor, unit, meaning in COLUMNS:
        ok = table[col].notna()
        x = table.loc[ok, col].to_numpy(dtype=float) * factor
        q1, med, q3 = np.percentile(x, [25, 50, 75])
        rows.append({"quantity": name, "unit": unit, "source_column": col, "n": int(x.size),
                     "n_pitchers": int(table.loc[ok, "user"].nunique()), "q1": q1, "median": med,
                     "q3": q3, "min": float(x.min()), "max": float(x.max()), "meaning": meaning})
    provenance = {
        "description": "Median and quartiles (per pitch) of fastball pitching data, the validation "
                       "targets of ocp's pitching model",
        "source": "The OpenBiomechanics Project, Driveline Baseball Research & Development "
                  "(openbiomechanics.org), baseball_pitching/data, data tag dataset-v1",
        "source_repository": SOURCE_REPOSITORY,
        "source_commit": _source_commit(folder),
        "files": {f: {"sha256": _sha256(folder / f)} for f in _FILES},
        "rows": int(len(table)),
        "pitchers": int(table["user"].nunique()),
        "licence": LICENCE,
        "licence_note": "The table is derived from the data and is distributed under the data's "
                        "licence, CC BY-NC-SA 4.0, with its additional restriction; it was changed "
                        "from the source by computing per-pitch quartiles and converting units "
                        "(mph to m/s, deg/s to rad/s). The code that computed it is MIT.",
        "additional_restriction": RESTRICTION,
        "computed_by": "ocp.tasks.pitching_data.summarise (tools/derive_pitching_stats.py)",
        "statistics": "per pitch; quartiles by linear interpolation (numpy.percentile default); "
                      "min and max: the smallest and largest pitch",
    }
    return pd.DataFrame(rows), provenance


def write_summary(folder, out_dir=DATA_DIR) -> tuple[Path, Path]:
    """Compute (:func:`summarise`) and write the summary CSV (10 significant digits) and its
    provenance JSON into ``out_dir``; returns the two paths."""
    summary, prov = summarise(folder)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = out / SUMMARY_PATH.name, out / PROVENANCE_PATH.name
    summary.to_csv(csv_path, index=False, float_format="%.10g")
    json_path.write_text(json.dumps(prov, indent=2) + "\n")
    return csv_path, json_path


def load_summary() -> pd.DataFrame:
    """The shipped summary table, indexed by ``quantity`` (see :func:`summarise`)."""
    return pd.read_csv(SUMMARY_PATH).set_index("quantity")


def load_provenance() -> dict:
    """The shipped provenance record (source, commit, sha256, licence, restriction)."""
    return json.loads(PROVENANCE_PATH.read_text())


#: The statistics of the summary, per quantity.
STATS = ("q1", "median", "q3", "min", "max")


def summary_value(quantity: str, stat: str = "median") -> float:
    """One statistic (``"q1"``, ``"median"``, ``"q3"``, ``"min"``, ``"max"``) of a quantity, in its unit.

    Raises
    ------
    KeyError
        Naming the known quantities or statistics.
    """
    table = load_summary()
    if quantity not in table.index:
        raise KeyError(f"quantity {quantity!r} is not in the pitching summary; known: {list(table.index)}")
    if stat not in STATS:
        raise KeyError(f"stat must be one of {STATS}, got {stat!r}")
    return float(table.loc[quantity, stat])
