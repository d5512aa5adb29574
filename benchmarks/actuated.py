"""Benchmark: single-start solve times of torque-driven and muscle-driven strikes.

Four strike OCPs, each on N = 50 intervals, Radau collocation of degree 3, IPOPT
with exact Hessian (the package's default settings), single start from the
package's default guess (the forward simulation of the first control at its
upper bound, every other control at its lower bound):

(a) ``2seg torque``: today's two-segment torque-driven strike: the paper's arm,
    horizon 0.356 s, ``tau_max = (30, 15)`` N m, maximal distal-CM speed;
(b) ``2seg activation``: the de Leva male arm (2 segments) driven by
    ``default_arm_actuators(activation="direct")`` (activations are the controls);
(c) ``2seg dynamics``: the same with activation dynamics (excitations are the
    controls, activations are states);
(d) ``3seg dynamics``: the three-segment de Leva arm (upper arm, forearm, hand)
    with ``default_arm_actuators(segments=3)``: activation dynamics at the
    shoulder, elbow and wrist.

(b)-(d) maximise the hand's speed at the fixed final time 0.25 s from rest at
``q = (pi/4, 0.5[, 0.5])`` rad, with the ranges of motion of
``ocp.model.human_rom`` (elbow 0..150 deg; wrist -70..80 deg, forearm supinated).

Build (``StrikeOCP(...)``, which builds the NLP) and solve are timed apart. Each
solve runs ``--repeats`` times with ``verify=False`` (IPOPT's own wall time,
without the guess's forward simulation) and the median is reported, the machine
being shared and noisy; then one verified solve reports the status. IPOPT's
iteration cap is raised from the package's 500 to 3000 for every case (it changes
nothing for a run that converges sooner): (d) needs about 750 iterations from this
guess. The last line is ``ratio 3seg_dynamics/2seg_torque per iteration = X``, the
time per IPOPT iteration of (d) over that of (a).

Run: ``.venv/bin/python benchmarks/actuated.py [--repeats 3]``
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402

from ocp.actuators import default_arm_actuators  # noqa: E402
from ocp.model import de_leva_arm, human_rom, paper_arm  # noqa: E402
from ocp.optimal.problem import StrikeProblem  # noqa: E402
from ocp.optimal.strike import StrikeOCP  # noqa: E402

N = 50
HORIZON = 0.25  # s, the muscle-driven strikes' fixed final time
MAX_ITER = 3000
TARGET_3SEG = 0.5  # s


def cases():
    """(name, StrikeOCP constructor arguments, problem) of the four benchmarks."""
    act_direct = default_arm_actuators(activation="direct")
    act_dyn = default_arm_actuators(activation="dynamics")
    act_3 = default_arm_actuators(segments=3, activation="dynamics")
    rom2 = {"elbow": human_rom(2)[1]}
    rom3 = dict(zip(("elbow", "wrist"), human_rom(3)[1:]))
    x02, x03 = (np.pi / 4, 0.5, 0.0, 0.0), (np.pi / 4, 0.5, 0.5, 0.0, 0.0, 0.0)
    return [
        ("2seg torque", dict(n_segments=2),
         StrikeProblem(paper_arm(), horizon=0.356, tau_max=(30.0, 15.0))),
        ("2seg activation", dict(n_segments=2, actuators=act_direct),
         StrikeProblem(de_leva_arm(), horizon=HORIZON, actuators=act_direct, objective="hand_speed",
                       x0=x02, rom=rom2)),
        ("2seg dynamics", dict(n_segments=2, actuators=act_dyn),
         StrikeProblem(de_leva_arm(), horizon=HORIZON, actuators=act_dyn, objective="hand_speed",
                       x0=x02, rom=rom2)),
        ("3seg dynamics", dict(n_segments=3, actuators=act_3),
         StrikeProblem(de_leva_arm(segments=3), horizon=HORIZON, actuators=act_3,
                       objective="hand_speed", x0=x03, rom=rom3)),
    ]


def run(name, kwargs, prob, repeats):
    t0 = time.perf_counter()
    ocp = StrikeOCP(N=N, roots="radau", degree=3, solver_options={"max_iter": MAX_ITER}, **kwargs)
    build = time.perf_counter() - t0
    nlp = ocp.nlp(N)
    times, iters, walls, speeds, statuses = [], [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = ocp.solve(prob, verify=False)
        walls.append(time.perf_counter() - t0)
        times.append(r.solve_time)
        iters.append(r.iterations)
        speeds.append(r.speed_final)
        statuses.append(r.solver_status)
    t0 = time.perf_counter()
    v = ocp.solve(prob)
    verified_wall = time.perf_counter() - t0
    solve = statistics.median(times)
    it = int(statistics.median(iters))
    return dict(name=name, N=N, variables=nlp.layout.size, build=build, iterations=it,
                iterations_all=iters, solve=solve, solve_all=times, per_iter=solve / max(it, 1),
                guess=statistics.median(w - s for w, s in zip(walls, times)), speed=speeds[0],
                ipopt=statuses[0], same=len(set(iters)) == 1 and len(set(statuses)) == 1,
                status=v.status, verified_N=v.N, verified_wall=verified_wall,
                verified_speed=v.speed_final, message=v.message)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="solves per case (median reported)")
    args = ap.parse_args()
    print(f"N = {N}, Radau degree 3, IPOPT exact Hessian, max_iter {MAX_ITER}, median of "
          f"{args.repeats} single-start solves (verify=False); load average at start "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    rows = [run(name, kw, prob, args.repeats) for name, kw, prob in cases()]
    head = (f"{'problem':<16} {'N':>3} {'variables':>9} {'build s':>8} {'iterations':>10} "
            f"{'solve s':>9} {'ms/iter':>8} {'guess s':>8} {'speed m/s':>9}  IPOPT")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['name']:<16} {r['N']:>3} {r['variables']:>9} {r['build']:>8.3f} {r['iterations']:>10} "
              f"{r['solve']:>9.3f} {1e3 * r['per_iter']:>8.2f} {r['guess']:>8.3f} {r['speed']:>9.3f}  "
              f"{r['ipopt']}{'' if r['same'] else ' (runs differ!)'}")
    print("solve times of the repeats (s): " + "; ".join(
        f"{r['name']}: " + ", ".join(f"{t:.3f}" for t in r["solve_all"]) for r in rows))
    print("verified runs (default VerifyOptions: re-simulation, mesh refined while it fails):")
    for r in rows:
        print(f"  {r['name']:<16} status {r['status']}, final N = {r['verified_N']}, speed "
              f"{r['verified_speed']:.3f} m/s, wall {r['verified_wall']:.2f} s")
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    d = next(r for r in rows if r["name"] == "3seg dynamics")
    a = next(r for r in rows if r["name"] == "2seg torque")
    ok = d["solve"] <= TARGET_3SEG
    print(f"three-segment solve <= {TARGET_3SEG} s: {'yes' if ok else 'no'} (median {d['solve']:.3f} s, "
          f"{d['iterations']} iterations)")
    print(f"ratio 3seg_dynamics/2seg_torque per iteration = {d['per_iter'] / a['per_iter']:.2f}")


if __name__ == "__main__":
    main()
