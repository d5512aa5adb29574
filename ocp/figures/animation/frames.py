"""Frame timing and layout (pure helpers): which strike instants, and where the panels sit."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: Frame size in pixels (width, height), when ``size`` is not given.
DEFAULT_SIZE = (800, 400)
#: Target playback length, s: without ``duration`` the slow-motion factor is the largest
#: of 1, 2, 2.5, 5 x 10^k that keeps the playback within it (4 s for a 0.2 s strike).
TARGET_PLAYBACK_S = 5.0
#: Largest number of frames of one animation (a guard against a mistyped duration).
MAX_FRAMES = 3000
# where the panels sit in the figure, in figure fractions (left, bottom, width, height)
STICK_RECT = (0.07, 0.12, 0.43, 0.74)
SPEED_RECT = (0.61, 0.14, 0.36, 0.70)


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

