"""Analyses of trajectories: event states, strike timing, segment interaction.

Every analysis works for chains of any number of segments ``n >= 2``; the
two-segment arm keeps its own names (``alpha``/``beta``, shoulder/elbow,
forearm) and outputs.

Everything here returns numbers or frames; plotting lives in :mod:`ocp.figures.plotting`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.model.conventions import torque_names
from ocp.model.dynamics import dynamics_for
from ocp.simulate.trajectory import Trajectory

__all__ = ["states_at", "amplitude_trend", "induced_accelerations", "energy_flow",
           "local_maxima", "strike_metrics", "deceleration_causes",
           "energy_budget"]


def states_at(sim, times) -> pd.DataFrame:
    """Exact states of a simulation at given instants (integrated, not interpolated).

    Parameters
    ----------
    sim : ocp.simulate.forward.SimulationResult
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


def induced_accelerations(traj: Trajectory) -> pd.DataFrame:
    """Induced-acceleration decomposition of ``M(q) q'' = Q - c(q, q') - G(q)``.

    ``q'' = M^-1 Q + M^-1 (-c) + M^-1 (-G)``: the contributions of the applied
    torques, the motion-dependent (velocity) terms and gravity, which sum
    exactly to the total.

    Parameters
    ----------
    traj : Trajectory

    Returns
    -------
    DataFrame
        ``t`` and, per coordinate ``<seg>``, ``<seg>_ddot_total``,
        ``<seg>_ddot_applied``, ``<seg>_ddot_motion``, ``<seg>_ddot_gravity``
        in rad/s^2.
    """
    dyn = dynamics_for(traj.chain)
    M = dyn.mass_matrix(traj.q)
    c, G = dyn.bias(traj.q, traj.qd)
    parts = {
        "applied": np.linalg.solve(M, traj.Q[..., None])[..., 0],
        "motion": np.linalg.solve(M, -c[..., None])[..., 0],
        "gravity": np.linalg.solve(M, -G[..., None])[..., 0],
    }
    df = pd.DataFrame({"t": traj.t})
    for i, name in enumerate(traj.chain.coordinate_names):
        df[f"{name}_ddot_total"] = traj.qdd[:, i]
        for key, val in parts.items():
            df[f"{name}_ddot_{key}"] = val[:, i]
    return df


# --------------------------------------------------------------------------
# energy flow through the joints
# --------------------------------------------------------------------------

#: Two-segment (arm) names of the energy-flow columns: per-joint name -> arm name.
_ARM_FLOW_COLUMNS = {
    "power_joint1": "power_shoulder",
    "power_joint2": "power_elbow",
    "subchain2_energy": "forearm_energy",
    "subchain2_energy_rate": "forearm_energy_rate",
    "power_transfer_joint2": "power_transfer_to_forearm",
}


def _acc_unit(q, qd, qdd):
    """d^2/dt^2 of the segment direction e(q) = (-cos q, sin q), shape (n_t, 2)."""
    return np.stack([np.sin(q) * qdd + np.cos(q) * qd**2,
                     np.cos(q) * qdd - np.sin(q) * qd**2], axis=1)


