"""The human strike's report (``report.md``): the findings in numbers, from the strategies
table and the rebuilt published model (docs/human_strike.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ocp.tasks.alexander import ALEXANDER, ALEXANDER_DOCUMENTED, ALEXANDER_SOURCE
from ocp.tasks.counterfactual_report import counterfactual_sections
from ocp.tasks.human import (
    ELBOW0_RAD,
    FORWARD,
    HORIZON,
    LITERATURE,
    PITCHING_SOURCE,
    SHOULDER0_DEG,
    SHOULDER_FLEXION_MAX_DEG,
    STRATEGIES,
    WRIST0_RAD,
)
from ocp.tasks.human_share_report import share_bounds_section, summary_bullet
from ocp.tasks.pitching_data import summary_value

__all__ = ["summary_lines", "write_report"]


def _f(x, fmt=".2f"):
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, fmt)


def summary_lines(T: pd.DataFrame, segments) -> list[str]:
    """The answer in a few sentences, every number from the table."""
    out = []
    speeds = T.pivot_table(index="group", columns="strategy", values="speed_forward_m_s", sort=False)
    shares = T.pivot_table(index="group", columns="strategy", values="whip_share", sort=False)
    jshares = T.pivot_table(index="group", columns="strategy", values="whip_share_joint_power",
                            sort=False)

    def rng(v, fmt=".0f", pct=False):
        v = pd.Series(v).dropna() * (100 if pct else 1)
        lo, hi = format(v.min(), fmt), format(v.max(), fmt)
        return (lo if lo == hi else f"{lo}-{hi}") + (" %" if pct else "")

    for n in segments:
        rows = [g for g in speeds.index if f"_{n}seg_" in g]
        S, W, J = speeds.loc[rows], shares.loc[rows], jshares.loc[rows]
        arm = ("two-segment arm (forearm and hand one segment)" if n == 2
               else "three-segment arm (with the hand)")
        out.append(
            f"- **{arm.capitalize()}, muscles**: the optimised strike reaches {rng(S['optimised'], '.1f')} "
            f"m/s forward at release (hand and ball, {' and '.join(dict.fromkeys(T['arm']))} arm). The "
            f"delay strategy falls {rng(1 - S['delay'] / S['optimised'], '.0f', True)} short of it, "
            f"simultaneous activation {rng(1 - S['simultaneous'] / S['optimised'], '.0f', True)}, and "
            "the free whip reaches only "
            f"{rng(S['free_whip'] / S['optimised'], '.0f', True)} of it. In the optimised strike "
            f"{rng(W['optimised'], '.0f', True)} of the forearm-and-hand's energy gain arrives through "
            "the elbow's joint force (the whip) and the rest is the distal muscles' work (control), "
            "counting each muscle's torque times its segment's angular velocity (the segment-power "
            f"split); the joint-power split, which counts the elbow torque times the upper arm's "
            f"angular velocity as transfer, gives {rng(J['optimised'], '.0f', True)} whip.")
        out.append(
            f"- **{arm.capitalize()}, ideal torques** at the same isometric strengths: "
            f"{rng(S['optimised_ideal'], '.1f')} m/s optimised, "
            f"{rng(S['optimised_ideal'] / S['optimised'], '.1f')} times the muscles'; the whip share "
            f"falls to {rng(W['optimised_ideal'], '.0f', True)} at the optima. Ideal torques change "
            "the torque-velocity curve, activation dynamics and the eccentric plateau at once: the "
            "factorial below ('Actuator features one at a time') separates them, and over near-optimal "
            "strikes the two shares' intervals overlap ('How much is whip: the share as an interval').")
    if 3 in segments and 2 in segments:
        gain = []
        for g in speeds.index:
            if "_3seg_" in g:
                g2 = g.replace("_3seg_", "_2seg_")
                if g2 in speeds.index:
                    gain.append(speeds.loc[g, "optimised"] / speeds.loc[g2, "optimised"] - 1)
        h = T[(T["segments"] == 3) & (T["strategy"] == "optimised")]
        out.append(f"- The hand segment adds {rng(gain, '.0f', True)} to the optimised muscle strike; its "
                   f"energy arrives {rng(h['whip_share_joint3'], '.0f', True)} through the wrist's joint "
                   "force (segment-power split; joint-power split "
                   f"{rng(h['whip_share_joint_power_joint3'], '.0f', True)} from above): the hand is "
                   "whipped, the wrist muscles add almost nothing net.")
    ball = T[(T["task"] == "ball") & (T["actuators"] == "muscle")]["speed_forward_m_s"]
    speeds = [lit for lit in LITERATURE if lit["unit"] == "m/s"]
    out.append(f"- Ball speeds with muscles, {rng(ball, '.1f')} m/s, are far below published whole-body "
               f"throws, serves and pitches ({min(x['low'] for x in speeds):.1f}-"
               f"{max(x['high'] for x in speeds):.1f} m/s): the model is an arm alone in one plane.")
    return out


def write_report(path: Path, table: pd.DataFrame, alex: dict, cfg: dict, quick: bool, wall: float,
                 wrist: tuple, segments: tuple, acts: dict, counterfactual: dict | None = None,
                 share_bounds: pd.DataFrame | None = None, share_eps: float = 0.0,
                 bounds_lines: list | None = None):
    """Write ``report.md``.

    Parameters
    ----------
    path : Path
        The file.
    table : DataFrame
        ``strategies.csv`` (rows of :func:`ocp.tasks.human.outcome_row`).
    alex : dict
        :func:`ocp.tasks.alexander.alexander_study`'s result.
    cfg : dict
        The study's settings (mesh, starts, screen, delay grid, search points, workers).
    quick : bool
        Quick mode (a smoke test): said at the top.
    wall : float
        Wall time of the run, s (not written: it is in ``timings.json``, apart from the
        results).
    wrist : (bool, str)
        :func:`ocp.tasks.human.wrist_support`.
    segments : tuple of int
        The arms' segments run.
    acts : dict
        ``elbow_wmax`` (rad/s), ``shoulder_pos_tau`` and ``shoulder_neg_tau`` (N m) of the
        default male arm.
    counterfactual : dict, optional
        :func:`ocp.tasks.counterfactual.counterfactual_study`'s result (its report sections).
    share_bounds : DataFrame, optional
        :func:`ocp.tasks.human_share.share_bounds_table` (the section "How much is whip: the
        share as an interval", :func:`ocp.tasks.human_share_report.share_bounds_section`).
    share_eps : float
        Its ``eps`` (0: the bounds were off, and the section says so).
    bounds_lines : list of str, optional
        :func:`ocp.tasks.bounds_report.human_bounds_section`'s lines (active bounds and their
        prices), appended after the counterfactual sections.
    """
    T = table
    L = ["# The human strike: whip or control, for a human arm with muscle-like limits", ""]
    if quick:
        L += ["**Quick mode**: one arm, few starts, a coarse mesh and a coarse delay grid; the numbers "
              "are a smoke test, not results.", ""]
    L += ["## Summary", ""] + summary_lines(T, segments) + \
        (summary_bullet(share_bounds) if share_bounds is not None else []) + [""]
    L += [
        f"Run on {cfg['workers']} worker process(es); its wall and solve times are in "
        "`timings.json` (apart from the results, which two runs reproduce byte for byte).", "",
        "## What was computed", "",
        "A planar arm (de Leva 1996 segments, shoulder fixed, no trunk) strikes forward (+x) in "
        "the sagittal plane. Every joint is driven by the package's Hill-type torque generators "
        "(flexors and extensors, torque-velocity curve, first-order activation dynamics with "
        "15 ms / 60 ms time constants) at their default, published strengths; gravity acts.",
        f"Start: at rest, muscles relaxed, upper arm {SHOULDER0_DEG:.0f} deg from the backward "
        f"horizontal (10 deg in front of the vertical, shoulder flexion 170 deg), elbow flexed "
        f"{ELBOW0_RAD:.1f} rad ({math.degrees(ELBOW0_RAD):.0f} deg), the forearm behind the head"
        + (f"; with the hand, the wrist extended {WRIST0_RAD} rad ({math.degrees(WRIST0_RAD):.0f} "
           "deg, forearm pronated: the palm leads)" if 3 in segments else "") + ".",
        "Task: maximise the forward (+x) velocity of the hand (task `hand`) or of a 0.145 kg ball "
        "held at the hand (task `ball`, a point mass at the distal end) at release; release time "
        f"free in [{HORIZON[0]}, {HORIZON[1]}] s; at release the upper arm may not have passed the "
        "forward horizontal (alpha <= pi); along the way the joints stay in their ranges of motion "
        "(elbow 0-150 deg, AAOS; shoulder flexion <= 180 deg, i.e. alpha >= pi/2"
        + ("; wrist 80 deg flexion, 70 deg extension" if 3 in segments else "") + ").",
        "",
        "Strategies (each at its optimum; rows of `strategies.csv`):",
        "",
        "- `free_whip`: shoulder agonists (the positive generator, which swings the arm forward) "
        "fully excited from t = 0, the distal muscles relaxed: a forward simulation.",
        "- `simultaneous`: every agonist fully excited from t = 0 (the delay strategy at d = 0).",
        "- `delay`: shoulder agonists from t = 0, the distal joint(s) locked at their initial angle "
        "until d, then their agonists fully excited (`simulate(..., locked=...)`); d from a "
        f"{cfg['delay_grid']}-point grid on [0, {HORIZON[1]}] s and a bounded Brent search "
        "(`scipy.optimize.minimize_scalar`) about the best grid point.",
        "- `optimised`: the excitations free (activation dynamics"
        + ("; solved in the smoothed drive form, the same model with the drives of its rates as "
           "the controls, docs/activation_drive.md" if cfg.get("activation") == "drive_smoothed" else "")
        + f"), a seeded multi-start "
        f"({cfg['starts']} starts on 2 segments"
        + (f", {cfg['starts_3seg']} on 3" if 3 in segments else "")
        + f", {cfg['screen']} screened profiles, the delay strategy's profile as one more start) of "
        f"Radau-3 collocation on N = {cfg['N']} intervals; each optimum verified by CVODES "
        f"re-simulation (mesh doubled up to N = {cfg['max_N']} until speed and states agree to 1 %).",
        "- `*_ideal`: the same four with ideal torque sources at the generators' isometric "
        "strengths (`IdealTorque(tau_max_pos, tau_max_neg) = tau_iso` of the positive and negative "
        "generator): no torque-velocity limit, instant activation.",
        "",
        "Release rule, the same for all: the forward-simulated strategies are released at the "
        "time that maximises the objective among the admissible times (within the bounds, "
        "alpha <= pi, every joint within its range up to then: the optimiser's own constraints), "
        f"found on a {1e3 * HORIZON[1] / (cfg['search_points'] - 1):.2f} ms grid and refined on the "
        "exact CVODES states (Brent; boundaries by root finding); the optimiser's release is its "
        "free final time. Forward strategies are checked by re-running the released strike with "
        "CVODES BDF at rtol 1e-12 (status `verified` when the speeds agree to 1 %).",
        "",
    ]
    bad = T[T["status"] != "verified"]
    L += [f"Status: {int((T['status'] == 'verified').sum())} of {len(T)} strategy rows are "
          "`verified`." + ("" if bad.empty else " NOT verified: " + "; ".join(
              f"{r.case} ({r.status}: {r.message})" for r in bad.itertuples()))]
    if 3 not in segments:
        why = ("quick mode runs two segments only" if wrist[0] else wrist[1])
        L += ["", f"Three-segment arm (with the hand): not run ({why})."]
    L += ["", "## The answer: forward speed at release (m/s)", "",
          "| arm | task | " + " | ".join(STRATEGIES) + " | " +
          " | ".join(s + "_ideal" for s in STRATEGIES) + " |",
          "|---|---|" + "---|" * (2 * len(STRATEGIES))]
    for _, G in T.groupby("group", sort=False):
        S = G.set_index("strategy")
        vals = [_f(S.loc[s, "speed_forward_m_s"]) for s in STRATEGIES] + \
               [_f(S.loc[s + "_ideal", "speed_forward_m_s"]) for s in STRATEGIES]
        L.append(f"| {G['arm'].iloc[0]} ({G['segments'].iloc[0]} seg.) | {G['task'].iloc[0]} | "
                 + " | ".join(vals) + " |")
    L += ["", "Release times (s), the constraint that decides them, and the optimal delays:", "",
          "| arm | task | strategy | release (s) | decided by | delay d* (s) | hand speed (m/s) | status |",
          "|---|---|---|---|---|---|---|---|"]
    for r in T.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {_f(r.release_time_s, '.4f')} | "
                 f"{r.release_bound} | {_f(r.delay_s, '.4f')} | {r.hand_speed_m_s:.2f} | {r.status} |")
    # orderings
    L += ["", "Orderings (the claim tested by `tests/test_study_human_strike.py`, 1 % slack: the "
          "verification tolerance):", ""]
    for g, G in T.groupby("group", sort=False):
        S = G.set_index("strategy")["speed_forward_m_s"]
        for sfx in ("", "_ideal"):
            o, d, s, f = (S[k + sfx] for k in ("optimised", "delay", "simultaneous", "free_whip"))
            ok = o >= 0.99 * d and (not np.isfinite(s) or d >= 0.99 * s)
            L.append(f"- {g}{sfx or ' (muscles)'}: optimised {o:.2f} >= delay {d:.2f} >= simultaneous "
                     + (f"{s:.2f} m/s" if np.isfinite(s) else "(no admissible release)")
                     + f": {'yes' if ok else 'NO'}; free whip "
                     + (f"{f:.2f} m/s ({100 * (f / o - 1):+.0f} % relative to the optimum)."
                        if np.isfinite(f) else "no admissible release."))
    mus = T[T["actuators"] == "muscle"].set_index("case")
    ide = T[T["actuators"] == "ideal"].set_index("case")
    ratio = [ide.loc[c + "_ideal", "speed_forward_m_s"] / mus.loc[c, "speed_forward_m_s"]
             for c in mus.index if c + "_ideal" in ide.index]
    opt_m = T[(T["strategy"] == "optimised")]
    opt_i = T[(T["strategy"] == "optimised_ideal")]
    L += ["", "## What the muscle properties cost", "",
          f"Ideal torque sources at the same isometric strengths give {np.nanmin(ratio):.1f}-"
          f"{np.nanmax(ratio):.1f} "
          "times the muscles' speed, strategy by strategy. The optimised strikes: muscles "
          f"{opt_m['speed_forward_m_s'].min():.1f}-{opt_m['speed_forward_m_s'].max():.1f} m/s, ideal "
          f"{opt_i['speed_forward_m_s'].min():.1f}-{opt_i['speed_forward_m_s'].max():.1f} m/s. The "
          "difference is the torque-velocity curve (a generator's torque falls to zero at its maximal "
          "shortening velocity, 16-19 rad/s at the shoulder and elbow of the default table) and, "
          "less, the activation delay.", ""]
    # what the optimiser does
    om = T[T["strategy"] == "optimised"]
    at_hi = om[om["release_bound"].str.contains("upper bound")]
    L += ["## What the optimised muscle strike does", "",
          "| arm | task | countermovement (deg) | shoulder agonist onset (s) | elbow agonist onset (s) "
          "| release (s) | last shoulder reversal + to - (s) | shoulder torque at release (N m) | peak "
          "elbow extension (deg/s) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in om.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.countermovement_deg:.1f} | "
                 f"{_f(r.t_onset_joint1_s, '.3f')} | {_f(r.t_onset_joint2_s, '.3f')} | "
                 f"{r.release_time_s:.3f} | {_f(r.t_shoulder_last_reversal_s, '.3f')} | "
                 f"{r.shoulder_torque_release_Nm:.1f} | {r.peak_joint2_forward_velocity_deg_s:.0f} |")
    cm = om[om["countermovement_deg"] > 1.0]
    at_rom = cm[cm["countermovement_deg"] >= SHOULDER0_DEG - (270.0 - SHOULDER_FLEXION_MAX_DEG) - 0.2]
    brake = om[om["shoulder_torque_release_Nm"] < 0]
    fast = om[om["peak_joint2_forward_velocity_deg_s"] > math.degrees(acts["elbow_wmax"])]
    L += ["", f"- Countermovement: {len(cm)} of {len(om)} optimised muscle strikes first swing the upper "
          "arm back (by the angle in the table; gravity pulls the forearm, behind the head, down and "
          "back) before the forward swing"
          + (f" ({', '.join(cm['group'])})" if 0 < len(cm) < len(om) else "")
          + f"; {len(at_rom)} of them as far as the shoulder's range allows (alpha = pi/2, 180 deg of "
          "flexion): the range of motion limits the countermovement.",
          f"- Braking: {len(brake)} of {len(om)} end with a negative shoulder torque (the antagonist "
          "braking the upper arm at release).",
          f"- {len(at_hi)} of {len(om)} release at the window's upper bound ({HORIZON[1]} s): with more "
          "time the strike would gain a little.",
          f"- {len(fast)} of {len(om)} reach a peak elbow extension velocity above the elbow extensors' "
          f"maximal shortening velocity ({math.degrees(acts['elbow_wmax']):.0f} deg/s), where the "
          "extensors can add no torque: that part of the extension is the joint force's (whip).", ""]
    # literature
    L += ["## Against published human strikes and throws", "",
          "| what | published | unit | source |", "|---|---|---|---|"]
    for lit in LITERATURE:
        rng = f"{lit['low']:g}" if lit["low"] == lit["high"] else f"{lit['low']:g}-{lit['high']:g}"
        L.append(f"| {lit['what']} | {rng} | {lit['unit']} | {lit['source']} |")
    ball = T[(T["task"] == "ball") & (T["actuators"] == "muscle")]
    pk = T[T["strategy"] == "optimised"]["peak_joint2_forward_velocity_deg_s"]
    speeds = [lit for lit in LITERATURE if lit["unit"] == "m/s"]
    elbow = next(lit for lit in LITERATURE if "elbow extension velocity" in lit["what"])
    L += ["", f"The muscle-driven arm throws the ball at {ball['speed_forward_m_s'].min():.1f}-"
          f"{ball['speed_forward_m_s'].max():.1f} m/s: well below every published throw, serve and pitch "
          f"({min(x['low'] for x in speeds):.1f}-{max(x['high'] for x in speeds):.1f} m/s). That is "
          "expected of this model, not a contradiction: the published speeds come from whole-body "
          "movements (run-up or stride, trunk rotation, shoulder internal rotation, a wrist snap), and "
          "the arm alone, in one plane, with only flexion/extension at the shoulder and elbow, has none "
          "of them. Peak elbow extension velocities of the optimised muscle strikes: "
          f"{pk.min():.0f}-{pk.max():.0f} deg/s, against {elbow['low']:.0f}-{elbow['high']:.0f} deg/s "
          "(quartiles) in the measured fastballs; the default elbow extensors' maximal shortening "
          f"velocity is {math.degrees(acts['elbow_wmax']):.0f} deg/s, so any faster elbow extension is "
          "passive. The measured pitches say the same of the real elbow: from foot plant to release its "
          f"moment generates a median {summary_value('elbow_generation'):.1f} J, while "
          f"{summary_value('elbow_transfer'):.1f} J cross it as transfer ({PITCHING_SOURCE}).", ""]
    # energy
    L += ["## Whip or control: where the forearm's energy comes from", "",
          "From rest to release (J; trapezoidal integrals of `ocp.analysis.energy_flow` on the saved "
          "trajectory). The forearm-and-hand sub-chain's energy gain = the energy arriving through "
          "the elbow's joint force from the upper arm (the whip, `transfer_joint2_J`) + a lock's "
          "holding moment (delay strategy, while the elbow is locked: also energy from the upper "
          "arm, through the locked joint) + the distal muscles' work on the sub-chain (control). "
          "`elbow joint work` is the elbow muscles' own mechanical work (torque times joint "
          "velocity). With a ball the forearm includes it (the energy analyses use each segment "
          "lumped with its point masses). These columns are the *segment-power* split: the distal "
          "muscles' work on the forearm is the elbow torque times the forearm's absolute angular "
          "velocity.", "",
          "| arm | task | strategy | shoulder work | elbow joint work | forearm gain | via joint force "
          "| via lock | via distal muscles | whip share | control share |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    TS = T[np.isfinite(T["speed_forward_m_s"])]  # the strikes (rows with an admissible release)
    for r in TS.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {r.work_joint1_J:.1f} | "
                 f"{r.work_joint2_J:.1f} | {r.forearm_energy_gain_J:.1f} | {r.transfer_to_forearm_J:.1f} | "
                 f"{r.lock_work_on_forearm_J:.1f} | {r.distal_muscle_work_on_forearm_J:.1f} | "
                 f"{100 * r.whip_share:.0f} % | {100 * r.control_share:.0f} % |")
    if 3 in segments:
        h = TS[TS["segments"] == 3]
        L += ["", "Hand (sub-chain 3) of the three-segment arm:", "",
              "| arm | task | strategy | hand gain | via wrist joint force | via lock | via wrist muscles |",
              "|---|---|---|---|---|---|---|"]
        for r in h.itertuples():
            L.append(f"| {r.arm} | {r.task} | {r.strategy} | {r.subchain3_energy_gain_J:.2f} | "
                     f"{r.transfer_joint3_J:.2f} | {r.lock_work_on_subchain3_J:.2f} | "
                     f"{r.actuator_work_on_subchain3_J:.2f} |")
    L += ["", "The same gain under the *joint-power* split (Robertson & Winter 1980; "
          "docs/joint_power.md): generation at the distal joints (the elbow's, and the wrist's, "
          "torque times its joint's angular velocity: the muscles' own net work) against everything "
          "that arrives from above, through the elbow's joint force and through the elbow's moment "
          "times the upper arm's angular velocity (energy passed through the muscle, or the lock).",
          "", "| arm | task | strategy | forearm gain | via joint force | via elbow moment "
          "(transfer) | generated at distal joints | whip share (segment power) | whip share "
          "(joint power) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in TS.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {r.forearm_energy_gain_J:.1f} | "
                 f"{r.transfer_to_forearm_J:.1f} | {round(r.moment_transfer_to_forearm_J, 1) + 0.0:.1f} | "
                 f"{round(r.generation_at_distal_joints_J, 1) + 0.0:.1f} | "  # + 0.0: no "-0.0"
                 f"{100 * r.whip_share_segment_power:.0f} % | "
                 f"{100 * r.whip_share_joint_power:.0f} % |")

    def share_range(name, col="whip_share"):
        v = 100 * T[(T["strategy"] == name) & np.isfinite(T["speed_forward_m_s"])][col].dropna()
        if v.empty:  # no admissible release in any case (a joint leaves its range at once)
            return f"{name} n/a"
        lo, hi = round(v.min()), round(v.max())
        return f"{name} {lo} %" if lo == hi else f"{name} {lo} to {hi} %"

    L += ["", "- Segment-power split, with muscles: whip share (joint force + lock) "
          + ", ".join(share_range(s) for s in STRATEGIES) + ".",
          "- With ideal torques: whip share " + ", ".join(share_range(s + "_ideal") for s in STRATEGIES)
          + ".",
          "- Joint-power split, with muscles: whip share "
          + ", ".join(share_range(s, "whip_share_joint_power") for s in STRATEGIES) + "; with ideal "
          "torques: " + ", ".join(share_range(s + "_ideal", "whip_share_joint_power") for s in STRATEGIES)
          + ".",
          "- A share above 100 % means the distal muscles took energy out of the forearm (negative "
          "work: braking, or an antagonist burst), below 0 % that the joint force took energy back "
          "to the upper arm.", ""]
    # timing
    L += ["## Timing: onsets, sequence, what decelerates the upper arm", "",
          "Onset: first time a joint's agonist excitation (ideal: torque) reaches half its maximum. "
          "Peaks: largest absolute angular velocity of each segment on [0, release]. Deceleration: "
          "`ocp.analysis.deceleration_causes` of the upper arm after its angular-speed peak "
          "(`passive`: the motion-dependent coupling with the forearm decelerates it while the "
          "applied torques push it on; `active`: the torques brake it).", "",
          "| arm | task | strategy | elbow onset - shoulder onset (s) | t peak upper arm (s) | t peak "
          "forearm (s) | proximal-to-distal | peak elbow ext. (deg/s) | elbow at release (deg flexion) "
          "| upper-arm deceleration |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in TS.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {_f(r.onset_delay_joint2_s, '.4f')} | "
                 f"{r.t_peak_seg1_s:.4f} | {r.t_peak_seg2_s:.4f} | {'yes' if r.proximal_to_distal else 'no'} | "
                 f"{r.peak_joint2_forward_velocity_deg_s:.0f} | {r.joint2_angle_release_deg:.0f} | "
                 f"{r.deceleration_seg1} |")
    L += ["", "A segment whose angular speed still grows at release has its 'peak' at release; "
          "proximal-to-distal then means the upper arm peaked first.", ""]
    # ROM
    fw = T[T["base_strategy"].isin(FORWARD)]
    L += ["## Ranges of motion in the forward simulations", "",
          "A forward simulation does not enforce the ranges of motion (a relaxed elbow has no stop "
          "in the model). Over the whole window (0 to 0.40 s) of each forward-simulated strategy, "
          "and from rest to release (elbow range 0 to 150 deg of flexion):", "",
          "| arm | task | strategy | leaves its range in the window | when (s) | which joint, side "
          "| release (s) | elbow flexion before release, min-max (deg) | speed if ranges were ignored "
          "(m/s) | at (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in fw.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {'yes' if r.leaves_rom else 'no'} | "
                 f"{_f(r.t_leaves_rom_s, '.4f')} | {r.rom_joint} {r.rom_side} | "
                 f"{_f(r.release_time_s, '.4f')} | {r.joint2_angle_min_deg:.0f}-{r.joint2_angle_max_deg:.0f} | "
                 f"{_f(r.speed_ignoring_rom_m_s)} | {_f(r.release_time_ignoring_rom_s, '.4f')} |")
    L += ["", "The release rule keeps every released strike within the ranges (as the optimiser "
          "must); the 'ignored' columns show what an elbow without a stop would add.", ""]
    # published model
    a = alex
    vu = a["velocity_unit_m_s"]
    L += ["## A published optimal-throwing model rebuilt with the package", "",
          "**Alexander (1991), the underarm throw**: two segments driven by shoulder and elbow "
          "torque generators with Hill's torque-velocity relation; the shoulder maximal from the "
          "start, the elbow locked straight and then maximal after a delay. The paper itself, and so "
          "its own printed numbers, were not available here. Its parameters and a documented result "
          "were found in public course code that re-implements it. Source: " + ALEXANDER_SOURCE
          + ". What is reproduced is that code's documented result, not a number read in Alexander "
          "(1991). Chowdhary & Challis (2001, J Theor Biol 211:39-53) and Herring & Chapman (1992) "
          "were looked for too; their parameters and results were not found in public text, so they "
          "were not rebuilt.", "",
          "| parameter | value (dimensionless) |", "|---|---|"]
    for k, lab in (("l_ua", "upper-arm length (s)"), ("l_fa", "forearm length, shoulder to ball (s)"),
                   ("r_ua", "upper-arm point mass at (s)"), ("r_fa", "forearm point mass at (s)"),
                   ("m_ua", "upper-arm mass (M)"), ("m_fa", "forearm mass (M)"),
                   ("m_ball", "ball mass (M)"), ("T_max", "isometric torque, both joints (M g s)"),
                   ("w_max", "maximal angular velocity, both joints (sqrt(g/s))"),
                   ("G", "Hill curvature"), ("t_max", "simulated time (sqrt(s/g))")):
        L.append(f"| {lab} | {ALEXANDER[k]:g} |")
    L += ["", "Segments are point masses (no moments of inertia), gravity is neglected, the throw "
          "starts straight and at rest (both angles 0), the ball speed is the maximum before the "
          "shoulder reaches 180 deg. Rebuilt: `Chain` of two point-mass segments with the ball as a "
          "`PointMass`, g = 0; `TorqueGenerator`s with `activation='direct'` (instant, as in the "
          "model), tau_iso = 0.7, w_max = 8, G = 3, eccentric plateau 1 (no eccentric gain) and "
          "absent negative generators (1e-9); the lock by `simulate(..., locked={'elbow': d})`; "
          "release by the rule above with terminal alpha <= pi; d by the code's 30-point sweep on "
          "[0.02, 1] and Brent.", "",
          "| | optimal delay (sqrt(s/g)) | ball speed (sqrt(g s)) | in m/s (s = 0.44 m) | vs documented |",
          "|---|---|---|---|---|",
          f"| documented (course code) | not stated | {ALEXANDER_DOCUMENTED['delay']} | "
          f"{ALEXANDER_DOCUMENTED['delay'] * vu:.2f} | - |",
          f"| exact port of its equations (scipy, sharp curve) | {a['delay_reference']:.4f} | "
          f"{a['speed_reference']:.5f} | {a['speed_reference'] * vu:.2f} | "
          f"{100 * a['rel_diff_reference_vs_documented']:+.2f} % |",
          f"| rebuilt with the package (default smoothing 0.01, lock) | {a['delay_package']:.4f} | "
          f"{a['speed_package']:.5f} | {a['speed_package'] * vu:.2f} | "
          f"{100 * a['rel_diff_package_vs_documented']:+.2f} % |",
          f"| rebuilt with the package, smoothing 0.001 | {a['delay_package_smoothing_0.001']:.4f} | "
          f"{a['speed_package_smoothing_0.001']:.5f} | {a['speed_package_smoothing_0.001'] * vu:.2f} | "
          f"{100 * a['rel_diff_package_smoothing_0.001_vs_documented']:+.2f} % |",
          f"| the package's optimiser, both torques free | free time {a['optimised_horizon']:.3f} | "
          f"{a['optimised_speed']:.4f} ({a['optimised_status']}) | {a['optimised_speed'] * vu:.2f} | "
          f"{100 * (a['optimised_speed'] / ALEXANDER_DOCUMENTED['delay'] - 1):+.1f} % |", "",
          f"The course code's own spline optimisations reached {ALEXANDER_DOCUMENTED['spline_all_range'][0]}-"
          f"{ALEXANDER_DOCUMENTED['spline_all_range'][1]} (10 knots, fmincon); direct collocation with "
          "both torques free " + ("stays" if a.get("optimised_physical", False) else "does not stay")
          + " within the anatomical ranges (the model has none): see 'Physically admissible results' "
          "below for its optimum within them.", "",
          "The exact port reproduces the documented number to "
          f"{abs(a['rel_diff_reference_vs_documented']):.1e} (relative): the parameters and equations "
          "were read right. The package's rebuild differs from it only by the smoothing of the "
          "torque-velocity curve's corner at w_max (docs/actuators.md: at most smoothing x ln 2 of "
          "tau_iso): the shoulder spends most of this throw near its maximal velocity, so the smooth "
          f"curve's small torque there adds {100 * a['rel_diff_package_vs_documented']:+.2f} % at the "
          f"default smoothing 0.01 and {100 * a['rel_diff_package_smoothing_0.001_vs_documented']:+.2f} % "
          "at 0.001 (the difference shrinks in proportion to the smoothing). Tolerances of the test: "
          "1e-4 for the port (the documented value has six digits and came from ode45 at its default "
          "RelTol 1e-3 and fminsearch's TolX 1e-4, which these two agree far better than), 0.25 % for "
          "the package at smoothing 0.001 and 1.5 % at the default smoothing (about 1.3 x the "
          "smoothing, as measured).", ""]
    if share_bounds is not None:  # issue 18: the share as an interval (ocp.tasks.human_share_report)
        L += share_bounds_section(T, share_bounds, share_eps)
    L += counterfactual_sections(T, alex, counterfactual)  # issue 18 (ocp.tasks.counterfactual_report)
    L += list(bounds_lines or [])  # active bounds and their prices (ocp.tasks.bounds_report)
    # conventions and limits
    L += ["## The shoulder's agonist", "",
          "The forward-and-down swing from 170 deg of flexion is shoulder *extension* (with the "
          "subject facing +x, hanging is alpha = 3 pi/2 and forward flexion decreases alpha), so "
          "the shoulder's agonist here is its extensor group "
          f"({acts['shoulder_pos_tau']:.1f} N m isometric for the male arm; the flexors, "
          f"{acts['shoulder_neg_tau']:.1f} N m, oppose the swing). docs/actuators.md gives the "
          "label of every joint's positive generator and the test that checks it.", "",
          "## Limits", "",
          "- Planar: flexion/extension in one sagittal plane; no shoulder internal rotation, "
          "horizontal adduction, pronation or wrist ulnar deviation, which carry much of a real "
          "throw's speed.",
          "- No trunk, pelvis or legs: the shoulder is fixed in space, so none of the whole-body "
          "kinetic chain (stride, trunk rotation) is available; speeds are those of an arm alone.",
          "- Torque generators instead of muscles: one flexor and one extensor per joint, no "
          "biarticular muscles, no tendon elasticity or stretch-shortening storage; a Gaussian "
          "torque-angle relation per generator (the gymnast data set's own parameters); eccentric "
          "torque up to the plateau only.",
          "- Strengths from the population table (docs/actuators.md names each value's source): "
          "isometric strengths from population data or published female/male ratios (about 0.5 at "
          "the shoulder and elbow, 0.62 at the wrist), the wrist from a population model; maximal "
          "velocities, curvatures and eccentric plateaus are the gymnast data set's for both sexes.",
          "- Activation dynamics with typical (not measured) time constants; excitations bounded in "
          "[0, 1], no co-contraction cost.",
          "- The ball is a point mass fixed at the hand (the third metacarpal head), released "
          "instantly.",
          "- The initial posture and the release bounds are choices stated above, not measurements.",
          "", "## Files", "",
          "`strategies.csv` (one row per arm x task x strategy), `trajectories/<case>.csv`, "
          "`energy/<case>.csv`, `delay_search/<group>_<kind>.csv`, `starts/<case>.csv`, "
          "`published_model.csv`, `share_bounds.csv`, `counterfactual_*.csv`, `summary.json`, figures "
          "`answer.png`, `share_bounds.png` and `figures/` (stick figures, controls and torques, "
          "speeds and delay searches, energy flow per group). Columns "
          "and units: docs/human_strike.md."]
    path.write_text("\n".join(L) + "\n")
