"""Loading a strike to animate from a trajectory or a trajectory CSV.

Where the segment lengths of a CSV come from (its contract columns carry angles, not
positions; the order is that of :mod:`ocp.figures.animate` and ``docs/animation.md``): the
``chain=`` given; otherwise the metadata JSON beside the CSV (:func:`_metadata_chain`);
otherwise fitted from the ``hand_speed`` column (:func:`~ocp.figures.animation.geometry.fit_lengths`).
A chain that does not reproduce the CSV's hand speed is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ocp.figures.animation.geometry import (
    HAND_SPEED_RTOL,
    Strike,
    _hand_speed,
    _speed_matches,
    fit_lengths,
)
from ocp.model import Chain
from ocp.simulation.trajectory import Trajectory

_NEEDED = ("a time column 't' (s, strictly increasing); the segment angles (rad) 'alpha', 'beta' "
           "for two segments or 'q1' ... 'qn' (or the chain's coordinate names); and the hand speed "
           "'hand_speed' (m/s) or the angular velocities '<angle>_dot' (rad/s)")


def _angle_columns(columns, chain: Chain | None) -> list[str] | None:
    cols = set(columns)
    if chain is not None:
        names = list(chain.coordinate_names)
        return names if all(c in cols for c in names) else None
    if "alpha" in cols and "beta" in cols:
        return ["alpha", "beta"]
    names = []
    while f"q{len(names) + 1}" in cols:
        names.append(f"q{len(names) + 1}")
    return names if len(names) >= 2 else None


def _is_trajectory_csv(path: Path) -> bool:
    """A trajectory file of the studies: t, angles, their _dot and _ddot columns, hand_speed."""
    try:
        cols = list(pd.read_csv(path, nrows=0).columns)
    except (OSError, ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return False
    names = _angle_columns(cols, None)
    if "t" not in cols or "hand_speed" not in cols or names is None:
        return False
    return all(f"{c}_dot" in cols and f"{c}_ddot" in cols for c in names)


def _chain_from_json(data, stem: str) -> Chain | None:
    """The chain a study's metadata records for the trajectory ``stem``, or None."""
    if not isinstance(data, dict):
        return None
    if "segments" in data:
        return Chain.from_dict(data)
    if isinstance(data.get("chain"), dict):
        return Chain.from_dict(data["chain"])
    for key in ("scenarios", "results"):  # the studies' summary.json, then ocp run's
        scen = data.get(key)
        if isinstance(scen, dict) and isinstance(scen.get(stem), dict):
            ch = (scen[stem].get("problem") or {}).get("chain")
            if isinstance(ch, dict):
                return Chain.from_dict(ch)
    arms = data.get("arms")
    if isinstance(arms, dict):
        keys = [k for k in arms if stem == k or stem.startswith(f"{k}_")]
        if keys:
            arm = arms[max(keys, key=len)]
            ch = arm.get("chain", arm) if isinstance(arm, dict) else None
            if isinstance(ch, dict) and "segments" in ch:
                return Chain.from_dict(ch)
    params = data.get("parameters")
    if isinstance(params, dict) and "segments" in params:
        return Chain.from_dict(params)
    return None


def _metadata_chain(path: Path) -> tuple[Chain | None, str]:
    """Search the metadata JSON beside a trajectory CSV (:mod:`ocp.figures.animate`, item 2)."""
    candidates = [path.with_suffix(".json")]
    d = path.parent
    for _ in range(3):
        candidates.append(d / "summary.json")
        if d.parent == d:
            break
        d = d.parent
    for c in candidates:
        if not c.is_file():
            continue
        try:
            data = json.loads(c.read_text())
            chain = _chain_from_json(data, path.stem)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{c}: cannot read the chain of {path.name} from this metadata file "
                             f"({exc}); fix it or pass chain=") from exc
        if chain is not None:
            return chain, f"metadata {c}"
    return None, ""


