"""Benchmark: the torque-driven and the muscle-driven spatial pitch, side by side in one process.

Both on the default :class:`~ocp.spatial.pitch_problem.PitchProblem` (the data's median
pitcher, 9 rotations, the sourced strengths) at the study's mesh (``N = 40``, free release
time), each by its study recipe, from its default guess, verified by re-simulation
(:func:`ocp.tasks.pitching_study.pitch_status`: IPOPT converged, the release velocity within
1 %, the ranges of motion to 0.005 rad and the rate guard to 1 rad/s on the dense grid):

* torque-driven: :func:`ocp.tasks.pitching_study.solve_pitch` (ideal torques, degree 4,
  smoothing, two stages: bounds at the nodes, then on the whole motion);
* muscle-driven: :func:`ocp.tasks.pitching_muscle.solve_muscle_pitch` (``MuscleTorque()``, two
  Hill-type generators per rotation, activations as controls; the same two stages with the
  muscle recipe's degree and smoothing) from ``STARTS`` seeded starts (start 0 the default
  guess);
* muscle-driven with activation dynamics (``activation="drive_smoothed"``): the same recipe from
  its default guess, then warm-started from the activations-as-controls optimum
  (:func:`ocp.spatial.pitch_guess.guess_from_stateless`).

Prints, per model and start, the iterations of both stages, the wall and CPU time (guess, both
stages and the re-simulation; ``time.process_time``), the collocated and re-simulated release
velocities and the verification; then the planar three-segment arm driven by activations and
with activation dynamics (N = 50, unverified, as in benchmarks/actuated.py); the ratios of the
wall times; the last line is issue 20's target: the muscle-driven pitch verified at N = 40 in
under 30 s of wall time from its default guess (start 0).
Run: ``.venv/bin/python benchmarks/pitch_muscle.py [N] [STARTS]``
"""

import os
import sys
import time
from pathlib import Path

# benchmarks/ocp.py would shadow the package: keep this folder off the import path
_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402

from ocp.actuators import default_arm_actuators  # noqa: E402
from ocp.model import de_leva_arm, human_rom  # noqa: E402
from ocp.optimal.problem import StrikeProblem  # noqa: E402
from ocp.optimal.strike import StrikeOCP  # noqa: E402
from ocp.spatial.pitch_guess import guess_from_stateless  # noqa: E402
from ocp.spatial.pitch_problem import PitchProblem  # noqa: E402
from ocp.tasks import pitching_muscle as pm  # noqa: E402
from ocp.tasks import pitching_study as ps  # noqa: E402

TARGET = 30.0  # s, the muscle-driven solve from its default guess, verified (issue 20)
N = int(sys.argv[1]) if len(sys.argv) > 1 else 40
STARTS = int(sys.argv[2]) if len(sys.argv) > 2 else 3

prob = PitchProblem()
print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
c0, t0 = time.process_time(), time.perf_counter()
run = ps.solve_pitch(N, problem=prob)
tw, tc = time.perf_counter() - t0, time.process_time() - c0
ok, why = ps.pitch_status(run.result)
r = run.result
torque_wall = tw - run.build_time
print(f"torque-driven pitch (N = {N}, degree {ps.DEGREE}, {run.n_variables} variables): "
      f"build {run.build_time:.2f} s; {run.first_stage.iterations} + {r.iterations} iterations, "
      f"{torque_wall:.2f} s wall / {tc:.2f} s CPU (guess, stages, re-simulation); "
      f"{r.release_velocity:.3f} m/s collocated, {r.check.release_velocity:.3f} re-simulated: {why}")


def show(name, mrun):
    print(f"{name} (N = {mrun.N}, degree {mrun.degree}, smoothing {mrun.smoothing:g}, "
          f"{mrun.n_variables} variables): build {mrun.build_time:.2f} s")
    for s in mrun.starts:
        print(f"  start {s.start} (seed {s.seed}): {s.first_iterations} + {s.iterations} iterations "
              f"({s.status}), {s.wall_s:.2f} s wall / {s.cpu_s:.2f} s CPU; "
              f"{s.release_velocity:.3f} m/s collocated, {s.resimulated_velocity:.3f} re-simulated: {s.why}")
    b = mrun.starts[mrun.best]
    print(f"  best verified: start {b.start}, {b.release_velocity:.3f} m/s" if mrun.verified else
          "  no start verified")


muscle = pm.solve_muscle_pitch(N, problem=prob, starts=STARTS)
show("muscle-driven pitch, activations as controls", muscle)
act = pm.solve_muscle_pitch(N, problem=prob, activation="drive_smoothed")
show("muscle-driven pitch with activation dynamics (drive_smoothed)", act)
mp = pm.MusclePitch(prob.chain, N=N, activation="drive_smoothed")
first, warm, wall, cpu = mp.solve(prob, guess_from_stateless(mp.first, prob, muscle.result))
wok, wwhy = ps.pitch_status(warm)
print(f"  warm-started from the activations-as-controls optimum: {first.iterations} + {warm.iterations} "
      f"iterations, {wall:.2f} s wall / {cpu:.2f} s CPU; {warm.release_velocity:.3f} m/s collocated, "
      f"{warm.check.release_velocity:.3f} re-simulated: {wwhy}")

# the planar arm beside it: the three-segment de Leva arm, activations as controls and with the
# smoothed drive form of activation dynamics, maximal hand speed at 0.25 s (benchmarks/actuated.py)
pwalls = {}
for name, mode, what in (("muscle", "direct", "activations as controls"),
                         ("activation", "drive_smoothed", "activation dynamics (drive_smoothed)")):
    acts = default_arm_actuators(segments=3, activation=mode)
    planar = StrikeOCP(n_segments=3, N=50, roots="radau", degree=3, actuators=acts)
    pp = StrikeProblem(de_leva_arm(segments=3), horizon=0.25, actuators=acts, objective="hand_speed",
                       x0=(np.pi / 4, 0.5, 0.5, 0.0, 0.0, 0.0),
                       rom=dict(zip(("elbow", "wrist"), human_rom(3)[1:])))
    w0 = planar._initial_guess(pp, None, planar.N)
    c0, t0 = time.process_time(), time.perf_counter()
    rp = planar.solve(pp, guess=w0, verify=False)
    pwalls[name], pcpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"planar 3-segment arm, {what} (N = 50): solve {pwalls[name]:.2f} s wall / {pcpu:.2f} s CPU, "
          f"{rp.iterations} iterations, {rp.solver_status}, hand speed {rp.speed_final:.3f} m/s")
s0, a0 = muscle.starts[0], act.starts[0]
print(f"ratio muscle pitch / planar muscle arm = {s0.wall_s / pwalls['muscle']:.1f}")
print(f"ratio activation pitch / planar activation arm = {a0.wall_s / pwalls['activation']:.1f}")
print(f"ratio activation/muscle = {a0.wall_s / s0.wall_s:.2f}")
print(f"ratio muscle/torque = {s0.wall_s / torque_wall:.2f}")
met = s0.verified and s0.wall_s < TARGET
print(f"muscle-driven pitch verified from its default guess in < {TARGET:g} s wall: "
      f"{'met' if met else 'not met'} ({s0.wall_s:.2f} s wall, {s0.cpu_s:.2f} s CPU, "
      f"{'verified' if s0.verified else 'not verified'})")
