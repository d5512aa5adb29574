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

This module is the entry point (:func:`animate`: sources, targets, formats); its parts live in
:mod:`ocp.figures.animation` (``geometry``, ``load``, ``frames``, ``render``, ``sinks``), and
their public names are importable from here.
"""

from __future__ import annotations

import fnmatch
import math
import sys
from pathlib import Path

from ocp.figures.animation.frames import (  # noqa: F401  (re-exported)
    DEFAULT_SIZE,
    MAX_FRAMES,
    SPEED_RECT,
    STICK_RECT,
    TARGET_PLAYBACK_S,
    FrameLayout,
    _even_size,
    _slow_label,
    frame_layout,
    frame_times,
)
from ocp.figures.animation.geometry import (  # noqa: F401  (re-exported)
    HAND_SPEED_RTOL,
    Strike,
    fit_lengths,
    joint_positions,
)
from ocp.figures.animation.load import _is_trajectory_csv, load_strike
from ocp.figures.animation.render import (  # noqa: F401  (re-exported)
    HAND_COLOUR,
    POINT_COLOUR,
    SEGMENT_COLOUR,
    TRACE_COLOUR,
    TRAIL_COLOUR,
    _Renderer,
)
from ocp.figures.animation.sinks import _GifSink, _Mp4Sink, find_ffmpeg
from ocp.model import Chain
from ocp.simulation.trajectory import Trajectory

__all__ = ["animate", "load_strike", "Strike", "joint_positions", "fit_lengths", "frame_times",
           "frame_layout", "FrameLayout", "find_ffmpeg", "FORMATS", "DEFAULT_FPS", "DEFAULT_SIZE"]

#: Output formats: ``"gif"`` (Pillow), ``"mp4"`` (needs ffmpeg), ``"auto"`` (GIF, plus MP4
#: when ffmpeg is on the PATH).
FORMATS = ("gif", "mp4", "auto")
#: Frames per second of the animation (playback), when ``fps`` is not given.
DEFAULT_FPS = 25.0

_DIR_DEFAULT = "animations"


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


#: Sub-directory of a result directory holding collocation solutions (not animated by default).
_COLLOCATION_DIR = "collocation"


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
        # the collocation solutions (collocation/<name>.csv of `ocp run`) are not animated
        # unless asked for by path: the trajectories are their CVODES re-simulations
        resim = [p for p in found if _COLLOCATION_DIR not in p.relative_to(path).parts[:-1]]
        if select is None:
            found = resim or found
        else:
            pats = [select] if isinstance(select, str) else list(select)
            keep = [p for p in found if any((p in resim and fnmatch.fnmatch(p.stem, pat))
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
        A :class:`~ocp.simulation.trajectory.Trajectory` (a simulation, a result's trajectory), a
        trajectory CSV, or a result directory of one of the studies: every trajectory
        CSV in it or below it (those with the ``t``, angle, ``_dot``, ``_ddot`` and
        ``hand_speed`` columns; ``select`` picks some) except the collocation solutions
        under a ``collocation/`` directory (``ocp run`` writes them beside their CVODES
        re-simulations in ``trajectories/``, which are animated; select them by path,
        ``select="collocation/*"``, to animate them).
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
