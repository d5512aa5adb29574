"""The pitching validation study's report (Markdown): the comparison table, what matches and
what does not and why, with every number taken from the comparison table (4 significant
digits, :func:`fmt`) so that the report and ``comparison.csv`` agree."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ocp.tasks.pitching_study import DEGREE, LICENCE_LINE, RATE_TOL, REL_TOL, ROM_TOL, SMOOTHING

__all__ = ["fmt", "comparison_markdown", "write_report", "beyond_data", "physical_lines"]

COLUMNS = ("quantity", "unit", "model_pitch", "muscle_pitch", "arm_only", "planar_arm", "data_q1",
           "data_median", "data_q3", "data_max", "data_column")

#: The units of the quantities whose model values beyond the fastest measured pitch make a
#: model non-physical: the ball speed and the peak angular velocities (the energies follow).
PHYSICAL_UNITS = ("m/s", "rad/s")


def beyond_data(table, col: str) -> list[str]:
    """The speeds and peak rates (units :data:`PHYSICAL_UNITS`) of the model column ``col``
    above the fastest of the measured pitches (``data_max``): an empty list when the model
    stays within what the 411 pitchers did."""
    out = []
    for _, r in table.iterrows():
        m, hi = float(r[col]), float(r["data_max"])
        if r["unit"] in PHYSICAL_UNITS and math.isfinite(m) and math.isfinite(hi) and m > hi:
            out.append(f"{r['quantity']} {fmt(m)} {r['unit']} (fastest pitch {fmt(hi)})")
    return out


def physical_lines(table) -> list[str]:
    """One line per model: physical, or **NON-PHYSICAL** with the speeds and rates beyond
    every measured pitch (:func:`beyond_data`)."""
    lines = []
    for col, name in (("model_pitch", "Pitch"), ("muscle_pitch", "Muscle-driven pitch"),
                      ("arm_only", "Spatial arm with the trunk fixed"), ("planar_arm", "Planar arm")):
        if col not in table or not np.isfinite(table[col].astype(float)).any():
            continue  # not run
        over = beyond_data(table, col)
        lines.append(f"* {name}: " + ("**NON-PHYSICAL**: beyond the fastest of the 411 measured pitches in "
                                      + "; ".join(over) if over else
                                      "not beyond the fastest of the measured pitches in any speed or peak "
                                      "rate (only the upper side is checked: slower than every pitch is "
                                      "possible; the verification is a separate line)") + ".")
    return lines


def fmt(x) -> str:
    """A table number: 4 significant digits, ``n/a`` for NaN."""
    if isinstance(x, str):
        return x
    x = float(x)
    return "n/a" if not math.isfinite(x) else f"{x:.4g}"


def comparison_markdown(table) -> list[str]:
    """The comparison as a Markdown table (the columns of :data:`COLUMNS`)."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for _, r in table.iterrows():
        lines.append("| " + " | ".join(fmt(r[c]) if c not in ("quantity", "unit", "data_column")
                                       else (r[c] or "-") for c in COLUMNS) + " |")
    return lines


#: A peak rate within this fraction of the problem's rate guard is reported as set by it.
GUARD_FRACTION = 0.95


def _verdict(r, col, rate_limit=np.inf) -> str | None:
    m, lo, med, hi = (float(r[c]) for c in (col, "data_q1", "data_median", "data_q3"))
    if r["unit"] not in ("m/s", "rad/s", "J") or not (np.isfinite(m) and np.isfinite(med)):
        return None  # timings and yes/no rows: the order paragraph
    if lo <= m <= hi:
        where = "within the data's quartiles"
    else:
        where = "above the data's upper quartile" if m > hi else "below the data's lower quartile"
    ratio = f", {fmt(m / med)} x the median" if med != 0.0 else ""
    hi_max = float(r["data_max"])
    if np.isfinite(hi_max) and m > hi_max:
        where += (f", beyond the largest of the measured pitches ({fmt(hi_max)}"
                  + (": non-physical)" if r["unit"] in PHYSICAL_UNITS else ")"))
    at_guard = r["unit"] == "rad/s" and GUARD_FRACTION * rate_limit <= m <= rate_limit / GUARD_FRACTION
    over_guard = r["unit"] == "rad/s" and m > rate_limit / GUARD_FRACTION
    guard = (f" (at the {fmt(rate_limit)} rad/s rate guard of the problem, a bound chosen for the "
             "collocation, not measured: the guard, not the model, sets it)" if at_guard else
             f" (above the {fmt(rate_limit)} rad/s rate guard of the problem, which the NLP holds only "
             "where it bounds the motion: the re-simulation left it, see the verification)"
             if over_guard else "")
    return (f"{r['quantity']}: {fmt(m)} {r['unit']} against a median of {fmt(med)} ({fmt(lo)}-{fmt(hi)}): "
            f"{where}{ratio}{guard}")


