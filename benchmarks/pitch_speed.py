"""Benchmark: the pitching study's torque-driven pitch from the default guess, old settings beside new.

Both solve the study's pitch as :func:`ocp.tasks.pitching_study.solve_pitch` does (the data's
median pitcher, 9 rotations, free release time; N = 40, Radau degree ``DEGREE``, smoothing
``SMOOTHING``): a first stage with the ranges of motion and the rate guard at the nodes only,
from the default guess, then a second stage with them on the whole motion
(``interior="bernstein"``) warm-started from the first. *Old*: the settings before issue 20
(the second stage from the first's variables only, the barrier parameter from 1e-5).
*New*: ``solve_pitch()`` as it stands (the second stage also starts from the first's
multipliers, IPOPT's ``warm_start_init_point``; ``REFINE_IPOPT``). Every optimum is verified
by :func:`~ocp.tasks.pitching_study.pitch_status` (the CVODES re-simulation within 1 %, the
ranges to 0.005 rad, the rate guard to 1 rad/s on the dense grid).

Prints per variant the iterations of both stages, the wall time (and CPU time,
``time.process_time``: the machine is shared, wall times are noisy) of the whole (the NLP
builds and the verification included), the collocated and the re-simulated release
velocity and the verification; then whether the 2 s target is met and, last,
``ratio new/old = X`` of the wall times.
Run: ``.venv/bin/python benchmarks/pitch_speed.py``
"""

import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

from ocp.spatial.pitch import SpatialPitch  # noqa: E402
from ocp.spatial.pitch_problem import PitchProblem  # noqa: E402
from ocp.tasks import pitching_study as ps  # noqa: E402

TARGET = 2.0  # s, issue 20: the solve from the default guess
#: The study's settings before issue 20.
OLD_FIRST = {"tol": 1e-4}
OLD_REFINE = {"mu_strategy": "monotone", "mu_init": 1e-5, "bound_push": 1e-6, "bound_frac": 1e-6,
              "acceptable_tol": 1e-4, "acceptable_iter": 10}


def timed(f, *args, **kw):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f(*args, **kw)
    return out, time.perf_counter() - t0, time.process_time() - c0


def old(prob):
    """The study's pitch with the old settings, built, solved and verified (one mesh)."""
    first = SpatialPitch(prob.chain, N=ps.DEFAULT_N, degree=ps.DEGREE, smoothing=ps.SMOOTHING, ipopt=OLD_FIRST)
    nlp = SpatialPitch(prob.chain, N=ps.DEFAULT_N, degree=ps.DEGREE, smoothing=ps.SMOOTHING,
                       interior="bernstein", ipopt=OLD_REFINE)
    start = first.solve(prob, verify=False)
    return start, nlp.solve(prob, guess=start.w), first.build_time + nlp.build_time


def new(prob):
    """``solve_pitch()``: the study's current settings."""
    run = ps.solve_pitch(problem=prob)
    return run.first_stage, run.result, run.build_time


def report(name, f):
    (start, res, build), wall, cpu = timed(f, prob)
    ok, why = ps.pitch_status(res)
    c = res.check
    print(f"{name}: {start.iterations} + {res.iterations} = {start.iterations + res.iterations} iterations "
          f"(IPOPT {start.solve_time:.2f} + {res.solve_time:.2f} s wall); in all {wall:.2f} s wall, "
          f"{cpu:.2f} s CPU "
          f"(builds {build:.2f} s wall, and the verification, included)")
    print(f"  first stage {start.status}, collocated {start.release_velocity:.4f} m/s; second {res.status}: "
          f"release velocity collocated {res.release_velocity:.4f} m/s, re-simulated "
          f"{c.release_velocity:.4f} m/s "
          f"({100 * c.relative_difference:.3f} %), ranges {c.rom_violation:.4f} rad, rate guard "
          f"{c.rate_violation:.3f} rad/s: {why}")
    return wall, cpu, ok


prob = PitchProblem()
print(f"settings: degree {ps.DEGREE}, N = {ps.DEFAULT_N}, smoothing {ps.SMOOTHING}; new FIRST_IPOPT "
      f"{ps.FIRST_IPOPT}, REFINE_IPOPT {ps.REFINE_IPOPT}")
# the compiled per-interval functions loaded (or built, once per machine) before timing either
SpatialPitch(prob.chain, N=2, degree=ps.DEGREE)
w_old, c_old, ok_old = report("old", old)
w_new, c_new, ok_new = report("new", new)
print(f"2 s target (new, wall, builds included): {'met' if w_new < TARGET else 'not met'}; "
      f"CPU new/old = {c_new / c_old:.3f}; new verified: {ok_new}, old verified: {ok_old}")
print(f"ratio new/old = {w_new / w_old:.3f}")
