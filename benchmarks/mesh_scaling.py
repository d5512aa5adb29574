"""Benchmark: how the solve time of one strike grows with the mesh size N.

Problem: the ``opt_elbow_15`` strike of ``benchmarks/ocp.py`` (maximal distal-CM speed at
T*, |tau_s| <= 30, |tau_e| <= 15 N m, |angular velocity| <= 400 rad/s), with ``--rom`` the
same within the elbow's range of motion; Radau collocation of degree 3, the package's
default IPOPT settings, single start from the forward simulation of the free strike's
torques, for N = 25, 50, 100, 200, 400 intervals.

For each N: the NLP's build time, the solve time (median of ``--repeats`` solves of the built
NLP from the same guess: IPOPT's wall time, nothing else), the iterations and the time per
iteration, and the share of IPOPT's time spent in function evaluations. Then the exponents
``p`` of least-squares fits ``time ~ N**p`` of the solve time and of the time per iteration
(the iteration count depends on the mesh, the cost of an iteration should not grow faster
than the NLP: target p <= 1.1).

Run: ``.venv/bin/python benchmarks/mesh_scaling.py [--repeats 3] [--rom]``
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402

from ocp.model import paper_arm  # noqa: E402
from ocp.optimal.problem import StrikeProblem  # noqa: E402
from ocp.optimal.strike import StrikeOCP  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402

MESHES = (25, 50, 100, 200, 400)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="solves per mesh (median reported)")
    ap.add_argument("--rom", action="store_true", help="with the elbow's range of motion")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    chain = paper_arm()
    x0 = np.array([np.pi / 4, 0.0, 0.0, 0.0])
    T = simulate(chain, np.linspace(0, 1, 1001), [30.0, 0.0], x0[:2]).first("straight")
    prob = StrikeProblem(chain, horizon=T, tau_max=(30, 15), rate_limit=400.0,
                         rom=(0.0, 2.6) if args.rom else None)
    print(f"opt_elbow_15{'_rom' if args.rom else ''}: solve time against mesh size "
          f"(median of {args.repeats})")
    print(f"{'N':>5} {'build s':>8} {'solve s':>9} {'iter':>5} {'ms/iter':>8} {'f-eval %':>8}  status")
    rows = []
    for N in MESHES:
        t0 = time.perf_counter()
        ocp = StrikeOCP(N=N)
        build = time.perf_counter() - t0
        reach, cons, inputs = ocp.formulation(prob)
        nlp = ocp.nlp(N, False, cons, reach)
        w0 = ocp._initial_guess(prob, None, N)
        times, sol = [], None
        for _ in range(args.repeats):
            sol = nlp.solve(w0=w0, **inputs)
            times.append(sol.solve_time)
        st = nlp.solver.stats()
        fev = sum(v for k, v in st.items() if k.startswith("t_wall_nlp"))
        t = statistics.median(times)
        rows.append((N, t, sol.iterations))
        print(f"{N:5d} {build:8.3f} {t:9.4f} {sol.iterations:5d} {1e3 * t / sol.iterations:8.2f} "
              f"{100 * fev / max(sol.solve_time, 1e-12):8.1f}  {sol.status}", flush=True)
    N_, t_, it_ = (np.array(c, float) for c in zip(*rows))
    p_solve = np.polyfit(np.log(N_), np.log(t_), 1)[0]
    p_iter = np.polyfit(np.log(N_), np.log(t_ / it_), 1)[0]
    print(f"fitted exponent of the solve time: {p_solve:.2f} (target <= 1.1; the iteration count "
          f"varies from {int(it_.min())} to {int(it_.max())} with N)")
    print(f"fitted exponent of the time per iteration: {p_iter:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
