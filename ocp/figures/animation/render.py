"""The renderer: frames of one strike drawn on a fixed Agg figure (no pyplot, any backend)."""

from __future__ import annotations

import math

import numpy as np

from ocp.figures.animation.frames import (
    DEFAULT_SIZE,
    SPEED_RECT,
    STICK_RECT,
    _slow_label,
    frame_layout,
)
from ocp.figures.animation.geometry import Strike, _point_positions, joint_positions

_DPI = 100
# colours (RGB 0..1); distinct so that frames can be checked pixel by pixel
SEGMENT_COLOUR = (0.12, 0.23, 0.45)
HAND_COLOUR = (0.84, 0.15, 0.16)
TRAIL_COLOUR = (1.0, 0.50, 0.05)
POINT_COLOUR = (0.17, 0.63, 0.17)
TRACE_COLOUR = (0.12, 0.47, 0.71)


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