def _ladder(t, label, arm_status) -> list[str]:
    """The degrees-of-freedom ladder: planar arm (3 rotations), spatial arm on a fixed trunk
    (6), the full pitch (9), each quantity from the comparison table."""
    arm_label = "" if arm_status[0] else " (UNVERIFIED)"

    def row(q, unit):
        return (f"planar arm {fmt(t.loc[q, 'planar_arm'])} {unit}, spatial arm on a fixed trunk "
                f"{fmt(t.loc[q, 'arm_only'])} {unit}{arm_label}, full pitch {fmt(t.loc[q, 'model_pitch'])} "
                f"{unit}{label}; data median {fmt(t.loc[q, 'data_median'])} {unit}")

    return [f"* Ball speed: {row('ball_speed', 'm/s')}. The planar arm has 3 rotations in one plane "
            "(de Leva's 73 kg reference subject, ideal torques at human isometric strengths); the spatial arm "
            "adds the shoulder's elevation plane and axial rotation and pronation (6 rotations, the pitcher's "
            "body and its strength table); the full pitch adds pelvis and trunk rotation and trunk flexion "
            "(9).",
            f"* Shoulder transfer: {row('shoulder_transfer', 'J')}. On a fixed trunk nothing crosses the "
            "shoulder as transfer: all of the arm's energy is generated at its joints "
            f"(shoulder generation: planar {fmt(t.loc['shoulder_generation', 'planar_arm'])} J, spatial arm "
            f"{fmt(t.loc['shoulder_generation', 'arm_only'])} J, full pitch "
            f"{fmt(t.loc['shoulder_generation', 'model_pitch'])} J; data median "
            f"{fmt(t.loc['shoulder_generation', 'data_median'])} J).",
            f"* Elbow transfer: {row('elbow_transfer', 'J')}.",
            f"* Elbow generation: {row('elbow_generation', 'J')}.",
            "* Peak shoulder internal rotation rate: "
            f"{row('peak_shoulder_internal_rotation_velocity', 'rad/s')}"
            " (n/a: the planar arm has no axial rotation).",
            "* The rungs differ in more than rotations (the planar arm's body and strengths), and a finer "
            "ablation (the shoulder's axial rotation alone, pronation alone) is not run.", ""]


def _posture_lines(posture) -> list[str]:
    if not posture:
        return []
    x, y, z = posture["ball_position_m"]
    bounds = ", ".join(posture["at_bounds"]) or "none"
    return [f"* At release (model) the coordinates at a range-of-motion bound (within 1 deg) are: {bounds}; "
            f"the ball is at x = {fmt(x)} m (forward of the mid-hip point; negative: behind it), y = {fmt(y)} "
            "m, "
            f"z = {fmt(z)} m. A coordinate at a bound at release is set by that range "
            "(docs/spatial_strengths.md gives each range's source or marks it assumed), not by the model."]


