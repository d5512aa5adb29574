"""Animations of strikes: GIF (Pillow) or MP4 (ffmpeg) of a trajectory.

Each frame shows the chain as a stick figure in metres (equal aspect, the shoulder
fixed at the origin, point masses such as a ball as dots), the hand's trail so far,
and the hand speed against time (m/s vs s) with a marker at the frame's instant. The
title gives the strike's time and the slow-motion factor: a 0.2 s strike is shown
over a few seconds. Frames are one playback step ``1 / fps`` apart, which is
``1 / (fps * slow)`` of strike time on the trajectory's own time column; the states are
interpolated to the frame times (angles linearly, so the segments keep their lengths).
The first frame is the first sample, the last frame the last sample.

::

    from ocp.figures.animate import animate
    animate("results/free_vs_optimal/trajectories/free.csv")        # -> free.gif beside it
    animate("results/human_strike", out="/tmp/anim", select="male_2seg_ball_*")

Where the segment lengths come from, for a trajectory CSV (the contract columns carry
angles, not positions; see ``docs/animation.md``):

1. ``chain=`` when given;
2. otherwise the metadata JSON beside the CSV: ``<stem>.json``, or the ``summary.json``
   of its directory or of up to two directories above it (the studies'
   ``parameters``, ``scenarios/<stem>/problem/chain``, ``ocp run``'s
   ``results/<stem>/problem/chain``, or ``arms/<arm>/chain`` for a file named
   ``<arm>_<strategy>.csv``, or a top-level ``chain``);
3. otherwise fitted from the ``hand_speed`` column (the hand speed squared is a
   quadratic form in the lengths, :func:`fit_lengths`); point masses cannot be fitted.

A chain from 1 or 2 is checked against the CSV's ``hand_speed`` column (when the CSV
has it and the rate columns): a chain that does not reproduce it is refused, so a
wrong metadata file cannot silently draw another arm.

Files are written atomically: frames go to a hidden temporary file in the target
directory, renamed into place only when complete.
"""

from __future__ import annotations

import fnmatch
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from ocp.model import Chain
from ocp.simulate.trajectory import Trajectory

__all__ = ["animate", "load_strike", "Strike", "joint_positions", "fit_lengths", "frame_times",
           "frame_layout", "FrameLayout", "find_ffmpeg", "FORMATS", "DEFAULT_FPS", "DEFAULT_SIZE"]

#: Output formats: ``"gif"`` (Pillow), ``"mp4"`` (needs ffmpeg), ``"auto"`` (GIF, plus MP4
#: when ffmpeg is on the PATH).
FORMATS = ("gif", "mp4", "auto")
#: Frames per second of the animation (playback), when ``fps`` is not given.
DEFAULT_FPS = 25.0
#: Frame size in pixels (width, height), when ``size`` is not given.
DEFAULT_SIZE = (800, 400)
#: Target playback length, s: without ``duration`` the slow-motion factor is the largest
#: of 1, 2, 2.5, 5 x 10^k that keeps the playback within it (4 s for a 0.2 s strike).
TARGET_PLAYBACK_S = 5.0
#: Largest number of frames of one animation (a guard against a mistyped duration).
MAX_FRAMES = 3000
#: Relative agreement (against the peak hand speed) required between a chain's hand speed
#: and the CSV's ``hand_speed`` column. The CSV holds full-precision floats, so a correct
#: chain agrees to round-off (~1e-12); a length off by 1 mm in 1 m disagrees by ~1e-3.
HAND_SPEED_RTOL = 1e-6

_DIR_DEFAULT = "animations"
_DPI = 100
# colours (RGB 0..1); distinct so that frames can be checked pixel by pixel
SEGMENT_COLOUR = (0.12, 0.23, 0.45)
HAND_COLOUR = (0.84, 0.15, 0.16)
TRAIL_COLOUR = (1.0, 0.50, 0.05)
POINT_COLOUR = (0.17, 0.63, 0.17)
TRACE_COLOUR = (0.12, 0.47, 0.71)
# where the panels sit in the figure, in figure fractions (left, bottom, width, height)
STICK_RECT = (0.07, 0.12, 0.43, 0.74)
SPEED_RECT = (0.61, 0.14, 0.36, 0.70)


