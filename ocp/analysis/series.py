"""Time series of a simulation: exact states at instants, local maxima, amplitude trends."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.model.dynamics import dynamics_for

__all__ = ["states_at", "local_maxima", "amplitude_trend"]


def states_at(sim, times) -> pd.DataFrame:
    """Exact states of a simulation at given instants (integrated, not interpolated).

    Parameters
    ----------
    sim : ocp.simulation.forward.SimulationResult
    times : array_like, s

    Returns
    -------
    DataFrame
        ``t`` and, per coordinate, angle (rad) and angular velocity (rad/s),
        plus ``joint_angle_deg`` and ``cm_speed`` (m/s).
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    n = sim.chain.n
    names = sim.chain.coordinate_names
    if times.size == 0:
        cols = ["t", *names, *(f"{c}_dot" for c in names), "joint_angle_deg", "cm_speed",
                "hand_speed"]
        return pd.DataFrame(columns=cols, dtype=float)
    X = np.array([sim.state_at(t) for t in times])
    q, qd = X[:, :n], X[:, n:]
    kin = dynamics_for(sim.chain).kinematics(q, qd)
    df = pd.DataFrame({"t": times})
    for i, c in enumerate(names):
        df[c] = q[:, i]
    for i, c in enumerate(names):
        df[f"{c}_dot"] = qd[:, i]
    df["joint_angle_deg"] = 180.0 - np.degrees(q[:, -2] - q[:, -1])
    df["cm_speed"] = np.linalg.norm(kin["cm_vel"][:, -1], axis=1)
    df["hand_speed"] = np.linalg.norm(kin["hand_vel"], axis=1)
    return df


def local_maxima(t, y) -> np.ndarray:
    """Times of interior local maxima of a sampled signal, refined by a parabola, s."""
    t, y = np.asarray(t), np.asarray(y)
    k = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    out = []
    for i in k:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        out.append(t[i] + shift * (t[i + 1] - t[i]))
    return np.array(out)


def amplitude_trend(extrema: pd.DataFrame, mean_rate: np.ndarray | None = None) -> dict:
    """Summarise successive joint-angle extrema: amplitude about straight and its trend.

    Parameters
    ----------
    extrema : DataFrame with ``t`` (s) and ``joint_angle_deg`` (deg)
    mean_rate : ndarray, optional
        Mean segment angular velocity at each extremum (rad/s); when given, the
        log-log slope of amplitude against it is returned (``-0.5`` is the
        adiabatic-invariant expectation for an oscillation stiffened by rotation).

    Returns
    -------
    dict
        ``amplitude_deg`` (|angle - 180| at each extremum), ``flexion_peaks_deg``
        and ``extension_peaks_deg`` (successive extrema below / above 180),
        ``flexion_monotone`` and ``extension_monotone`` (each series moves toward
        180 at every step), and ``loglog_slope_vs_rate``.
    """
    a = extrema["joint_angle_deg"].to_numpy()
    amp = np.abs(a - 180.0)
    flex, ext = a[a < 180], a[a > 180]
    out = {
        "amplitude_deg": amp.tolist(),
        "flexion_peaks_deg": flex.tolist(),
        "extension_peaks_deg": ext.tolist(),
        "flexion_monotone": bool(np.all(np.diff(flex) > 0)),
        "extension_monotone": bool(np.all(np.diff(ext) < 0)),
        "first_amplitude_deg": float(amp[0]) if amp.size else float("nan"),
        "last_amplitude_deg": float(amp[-1]) if amp.size else float("nan"),
    }
    if mean_rate is not None and amp.size > 3:
        ok = (np.asarray(mean_rate) > 0) & (amp > 0)
        slope = np.polyfit(np.log(np.asarray(mean_rate)[ok]), np.log(amp[ok]), 1)[0]
        out["loglog_slope_vs_rate"] = float(slope)
    return out