def _joint_energy_flow(traj: Trajectory) -> dict:
    """Per-joint powers and sub-chain energies of ``traj`` (arrays keyed by per-joint name).

    Exact: velocities from the chain's kinematics, accelerations from the
    trajectory's own ``qdd`` (no finite differences).
    """
    ch = traj.chain
    n = ch.n
    kin = dynamics_for(ch).kinematics(traj.q, traj.qd)
    q, qd, qdd, tau = traj.q, traj.qd, traj.qdd, traj.tau
    # lumped values: a point mass (a ball in the hand) belongs to its segment's energy
    L, c, m, inertia, g = ch.lengths, ch.lumped_coms, ch.lumped_masses, ch.lumped_inertias, ch.g
    units = [_acc_unit(q[:, i], qd[:, i], qdd[:, i]) for i in range(n)]
    E_seg, dE_seg = [], []
    proximal = None  # acceleration of segment k's proximal joint, sum_{i<k} L_i e_i''
    for k in range(n):  # (empty sums left out rather than started at 0.0: exact zeros)
        own = c[k] * units[k]
        acc = own if proximal is None else proximal + own
        proximal = L[k] * units[k] if proximal is None else proximal + L[k] * units[k]
        v, y = kin["cm_vel"][:, k], kin["cm"][:, k, 1]
        E_seg.append(0.5 * inertia[k] * qd[:, k]**2 + 0.5 * m[k] * np.sum(v**2, axis=1)
                     + m[k] * g * y)
        dE_seg.append(inertia[k] * qd[:, k] * qdd[:, k] + m[k] * np.sum(v * acc, axis=1)
                      + m[k] * g * v[:, 1])
    # joint j's torque acts on segment j with its reaction on segment j-1: its power is
    # tau_j (q_j' - q_{j-1}') (q_0' = 0, the ground)
    power = [tau[:, 0] * qd[:, 0]] + [tau[:, j] * (qd[:, j] - qd[:, j - 1]) for j in range(1, n)]
    out = {"t": traj.t}
    for j in range(n):
        out[f"power_joint{j + 1}"] = power[j]
    E_sub, dE_sub, internal = E_seg[-1], dE_seg[-1], None
    rows = {}
    for j in range(n - 1, -1, -1):  # distal first: suffix sums over segments k >= j
        if j < n - 1:
            E_sub, dE_sub = E_seg[j] + E_sub, dE_seg[j] + dE_sub
            internal = power[j + 1] if internal is None else power[j + 1] + internal
        torque_power = tau[:, j] * qd[:, j]
        if internal is not None:
            torque_power = torque_power + internal
        rows[j] = (E_sub, dE_sub, torque_power, dE_sub - torque_power)
    for j in range(n):
        E_sub, dE_sub, torque_power, transfer = rows[j]
        out[f"subchain{j + 1}_energy"] = E_sub
        out[f"subchain{j + 1}_energy_rate"] = dE_sub
        out[f"subchain{j + 1}_torque_power"] = torque_power
        out[f"power_transfer_joint{j + 1}"] = transfer
    return out


def energy_flow(traj: Trajectory, *, per_joint: bool = False) -> pd.DataFrame:
    """Power of each joint torque and the energy passed along the chain through the joints.

    Joints are numbered ``j = 1`` (shoulder) .. ``n``; joint ``j`` connects segment
    ``j - 1`` (the ground for ``j = 1``) to segment ``j``, its relative angle is
    ``theta_j = q_j - q_{j-1}`` (``theta_1 = q_1``). The *distal sub-chain* of joint
    ``j`` is segments ``j..n``. Its mechanical energy ``E_j`` (kinetic plus potential)
    changes by the power of the torques acting on it -- ``tau_j q_j'`` from joint
    ``j`` (its reaction acts on segment ``j - 1``, outside) and ``tau_k theta_k'``
    from each joint ``k > j`` inside it -- and by the power of joint ``j``'s joint
    (reaction) force ``F_j`` at the joint's velocity ``v_j`` (internal joint forces
    do no net work)::

        P_transfer_j = F_j . v_j = dE_j/dt - tau_j q_j' - sum_{k>j} tau_k (q_k' - q_{k-1}')

    with ``F_j = sum_{k>=j} m_k (a_cm,k - g_vec)`` by Newton's law on the sub-chain.
    It is the energy the proximal segments pass to the sub-chain through the joint;
    for ``j = 1`` it is 0 (the shoulder is fixed). For the arm (``n = 2``, ``j = 2``)
    this is ``dE_forearm/dt - tau_e beta'``. ``dE_j/dt`` is exact: the trajectory's
    accelerations ``qdd``, not finite differences.

    Parameters
    ----------
    traj : Trajectory
    per_joint : bool
        For ``n = 2``, return the per-joint columns below instead of the arm's.
        Chains of ``n >= 3`` segments always get per-joint columns.

    Returns
    -------
    DataFrame
        For the two-segment arm (default): ``t`` (s), ``power_shoulder``
        (``tau_s alpha'``, W), ``power_elbow`` (``tau_e (beta' - alpha')``, W),
        ``forearm_energy`` (J), ``forearm_energy_rate`` (W) and
        ``power_transfer_to_forearm`` (W).

        Otherwise: ``t`` (s); ``power_joint{j}`` (``tau_j theta_j'``, W) for
        ``j = 1..n``; then per joint ``subchain{j}_energy`` (``E_j``, J),
        ``subchain{j}_energy_rate`` (``dE_j/dt``, W), ``subchain{j}_torque_power``
        (``tau_j q_j' + sum_{k>j} tau_k theta_k'``, W) and ``power_transfer_joint{j}``
        (W). ``subchain1_energy`` is the whole chain's energy.
    """
    cols = _joint_energy_flow(traj)
    if traj.chain.n == 2 and not per_joint:
        return pd.DataFrame({"t": cols["t"],
                             **{arm: cols[key] for key, arm in _ARM_FLOW_COLUMNS.items()}})
    return pd.DataFrame(cols)


