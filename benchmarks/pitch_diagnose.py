"""Where and why a spatial pitch's optimum fails its re-simulation (issue 20).

Solves ``SpatialPitch(PitchProblem().chain, N, degree, interior=..., smoothing=...)`` from
the default guess once and prints: the verification (:meth:`SpatialPitch.verify`); the
re-simulation's relative release-velocity error when started from the collocated state at
the start of interval ``k`` (where the error is made); the local defect of every interval
(one interval re-simulated from its collocated start node against its end node: the
collocation error); the largest excursions of the collocation polynomials themselves
between the nodes; the torques' sign switches and the nodes at a bound per coordinate.

Usage::

    python -P benchmarks/pitch_diagnose.py [--N 40] [--degree 3] [--smoothing 0]
        [--interior none|midpoints|bernstein]
"""

from __future__ import annotations

import argparse

import numpy as np

from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_nlp import lagrange_basis
from ocp.spatial.pitch_problem import PitchProblem
from ocp.spatial.simulate import simulate_spatial


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=40)
    ap.add_argument("--degree", type=int, default=3)
    ap.add_argument("--interior", choices=("none", "midpoints", "bernstein"), default="none")
    ap.add_argument("--smoothing", type=float, default=0.0)
    a = ap.parse_args(argv)
    prob = PitchProblem()
    ch, nq, names = prob.chain, prob.chain.nq, prob.chain.coordinate_names
    interior = None if a.interior == "none" else a.interior
    nlp = SpatialPitch(ch, N=a.N, degree=a.degree, interior=interior, smoothing=a.smoothing)
    r = nlp.solve(prob)
    c, N, d, T, X = r.check, a.N, a.degree, r.T, r.X
    print(f"N={N} d={d} interior={a.interior} smoothing={a.smoothing}: build {nlp.build_time:.1f} s, "
          f"{r.status} after {r.iterations} iterations in {r.solve_time:.1f} s, T = {T:.4f} s")
    print(f"release velocity {r.release_velocity:.4f} m/s collocated, {c.release_velocity:.4f} re-simulated "
          f"({100 * c.relative_difference:.3g} %); beyond the ranges {c.rom_violation:.3g} rad, "
          f"beyond the rate guard {c.rate_violation:.3g} rad/s")
    h, Xn = T / N, X[::d]
    for k in range(0, N, max(1, N // 10)):
        tr = simulate_spatial(ch, np.linspace(k * h, T, N - k + 1), r.tau[k:], Xn[k][:nq], Xn[k][nq:],
                              per_interval=1)
        v = prob.direction @ tr.point_velocity("ball")[-1]
        rel = 100 * (v - r.release_velocity) / r.release_velocity
        print(f"  re-simulated from interval {k:3d}: {rel:+.4f} %")
    def one_interval(k):
        tr = simulate_spatial(ch, [0, h], r.tau[k], Xn[k][:nq], Xn[k][nq:], per_interval=1)
        return np.concatenate([tr.q[-1], tr.qd[-1]]) - Xn[k + 1]

    loc = np.array([one_interval(k) for k in range(N)])
    worst = np.abs(loc[:, nq:]).max(1)
    print("local defect, largest |rate error| per interval (rad/s):", np.array2string(worst, precision=4))
    L = lagrange_basis(nlp.tau_nodes, np.linspace(0, 1, 41))
    P = np.concatenate([L @ X[k * d:(k + 1) * d + 1] for k in range(N)])
    lo, hi = prob.rom[:, 0], prob.rom[:, 1]
    rom = np.max(np.maximum(lo - P[:, :nq], P[:, :nq] - hi))
    print(f"collocation polynomials between the nodes: {rom:.4g} rad "
          f"beyond the ranges, {np.max(np.abs(P[:, nq:])) - prob.rate_limit:.4g} rad/s beyond the guard")
    for j, n in enumerate(names):
        sw = int((np.diff(np.sign(r.tau[:, j])) != 0).sum())
        at = int(np.sum((X[:, j] - lo[j] < 1e-4) | (hi[j] - X[:, j] < 1e-4)))
        print(f"  {n:20s} torque sign switches {sw:3d}, nodes at a range bound {at:3d}")


if __name__ == "__main__":
    main()
