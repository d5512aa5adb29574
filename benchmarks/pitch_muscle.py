"""Benchmark: the torque-driven and the muscle-driven spatial pitch, side by side in one process.

Both are :class:`ocp.spatial.pitch.SpatialPitch` on the default :class:`~ocp.spatial.pitch_problem.
PitchProblem` (the data's median pitcher, 9 rotations, the sourced strengths), at the study's
mesh (``N = 40``, Radau degree 3, free release time), solved from their default guess and
verified by re-simulation (:func:`ocp.tasks.pitching_study.pitch_status`: the release velocity
within 1 %, the ranges of motion and the rate guard on the dense grid):

* torque-driven: :class:`~ocp.spatial.torque.IdealTorque`, ``|tau_i| <= tau_max_i``;
* muscle-driven: :class:`~ocp.spatial.muscle_torque.MuscleTorque`, two Hill-type generators
  per rotation driven by activations in [0, 1] (torque-velocity, torque-angle; no activation
  dynamics), re-simulated with the torque evaluated inside the ODE;
* muscle-driven with activation dynamics: ``MuscleTorque(activation="drive_smoothed")``, the
  activations node states (the drive form of the smoothed first-order dynamics, the strength
  table's time constants), the drives in [0, 1] the controls; the re-simulation integrates the
  activations too.

Prints, per model, the build time, the default guess's time, the solve's wall and CPU time
(IPOPT from that guess), the iterations, the collocated and re-simulated release velocities
and the verification; then, beside them, the planar three-segment arm driven by activations
(``default_arm_actuators(segments=3, activation="direct")``, N = 50, unverified, as in
benchmarks/actuated.py) and with activation dynamics (``activation="drive_smoothed"``); the
last line is ``ratio muscle/torque = X`` (of the pitch solves'
wall times). Issue 20's target: the muscle-driven
pitch solves from its default guess in under 30 s.
Run: ``.venv/bin/python benchmarks/pitch_muscle.py [N]``
"""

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
from ocp.spatial.muscle_torque import MuscleTorque  # noqa: E402
from ocp.spatial.pitch import SpatialPitch  # noqa: E402
from ocp.spatial.pitch_problem import PitchProblem  # noqa: E402
from ocp.spatial.torque import IdealTorque  # noqa: E402
from ocp.tasks.pitching_study import pitch_status  # noqa: E402

TARGET = 30.0  # s, the muscle-driven solve (issue 20)
N = int(sys.argv[1]) if len(sys.argv) > 1 else 40

prob = PitchProblem()
walls = {}
LABELS = {"torque": "torque-driven pitch", "muscle": "muscle-driven pitch",
          "activation": "muscle-driven pitch with activation dynamics"}
for name, model in (("torque", IdealTorque()), ("muscle", MuscleTorque()),
                    ("activation", MuscleTorque(activation="drive_smoothed"))):
    t0 = time.perf_counter()
    pitch = SpatialPitch(prob.chain, N=N, torque=model)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    w0 = pitch.default_guess(prob)
    guess = time.perf_counter() - t0
    c0, t0 = time.process_time(), time.perf_counter()
    r = pitch.solve(prob, guess=w0, verify=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    r = type(r)(**{**r.__dict__, "check": pitch.verify(prob, r, per_interval=20)})
    vt = time.perf_counter() - t0
    ok, why = pitch_status(r)
    walls[name] = wall
    c = r.check
    print(f"{LABELS[name]} (N = {N}, {pitch.nu} controls per interval, {pitch.n_w} variables, "
          f"{'compiled' if pitch.compiled else 'interpreted'}): build {build:.2f} s, "
          f"default guess {guess:.2f} s, solve {wall:.2f} s wall / {cpu:.2f} s CPU, {r.iterations} iterations, "
          f"{r.status}")
    print(f"  release at T = {r.T:.4f} s; ball velocity along the direction: collocated "
          f"{r.release_velocity:.3f} m/s, re-simulated {c.release_velocity:.3f} m/s "
          f"(relative difference {c.relative_difference:.2e}); re-simulation {vt:.2f} s")
    print(f"  verified: {ok} ({why})")

# the planar arm beside it: the three-segment de Leva arm, activations as controls (the same first
# stage: torque-velocity, no activation dynamics) and with the same activation dynamics (the smoothed
# drive form), maximal hand speed at 0.25 s (benchmarks/actuated.py)
pwalls = {}
for name, mode, what in (("muscle", "direct", "activations as controls"),
                         ("activation", "drive_smoothed", "activation dynamics (drive_smoothed)")):
    act = default_arm_actuators(segments=3, activation=mode)
    t0 = time.perf_counter()
    planar = StrikeOCP(n_segments=3, N=50, roots="radau", degree=3, actuators=act)
    pbuild = time.perf_counter() - t0
    pp = StrikeProblem(de_leva_arm(segments=3), horizon=0.25, actuators=act, objective="hand_speed",
                       x0=(np.pi / 4, 0.5, 0.5, 0.0, 0.0, 0.0),
                       rom=dict(zip(("elbow", "wrist"), human_rom(3)[1:])))
    w0 = planar._initial_guess(pp, None, planar.N)
    c0, t0 = time.process_time(), time.perf_counter()
    rp = planar.solve(pp, guess=w0, verify=False)
    pwalls[name], pcpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"planar 3-segment arm, {what} (N = 50): build {pbuild:.2f} s, "
          f"solve {pwalls[name]:.2f} s wall / {pcpu:.2f} s CPU, {rp.iterations} iterations, "
          f"{rp.solver_status}, "
          f"hand speed {rp.speed_final:.3f} m/s")
pwall = pwalls["muscle"]
print(f"ratio activation pitch / planar activation arm = {walls['activation'] / pwalls['activation']:.1f}")
print(f"ratio muscle pitch / planar muscle arm = {walls['muscle'] / pwall:.1f}")
print(f"muscle-driven solve target < {TARGET:g} s: {'met' if walls['muscle'] < TARGET else 'not met'}")
print(f"ratio activation/muscle = {walls['activation'] / walls['muscle']:.2f}")
print(f"ratio muscle/torque = {walls['muscle'] / walls['torque']:.2f}")