def energy_budget(traj: Trajectory, *, per_joint: bool = False) -> dict:
    """Work of each joint torque and the energy passed along the chain through the joints, J.

    Integrals over the trajectory (trapezoidal rule on its grid) of the powers of
    :func:`energy_flow`; energy gains are differences of the exact sub-chain energies.

    Parameters
    ----------
    traj : Trajectory
    per_joint : bool
        For ``n = 2``, return the per-joint keys instead of the arm's. Chains of
        ``n >= 3`` segments always get per-joint keys.

    Returns
    -------
    dict
        For the two-segment arm (default): ``work_shoulder_J`` (int tau_s alpha'),
        ``work_elbow_J`` (int tau_e (beta' - alpha')), ``transfer_to_forearm_J`` (int
        of the elbow joint force's power on the forearm: the whip),
        ``elbow_work_on_forearm_J`` (int tau_e beta'), ``forearm_energy_gain_J``
        (change of the forearm's mechanical energy), and ``transfer_share`` (transfer
        over gain; NaN when the gain is 0). Gain = transfer + elbow work on the forearm.

        Otherwise, for ``j = 1..n``: ``work_joint{j}_J`` (int tau_j theta_j'), and per
        joint ``transfer_joint{j}_J`` (int P_transfer_j), ``joint{j}_work_on_subchain_J``
        (int tau_j q_j'), ``subchain{j}_torque_work_J`` (int of all torque power on the
        sub-chain: ``joint{j}_work_on_subchain_J + sum_{k>j} work_joint{k}_J``),
        ``subchain{j}_energy_gain_J`` (change of E_j) and ``transfer_share_joint{j}``
        (transfer over gain; NaN when the gain is 0). Gain = transfer + torque work on
        the sub-chain; ``transfer_joint1_J`` is 0 (the shoulder does not move).
    """
    ef = _joint_energy_flow(traj)
    t = ef["t"]
    integ = lambda y: float(np.trapezoid(np.asarray(y), t))  # noqa: E731
    n = traj.chain.n

    def joint(j):  # 1-based joint index
        e = np.asarray(ef[f"subchain{j}_energy"])
        gain = float(e[-1] - e[0])
        transfer = integ(ef[f"power_transfer_joint{j}"])
        own = integ(traj.tau[:, j - 1] * traj.qd[:, j - 1])
        return transfer, own, gain

    if n == 2 and not per_joint:
        transfer, own, gain = joint(2)
        return {"work_shoulder_J": integ(ef["power_joint1"]),
                "work_elbow_J": integ(ef["power_joint2"]),
                "transfer_to_forearm_J": transfer,
                "elbow_work_on_forearm_J": own,
                "forearm_energy_gain_J": gain,
                "transfer_share": transfer / gain if gain else float("nan")}
    out = {f"work_joint{j}_J": integ(ef[f"power_joint{j}"]) for j in range(1, n + 1)}
    for j in range(1, n + 1):
        transfer, own, gain = joint(j)
        out[f"transfer_joint{j}_J"] = transfer
        out[f"joint{j}_work_on_subchain_J"] = own
        out[f"subchain{j}_torque_work_J"] = integ(ef[f"subchain{j}_torque_power"])
        out[f"subchain{j}_energy_gain_J"] = gain
        out[f"transfer_share_joint{j}"] = transfer / gain if gain else float("nan")
    return out


