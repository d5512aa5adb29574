"""The paper's forward case: the free-elbow strike under a constant proximal moment.

The paper (see docs/references.md) integrates its two-segment arm (Table 1) from
rest with a constant 30 N m moment on the proximal segment and the elbow free.
:func:`run_case` simulates one reading of its initial angle and returns the
runs and the numbers that check each of its claims (``key``); the study
``studies/paper_forward.py`` writes them out. :func:`reference_strike` is the paper's
free strike as the optimisation studies use it: the reference every optimised strike is
compared with, evaluated at its first straight-arm instant T*.
"""

from __future__ import annotations

import numpy as np

from ocp.analysis import amplitude_trend, induced_accelerations, local_maxima, states_at
from ocp.model import paper_arm
from ocp.simulation.forward import simulate
from ocp.tasks.reference import Reference
from ocp.tasks.reference import reference_strike as _reference_strike

__all__ = ["READINGS", "TAU", "EVENTS", "RTOL", "ATOL", "FREE_TORQUE", "run_case",
           "reference_strike"]

#: Readings of the paper's initial proximal angle (printed garbled), rad.
READINGS = {"pi/4": np.pi / 4, "-pi/4": -np.pi / 4}
TAU = [30.0, 0.0]  # the paper's moments (tau_1, tau_2), "segment" convention
EVENTS = ("straight", "joint_extremum", "q1_dot_peak", "q2_dot_peak", "cm_speed_peak")
RTOL = ATOL = 1e-10
#: Joint torques (tau_s, tau_e) of the free strike, N m: 30 N m at the shoulder, a free elbow
#: (the same strike as the paper's segment moments TAU).
FREE_TORQUE = (30.0, 0.0)


def reference_strike(chain=None) -> Reference:
    """The paper's free strike up to T*, its first straight-arm instant.

    :data:`FREE_TORQUE` on the paper's arm from :data:`ocp.tasks.scenarios.PAPER_X0`, at
    rest; the straight-arm event located on ``[0, 1]`` s (1001 points), the strike
    re-simulated on ``[0, T*]`` (1001 points). The reference of the free-versus-optimal
    scenarios (``examples/free_vs_optimal.toml`` builds the same one from its
    ``[reference]`` table) and of the paper's-arm sweeps.

    Parameters
    ----------
    chain : ocp.model.Chain, optional
        Default :func:`ocp.model.paper_arm`.

    Returns
    -------
    ocp.tasks.reference.Reference
        ``t_ref`` is T* (s), ``sim`` the strike on ``[0, T*]``, ``probe`` the 1 s run,
        ``hand`` the hand's position at T* (m); named ``"free"``.
    """
    from ocp.tasks.scenarios import PAPER_X0

    return _reference_strike(paper_arm() if chain is None else chain, FREE_TORQUE, PAPER_X0[:2],
                             event="straight", search_s=1.0, n_points=1001, name="free")


