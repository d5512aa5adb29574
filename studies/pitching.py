"""The pitching validation study: the optimal torque- and muscle-driven pitches against measured fastballs.

Solves the spatial pitch of the data's median pitcher (``SpatialPitch(...).solve(
PitchProblem())``, 9 rotations, the torque bounds of ocp.spatial.strengths), verifies it by CVODES
re-simulation, and holds it against the median and quartiles of 411 fastballs of The
OpenBiomechanics Project (``ocp/tasks/data/pitching_summary.csv``, CC BY-NC-SA 4.0): ball
speed; peak pelvis, torso, elbow extension and shoulder internal rotation rates, their
timing and order; energy transfer, generation and absorption at the elbow and the
shoulder (joint-power analysis). The same for a planar torque-driven arm (the human
study's male three-segment arm with a ball, ideal torques) to show what the added degrees
of freedom buy. Library: ``ocp.tasks.pitching_study``, ``pitching_report``,
``pitching_figures``; docs/pitching_validation.md.

Usage::

    python studies/pitching.py [--out DIR] [--quick] [--N N] [--muscle-starts K | --no-muscle]

Beside the torque-driven pitch the muscle-driven one (``ocp.tasks.pitching_muscle``: two
Hill-type generators per rotation, activations as controls, the same two-stage recipe) from
``--muscle-starts`` seeded starts (default 1: the default guess), its column ``muscle_pitch``
in the comparison and its section in the report.

Outputs (atomically, in ``--out``, default ``results/pitching/``, or
``results/quick/pitching/`` with ``--quick``): ``report.md``, ``comparison.csv``,
``pitch_trajectory.csv``, ``pitch_joint_power.csv``, ``figures/{rates,energy,pitch_3d}.png``,
``summary.json`` and ``timings.json`` (the run's wall and solve times, apart from the
results). Exit status 0, 2 on a usage error (found before any computing), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the study writes PNG files
import numpy as np
import pandas as pd

from ocp.figures.parallel import draw_figures
from ocp.io import (
    RESULT_DIGITS,
    TRAJECTORY_ROWS,
    atomic_output_dir,
    check_output,
    default_output,
    exit_process,
    run_study,
    versions,
    write_csv,
    write_json,
)
from ocp.spatial.joint_power import spatial_joint_power
from ocp.spatial.pitch_problem import COORDINATES
from ocp.tasks import pitching_figures as pfig
from ocp.tasks import pitching_muscle as pm
from ocp.tasks import pitching_report as pr
from ocp.tasks import pitching_study as ps
from ocp.tasks.pitching_data import load_provenance
from ocp.tasks.pitching_report import write_report
from ocp.timings import Timings

ROOT = Path(__file__).resolve().parents[1]
STUDY = "pitching"

DEFAULTS = {"full": dict(N=ps.DEFAULT_N, max_N=ps.MAX_N, planar_N=ps.PLANAR_N, planar_max_N=ps.PLANAR_MAX_N,
                         per_interval=20, stick_frames=6),
            "quick": dict(N=ps.QUICK_N, max_N=ps.QUICK_N, planar_N=ps.PLANAR_QUICK_N, planar_max_N=64,
                          per_interval=10, stick_frames=5)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default results/pitching/, or results/quick/pitching/ "
                         "with --quick)")
    ap.add_argument("--quick", action="store_true",
                    help=f"coarse meshes (pitch N = {ps.QUICK_N}): a smoke test, its numbers are not results")
    ap.add_argument("--N", type=int, default=None,
                    help=f"control intervals of the pitch (default {ps.DEFAULT_N}; --quick {ps.QUICK_N})")
    ap.add_argument("--muscle-starts", type=int, default=1,
                    help="starts of the muscle-driven pitch (default 1: its default guess; more: seeded "
                         "perturbed guesses, the best verified reported)")
    ap.add_argument("--no-muscle", action="store_true", help="skip the muscle-driven pitch")
    args = ap.parse_args(argv)
    if args.muscle_starts < 1:
        ap.error("--muscle-starts must be >= 1")
    cfg = dict(DEFAULTS["quick" if args.quick else "full"])
    if args.N is not None:
        if args.N < 2:
            ap.error("--N must be >= 2")
        cfg["N"] = args.N
        cfg["max_N"] = max(cfg["max_N"], args.N)
    out = args.out or default_output(ROOT, STUDY, args.quick)
    check_output(out, STUDY)  # before any computing: never over files it did not write
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)

    log(f"{STUDY}: {'quick' if args.quick else 'full'} run, {cfg} -> {out}")
    run = ps.solve_pitch(cfg["N"], per_interval=cfg["per_interval"], max_N=cfg["max_N"])
    res = run.result
    status = ps.pitch_status(res)
    for n, _ok, why in run.meshes[:-1]:
        log(f"pitch N = {n}: {why}; refined")
    log(f"pitch N = {run.N}, degree {ps.DEGREE}: built in {run.build_time:.1f} s; first stage (bounds at the "
        f"nodes) {run.first_stage.status} after {run.first_stage.iterations} iterations in "
        f"{run.first_stage.solve_time:.1f} s; second (bounds on the whole motion) {res.status} after "
        f"{res.iterations} iterations in {res.solve_time:.1f} s; {res.release_velocity:.3f} m/s collocated, "
        f"{res.check.release_velocity:.3f} m/s re-simulated: {status[1]}")
    arm = ps.solve_pitch(cfg["N"], problem=ps.arm_only_problem(run.problem), per_interval=cfg["per_interval"],
                         max_N=cfg["max_N"])
    arm_status = ps.pitch_status(arm.result)
    log(f"arm only (trunk fixed), N = {arm.N}: built in {arm.build_time:.1f} s, {arm.result.status} in "
        f"{arm.result.solve_time:.1f} s; {arm.result.check.release_velocity:.3f} m/s re-simulated: "
        f"{arm_status[1]}")
    muscle, muscle_wall = None, 0.0
    if not args.no_muscle:
        t_m = time.perf_counter()
        muscle = pm.solve_muscle_pitch(cfg["N"], problem=run.problem, starts=args.muscle_starts,
                                       per_interval=cfg["per_interval"], log=log)
        muscle_wall = time.perf_counter() - t_m
        log(f"muscle-driven pitch, N = {muscle.N}: best start {muscle.best} of {len(muscle.starts)}, "
            f"{muscle.result.check.release_velocity:.3f} m/s re-simulated: {muscle.starts[muscle.best].why} "
            f"({muscle_wall:.1f} s)")
    t_planar = time.perf_counter()
    case, planar = ps.solve_planar(cfg["planar_N"], cfg["planar_max_N"])
    planar_wall = time.perf_counter() - t_planar
    log(f"planar arm: {planar.status}, {planar.speed_final:.3f} m/s in {planar_wall:.1f} s")
    table = ps.comparison_table(ps.pitch_quantities(res), ps.planar_quantities(planar),
                                ps.pitch_quantities(arm.result),
                                None if muscle is None else ps.pitch_quantities(muscle.result))
    traj = res.check.trajectory
    names = traj.chain.coordinate_names
    tdf = pd.DataFrame({"t": traj.t, **{f"q_{n}": traj.q[:, i] for i, n in enumerate(names)},
                        **{f"qd_{n}": traj.qd[:, i] for i, n in enumerate(names)},
                        **{f"tau_{n}": traj.tau[:, i] for i, n in enumerate(names)}})
    power = spatial_joint_power(traj)
    with atomic_output_dir(out, study=STUDY, producer="studies/pitching.py") as tmp:
        (tmp / "figures").mkdir()
        tm = Timings(tmp)
        write_csv(table, tmp / "comparison.csv")
        write_csv(tdf, tmp / "pitch_trajectory.csv", max_rows=2 * TRAJECTORY_ROWS)
        write_csv(power, tmp / "pitch_joint_power.csv", max_rows=2 * TRAJECTORY_ROWS)
        label = "spatial pitch" + ("" if status[0] else " (UNVERIFIED)")
        ok = {"model_pitch": status[0], "arm_only": arm_status[0], "planar_arm": planar.status == "verified"}
        figs = {"figures/rates.png": lambda: pfig.rates_figure(table, ok),
                "figures/energy.png": lambda: pfig.energy_figure(table, ok),
                "figures/pitch_3d.png": lambda: pfig.stick_figure_3d(
                    traj, cfg["stick_frames"], f"Re-simulated {label}, N = {run.N}, rest to release")}
        tm.add("figure_wall_time_s", draw_figures(figs, tmp, dpi=50 if args.quick else 90, workers=1))
        posture = ps.release_posture(res, run.problem)
        write_report(tmp / "report.md", table, run, planar, status, cfg, args.quick, arm=arm,
                     arm_status=arm_status, posture=posture, muscle=muscle)
        prob = run.problem
        write_json(tmp / "summary.json", {
            "study": STUDY, "quick": args.quick, "settings": cfg,
            "data": {"source": ps.DATA_SOURCE, "licence_line": ps.LICENCE_LINE,
                     "provenance": load_provenance()},
            "pitch": {"chain": "ocp.spatial.pitch_problem.default_chain(): pitcher(88.9 kg, 1.854 m), "
                               "ball 0.145 kg",
                      "coordinates": list(COORDINATES),
                      "tau_max_N_m": dict(zip(COORDINATES, np.asarray(prob.tau_max).tolist())),
                      "rom_rad": dict(zip(COORDINATES, np.asarray(prob.rom).tolist())),
                      "start_rad": dict(zip(COORDINATES, np.asarray(prob.start).tolist())),
                      "horizon_s": list(prob.horizon), "rate_limit_rad_s": prob.rate_limit,
                      "direction": np.asarray(prob.direction).tolist(),
                      "bounds_source": "ocp.spatial.strengths (docs/spatial_strengths.md)",
                      "N": run.N, "meshes": [list(m) for m in run.meshes], "degree": ps.DEGREE,
                      "smoothing": ps.SMOOTHING, "interior_bounds": "bernstein",
                      "first_stage": {"ipopt_status": run.first_stage.status,
                                      "iterations": run.first_stage.iterations,
                                      "solve_time_s": run.first_stage.solve_time,
                                      "release_velocity_collocated_m_s": run.first_stage.release_velocity},
                      "n_variables": run.n_variables,
                      "n_constraints": run.n_constraints,
                      "ipopt_status": res.status, "iterations": res.iterations, "release_time_s": res.T,
                      "release_velocity_collocated_m_s": res.release_velocity,
                      "release_velocity_resimulated_m_s": res.check.release_velocity,
                      "relative_difference": res.check.relative_difference,
                      "rom_violation_rad": res.check.rom_violation,
                      "rate_violation_rad_s": res.check.rate_violation,
                      "verified": status[0], "verification": status[1], "release_posture": posture,
                      "tolerances": {"relative": ps.REL_TOL, "rom_rad": ps.ROM_TOL, "rate_rad_s": ps.RATE_TOL},
                      "solve_time_s": res.solve_time, "build_time_s": run.build_time},
            "arm_only": {"chain": "ocp.tasks.pitching_study.fixed_trunk_chain: the pitcher's arm with the "
                                  "pelvis and trunk held at their start posture",
                         "N": arm.N, "meshes": [list(m) for m in arm.meshes],
                         "ipopt_status": arm.result.status, "iterations": arm.result.iterations,
                         "release_time_s": arm.result.T,
                         "release_velocity_collocated_m_s": arm.result.release_velocity,
                         "release_velocity_resimulated_m_s": arm.result.check.release_velocity,
                         "relative_difference": arm.result.check.relative_difference,
                         "rom_violation_rad": arm.result.check.rom_violation,
                         "rate_violation_rad_s": arm.result.check.rate_violation,
                         "verified": arm_status[0], "verification": arm_status[1],
                         "solve_time_s": arm.result.solve_time, "build_time_s": arm.build_time},
            "muscle_pitch": None if muscle is None else {
                "torque_model": "ocp.spatial.muscle_torque.MuscleTorque() (activations as controls)",
                "N": muscle.N, "degree": muscle.degree, "smoothing": muscle.smoothing,
                "first_ipopt": pm.MUSCLE_FIRST_IPOPT, "interior_bounds": "bernstein",
                "seed": pm.MUSCLE_SEED, "release_sigma_rad": pm.RELEASE_SIGMA,
                "n_variables": muscle.n_variables, "n_constraints": muscle.n_constraints,
                "best_start": muscle.best,
                "starts": [{k: v for k, v in r.as_dict().items() if k not in ("wall_s", "cpu_s")}
                           for r in muscle.starts],
                "release_time_s": muscle.result.T,
                "release_velocity_collocated_m_s": muscle.result.release_velocity,
                "release_velocity_resimulated_m_s": muscle.result.check.release_velocity,
                "relative_difference": muscle.result.check.relative_difference,
                "rom_violation_rad": muscle.result.check.rom_violation,
                "rate_violation_rad_s": muscle.result.check.rate_violation,
                "verified": muscle.verified, "verification": muscle.starts[muscle.best].why,
                "build_time_s": muscle.build_time},
            "planar_arm": {"case": case.group, "actuators": "ideal (isometric strengths)",
                           "status": planar.status, "message": planar.message,
                           "verification": planar.verification, "problem": case.problems["ideal"].to_dict()},
            "physical": {col: {"physical": not pr.beyond_data(table, col),
                               "beyond_fastest_pitch": pr.beyond_data(table, col)}
                         for col in ("model_pitch", "muscle_pitch", "arm_only", "planar_arm")
                         if col != "muscle_pitch" or muscle is not None},
            "versions": versions(),
        }, digits=RESULT_DIGITS, timings=tm)
        tm.add("planar_wall_time_s", planar_wall)
        tm.add("muscle_wall_time_s", muscle_wall)
        if muscle is not None:  # each start's guess, two stages and re-simulation, s
            tm.add("muscle_starts_wall_s", [r.wall_s for r in muscle.starts])
            tm.add("muscle_starts_cpu_s", [r.cpu_s for r in muscle.starts])
        tm.add("wall_time_s", time.perf_counter() - t0)
        tm.write()
    log(f"wrote {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    exit_process(run_study(main))