# --------------------------------------------------------------------------
# strike timing and what decelerates the segments
# --------------------------------------------------------------------------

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


def _segment_deceleration(traj: Trajectory, ia: pd.DataFrame, i: int) -> dict:
    """:func:`deceleration_causes` for segment ``i`` (0-based)."""
    t = traj.t
    nm = traj.chain.coordinate_names[i]
    k_pk = int(np.argmax(np.abs(traj.qd[:, i])))
    sgn = np.sign(traj.qd[k_pk, i]) or 1.0  # decelerating = accelerating against the motion
    mask = (t > t[k_pk]) & (sgn * traj.qdd[:, i] < 0)
    if not mask.any():
        return {"span": [float("nan"), float("nan")], "mean": {}, "at_strongest": {},
                "verdict": "no deceleration"}
    k = int(np.flatnonzero(mask)[np.argmin(sgn * traj.qdd[mask, i])])
    parts = ("applied", "motion", "gravity", "total")
    mean = {p: float(ia[f"{nm}_ddot_{p}"][mask].mean()) for p in parts}
    # passive: the applied torques push along the motion while the motion-dependent
    # terms pull against it; active: the applied torques themselves oppose the motion
    applied, motion = sgn * mean["applied"], sgn * mean["motion"]
    verdict = ("passive" if applied >= 0 > motion else
               "active" if applied < 0 <= motion else "mixed")
    return {
        "span": [float(t[mask][0]), float(t[mask][-1])],
        "mean": mean,
        "t_strongest": float(t[k]),
        "at_strongest": {p: float(ia[f"{nm}_ddot_{p}"].iloc[k]) for p in parts},
        "verdict": verdict,
    }


def deceleration_causes(traj: Trajectory) -> dict:
    """What decelerates the proximal segment(s) after their angular speed peaks.

    For a segment ``<q>``: over the samples after the peak of |q'| where q'' opposes
    q', the time span (s), the mean of each induced-acceleration contribution
    (``applied``, ``motion``, ``gravity``, ``total``; rad/s^2), the instant of
    strongest deceleration ``t_strongest`` (s) and the contributions there, and the
    ``verdict``: ``"passive"`` (on average the applied torques push the segment along
    its motion and the motion-dependent terms decelerate it), ``"active"`` (the
    applied torques decelerate it and the motion-dependent terms do not), ``"mixed"``,
    or ``"no deceleration"`` (then ``span`` is NaN and ``mean``, ``at_strongest`` empty).

    Returns
    -------
    dict
        The result for the proximal segment (the upper arm) at the top level:
        ``span``, ``mean``, ``t_strongest``, ``at_strongest``, ``verdict``. For
        ``n >= 3`` segments also ``segments``: coordinate name -> the same dict, for
        every non-distal segment (the first equal to the top level).
    """
    ia = induced_accelerations(traj)
    out = _segment_deceleration(traj, ia, 0)
    n = traj.chain.n
    if n > 2:
        names = traj.chain.coordinate_names
        out = dict(out)
        out["segments"] = {names[i]: _segment_deceleration(traj, ia, i) for i in range(n - 1)}
    return out
