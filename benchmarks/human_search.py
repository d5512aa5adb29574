"""The human study's optimisation section, case by case: wall, CPU and IPOPT iterations.

For each case (arm, segments, task) and kind the study's own steps are run as
``studies/human_strike.py`` runs them: the delay search (its optimum is a start), then
``ocp.strategies.optimise`` (screening, the seeded starts in a two-worker pool, verification
with mesh refinement). Per case it prints the wall time of the delay search and of the
optimisation, the CPU time of the main process and of the pool's workers (from
``/proc/<pid>/stat``, Linux), the IPOPT iterations of every start, the optimum (m/s, CVODES
re-simulation) and the verified mesh, and compares it with a committed ``strategies.csv``.

Usage::

    python benchmarks/human_search.py [--cases male_2seg_hand ...] [--kinds muscle ideal]
        [--activation drive_smoothed] [--N 50] [--N3 50] [--starts 16] [--starts3 16]
        [--screen 150] [--screen3 60] [--max-N 120] [--workers 2]
        [--reference results/human_strike/strategies.csv] [--csv out.csv]
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

import pandas as pd

from ocp.optimal.search import WorkerPool, seed_sequence
from ocp.optimal.strike import StrikeOCP
from ocp.strategies import delay_search, optimise
from ocp.tasks import human

TICK = os.sysconf("SC_CLK_TCK")


def _proc_cpu(pid: int) -> float:
    """User + system CPU seconds of a live process (Linux /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / TICK


def _pool_cpu(pool) -> float:
    procs = (getattr(pool.executor, "_processes", None) or {}).values() if pool else ()
    return sum(_proc_cpu(p.pid) for p in procs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    groups = [f"{s}_{n}seg_{t}" for s in human.ARMS for n in (2, 3) for t in human.TASKS]
    ap.add_argument("--cases", nargs="+", default=groups, choices=groups)
    ap.add_argument("--kinds", nargs="+", default=list(human.KINDS), choices=human.KINDS)
    ap.add_argument("--activation", default="drive_smoothed", choices=human.ACTIVATIONS)
    ap.add_argument("--N", type=int, default=50)
    ap.add_argument("--N3", type=int, default=50)
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--starts3", type=int, default=16)
    ap.add_argument("--screen", type=int, default=150)
    ap.add_argument("--screen3", type=int, default=60)
    ap.add_argument("--n-verify", type=int, default=2)
    ap.add_argument("--max-N", type=int, default=120)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--reference", type=Path, default=None)
    ap.add_argument("--csv", type=Path, default=None)
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # the pools close in `finally`
    ref = pd.read_csv(args.reference) if args.reference else None
    root = seed_sequence(args.seed)
    all_keys = [(s, n, t, k) for s in human.ARMS for n in (2, 3) for t in human.TASKS for k in human.KINDS]
    ocps, pools, rows = {}, {}, []
    print(f"load average at start {os.getloadavg()}", flush=True)
    try:
        for g in args.cases:
            sex, seg, task = g.split("_")
            n = int(seg[0])
            case = human.make_case(sex, n, task, activation=args.activation)
            for kind in args.kinds:
                t0, c0 = time.perf_counter(), time.process_time()
                dl = delay_search(case, kind, grid_points=33, maxiter=20, search_points=601, n_out=1001)
                t_delay = time.perf_counter() - t0
                key = (n, kind)
                if key not in ocps:
                    ocps[key] = StrikeOCP(n_segments=n, N=args.N if n == 2 else args.N3,
                                          actuators=case.problems[kind].actuators)
                    pools[key] = WorkerPool(ocps[key], args.workers) if args.workers > 1 else None
                w0, c1, p0 = time.perf_counter(), time.process_time(), _pool_cpu(pools[key])
                op = optimise(case, kind, ocps[key], pools[key],
                              n_starts=args.starts if n == 2 else args.starts3,
                              n_screen=args.screen if n == 2 else args.screen3, n_verify=args.n_verify,
                              max_N=args.max_N, seed=seed_sequence(root, all_keys.index((sex, n, task, kind))),
                              warm=dl)
                wall = time.perf_counter() - w0
                st = op.result.starts
                best = st["speed"].max()
                row = dict(case=g, kind=kind, activation=args.activation, N0=ocps[key].N, N=op.result.N,
                           starts=len(st), status=op.status, speed=op.speed, t_release=op.t_release,
                           iters_total=int(st["iterations"].sum()),
                           iters_median=float(st["iterations"].median()),
                           solve_s=float(st["solve_time_s"].sum()), delay_wall_s=t_delay,
                           main_cpu_s=time.process_time() - c1, delay_cpu_s=c1 - c0,
                           worker_cpu_s=_pool_cpu(pools[key]) - p0, wall_s=wall,
                           n_at_best=int((abs(st["speed"] - best) < 1e-4 * best).sum()),
                           load1=os.getloadavg()[0])
                if ref is not None:
                    name = "optimised" if kind == "muscle" else "optimised_ideal"
                    r = ref[(ref["group"] == g) & (ref["strategy"] == name)]
                    if len(r):
                        row["ref_speed"] = float(r["speed_forward_m_s"].iloc[0])
                        row["rel_vs_ref"] = op.speed / row["ref_speed"] - 1
                rows.append(row)
                print(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()),
                      flush=True)
    finally:
        for p in pools.values():
            if p is not None:
                p.close()
    table = pd.DataFrame(rows)
    if args.csv:
        table.to_csv(args.csv, index=False)
    print(table.to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