def load_strike(source, *, chain: Chain | None = None, name: str | None = None) -> Strike:
    """Read what an animation needs from a trajectory or a trajectory CSV.

    Parameters
    ----------
    source : Trajectory, str or Path
        A :class:`~ocp.simulation.trajectory.Trajectory` (a simulation or a result's trajectory), or a
        trajectory CSV (the studies' trajectory columns, ``docs/outputs.md``).
    chain : Chain, optional
        The arm, overriding any metadata; checked against the CSV's ``hand_speed``.
    name : str, optional
        Name used in titles and file names; default the CSV's stem or ``"trajectory"``.

    Returns
    -------
    Strike

    Raises
    ------
    ValueError
        A CSV without the needed columns (the message lists them), a time column that is
        not strictly increasing or has fewer than 2 rows, a chain that does not reproduce
        the CSV's hand speed, or lengths that can be neither found nor fitted.
    FileNotFoundError
        When the CSV does not exist.
    """
    if isinstance(source, Trajectory):
        ch = chain if chain is not None else source.chain
        t, q = np.asarray(source.t, float), np.asarray(source.q, float)
        if ch.n != q.shape[1]:
            raise ValueError(f"chain: has {ch.n} segments but the trajectory has {q.shape[1]} angles")
        speed = _hand_speed(q, np.asarray(source.qd, float), ch.lengths)
        _check_time(t, "trajectory")
        return Strike(name or "trajectory", t, q, speed, ch.lengths,
                      _points_of(ch), "given chain" if chain is not None else "the trajectory's chain")
    path = Path(source)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such trajectory CSV")
    try:
        df = pd.read_csv(path)
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a readable CSV ({exc}); a trajectory CSV needs {_NEEDED}") from exc
    src = "given chain"
    ch = chain
    if ch is None:
        ch, src = _metadata_chain(path)
    cols = _angle_columns(df.columns, ch)
    rates = [f"{c}_dot" for c in cols] if cols else []
    has_rates = bool(cols) and all(r in df.columns for r in rates)
    missing = [c for c in ("t",) if c not in df.columns]
    if cols is None:
        missing.append(f"angles {list(ch.coordinate_names)}" if ch is not None
                       else "angles alpha, beta or q1..qn")
    if "hand_speed" not in df.columns and not has_rates:
        missing.append("hand_speed or the *_dot columns")
    if missing:
        raise ValueError(f"{path}: cannot animate: missing {', '.join(missing)}; a trajectory CSV "
                         f"needs {_NEEDED}; it has {list(df.columns)[:20]}")
    t = df["t"].to_numpy(float)
    _check_time(t, str(path))
    q = df[cols].to_numpy(float)
    qd = df[rates].to_numpy(float) if has_rates else None
    column = df["hand_speed"].to_numpy(float) if "hand_speed" in df.columns else None
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{path}: the angle columns {cols} hold missing or non-finite values")
    if ch is not None:
        if ch.n != len(cols):
            raise ValueError(f"{path}: the chain ({src}) has {ch.n} segments but the CSV has "
                             f"{len(cols)} angle columns {cols}; pass the right chain=")
        lengths, points = ch.lengths, _points_of(ch)
        if column is not None and qd is not None:
            computed = _hand_speed(q, qd, lengths)
            if not _speed_matches(computed, column):
                rel = np.max(np.abs(computed - column)) / max(np.max(np.abs(column)), 1e-300)
                raise ValueError(
                    f"{path}: the chain from {src} (lengths {np.round(lengths, 6).tolist()} m) does "
                    f"not reproduce the CSV's hand_speed column (largest difference {rel:.2g} of its "
                    f"peak, allowed {HAND_SPEED_RTOL:g}): it describes another arm; pass chain=")
        speed = column if column is not None else _hand_speed(q, qd, lengths)
    else:
        if column is None or qd is None:
            raise ValueError(
                f"{path}: no chain: no metadata JSON with the chain beside it ({path.stem}.json, or "
                "summary.json in its directory or above), and no hand_speed plus *_dot columns to "
                "fit the segment lengths from; pass chain=")
        lengths = fit_lengths(q, qd, column)
        points, src, speed = (), "fitted from hand_speed", column
    return Strike(name or path.stem, t, q, np.asarray(speed, float), np.asarray(lengths, float),
                  points, src)


def _points_of(chain: Chain) -> tuple:
    return tuple((p.name, p.segment, p.distance) for p in chain.point_masses)


def _check_time(t, where: str) -> None:
    if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ValueError(f"{where}: the time column 't' must hold at least 2 finite, strictly "
                         f"increasing values (s); got {t.size} values")

