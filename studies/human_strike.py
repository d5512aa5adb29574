"""The human strike: whip or control, for a human arm with muscle-like limits.

A forward (+x) strike in the sagittal plane with a de Leva (1996) arm, male and female,
driven at every joint by Hill-type torque generators with activation dynamics and the
package's default (published) strengths, within the AAOS ranges of motion, gravity on.
Two tasks: the hand's forward velocity at release, and the forward velocity of a
0.145 kg ball held in the hand. Four strategies, each at its optimum:

1. ``free_whip``: shoulder agonists fully excited from t = 0, distal muscles relaxed
   (forward simulation);
2. ``delay``: shoulder agonists from t = 0, the distal joint(s) locked until a delay d and
   their agonists fully excited from d; d by a grid and ``scipy.optimize.minimize_scalar``
   over forward simulations; ``simultaneous`` (d = 0, no lock) is its baseline;
3. ``optimised``: excitations free (activation dynamics), seeded multi-start of direct
   collocation, verified by CVODES re-simulation;
4. the same four with ideal torque sources at the isometric strengths (``*_ideal``): no
   torque-velocity limit, instant activation -- what the muscle properties cost.

Every strategy is evaluated with the same release rule (the release time within the
bounds that maximises the objective, with the upper arm not past the forward horizontal
and the joints within their ranges of motion up to release; the optimiser's free final
time is that rule). For each strategy the forearm's (and hand's) energy is split into the
energy arriving through the joint force from the segment above (the whip) and the
distal muscles' own work (control). A published optimal-throwing model, Alexander's
(1991) underarm throw with torque-velocity-limited joints, is rebuilt with the package.

Usage::

    python studies/human_strike.py [--out DIR] [--quick | --thorough] [--starts K] [--seed S]
                                   [--activation {dynamics,drive_smoothed}]
                                   [--window-start {cold,warm}]
                                   [--workers W] [--segments {auto,2,3,2+3}]
                                   [--share-eps EPS] [--share-segments {2,3,2+3}]

Outputs (atomically, in ``--out``, default ``results/human_strike/``, or
``results/quick/human_strike/`` with ``--quick``): ``strategies.csv``,
``trajectories/<case>.csv``, ``energy/<case>.csv``, ``delay_search/<group>.csv``,
``starts/<case>.csv``, ``published_model.csv``, ``counterfactual_{contributions,factorial,
effects}.csv`` (the shoulder optimised with the elbow relaxed or locked; actuator features one
at a time), ``share_bounds.csv`` (every optimum's whip share as ``[low, high]`` over the strikes
within ``--share-eps`` of its speed, both splits, run in the worker pools while the published
model and the counterfactuals run here), figures (PNG, ``share_bounds.png`` among them),
``summary.json``, ``report.md`` and ``timings.json`` (the run's wall and solve times, the only
file that differs between two runs; docs/human_strike.md). Exit status 0, 2 on a usage error
(for instance an unwritable ``--out``, found before any computing), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the study writes PNG files
import pandas as pd

from ocp.analysis import energy_split, strike_timing
from ocp.errors import FieldError
from ocp.figures.parallel import draw_figures
from ocp.figures.plotting import torque_histories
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
from ocp.model import DE_LEVA_REFERENCE
from ocp.optimal.search import WorkerPool, seed_sequence
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.strategies import Outcome, delay_search, forward_outcome, optimise
from ocp.tasks import human
from ocp.tasks import human_figures as hfig
from ocp.tasks.alexander import alexander_study
from ocp.tasks.bounds_report import human_bounds_section
from ocp.tasks.counterfactual import counterfactual_study
from ocp.tasks.human_config import study_config
from ocp.tasks.human_report import write_report
from ocp.tasks.human_share import (
    DEFAULT_EPS,
    bounds_columns,
    check_eps,
    collect_share_bounds,
    submit_share_bounds,
)
from ocp.timings import Timings

ROOT = Path(__file__).resolve().parents[1]
STUDY = "human_strike"

# --------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default results/human_strike/, or "
                         "results/quick/human_strike/ with --quick)")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true",
                      help="one arm, few starts, coarse mesh (a smoke test, about a minute)")
    mode.add_argument("--thorough", action="store_true",
                      help="N = 50 and 16 starts on every case, smoothed drive form, warm window "
                           "re-solves (docs/human_strike.md; about 800 s of CPU: at least 7 min on two "
                           "free cores)")
    ap.add_argument("--activation", choices=("dynamics", "drive_smoothed"), default=None,
                    help="form of the muscles' activation dynamics, the same model either way: "
                         "'dynamics' (excitations as controls) or 'drive_smoothed' (drives in [0, 1] as "
                         "controls, fewer IPOPT iterations; docs/activation_drive.md); default: "
                         "'dynamics', 'drive_smoothed' with --thorough")
    ap.add_argument("--window-start", choices=("cold", "warm"), default=None,
                    help="how a strike released at its time bound is re-solved with a wider "
                         "release window: 'cold' from the default guess, 'warm' from its own "
                         "optimum (default: 'cold', 'warm' with --thorough)")
    ap.add_argument("--starts", type=int, default=None,
                    help="multi-start starts per problem (default: 10 on two segments, 4 on three; "
                         "16 with --thorough)")
    ap.add_argument("--seed", type=int, default=2026, help="base seed of the multi-starts (>= 0)")
    ap.add_argument("--workers", type=int, default=None,
                    help="parallel processes for the multi-starts (default: all cores)")
    ap.add_argument("--arms", choices=("male", "female", "male+female"), default=None,
                    help="de Leva presets to run (default both; --quick: male)")
    ap.add_argument("--segments", choices=("auto", "2", "3", "2+3"), default="auto",
                    help="arm segments: 2, 3 (with the hand, needs wrist actuators) or both; auto: "
                         "2 (and 3 in a full run when the wrist actuators exist)")
    ap.add_argument("--share-eps", type=float, default=DEFAULT_EPS,
                    help="bound every optimum's whip share over the strikes within this fraction "
                         f"of its speed (default {DEFAULT_EPS}; 0: no bounds)")
    ap.add_argument("--share-segments", choices=("2", "3", "2+3"), default="2",
                    help="the arms whose optima's shares are bounded (default 2: the three-segment "
                         "bounds take minutes)")
    args = ap.parse_args(argv)
    preset = "quick" if args.quick else "thorough" if args.thorough else "full"
    over = {k: v for k, v in (("activation", args.activation), ("window_start", args.window_start))
            if v is not None}
    if args.starts is not None:
        over["starts"] = over["starts_3seg"] = args.starts
    if args.arms is not None:
        over["arms"] = tuple(args.arms.split("+"))
    try:
        cfg = study_config(preset, **over)
    except FieldError as exc:
        ap.error(f"settings: {exc}")
    if args.seed < 0:
        ap.error("--seed must be >= 0")
    if args.workers is not None and args.workers < 1:
        ap.error("--workers must be >= 1")
    try:
        cfg["share_eps"] = check_eps(args.share_eps)
    except FieldError as exc:
        ap.error(f"--share-eps: {exc}")
    cfg["share_segments"] = [int(s) for s in args.share_segments.split("+")]
    wrist = human.wrist_support()
    if args.segments == "auto":
        segments = (2, 3) if (wrist[0] and not args.quick) else (2,)
    else:
        segments = tuple(int(s) for s in args.segments.split("+"))
        if 3 in segments and not wrist[0]:
            ap.error(f"--segments {args.segments}: {wrist[1]}")
    out = args.out or default_output(ROOT, STUDY, args.quick)
    check_output(out, STUDY)  # before any computing: never over files it did not write
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)

    workers = args.workers or os.cpu_count() or 1
    cfg["workers"] = workers
    cfg["segments"] = list(segments)
    log(f"{STUDY}: {preset} run, segments {segments}, {cfg} -> {out}")
    root = seed_sequence(args.seed)
    all_keys = [(s, n, task, kind) for s in human.ARMS for n in (2, 3) for task in human.TASKS
                for kind in human.KINDS]
    cases = [human.make_case(s, n, task, cfg["activation"]) for s in cfg["arms"] for n in segments
             for task in human.TASKS]
    ocps, pools = {}, {}
    outcomes: list[Outcome] = []
    searches = {}
    try:
        for case in cases:
            for kind in human.KINDS:
                outs = [forward_outcome(case, kind, s, 0.0, search_points=cfg["search_points"],
                                        n_out=cfg["n_out"]) for s in ("free_whip", "simultaneous")]
                for o in outs:
                    log(f"  {case.group:<18} {o.name:<13} {o.speed:.3f} m/s at {o.t_release:.4f} s "
                        f"({o.bound})")
                dl = delay_search(case, kind, grid_points=cfg["delay_grid"], maxiter=cfg["delay_maxiter"],
                                  search_points=cfg["search_points"], n_out=cfg["n_out"], log=log)
                searches[(case.group, kind)] = dl.search
                key = (case.n, kind)
                if key not in ocps:
                    ocps[key] = StrikeOCP(n_segments=case.n, N=cfg["N"] if case.n == 2 else cfg["N_3seg"],
                                          actuators=case.problems[kind].actuators)
                    pools[key] = WorkerPool(ocps[key], workers) if workers > 1 else None
                seed = seed_sequence(root, all_keys.index((case.sex, case.n, case.task, kind)))
                sfx = "" if case.n == 2 else "_3seg"
                op = optimise(case, kind, ocps[key], pools[key], n_starts=cfg["starts" + sfx],
                              n_screen=cfg["screen" + sfx], n_verify=cfg["n_verify"],
                              max_N=cfg["max_N"], seed=seed, warm=dl, log=log)
                outcomes += outs + [dl, op]
        t_sb = time.perf_counter()  # the pools bound the shares while Alexander's model runs here
        pending = submit_share_bounds(outcomes, cfg["share_eps"], pools=pools, segments=cfg["share_segments"])
        alex = alexander_study(N=cfg["alex_N"], n_starts=cfg["alex_starts"], n_screen=cfg["screen"],
                               grid_points=cfg["alex_grid"], seed=seed_sequence(root, len(all_keys)),
                               range_starts=cfg["alex_range_starts"], log=log)
        cf = counterfactual_study(cases, outcomes, groups=cfg["cf_groups"], modes=cfg["cf_modes"],
                                  factorial_group=cfg["cf_groups"][0], N=cfg["cf_N"], n_starts=cfg["cf_starts"],
                                  n_screen=cfg["cf_screen"], max_N=cfg["max_N"], fact_N=cfg["fact_N"],
                                  fact_starts=cfg["fact_starts"], fact_screen=cfg["fact_screen"],
                                  seed=seed_sequence(root, len(all_keys) + 1), log=log)
        t_wait = time.perf_counter()
        sbounds = collect_share_bounds(pending, ocps, log=log)
        share_wall = dict(since_submitted=time.perf_counter() - t_sb, waited=time.perf_counter() - t_wait,
                          calls=float(sbounds["wall_time_s"].sum()))
        log(f"share bounds: {len(sbounds)} calls, {share_wall['calls']:.1f} s of calls, "
            f"waited {share_wall['waited']:.1f} s for them after the other work")
    except BaseException:  # Ctrl-C or an error: stop the workers now, not after their running calls
        for p in pools.values():
            if p is not None:
                p.terminate()
        raise
    else:
        for p in pools.values():
            if p is not None:
                p.close()

    order = {(s + ("_ideal" if k == "ideal" else "")): i
             for i, (k, s) in enumerate((k, s) for k in human.KINDS for s in human.STRATEGIES)}
    outcomes.sort(key=lambda o: (cases.index(o.case), order[o.name]))
    rows, frames = [], {}
    for o in outcomes:
        act = o.case.problems[o.kind].actuators
        ef, bud = energy_split(o.traj, act)
        frames[o.label] = ef
        rows.append(human.outcome_row(o, bud, strike_timing(o.traj, act)))
    table = pd.DataFrame(rows)
    why_not = ("not bounded (--share-eps 0)" if cfg["share_eps"] == 0 else
               f"not bounded (--share-segments {args.share_segments})")
    table = bounds_columns(table, sbounds, why_not)
    table = table[[c for c in table.columns if c != "message"] + ["message"]]  # 3-segment columns too
    m_act = human.muscle_actuators("male", 2)
    mv = m_act.unpack(m_act.default_params())
    acts = {"elbow_wmax": mv["elbow.extension.w_max"], "shoulder_pos_tau": mv["shoulder.extension.tau_iso"],
            "shoulder_neg_tau": mv["shoulder.flexion.tau_iso"]}

    t_ab = time.perf_counter()  # active bounds and their prices: one warm re-solve per optimum
    bounds_lines = human_bounds_section(outcomes, ocps, window_start=cfg["window_start"])
    active_wall = time.perf_counter() - t_ab
    log(f"active bounds of {sum(o.result is not None for o in outcomes)} optima in {active_wall:.1f} s")
    log("analysed every strategy; writing")
    with atomic_output_dir(out, study=STUDY, producer="studies/human_strike.py") as tmp:
        for sub in ("trajectories", "energy", "delay_search", "starts", "figures"):
            (tmp / sub).mkdir()
        tm = Timings(tmp)  # solve and wall times: timings.json, apart from the results
        write_csv(table, tmp / "strategies.csv", timings=tm)
        for o in outcomes:
            write_csv(o.traj.to_dataframe(), tmp / "trajectories" / f"{o.label}.csv", max_rows=TRAJECTORY_ROWS)
            write_csv(frames[o.label], tmp / "energy" / f"{o.label}.csv", max_rows=TRAJECTORY_ROWS)
            if o.result is not None:
                write_csv(o.result.starts, tmp / "starts" / f"{o.label}.csv", timings=tm)
        for (g, kind), tab in searches.items():
            write_csv(tab, tmp / "delay_search" / f"{g}_{kind}.csv")
        write_csv(alex["sweep"], tmp / "published_model.csv")
        write_csv(sbounds, tmp / "share_bounds.csv", timings=tm)  # wall_time_s -> timings.json
        tm.add("share_bounds_wall_time_s", share_wall)
        tm.add("active_bounds_wall_time_s", active_wall)
        for name in ("contributions", "factorial", "effects"):  # counterfactuals, factorial
            if cf[name] is not None:
                write_csv(cf[name], tmp / f"counterfactual_{name}.csv", timings=tm)
        dpi = 40 if args.quick else 80
        figs = {"answer.png": lambda: hfig.answer_figure(table),  # drawn, saved and closed one by one
                "share_bounds.png": lambda: hfig.share_bounds_figure(table, sbounds)}
        for case in (cases[:1] if args.quick else cases):  # quick: one group's figures (smoke test)
            outs = [o for o in outcomes if o.case is case]
            g = case.group
            figs[f"figures/sticks_{g}.png"] = lambda o=outs, g=g: hfig.stick_panels(
                o, f"{g}: from rest to release")
            figs[f"figures/controls_{g}.png"] = lambda o=outs, g=g: hfig.controls_figure(
                o, f"{g}: activations and joint torques")
            figs[f"figures/torques_{g}.png"] = lambda o=outs, g=g: torque_histories(
                {x.name: x.traj for x in o}, "free_whip", f"{g}: joint torques")
            figs[f"figures/speeds_{g}.png"] = lambda o=outs, g=g: hfig.speed_figure(
                o, {k: searches[(g, k)] for k in human.KINDS}, f"{g}: forward velocity and delay search")
            figs[f"figures/energy_{g}.png"] = lambda o=outs, g=g: hfig.energy_figure(
                o, frames, f"{g}: energy flow per joint")
        fig_times = draw_figures(figs, tmp, dpi=dpi, workers=workers)  # on both cores
        tm.add("figure_wall_time_s", fig_times)
        log(f"figures written ({len(figs)}): " + ", ".join(f"{k.split('/')[-1]} {v:.1f} s"
                                                          for k, v in fig_times.items()))
        write_report(tmp / "report.md", table, alex, cfg, args.quick, time.perf_counter() - t0, wrist,
                     segments, acts, counterfactual=cf, share_bounds=sbounds, share_eps=cfg["share_eps"],
                     bounds_lines=bounds_lines)
        write_json(tmp / "summary.json", {
            "study": STUDY, "quick": args.quick,
            "settings": cfg,
            "seed": {"base": args.seed, "streams": "SeedSequence(base) child i for the i-th (arm, "
                     "segments, task, actuators) of " + str(all_keys) + "; Alexander's optimiser the "
                     f"child {len(all_keys)}"},
            "three_segments": {"available": wrist[0], "why": wrist[1], "run": 3 in segments},
            "task": {"initial_shoulder_deg": human.SHOULDER0_DEG, "initial_elbow_flexion_rad": human.ELBOW0_RAD,
                     "initial_wrist_extension_rad": human.WRIST0_RAD, "forearm": human.FOREARM,
                     "horizon_s": list(human.HORIZON), "release_alpha_max_rad": human.RELEASE_ALPHA_MAX,
                     "direction": list(human.DIRECTION), "ball_mass_kg": human.BALL_MASS,
                     "a0": "relaxed (0)", "sources": human.TASK_SOURCES},
            "arms": {c.group: {"chain": c.chain.to_dict(),
                               "body_mass_kg": DE_LEVA_REFERENCE[c.sex][0],
                               "height_m": DE_LEVA_REFERENCE[c.sex][1],
                               "problems": {k: p.to_dict() for k, p in c.problems.items()}}
                     for c in cases},
            "actuator_table": human.actuator_table(cfg["arms"], segments),
            "ideal_actuators": {c.group: c.problems["ideal"].actuators.to_dict() for c in cases},
            "solver": next(iter(ocps.values())).solver_settings.to_dict(),
            "meshes": {f"{n}seg_{k}": o.config() for (n, k), o in ocps.items()},
            "verification": dataclasses.asdict(VerifyOptions(max_N=cfg["max_N"])),
            "release_rule": "forward strategies: argmax of the objective over admissible output "
                            "times (horizon bounds, terminal bounds, ranges of motion up to release), "
                            "refined by Brent on state_at; optimiser: free final time",
            "optimised": {o.label: {"status": o.status, "message": o.message,
                                    "verification": o.result.verification,
                                    "search": o.result.search, "settings": o.result.settings}
                          for o in outcomes if o.result is not None},
            "published_model": {k: v for k, v in alex.items() if k != "sweep"},
            "share_bounds": {"eps": cfg["share_eps"], "segments": cfg["share_segments"], "left_out": why_not,
                             "rows": sbounds.drop(columns="wall_time_s").to_dict("records")},
            "literature": human.LITERATURE,
            "versions": versions(),
        }, digits=RESULT_DIGITS, timings=tm)
        tm.add("wall_time_s", time.perf_counter() - t0)
        tm.write()
    log(f"wrote {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    exit_process(run_study(main))