# ---------------------------------------------------------------------------
# the strike to draw
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Strike:
    """What an animation needs of a trajectory.

    Attributes
    ----------
    name : str
        Used for the file name and the title.
    t : ndarray, shape (n_t,), s
        Strictly increasing.
    q : ndarray, shape (n_t, n), rad
        Absolute segment angles from the horizontal, proximal first.
    hand_speed : ndarray, shape (n_t,), m/s
    lengths : ndarray, shape (n,), m
    points : tuple of (str, int, float)
        Point masses (name, segment index 0-based, distance from its proximal joint in m).
    chain_source : str
        Where the lengths came from, in words.
    """

    name: str
    t: np.ndarray
    q: np.ndarray
    hand_speed: np.ndarray
    lengths: np.ndarray
    points: tuple = ()
    chain_source: str = ""

    @property
    def n(self) -> int:
        """Number of segments."""
        return self.q.shape[1]

    def at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Angles (rad, shape (len(times), n)) and hand speed (m/s) interpolated to ``times`` (s)."""
        times = np.asarray(times, dtype=float)
        q = np.column_stack([np.interp(times, self.t, self.q[:, i]) for i in range(self.n)])
        return q, np.interp(times, self.t, self.hand_speed)


def joint_positions(q, lengths) -> np.ndarray:
    """Positions of the shoulder, every joint and the hand, m.

    The package's convention: segment i points along ``(-cos q_i, sin q_i)`` from its
    proximal joint, the shoulder at the origin, so the hand is at
    ``x = -sum L_i cos q_i, y = sum L_i sin q_i``.

    Parameters
    ----------
    q : array_like, shape (n_t, n) or (n,), rad
    lengths : array_like, shape (n,), m

    Returns
    -------
    ndarray, shape (n_t, n + 1, 2) (or (n + 1, 2) for one state), m
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q2 = np.atleast_2d(q)
    L = np.asarray(lengths, dtype=float)
    if q2.shape[1] != L.size:
        raise ValueError(f"lengths: expected {q2.shape[1]} values, one per angle column, got {L.size}")
    steps = np.stack([-L * np.cos(q2), L * np.sin(q2)], axis=-1)
    out = np.concatenate([np.zeros((q2.shape[0], 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    return out[0] if single else out


def _point_positions(q, lengths, points) -> np.ndarray:
    """Positions of the point masses, shape (n_t, n_points, 2), m."""
    q = np.atleast_2d(q)
    joints = joint_positions(q, lengths)
    if not points:
        return np.zeros((q.shape[0], 0, 2))
    cols = []
    for _, seg, dist in points:
        u = np.stack([-np.cos(q[:, seg]), np.sin(q[:, seg])], axis=-1)
        cols.append(joints[:, seg] + dist * u)
    return np.stack(cols, axis=1)


def _hand_speed(q, qd, lengths) -> np.ndarray:
    """|d/dt hand| = |sum L_i qd_i (sin q_i, cos q_i)|, m/s."""
    L = np.asarray(lengths, float)
    vx = np.sum(L * qd * np.sin(q), axis=1)
    vy = np.sum(L * qd * np.cos(q), axis=1)
    return np.hypot(vx, vy)


def fit_lengths(q, qd, hand_speed) -> np.ndarray:
    """Segment lengths that reproduce a trajectory's hand speed, m.

    The hand velocity is ``sum_i L_i q_i' (sin q_i, cos q_i)``, so its square is
    ``sum_ij L_i L_j q_i' q_j' cos(q_i - q_j)``: linear in the entries of ``P = L L^T``.
    ``P`` is solved by least squares over all samples and ``L`` is its leading
    eigenvector scaled by the square root of its eigenvalue.

    Parameters
    ----------
    q, qd : array_like, shape (n_t, n), rad and rad/s
    hand_speed : array_like, shape (n_t,), m/s

    Returns
    -------
    ndarray, shape (n,), m

    Raises
    ------
    ValueError
        When the motion cannot tell the lengths apart (for instance the segments stay
        aligned, or the arm does not move), or no positive lengths reproduce the speed
        to :data:`HAND_SPEED_RTOL`.
    """
    q, qd = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qd, float))
    v = np.asarray(hand_speed, float)
    n = q.shape[1]
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    A = np.column_stack([(1.0 if i == j else 2.0) * qd[:, i] * qd[:, j] * np.cos(q[:, i] - q[:, j])
                         for i, j in pairs])
    why = ("the trajectory's motion cannot tell the segment lengths apart from its hand_speed "
           "column; give the chain (chain=, or a summary.json with the chain beside the CSV)")
    if not np.all(np.isfinite(A)) or not np.all(np.isfinite(v)) or np.max(np.abs(v), initial=0.0) == 0:
        raise ValueError(why)
    s = np.linalg.svd(A, compute_uv=False)
    if s[-1] <= 1e-10 * s[0]:
        raise ValueError(why)
    p = np.linalg.lstsq(A, v * v, rcond=None)[0]
    P = np.zeros((n, n))
    for (i, j), val in zip(pairs, p):
        P[i, j] = P[j, i] = val
    w, V = np.linalg.eigh(P)
    e = V[:, -1] * np.sign(V[:, -1].sum())
    L = math.sqrt(max(w[-1], 0.0)) * e
    if np.any(L <= 0) or not _speed_matches(_hand_speed(q, qd, L), v):
        raise ValueError("no positive segment lengths reproduce the CSV's hand_speed column; give "
                         "the chain (chain=, or a summary.json with the chain beside the CSV)")
    return L


def _speed_matches(computed, column) -> bool:
    scale = max(float(np.max(np.abs(column))), 1e-300)
    return float(np.max(np.abs(computed - column))) <= HAND_SPEED_RTOL * scale


# ---------------------------------------------------------------------------
# reading a trajectory CSV
# ---------------------------------------------------------------------------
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
    """Search the metadata JSON beside a trajectory CSV (module docstring, item 2)."""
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
        A :class:`~ocp.simulate.trajectory.Trajectory` (a simulation or a result's trajectory), or a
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


# ---------------------------------------------------------------------------
# timing and layout (pure helpers)
# ---------------------------------------------------------------------------
def _nice_factor(span: float) -> float:
    """Largest of 1, 2, 2.5, 5 x 10^k with span x factor <= TARGET_PLAYBACK_S."""
    target = TARGET_PLAYBACK_S / span
    k = math.floor(math.log10(target))
    best = 10.0 ** (k - 1)
    for e in (k - 1, k, k + 1):
        for m in (1.0, 2.0, 2.5, 5.0):
            f = m * 10.0 ** e
            if f <= target * (1 + 1e-12):
                best = max(best, f)
    return best


def frame_times(t0: float, t1: float, fps: float, duration: float | None = None):
    """Strike times of the frames and the slow-motion factor.

    Parameters
    ----------
    t0, t1 : float, s
        First and last instants of the strike, ``t1 > t0``.
    fps : float, 1/s
        Frames per second of playback, > 0.
    duration : float, s, optional
        Playback length (rounded up to whole frames); default ``(t1 - t0)`` times the
        largest of 1, 2, 2.5, 5 x 10^k that keeps it within :data:`TARGET_PLAYBACK_S`.

    Returns
    -------
    times : ndarray, shape (n_frames,), s
        ``t0, t0 + dt, t0 + 2 dt, ...`` with ``dt = 1 / (fps * slow)``, and the last frame at
        ``t1`` exactly (closer to the one before it when the span is not a whole number of
        steps): ``n_frames = ceil((t1 - t0) / dt) + 1``, at least 2.
    slow : float
        Playback time per strike time, ``duration / (t1 - t0)`` (20 means a strike second
        lasts 20 s on screen; below 1 the strike is sped up).
    """
    span = float(t1) - float(t0)
    if not span > 0:
        raise ValueError(f"t1 must be > t0 (s), got t0 = {t0}, t1 = {t1}")
    slow = _nice_factor(span) if duration is None else float(duration) / span
    dt = 1.0 / (fps * slow)
    steps = max(1, math.ceil(span / dt - 1e-6))  # 1e-6: a whole number of steps up to round-off
    if steps + 1 > MAX_FRAMES:
        raise ValueError(f"duration: {span * slow:g} s at {fps:g} frames/s makes {steps + 1} frames, "
                         f"more than {MAX_FRAMES}; choose a shorter duration or a lower fps")
    times = float(t0) + dt * np.arange(steps + 1)
    times[-1] = float(t1)
    return times, slow


def _slow_label(slow: float) -> str:
    if abs(slow - 1.0) < 5e-4:
        return "real time"
    if slow > 1:
        return f"slow motion {slow:.3g}x"
    return f"sped up {1.0 / slow:.3g}x"


class FrameLayout(NamedTuple):
    """Where the stick-figure panel sits in a frame and which metres it shows.

    ``box`` is ``(left, top, right, bottom)`` in pixels from the frame's top-left corner;
    ``xlim``, ``ylim`` (m) are the metres at its edges, scaled equally in x and y.
    """

    size: tuple
    box: tuple
    xlim: tuple
    ylim: tuple

    @property
    def pixels_per_metre(self) -> float:
        """Scale of the panel, px/m (the same along x and y)."""
        return (self.box[2] - self.box[0]) / (self.xlim[1] - self.xlim[0])

    def to_pixels(self, xy) -> np.ndarray:
        """Map points in metres (..., 2) to (column, row) pixel coordinates (..., 2).

        Column 0 is the left edge, row 0 the top edge of the frame; a point lands in
        pixel ``floor(column), floor(row)``.
        """
        xy = np.asarray(xy, float)
        left, top, right, bottom = self.box
        col = left + (xy[..., 0] - self.xlim[0]) / (self.xlim[1] - self.xlim[0]) * (right - left)
        row = bottom - (xy[..., 1] - self.ylim[0]) / (self.ylim[1] - self.ylim[0]) * (bottom - top)
        return np.stack([col, row], axis=-1)


def _even_size(size) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size: expected (width, height) in pixels, got {size!r}") from None
    if w < 160 or h < 100:
        raise ValueError(f"size: frames must be at least 160 x 100 pixels, got {w} x {h}")
    return w - w % 2, h - h % 2


def frame_layout(positions, size=DEFAULT_SIZE, margin: float = 0.08) -> FrameLayout:
    """The stick panel's pixel box and equal-aspect limits that hold every position.

    Parameters
    ----------
    positions : array_like, shape (..., 2), m
        Every point to be drawn over the whole strike (joints, hand, point masses);
        the origin (shoulder) is always included.
    size : (int, int), px
        Frame width and height (rounded down to even numbers, which video encoders need);
        at least 160 x 100.
    margin : float
        Free border around the points, as a fraction of their larger extent.

    Returns
    -------
    FrameLayout
    """
    w, h = _even_size(size)
    pts = np.concatenate([np.asarray(positions, float).reshape(-1, 2), np.zeros((1, 2))])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = max(float(np.max(hi - lo)), 1e-9)
    lo, hi = lo - margin * extent, hi + margin * extent
    left, bottom, width, height = STICK_RECT
    box_w, box_h = width * w, height * h
    scale = max((hi[0] - lo[0]) / box_w, (hi[1] - lo[1]) / box_h)  # m per pixel
    cx, cy = 0.5 * (lo + hi)
    xlim = (cx - 0.5 * scale * box_w, cx + 0.5 * scale * box_w)
    ylim = (cy - 0.5 * scale * box_h, cy + 0.5 * scale * box_h)
    box = (left * w, h - (bottom + height) * h, (left + width) * w, h - bottom * h)
    return FrameLayout((w, h), box, xlim, ylim)


# ---------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------
class _Renderer:
    """Draws frames of one strike on a fixed Agg figure (no pyplot, any backend)."""

    def __init__(self, strike: Strike, times, slow: float, size, trail: bool):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.s, self.times, self.trail = strike, np.asarray(times), trail
        self.joints_all = joint_positions(strike.q, strike.lengths)  # at the samples
        pts = _point_positions(strike.q, strike.lengths, strike.points)
        self.layout = frame_layout(np.concatenate([self.joints_all.reshape(-1, 2), pts.reshape(-1, 2)]),
                                   size)
        w, h = self.layout.size
        self.fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI, facecolor="white")
        self.canvas = FigureCanvasAgg(self.fig)
        fs = min(max(w / DEFAULT_SIZE[0], 0.6), 1.25)  # font scale: small frames, smaller text
        ax = self.fig.add_axes(STICK_RECT)
        ax.set_xlim(*self.layout.xlim)
        ax.set_ylim(*self.layout.ylim)
        ax.set_xlabel("x (m)", fontsize=8 * fs)
        ax.set_ylabel("y (m)", fontsize=8 * fs)
        ax.tick_params(labelsize=7 * fs)
        ax.plot([0.0], [0.0], "s", color="0.2", ms=6, zorder=3)
        (self.trail_line,) = ax.plot([], [], "-", color=TRAIL_COLOUR, lw=1.6, zorder=2)
        (self.sticks,) = ax.plot([], [], "-o", color=SEGMENT_COLOUR, lw=3.0, ms=4,
                                 mfc="black", mec="black", zorder=4)
        (self.point_dots,) = ax.plot([], [], "o", color=POINT_COLOUR, ms=9, zorder=5)
        (self.hand_dot,) = ax.plot([], [], "o", color=HAND_COLOUR, ms=6, zorder=6)
        sp = self.fig.add_axes(SPEED_RECT)
        t, v = strike.t, strike.hand_speed
        vmax = float(np.max(v)) if np.max(v) > 0 else 1.0
        sp.set_xlim(t[0], t[-1])
        sp.set_ylim(0.0, 1.08 * vmax)
        sp.plot(t, v, "-", color="0.8", lw=1.2)
        (self.trace,) = sp.plot([], [], "-", color=TRACE_COLOUR, lw=1.8)
        (self.trace_dot,) = sp.plot([], [], "o", color=HAND_COLOUR, ms=5)
        sp.set_xlabel("t (s)", fontsize=8 * fs)
        sp.set_ylabel("hand speed (m/s)", fontsize=8 * fs)
        sp.tick_params(labelsize=7 * fs)
        sp.grid(alpha=0.3)
        self.speed_text = sp.text(0.03, 0.95, "", transform=sp.transAxes, va="top", fontsize=8 * fs)
        self.title = self.fig.text(0.5, 0.985, "", ha="center", va="top", fontsize=9 * fs, linespacing=1.3)
        dt = float(self.times[1] - self.times[0])  # the regular step (the last may be shorter)
        self.decimals = min(6, max(3, int(math.ceil(-math.log10(dt))) + 1))
        self.slow_text = _slow_label(slow)
        # blitting: the static parts are drawn once, each frame redraws only the moving artists
        self.moving = [self.trail_line, self.sticks, self.point_dots, self.hand_dot, self.trace,
                       self.trace_dot, self.speed_text, self.title]
        for a in self.moving:
            a.set_animated(True)
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def render(self, k: int) -> np.ndarray:
        """Frame ``k`` as an RGB array, shape (height, width, 3), uint8."""
        s, time = self.s, float(self.times[k])
        q, v = s.at([time])
        xy = joint_positions(q, s.lengths)[0]
        self.sticks.set_data(xy[:, 0], xy[:, 1])
        self.hand_dot.set_data([xy[-1, 0]], [xy[-1, 1]])
        pts = _point_positions(q, s.lengths, s.points)[0]
        self.point_dots.set_data(pts[:, 0], pts[:, 1])
        before = s.t < time
        if self.trail:
            tr = np.concatenate([self.joints_all[before][:, -1], xy[-1:]])
            self.trail_line.set_data(tr[:, 0], tr[:, 1])
        tt = np.concatenate([s.t[before], [time]])
        vv = np.concatenate([s.hand_speed[before], v])
        self.trace.set_data(tt, vv)
        self.trace_dot.set_data([time], [v[0]])
        self.speed_text.set_text(f"{v[0]:.2f} m/s")
        self.title.set_text(f"{s.name}\nt = {time:.{self.decimals}f} s    ({self.slow_text})")
        self.canvas.restore_region(self.background)
        for a in self.moving:
            self.fig.draw_artist(a)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        self.fig.clear()


# ---------------------------------------------------------------------------
# writers (atomic)
# ---------------------------------------------------------------------------
def find_ffmpeg() -> str | None:
    """Path of the ``ffmpeg`` executable on the PATH, or None when it is not installed."""
    return shutil.which("ffmpeg")


def _temp_beside(target: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # the mode of an ordinary new file, not mkstemp's 0600
    return Path(tmp)


class _GifSink:
    def __init__(self, target: Path, fps: float):
        self.target, self.frames = target, []
        self.delay_ms = 10 * max(2, int(round(100.0 / fps)))  # GIF delays: whole centiseconds

    def add(self, rgb: np.ndarray) -> None:
        from PIL import Image
        img = Image.fromarray(rgb, "RGB")
        self.frames.append(img.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                        dither=Image.Dither.NONE))

    def finish(self) -> None:
        tmp = _temp_beside(self.target)
        try:
            self.frames[0].save(tmp, format="GIF", save_all=True, append_images=self.frames[1:],
                                duration=self.delay_ms, loop=0, optimize=False)
            os.replace(tmp, self.target)
        finally:
            tmp.unlink(missing_ok=True)
            self.frames = []

    def abort(self) -> None:
        self.frames = []


class _Mp4Sink:
    def __init__(self, target: Path, fps: float, size, ffmpeg: str):
        self.target, self.tmp = target, _temp_beside(target)
        w, h = size
        cmd = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-",
               "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart",
               "-f", "mp4", str(self.tmp)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def add(self, rgb: np.ndarray) -> None:
        try:
            self.proc.stdin.write(np.ascontiguousarray(rgb).tobytes())
        except BrokenPipeError:
            self._fail()

    def _fail(self):
        err = self.proc.communicate()[1] if self.proc.poll() is None else self.proc.stderr.read()
        self.tmp.unlink(missing_ok=True)
        tail = (err or b"").decode(errors="replace").strip().splitlines()[-3:]
        raise RuntimeError(f"ffmpeg failed writing {self.target} (exit status {self.proc.returncode}): "
                           + " | ".join(tail))

    def finish(self) -> None:
        try:
            self.proc.stdin.close()
        except BrokenPipeError:
            pass
        err = self.proc.stderr.read()
        rc = self.proc.wait()
        if rc != 0:
            self.tmp.unlink(missing_ok=True)
            tail = (err or b"").decode(errors="replace").strip().splitlines()[-3:]
            raise RuntimeError(f"ffmpeg failed writing {self.target} (exit status {rc}): " + " | ".join(tail))
        os.replace(self.tmp, self.target)

    def abort(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.tmp.unlink(missing_ok=True)


# ---------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------
def _formats(fmt, out) -> list[str]:
    """The formats to write: 'gif', 'mp4', or both for 'auto' (mp4 decided later)."""
    suffix = Path(out).suffix.lower() if out is not None and not Path(out).is_dir() else ""
    if suffix and suffix not in (".gif", ".mp4"):
        raise ValueError(f"out: unknown format {suffix!r} for the file {out}; use a .gif or .mp4 file "
                         "name, or a directory")
    if fmt is None:
        fmt = suffix[1:] if suffix else "gif"
    if not isinstance(fmt, str) or fmt.lower() not in FORMATS:
        raise ValueError(f"fmt: unknown format {fmt!r}; allowed: 'gif' (default), 'mp4' (needs ffmpeg), "
                         "'auto' (GIF, plus MP4 when ffmpeg is on the PATH)")
    fmt = fmt.lower()
    if suffix and fmt != "auto" and suffix[1:] != fmt:
        raise ValueError(f"out: the file name {Path(out).name!r} does not match fmt={fmt!r}; use a "
                         f".{fmt} name or a directory")
    return ["gif", "mp4"] if fmt == "auto" else [fmt]


def _check_positive(value, name: str, unit: str, upper: float | None = None):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number in {unit}, got {value!r}") from None
    if not math.isfinite(v) or v <= 0 or (upper is not None and v > upper):
        rng = f"0 < {name} <= {upper:g}" if upper is not None else f"{name} > 0"
        raise ValueError(f"{name}: must be finite with {rng} ({unit}), got {value!r}")
    return v


def _sources(source, select) -> tuple[list, Path | None, bool]:
    """(items to load, default output directory or file base, source is a directory)."""
    if isinstance(source, Trajectory):
        if select is not None:
            raise ValueError("select: only applies when source is a result directory")
        return [source], None, False
    path = Path(source)
    if path.is_dir():
        found = sorted(p for p in path.rglob("*.csv")
                       if not any(part.startswith(".") for part in p.relative_to(path).parts)
                       and _is_trajectory_csv(p))
        if not found:
            raise ValueError(
                f"{path}: no trajectory CSV in this directory or below it (a trajectory CSV has the "
                "columns t, the angles alpha, beta or q1..qn, their _dot and _ddot columns, and "
                "hand_speed, as in results/<study>/trajectories/); pass a trajectory CSV or a study's "
                "result directory")
        if select is not None:
            pats = [select] if isinstance(select, str) else list(select)
            keep = [p for p in found if any(fnmatch.fnmatch(p.stem, pat)
                                            or fnmatch.fnmatch(p.relative_to(path).as_posix(), pat)
                                            for pat in pats)]
            if not keep:
                names = ", ".join(p.stem for p in found[:12]) + (", ..." if len(found) > 12 else "")
                raise ValueError(f"select: {pats} matches none of the {len(found)} trajectories in "
                                 f"{path} ({names})")
            found = keep
        return found, path / _DIR_DEFAULT, True
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such trajectory CSV or result directory")
    if select is not None:
        raise ValueError("select: only applies when source is a result directory")
    return [path], path.parent, False


def _unique_names(items, root: Path | None) -> list[str]:
    stems = [it.stem if isinstance(it, Path) else "trajectory" for it in items]
    if len(set(stems)) == len(stems) or root is None:
        return stems
    return [it.relative_to(root).with_suffix("").as_posix().replace("/", "-") for it in items]


def animate(source, out=None, *, fps=None, fmt=None, duration=None, trail=True, progress=True,
            chain: Chain | None = None, select=None, size=DEFAULT_SIZE) -> list[Path]:
    """Animate strikes: stick figure, hand trail and a speed trace, as GIF or MP4.

    Parameters
    ----------
    source : Trajectory, str or Path
        A :class:`~ocp.simulate.trajectory.Trajectory` (a simulation, a result's trajectory), a
        trajectory CSV, or a result directory of one of the studies: every trajectory
        CSV in it or below it (those with the ``t``, angle, ``_dot``, ``_ddot`` and
        ``hand_speed`` columns; ``select`` picks some).
    out : str or Path, optional
        A ``.gif`` / ``.mp4`` file (one trajectory only) or a directory (created if
        needed; files ``<name>.gif`` in it). Default beside the source: ``<stem>.gif``
        next to a CSV, ``<directory>/animations/`` for a result directory. Required for
        a Trajectory.
    fps : float, optional
        Playback frames per second, default :data:`DEFAULT_FPS`; ``0 < fps <= 50`` for
        GIF, whose delays are whole hundredths of a second, so fps is rounded to
        100 / k (50, 33.3, 25, 20, ...); up to 120 for MP4.
    fmt : {"gif", "mp4", "auto"}, optional
        Default from the suffix of ``out``, else ``"gif"``. ``"mp4"`` needs ffmpeg on the
        PATH (RuntimeError otherwise); ``"auto"`` writes the GIF and, when ffmpeg is
        present, an MP4 beside it (skipped with a note otherwise).
    duration : float, s, optional
        Playback length of each animation, rounded up to whole frames. Default: the
        strike's span times the largest of 1, 2, 2.5, 5 x 10^k keeping it within 5 s (a
        0.2 s strike lasts 5 s, slow motion 25x). The factor is written on every frame.
    trail : bool
        Draw the hand's path from the start to the frame's instant.
    progress : bool
        Report progress and each written file on standard error.
    chain : Chain, optional
        The arm, when a CSV has no metadata beside it (see the module documentation);
        checked against the CSV's ``hand_speed``.
    select : str or sequence of str, optional
        For a directory: shell patterns (``fnmatch``) on the trajectories' stems or
        relative paths, e.g. ``"male_2seg_*"``.
    size : (int, int), px
        Frame width and height, at least 160 x 100 (rounded down to even numbers).

    Returns
    -------
    list of Path
        The files written, in order.

    Raises
    ------
    ValueError
        Bad input, naming the field: an unknown format, a CSV without the needed columns
        (listing them), a directory without trajectories, a file ``out`` for several
        trajectories, a chain that does not match the CSV.
    FileNotFoundError
        A source that does not exist.
    RuntimeError
        ``fmt="mp4"`` without ffmpeg, or ffmpeg failing.
    """
    formats = _formats(fmt, out)
    if fps is None:
        fps = DEFAULT_FPS
    fps = _check_positive(fps, "fps", "frames per second", 50.0 if "gif" in formats else 120.0)
    if duration is not None:
        duration = _check_positive(duration, "duration", "s")
    size = _even_size(size)
    ffmpeg = find_ffmpeg() if "mp4" in formats else None
    skipped = False
    if ffmpeg is None and "mp4" in formats:
        if fmt is not None and str(fmt).lower() == "auto":
            formats, skipped = ["gif"], True
        else:
            raise RuntimeError("fmt='mp4': ffmpeg is not installed (not found on the PATH); install "
                               "ffmpeg, or write a GIF (fmt='gif')")
    if "gif" in formats:  # GIF delays are whole centiseconds: use the rate it will play at
        fps = 100.0 / max(2, int(round(100.0 / fps)))

    items, default_out, is_dir = _sources(source, select)
    names = _unique_names(items, Path(source) if is_dir else None)
    targets = _targets(items, names, out, default_out, formats)
    written: list[Path] = []
    for item, name, files in zip(items, names, targets):
        strike = load_strike(item, chain=chain, name=name)
        written += _write_one(strike, files, fps, duration, size, trail, progress, ffmpeg)
    if skipped and progress:
        print("ffmpeg not found on the PATH: MP4 skipped, GIF only", file=sys.stderr)
    return written


def _targets(items, names, out, default_out, formats) -> list[dict]:
    """Per item: {format: target path}."""
    if out is not None and Path(out).suffix.lower() in (".gif", ".mp4") and not Path(out).is_dir():
        if len(items) != 1:
            raise ValueError(f"out: {out} is a file but the source holds {len(items)} trajectories; "
                             "give a directory")
        base = Path(out)
        base.parent.mkdir(parents=True, exist_ok=True)
        return [{f: base.with_suffix(f".{f}") for f in formats}]
    if out is None:
        if default_out is None:
            raise ValueError("out: required when source is a Trajectory (a .gif/.mp4 file or a directory)")
        folder = default_out
    else:
        folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"out: {folder} exists and is not a directory; give a .gif/.mp4 file name "
                         "or a directory")
    folder.mkdir(parents=True, exist_ok=True)
    return [{f: folder / f"{name}.{f}" for f in formats} for name in names]


def _write_one(strike: Strike, files: dict, fps, duration, size, trail, progress, ffmpeg) -> list[Path]:
    times, slow = frame_times(strike.t[0], strike.t[-1], fps, duration)
    renderer = _Renderer(strike, times, slow, size, trail)
    sinks = []
    try:
        for f, target in files.items():
            sinks.append(_GifSink(target, fps) if f == "gif" else _Mp4Sink(target, fps, renderer.layout.size,
                                                                              ffmpeg))
        tty = progress and sys.stderr.isatty()
        for k in range(times.size):
            rgb = renderer.render(k)
            for sink in sinks:
                sink.add(rgb)
            if tty:
                print(f"\r{strike.name}: frame {k + 1}/{times.size}", end="", file=sys.stderr, flush=True)
        if tty:
            print("\r", end="", file=sys.stderr)
        for sink in sinks:
            sink.finish()
    except BaseException:
        for sink in sinks:
            sink.abort()
        raise
    finally:
        renderer.close()
    paths = list(files.values())
    if progress:
        for p in paths:
            print(f"wrote {p} ({times.size} frames at {fps:.3g}/s, {_slow_label(slow)}; lengths: "
                  f"{strike.chain_source})", file=sys.stderr)
    return paths
