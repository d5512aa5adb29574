"""Segment interaction: induced accelerations and what decelerates the proximal segments."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.model.dynamics import dynamics_for
from ocp.simulation.trajectory import Trajectory

__all__ = ["induced_accelerations", "deceleration_causes"]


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
