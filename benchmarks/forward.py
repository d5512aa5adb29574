"""Benchmark: the paper case over 1 s, ours (CasADi/CVODES) versus scipy DOP853.

Both integrate the paper's free-elbow strike (tau_1 = 30 N m, Table 1) over
[0, 1] s at rtol = atol = 1e-10 with output on 1001 points, in the same
process, interleaved, best of several repeats. Ours includes the assembly of
the full trajectory (accelerations, energies, work, kinematics), but not the
one-off integrator construction, which is cached across calls and printed
separately. The baseline is scipy's DOP853 with a hand-written numpy RHS.

Ours runs the right-hand side, its Jacobian and the trajectory's outputs compiled to C
when a compiler is found (``ocp.codegen``; the first call ever compiles them, later
ones load them from the on-disk cache); the interpreted path (``compiled=False``) is
timed too, for reference. Both give the same numbers.

Run: ``.venv/bin/python benchmarks/forward.py``
"""

import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import paper_rhs  # noqa: E402

from ocp.model import paper_arm  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402

TOL = 1e-10
REPEATS = 7
t = np.linspace(0.0, 1.0, 1001)
chain = paper_arm()
rhs = paper_rhs()


def ours(compiled=None):
    return simulate(chain, t, [30.0, 0.0], [np.pi / 4, 0.0], convention="segment",
                    events=(), rtol=TOL, atol=TOL, compiled=compiled)


def baseline():
    return solve_ivp(rhs, (0.0, 1.0), [np.pi / 4, 0, 0, 0], method="DOP853", t_eval=t,
                     rtol=TOL, atol=TOL)


t0 = time.perf_counter()
r = ours()
first = time.perf_counter() - t0
b = baseline()
kind = "compiled" if r.settings["compiled"] else "interpreted: no C compiler found"
print(f"first call (builds the CVODES integrator, {kind}): {first * 1e3:.1f} ms")
r_int = ours(compiled=False)
print(f"max |q_ours - q_dop853| = {np.abs(r.q - b.y[:2].T).max():.2e} rad; "
      f"compiled vs interpreted: {np.abs(r.q - r_int.q).max():.1e} rad")
best_o, best_i, best_b = np.inf, np.inf, np.inf
for _ in range(REPEATS):
    t0 = time.perf_counter()
    ours()
    best_o = min(best_o, time.perf_counter() - t0)
    t0 = time.perf_counter()
    baseline()
    best_b = min(best_b, time.perf_counter() - t0)
    t0 = time.perf_counter()
    ours(compiled=False)
    best_i = min(best_i, time.perf_counter() - t0)
print(f"ours, interpreted (compiled=False): {best_i * 1e3:.2f} ms")
print(f"ours (CVODES Adams, full trajectory, {'compiled' if r.settings['compiled'] else 'interpreted'}): "
      f"{best_o * 1e3:.2f} ms")
print(f"baseline (scipy DOP853, numpy RHS, {b.nfev} RHS evaluations): {best_b * 1e3:.2f} ms")
print(f"ratio ours/baseline = {best_o / best_b:.3f}")