def _muscle_lines(t, muscle, torque_label: str = "") -> list[str]:
    """The muscle-driven pitch's section: how it was solved, every start, its verification,
    and its numbers beside the torque-driven pitch's (all from the comparison table)."""
    if muscle is None:
        return ["## The muscle-driven pitch", "", "Not run (`--no-muscle`).", ""]
    res, c, best = muscle.result, muscle.result.check, muscle.starts[muscle.best]
    ok = best.verified
    lab = "" if ok else " (UNVERIFIED)"
    form = ("activations as controls, no activation dynamics" if muscle.activation is None else
            f"activation dynamics ({muscle.activation}), drives as controls")
    L = ["## The muscle-driven pitch", "",
         "The same pitcher, bounds of motion, start and objective, the joint torques from two Hill-type "
         "generators per rotation (`ocp.spatial.muscle_torque.MuscleTorque`: peak isometric torque = the "
         "torque-driven pitch's bound in that direction, torque-velocity and torque-angle factors of the "
         f"sourced table, docs/spatial_strengths.md; {form}), solved by the same recipe "
         f"(`ocp.tasks.pitching_muscle.solve_muscle_pitch`: Radau-{muscle.degree}, the controls' jumps "
         f"penalised with weight {muscle.smoothing:g}, the two stages) "
         f"at N = {muscle.N} ({muscle.n_variables} variables, {muscle.n_constraints} "
         f"constraints), "
         + ("from its default guess:" if len(muscle.starts) == 1 else
            f"from {len(muscle.starts)} starts (start 0 the default guess, the others the default guess "
            "towards a seeded perturbed release posture, `--muscle-starts`); the best verified start is "
            "reported:"), ""]
    for r in muscle.starts:
        L.append(f"* start {r.start}{' (reported)' if r.start == best.start else ''}: {r.first_status} after "
                 f"{r.first_iterations} iterations, then {r.status} after {r.iterations}; "
                 f"{fmt(r.release_velocity)} m/s collocated, {fmt(r.resimulated_velocity)} m/s re-simulated: "
                 f"{'verified' if r.verified else 'NOT VERIFIED (' + r.why + ')'}.")
    L += ["", f"* Muscle-driven pitch: **{'verified' if ok else 'NOT VERIFIED'}**"
          f"{'' if ok else ': ' + best.why}. Release at "
          f"{fmt(res.T)} s; relative difference {fmt(c.relative_difference)}, beyond the ranges "
          f"{fmt(c.rom_violation)} rad, beyond the rate guard {fmt(c.rate_violation)} rad/s.", ""]
    if not ok:
        L += ["**Every number of the muscle-driven pitch is UNVERIFIED.**", ""]

    def both(q, unit):
        return (f"muscle-driven {fmt(t.loc[q, 'muscle_pitch'])} {unit}{lab}, torque-driven "
                f"{fmt(t.loc[q, 'model_pitch'])} {unit}{torque_label}, "
                f"data median {fmt(t.loc[q, 'data_median'])} {unit}")

    order = "yes" if t.loc["proximal_to_distal", "muscle_pitch"] == 1 else "no"
    L += [f"* Ball speed: {both('ball_speed', 'm/s')}.",
          *[f"* Peak {name} rate: {both(f'peak_{key}_velocity', 'rad/s')}." for key, name in (
              ("pelvis_rotation", "pelvis rotation"), ("torso_rotation", "torso rotation"),
              ("elbow_extension", "elbow extension"),
              ("shoulder_internal_rotation", "shoulder internal rotation"))],
          "* Order of the peaks (muscle-driven): pelvis "
          f"{fmt(t.loc['time_peak_pelvis_rotation', 'muscle_pitch'])} s, torso "
          f"{fmt(t.loc['time_peak_torso_rotation', 'muscle_pitch'])} s, shoulder internal rotation "
          f"{fmt(t.loc['time_peak_shoulder_internal_rotation', 'muscle_pitch'])} s, elbow extension "
          f"{fmt(t.loc['time_peak_elbow_extension', 'muscle_pitch'])} s: proximal to distal {order}.",
          *[f"* {name}: {both(q, 'J')}." for q, name in (
              ("elbow_transfer", "Elbow transfer (net)"), ("elbow_generation", "Elbow generation"),
              ("shoulder_transfer", "Shoulder transfer (net)"),
              ("shoulder_generation", "Shoulder generation"))],
          "* The generators' torque falls with the joint's shortening speed (zero at its maximal speed) and "
          "with the angle where the table has a torque-angle curve: the speeds the ideal torques reach "
          "cost torque here.", ""]
    return L


