"""Timing of a strike with actuators: agonist onsets, peaks, joint velocities, reversals.

The *agonist* of a joint is its positive generator (or an ideal source's positive side):
the one that turns the distal segment forward.
"""

from __future__ import annotations

import numpy as np

from ocp.actuators import ArmActuators
from ocp.analysis.interaction import deceleration_causes
from ocp.analysis.metrics import strike_metrics

__all__ = ["agonist_index", "onset_times", "strike_timing"]


def agonist_index(act: ArmActuators) -> list[int]:
    """Index of each joint's agonist control (the positive generator, or the ideal torque):
    the generator that turns the distal segment forward.

    Parameters
    ----------
    act : ArmActuators

    Returns
    -------
    list of int
        Per joint, the index into ``act.control_names``.
    """
    idx, k = [], 0
    for j in act.joints:
        idx.append(k)
        k += len(j.controls())  # the agonist is each joint's first control
    return idx


def onset_times(traj, act: ArmActuators) -> list[float]:
    """First time each joint's agonist excitation reaches half its upper bound (s); NaN if never.

    The excitation is the control, or for a generator in a drive form (control ``v``, docs/
    activation_drive.md) the equivalent excitation (:func:`ocp.actuators.trajectory_excitation`),
    whose upper bound is the generator's ``a_max``.

    Parameters
    ----------
    traj : Trajectory
        With the actuators' controls (and states) in ``traj.extra`` (by ``act.control_names``).
    act : ArmActuators
    """
    from ocp.actuators import trajectory_excitation
    from ocp.actuators.activation_modes import state_generators

    ub = act.control_bounds()[1]
    names = act.control_names
    drives = [k for k in agonist_index(act) if names[k].endswith(".v")]
    exc = trajectory_excitation(traj, act) if drives else {}
    a_max = {nm[:-2]: g.a_max for nm, g in state_generators(act)} if drives else {}
    out = []
    for k in agonist_index(act):
        if k in drives:
            base = names[k][:-2]
            u, hi = exc[base + ".u"], a_max[base]
        else:
            u, hi = traj.extra[names[k]], ub[k]
        hit = np.flatnonzero(u >= 0.5 * hi)
        out.append(float(traj.t[hit[0]]) if hit.size else float("nan"))
    return out


def strike_timing(traj, act: ArmActuators) -> dict:
    """Onsets, peaks of the segments' angular speeds, joint velocities, what decelerates.

    Parameters
    ----------
    traj : Trajectory
        A strike from rest to release, with the actuators' controls in ``traj.extra``.
    act : ArmActuators

    Returns
    -------
    dict
        ``t_onset_joint{j}_s`` (s, :func:`onset_times`), ``onset_delay_joint{j}_s`` (s, minus
        the shoulder's; j >= 2), ``t_peak_seg{i}_s`` (s) and ``peak_seg{i}_rad_s`` (rad/s,
        :func:`~ocp.analysis.metrics.strike_metrics`), ``proximal_to_distal``,
        ``peak_joint{j}_forward_velocity_deg_s`` (largest joint velocity in the agonist's
        direction, deg/s), ``joint{j}_angle_release_deg``, ``joint{j}_angle_max_deg``,
        ``joint{j}_angle_min_deg`` (q_{j-1} - q_j, deg), ``t_shoulder_reversal_s`` and
        ``t_shoulder_last_reversal_s`` (first and last change of the shoulder torque from
        + to -, s; NaN if none), ``shoulder_torque_min_Nm``, ``shoulder_torque_release_Nm``
        (N m), ``countermovement_deg`` (alpha(0) - min alpha, deg), ``deceleration_seg1``
        (and ``deceleration_seg2`` for n > 2; :func:`~ocp.analysis.interaction.deceleration_causes`
        verdicts) and ``active_deceleration_seg1``.
    """
    n = traj.chain.n
    names = traj.chain.coordinate_names
    m = strike_metrics(traj)
    dec = deceleration_causes(traj)
    out = {}
    ons = onset_times(traj, act)
    for j in range(n):
        out[f"t_onset_joint{j + 1}_s"] = ons[j]
    for j in range(2, n + 1):
        out[f"onset_delay_joint{j}_s"] = ons[j - 1] - ons[0]
    for i, nm in enumerate(names):
        out[f"t_peak_seg{i + 1}_s"] = m[f"t_peak_{nm}_dot"]
        out[f"peak_seg{i + 1}_rad_s"] = m[f"peak_{nm}_dot"]
    out["proximal_to_distal"] = m["proximal_to_distal"]
    th, thd = act.joint_coordinates(traj.q, traj.qd)
    for j in range(2, n + 1):  # positive theta_j' turns the distal segment forward (agonist)
        out[f"peak_joint{j}_forward_velocity_deg_s"] = float(np.degrees(thd[:, j - 1].max()))
        rel = np.degrees(traj.q[:, j - 2] - traj.q[:, j - 1])
        out[f"joint{j}_angle_release_deg"] = float(rel[-1])
        out[f"joint{j}_angle_max_deg"] = float(rel.max())
        out[f"joint{j}_angle_min_deg"] = float(rel.min())
    tau1 = traj.tau[:, 0]
    rev = np.flatnonzero((tau1[:-1] > 0) & (tau1[1:] < 0))
    out["t_shoulder_reversal_s"] = float(traj.t[rev[0] + 1]) if rev.size else float("nan")
    out["t_shoulder_last_reversal_s"] = float(traj.t[rev[-1] + 1]) if rev.size else float("nan")
    out["shoulder_torque_min_Nm"] = float(tau1.min())
    out["shoulder_torque_release_Nm"] = float(tau1[-1])
    out["countermovement_deg"] = float(np.degrees(traj.q[0, 0] - traj.q[:, 0].min()))
    out["deceleration_seg1"] = dec["verdict"]
    if n > 2:
        out["deceleration_seg2"] = dec["segments"][names[1]]["verdict"]
    out["active_deceleration_seg1"] = m["active_deceleration"]
    return out