def run_case(alpha0: float, duration: float = 1.0, long_duration: float = 4.0,
             n_points: int = 1001) -> dict:
    """Simulate the paper's free strike from ``alpha0`` and compute its key numbers.

    Parameters
    ----------
    alpha0 : float, rad
        Initial proximal angle (the distal one is 0, both at rest).
    duration : float, s
        Length of the strike run (output on ``n_points`` uniform points).
    long_duration : float, s
        Length of the extended run whose joint-angle extrema are located (Fig. 4).
    n_points : int

    Returns
    -------
    dict
        ``sim`` (the strike run), ``long`` (the extended run), ``extrema`` (states at
        the joint-angle extrema of the long run, DataFrame) and ``key``: times and
        values of the first straight instant, the angular-velocity peaks, the CM- and
        hand-speed peaks nearest to it, the proximal deceleration and its
        induced-acceleration parts, the amplitude trend of the extrema, and the
        largest work-energy residual (J).
    """
    chain = paper_arm()
    q0 = [alpha0, 0.0]
    t = np.linspace(0.0, duration, n_points)
    sim = simulate(chain, t, TAU, q0, convention="segment", events=EVENTS, rtol=RTOL, atol=ATOL)
    t_long = np.linspace(0.0, long_duration, int(round(long_duration * 1000)) + 1)
    long = simulate(chain, t_long, TAU, q0, convention="segment", events=("joint_extremum",),
                    rtol=RTOL, atol=ATOL)
    ev = sim.events
    t_star = sim.first("straight")
    after = ev["joint_extremum"][ev["joint_extremum"] > t_star]
    t_stroke_end = float(after[0]) if after.size else duration
    in_stroke = lambda times: times[(times > 0) & (times <= t_stroke_end)]  # noqa: E731
    pk_a, pk_b = in_stroke(ev["q1_dot_peak"]), in_stroke(ev["q2_dot_peak"])
    at = states_at(sim, [t_star])
    cm_peaks = states_at(sim, ev["cm_speed_peak"])
    nearest = cm_peaks.iloc[int(np.argmin(np.abs(cm_peaks["t"] - t_star)))] if len(cm_peaks) else None
    extrema = states_at(long, long.events["joint_extremum"])
    mean_rate = 0.5 * (extrema["alpha_dot"] + extrema["beta_dot"]).to_numpy()
    trend = amplitude_trend(extrema, mean_rate)
    peaks_a = states_at(sim, pk_a[:1])
    peaks_b = states_at(sim, pk_b[:1])
    # acceleration of the upper arm at the straight instant, and what causes it
    ia = induced_accelerations(sim)
    k_star = int(np.argmin(np.abs(sim.t - t_star)))
    stroke = sim.t <= t_stroke_end
    hand_peaks = local_maxima(sim.t, sim.hand_speed)
    hand_near = float(hand_peaks[np.argmin(np.abs(hand_peaks - t_star))]) if hand_peaks.size else np.nan
    # the proximal deceleration phase of the first stroke: alpha'' < 0 after alpha' peaks
    t_pa = float(pk_a[0]) if pk_a.size else np.nan
    decel = (sim.t > t_pa) & (sim.t <= t_stroke_end) & (sim.qdd[:, 0] < 0)
    decel_parts = {part: float(ia[f"alpha_ddot_{part}"][decel].mean()) if decel.any() else np.nan
                   for part in ("applied", "motion", "gravity", "total")}
    key = {
        "alpha0_rad": alpha0,
        "nearest_hand_speed_peak_t": hand_near,
        "nearest_hand_speed_peak": float(np.interp(hand_near, sim.t, sim.hand_speed)),
        "proximal_deceleration_span": [float(sim.t[decel][0]), float(sim.t[decel][-1])]
        if decel.any() else [np.nan, np.nan],
        "proximal_deceleration_mean_parts": decel_parts,
        "t_first_straight": t_star,
        "cm_speed_at_first_straight": float(at["cm_speed"].iloc[0]),
        "hand_speed_at_first_straight": float(at["hand_speed"].iloc[0]),
        "alpha_dot_at_first_straight": float(at["alpha_dot"].iloc[0]),
        "beta_dot_at_first_straight": float(at["beta_dot"].iloc[0]),
        "alpha_at_first_straight": float(at["alpha"].iloc[0]),
        "first_stroke_end": t_stroke_end,
        "t_peak_alpha_dot": float(pk_a[0]) if pk_a.size else float("nan"),
        "t_peak_beta_dot": float(pk_b[0]) if pk_b.size else float("nan"),
        "peak_alpha_dot": float(peaks_a["alpha_dot"].iloc[0]) if len(peaks_a) else float("nan"),
        "peak_beta_dot": float(peaks_b["beta_dot"].iloc[0]) if len(peaks_b) else float("nan"),
        "nearest_cm_speed_peak_t": float(nearest["t"]) if nearest is not None else float("nan"),
        "nearest_cm_speed_peak": float(nearest["cm_speed"]) if nearest is not None else float("nan"),
        "max_flexion_first_stroke_deg": float(sim.joint_angle_deg[stroke].min()),
        "max_extension_first_stroke_deg": float(sim.joint_angle_deg[stroke].max()),
        "alpha_ddot_sample_near_straight": float(sim.qdd[k_star, 0]),
        "alpha_ddot_parts_near_straight": {
            part: float(ia[f"alpha_ddot_{part}"].iloc[k_star])
            for part in ("applied", "motion", "gravity")},
        "t_sample_near_straight": float(sim.t[k_star]),
        "straight_instants": ev["straight"].tolist(),
        "max_work_energy_residual": float(max(np.abs(sim.work_energy_residual).max(),
                                              np.abs(long.work_energy_residual).max())),
        "max_work": float(np.abs(long.work).max()),
        "trend": trend,
    }
    return {"sim": sim, "long": long, "extrema": extrema, "key": key}