def write_report(path, table, run, planar, status, settings: dict, quick: bool, arm=None,
                 arm_status=(False, "not run"), posture: dict | None = None, muscle=None) -> None:
    """Write ``report.md``.

    Parameters
    ----------
    path : path
    table : DataFrame
        :func:`ocp.tasks.pitching_study.comparison_table`.
    run : PitchRun
    planar : StrikeResult
        The planar comparator.
    status : (bool, str)
        :func:`ocp.tasks.pitching_study.pitch_status`.
    settings : dict
        The run's settings (recorded in summary.json): ``N``, ``planar_N``, ...
    quick : bool
    arm : PitchRun, optional
        The pitch with the trunk fixed (:func:`ocp.tasks.pitching_study.arm_only_problem`).
    arm_status : (bool, str)
        Its verification.
    posture : dict, optional
        :func:`ocp.tasks.pitching_study.release_posture` of the pitch.
    muscle : MuscleRun, optional
        The muscle-driven pitch (:func:`ocp.tasks.pitching_muscle.solve_muscle_pitch`); None: not run.
    """
    res, c = run.result, run.result.check
    verified, why = status
    t = table.set_index("quantity")
    label = "" if verified else " (UNVERIFIED)"
    L = ["# Pitching validation: the optimal torque-driven pitch against measured fastballs", ""]
    if quick:
        L += [f"**QUICK RUN** (N = {run.N}: a smoke test of the study's code; its numbers are not results).",
              ""]
    L += [f"**Data licence.** {LICENCE_LINE}", "",
          "## What was solved", "",
          "* **Spatial pitch** (`ocp.spatial.pitch.SpatialPitch(...).solve(PitchProblem())`): the data's "
          "median "
          "pitcher (88.9 kg, 1.854 m; de Leva 1996 segments) on a fixed mid-hip point, 9 rotations (pelvis; "
          "trunk "
          "rotation and flexion; shoulder elevation plane, elevation, axial rotation; elbow flexion, "
          "pronation; "
          "wrist), ideal joint torques within the bounds of "
          "`ocp.spatial.strengths` (each rotation's stronger direction's isometric strength, symmetric; "
          "pelvis and trunk axial rotation **assumed**, the others sourced: docs/spatial_strengths.md) "
          "and its ranges of motion, from rest; maximal forward ball velocity at a free "
          f"release time. Radau-{DEGREE} collocation, N = {run.N} ({run.n_variables} variables, "
          f"{run.n_constraints} constraints), the torques' jumps penalised with weight {SMOOTHING:g}; solved "
          "in two stages: the ranges of motion and the rate guard at the nodes, then (warm-started) on the "
          "whole of every state polynomial (its Bernstein coefficients bounded); IPOPT: "
          + (f"{run.first_stage.status}, {run.first_stage.iterations} iterations, then "
             if getattr(run, "first_stage", None) is not None else "")
          + f"{res.status}, {res.iterations} iterations.",
          "* **Planar arm** (the comparator): the human study's male three-segment arm (de Leva 1996 reference "
          "subject, 73 kg, 1.741 m; `ocp.tasks.human.make_case('male', 3, 'ball')`) throwing the same 0.145 kg "
          "ball forward in the sagittal plane with **ideal torque sources** at its muscles' isometric "
          "strengths "
          "(the problem `'ideal'`: torque-driven like the pitch), trunk fixed, one solve from the default "
          "guess, "
          f"N = {settings['planar_N']} (verification refines up to {settings['planar_max_N']}); "
          f"status: {planar.status}.",
          "* **Spatial arm, trunk fixed** (`arm_only`): the same pitch with the pelvis and the trunk held at "
          "their "
          "start posture (`ocp.tasks.pitching_study.arm_only_problem`: the arm's six rotations, the same "
          "bounds), "
          "the same N: what the pelvis and trunk rotations buy.",
          "* Every model number comes from the CVODES re-simulation of the optimum's torques, not from the "
          "collocation nodes; the energies from `ocp.spatial.joint_power` (planar: "
          "`ocp.analysis.joint_power`): "
          "transfer = joint-force power + the moment's transfer term M . w_proximal, generation/absorption = "
          "the "
          "positive/negative parts of M . (w_distal - w_proximal) (Robertson & Winter 1980), integrated over "
          "the "
          "whole motion (J).", "",
          "## Verification", ""]
    L += [f"* Pitch: **{'verified' if verified else 'NOT VERIFIED'}**: {why}. Release at {fmt(res.T)} s; "
          "forward "
          f"ball velocity {fmt(res.release_velocity)} m/s collocated, {fmt(c.release_velocity)} m/s "
          "re-simulated "
          f"(relative difference {fmt(c.relative_difference)}; tolerance {REL_TOL:g}); largest excursion "
          "beyond the "
          f"ranges of motion {fmt(c.rom_violation)} rad (tolerance {ROM_TOL:g}), beyond the rate guard "
          f"{fmt(c.rate_violation)} rad/s (tolerance {RATE_TOL:g}).",
          f"* Spatial arm with the trunk fixed: **{'verified' if arm_status[0] else 'NOT VERIFIED'}**: "
          f"{arm_status[1]}.",
          f"* Planar arm: **{planar.status}**: {planar.message}", "",
          "Physical (every ball speed and peak angular velocity within those of the measured pitches: "
          "a verified optimum beyond the fastest pitch is an optimum of the model, not a human throw):", "",
          *physical_lines(table), ""]
    for name, r in (("Pitch", run), ("Spatial arm with the trunk fixed", arm)):
        if len(getattr(r, "meshes", ())) > 1:  # refined: every mesh tried and why it failed
            L += [f"* {name}: meshes tried " + "; ".join(
                f"N = {n}: {'verified' if ok else 'failed (' + why + ')'}" for n, ok, why in r.meshes) + "."]
    if any(len(getattr(r, "meshes", ())) > 1 for r in (run, arm)):
        L += [""]
    if not verified:
        L += ["**Every number of the spatial pitch below is UNVERIFIED**: it describes the re-simulated "
              "motion "
              "of torques that are not a verified optimum (it is physical motion of the model, but not the "
              "optimal pitch, and it may leave the ranges of motion).", ""]
    if not arm_status[0]:
        L += ["**The numbers of the spatial arm with the trunk fixed (`arm_only`) are UNVERIFIED too.**", ""]
    if planar.status != "verified":
        L += ["**The planar arm's numbers are unverified too** (its status above).", ""]
    L += ["## Model against data", "",
          "Data: per-pitch quartiles and the largest value (`data_max`) of 411 fastballs by 100 pitchers "
          "(`ocp/tasks/data/pitching_summary.csv`, "
          "the "
          "column `data_column` names its quantity and the source's column). `n/a`: not in the model or not "
          "in the data. The same numbers are in `comparison.csv`. `ball_speed` is the ball's speed |v| at "
          "release, as the data's; the verification lines above quote the velocity along the throwing "
          "direction (the objective), which is smaller when the ball leaves off that direction.", ""]
    L += comparison_markdown(table) + [""]
    L += [f"## What matches and what does not{label}", ""]
    for _, r in table.iterrows():
        v = _verdict(r, "model_pitch", run.problem.rate_limit)
        if v is not None:
            L.append(f"* {v}.")
    L += ["",
          f"* Order of the peaks (model): pelvis {fmt(t.loc['time_peak_pelvis_rotation', 'model_pitch'])} s, "
          "torso "
          f"{fmt(t.loc['time_peak_torso_rotation', 'model_pitch'])} s, shoulder internal rotation "
          f"{fmt(t.loc['time_peak_shoulder_internal_rotation', 'model_pitch'])} s, elbow extension "
          f"{fmt(t.loc['time_peak_elbow_extension', 'model_pitch'])} s: proximal to distal "
          f"{'yes' if t.loc['proximal_to_distal', 'model_pitch'] == 1 else 'no'}. The data's summary times "
          "only "
          "the pelvis and torso peaks (median torso peak "
          f"{fmt(t.loc['time_peak_pelvis_to_peak_torso', 'data_median'])} s after the pelvis's); the timings "
          "of the elbow and shoulder peaks need the data's full signals, which the project does not ship.",
          *_posture_lines(posture),
          "* Transfer: the data's integration convention (net or positive part) is not stated in its summary; "
          "both model values are given. Neither compares one to one: the data integrate from foot plant, when "
          "the body already moves, the model from rest.", "",
          "## Why they differ", "",
          "* **No lower body**: the model stands on a fixed mid-hip point; the stride, the legs' drive and the "
          "pelvis's translation are missing (the pelvis rotation torque stands for the legs). The data's "
          "pelvis-"
          "led sequence starts at foot plant with a moving body; the model starts at rest.",
          "* **The actuator table**: the torque bounds are isometric strengths of single subjects or small "
          "samples (`ocp.spatial.strengths`), the pelvis and trunk axial rotations and several ranges of "
          "motion are assumed, each bound is the stronger direction's (symmetric), "
          "and the rate guard (100 rad/s) "
          "bounds the joint rates: the optimum depends on them. No number here is tuned to the data.",
          "* **Torque-driven**: ideal torque sources with no torque-velocity relation and no activation "
          "dynamics: "
          "a torque can be full at any speed, which favours fast distal joints (the muscle-driven pitch, "
          "its own section below, has a torque-velocity relation and torque-angle curves, but no activation "
          "dynamics).",
          "* **The data's 20 Hz filtering** of the markers lowers measured peak angular velocities (most for "
          "the "
          "fastest, shoulder internal rotation) and smooths the joint powers.",
          "* **Definitions**: the data's joint angles follow the source's conventions (ISB-like joint "
          "coordinate "
          "systems); the model's are its own rotation sequence; the trunk's vertical angular velocity stands "
          "for "
          "the torso rotation velocity.", "",
          *_muscle_lines(t, muscle, label),
          "## What each added degree of freedom buys", ""]
    L += _ladder(t, label, arm_status)
    L += ["## Files", "",
          "`comparison.csv` (this table), `pitch_trajectory.csv` (the re-simulated pitch: t, q, q', torques), "
          "`pitch_joint_power.csv` (its joint powers and segment balances as time series), "
          "`figures/rates.png`, `figures/energy.png`, `figures/pitch_3d.png`, `summary.json` (settings, "
          "parameters, versions, verification), `timings.json` (wall and solve times).", ""]
    Path(path).write_text("\n".join(L))
