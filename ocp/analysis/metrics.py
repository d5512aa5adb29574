"""Strike metrics: peaks of the segments' angular speeds, their order, torque features."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.analysis.interaction import induced_accelerations
from ocp.model.conventions import torque_names
from ocp.simulation.trajectory import Trajectory

__all__ = ["strike_metrics"]


def _first_reversal(t, y):
    """First instant (s) at which ``y`` goes from > 0 to < 0 (the sample after); NaN if none."""
    rev = np.flatnonzero((y[:-1] > 0) & (y[1:] < 0))
    return float(t[rev[0] + 1]) if rev.size else float("nan")


def _active_deceleration(traj: Trajectory, ia: pd.DataFrame, i: int):
    """Mask of samples after |q_i'| peaks where segment i decelerates and the applied
    torques' induced acceleration opposes its motion."""
    t = traj.t
    k = int(np.argmax(np.abs(traj.qd[:, i])))
    applied = ia[f"{traj.chain.coordinate_names[i]}_ddot_applied"].to_numpy()
    sgn = np.sign(traj.qd[k, i]) or 1.0
    return (t > t[k]) & (sgn * applied < 0) & (sgn * traj.qdd[:, i] < 0)


def strike_metrics(traj: Trajectory) -> dict:
    """Timing and control features of one strike on ``[t0, t_end]``.

    Segments are named by ``chain.coordinate_names`` (``alpha``, ``beta`` for the arm,
    ``q1..qn`` by default otherwise), joint torques by
    :func:`ocp.model.conventions.torque_names` (``tau_s``, ``tau_e``; ``tau_1..tau_n``), joints
    ``j = 1`` (shoulder) .. ``n`` with relative angle ``q_{j-1} - q_j`` (rad, reported
    in deg; 0 is straight, < 0 hyperextension for the arm).

    Returns
    -------
    dict
        For every segment ``<q>``: ``t_peak_<q>_dot`` (s, global maximum of the angular
        speed |q'|) and ``peak_<q>_dot`` (rad/s, the signed angular velocity there).
        ``proximal_to_distal`` (the peaks occur in strictly increasing time from the
        proximal to the distal segment, over all segments), ``direction``
        (``"forward"`` when the proximal angle has increased at the end, else
        ``"backward"``), ``rel_angle_min_deg`` and ``rel_angle_max_deg`` (extremes of
        the distal joint's relative angle, alpha - beta for the arm),
        ``joint_angle_end_deg`` (the distal joint angle at the end, 180 = straight),
        ``active_deceleration`` (the applied torques' contribution to the proximal
        segment's acceleration opposes its motion while it decelerates, somewhere after
        its angular speed peaks) and ``t_active_deceleration`` (s, the first such
        instant; NaN if none).

        Two segments add the arm's torque features: ``t_shoulder_reversal`` (s, first
        change of sign of tau_s from + to -, NaN if none), ``shoulder_negative_fraction``
        (share of the time with tau_s < 0), ``tau_s_min`` (N m) and
        ``t_elbow_first_positive`` (s, first tau_e > 1e-6 N m; NaN if none).

        ``n >= 3`` segments add, per joint torque ``<tau>``: ``t_<tau>_reversal`` (s),
        ``<tau>_negative_fraction``, ``<tau>_min`` (N m), ``t_<tau>_first_positive`` (s);
        per joint ``j = 2..n``: ``rel_angle_joint{j}_min_deg``,
        ``rel_angle_joint{j}_max_deg``, ``joint{j}_angle_end_deg`` (deg); per non-distal
        segment ``<q>``: ``active_deceleration_<q>`` and ``t_active_deceleration_<q>`` (s).
    """
    t = traj.t
    n = traj.chain.n
    names = traj.chain.coordinate_names
    tnames = torque_names(n)
    # peaks of angular *speed*: an optimum may strike in either direction
    kpk = [int(np.argmax(np.abs(traj.qd[:, i]))) for i in range(n)]
    dt = np.gradient(t)
    span = t[-1] - t[0]
    ia = induced_accelerations(traj)
    active = _active_deceleration(traj, ia, 0)
    rel = np.degrees(traj.relative_angle)
    out = {}
    for i, nm in enumerate(names):
        out[f"t_peak_{nm}_dot"] = float(t[kpk[i]])
        out[f"peak_{nm}_dot"] = float(traj.qd[kpk[i], i])
    out["proximal_to_distal"] = bool(np.all(np.diff(t[kpk]) > 0))
    out["direction"] = "forward" if traj.q[-1, 0] > traj.q[0, 0] else "backward"

    def first_positive(y):
        pos = np.flatnonzero(y > 1e-6)
        return float(t[pos[0]]) if pos.size else float("nan")

    if n == 2:
        tau_s = traj.tau[:, 0]
        out["t_shoulder_reversal"] = _first_reversal(t, tau_s)
        out["shoulder_negative_fraction"] = float(np.sum(dt[tau_s < 0]) / span)
        out["tau_s_min"] = float(tau_s.min())
        out["t_elbow_first_positive"] = first_positive(traj.tau[:, 1])
    else:
        for j, tn in enumerate(tnames):
            tau = traj.tau[:, j]
            out[f"t_{tn}_reversal"] = _first_reversal(t, tau)
            out[f"{tn}_negative_fraction"] = float(np.sum(dt[tau < 0]) / span)
            out[f"{tn}_min"] = float(tau.min())
            out[f"t_{tn}_first_positive"] = first_positive(tau)
    out["rel_angle_min_deg"] = float(rel.min())
    out["rel_angle_max_deg"] = float(rel.max())
    out["joint_angle_end_deg"] = float(traj.joint_angle_deg[-1])
    if n > 2:
        for j in range(2, n + 1):
            r = np.degrees(traj.q[:, j - 2] - traj.q[:, j - 1])
            out[f"rel_angle_joint{j}_min_deg"] = float(r.min())
            out[f"rel_angle_joint{j}_max_deg"] = float(r.max())
            out[f"joint{j}_angle_end_deg"] = float(180.0 - r[-1])
    out["active_deceleration"] = bool(active.any())
    out["t_active_deceleration"] = (float(t[np.flatnonzero(active)[0]]) if active.any()
                                    else float("nan"))
    if n > 2:
        for i in range(n - 1):
            act = _active_deceleration(traj, ia, i)
            out[f"active_deceleration_{names[i]}"] = bool(act.any())
            out[f"t_active_deceleration_{names[i]}"] = (float(t[np.flatnonzero(act)[0]])
                                                        if act.any() else float("nan"))
    return out

