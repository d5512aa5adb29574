"""Search quality: a thorough multi-start against the study's default strategy.

For every optimised canonical scenario, runs a thorough search (many seeded
starts on a finer search mesh, heavy screening) and prints the best verified
distal CM speed beside the default search of ``studies/free_vs_optimal.py``
(read from its ``scenarios.csv``), with the shortfall in percent.

It also serves to check the default strategy against a search of another
shape (more switches, more levels, another seed, another mesh).

Run: ``.venv/bin/python benchmarks/search_quality.py [--starts 150] [--N 100] [--workers 2]``
"""

import argparse
import json
import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ocp.model import paper_arm  # noqa: E402
from ocp.optimal.search import WorkerPool, multistart  # noqa: E402
from ocp.optimal.strike import StrikeOCP  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402
from ocp.tasks.scenarios import PAPER_X0, canonical_scenarios  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

ap = argparse.ArgumentParser()
ap.add_argument("--starts", type=int, default=150)
ap.add_argument("--screen", type=int, default=1500)
ap.add_argument("--N", type=int, default=100)
ap.add_argument("--seed", type=int, default=12345)
ap.add_argument("--only", default="")
ap.add_argument("--out", type=Path, default=None, help="write the thorough values as JSON")
ap.add_argument("--switches", type=int, default=6, help="most switches of bang-bang starts")
ap.add_argument("--levels", type=int, default=10, help="most levels of random starts")
ap.add_argument("--workers", type=int, default=1)
args = ap.parse_args()

chain = paper_arm()
free = simulate(chain, np.linspace(0, 1, 1001), [30.0, 0.0], PAPER_X0[:2], events=("straight",))
T = free.first("straight")
ocp = StrikeOCP(N=args.N)
pool = WorkerPool(ocp, args.workers) if args.workers > 1 else None
study = ROOT / "results" / "free_vs_optimal" / "scenarios.csv"
ours = pd.read_csv(study).set_index("scenario") if study.exists() else None
rows = {}
for sc in canonical_scenarios(contact=False):
    if sc.kind != "optimal" or (args.only and args.only not in sc.name):
        continue
    t0 = time.perf_counter()
    r = multistart(ocp, sc.problem(chain, T, rate_limit=400.0), n_starts=args.starts,
                   n_screen=args.screen, seed=args.seed, n_verify=6,
                   progress=True, label=sc.name, pool=pool, max_switches=args.switches,
                   max_levels=args.levels)
    mine = float(ours.loc[sc.name, "cm_speed_final"]) if ours is not None and sc.name in ours.index else np.nan
    rows[sc.name] = {"thorough": r.cm_speed_final, "passed": r.success,
                     "study": mine, "time_s": time.perf_counter() - t0}
    print(f"{sc.name:<22} thorough {r.cm_speed_final:8.3f} m/s (verified {r.success}, "
          f"N = {r.N})  study {mine:8.3f} m/s  shortfall {100 * (1 - mine / r.cm_speed_final):+.2f} %",
          flush=True)
if pool is not None:
    pool.close()
if args.out:
    args.out.write_text(json.dumps(rows, indent=2))
sys.exit(0)
