"""The pitching validation study: the optimal torque-driven pitch against measured fastballs.

One concept: the numbers of the study. :func:`solve_pitch` solves and verifies the spatial
pitch of the data's median pitcher (:class:`~ocp.spatial.pitch.SpatialPitch` with
:class:`~ocp.spatial.pitch_problem.PitchProblem`); :func:`solve_planar` the planar
comparator, the human study's three-segment male arm throwing a ball with ideal torque
sources at its muscles' isometric strengths (``ocp.tasks.human.make_case("male", 3,
"ball").problems["ideal"]``: torque-driven like the pitch, so the two differ by their
degrees of freedom, body and strengths, not by muscle properties). :func:`pitch_quantities`
and :func:`planar_quantities` take every model number from the CVODES re-simulation of the
optimum's torques; :func:`comparison_table` puts them beside the data's median and
quartiles (:mod:`ocp.tasks.pitching_data`), each data number with its summary column, with
the muscle-driven pitch (:mod:`ocp.tasks.pitching_muscle`) in a column of its own.

Definitions (those of the data where the data have them):

* ball speed: ``|v_ball|`` at release, m/s;
* peak rates (rad/s, the largest value of the signed rate of
  :mod:`ocp.spatial.pitch_report`): pelvis rotation (forward), torso rotation (the trunk's
  ground-frame angular velocity about the vertical), elbow extension, shoulder internal
  rotation; each with its time, s;
* energy (:func:`ocp.spatial.joint_power.spatial_joint_power_budget`, J, over the whole
  simulated motion: from rest to release; the data: foot plant to release): transfer
  into the distal segment (net, and its positive part), generation, absorption (reported
  as a positive number, as the data) at the elbow and the shoulder.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ocp.analysis.joint_power import joint_power, joint_power_budget
from ocp.model.spatial import SpatialChain, SpatialJoint, SpatialPointMass, SpatialSegment
from ocp.model.spatial_dynamics import SpatialDynamics, spatial_symbolic
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.spatial.joint_power import spatial_joint_power_budget
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_problem import PitchProblem
from ocp.tasks import human
from ocp.tasks.pitching_data import LICENCE, RESTRICTION, load_summary

__all__ = ["DEFAULT_N", "QUICK_N", "MAX_N", "PLANAR_N", "PLANAR_QUICK_N", "REL_TOL", "ROM_TOL", "RATE_TOL",
           "DATA_SOURCE", "LICENCE_LINE", "DEGREE", "SMOOTHING", "FIRST_IPOPT", "REFINE_IPOPT", "PitchRun",
           "solve_pitch", "solve_stages", "pitch_status", "solve_planar",
           "pitch_quantities", "planar_quantities", "comparison_table", "ROWS", "fixed_trunk_chain",
           "arm_only_problem", "ARM_FROM", "release_posture", "AT_BOUND_RAD"]

#: Control intervals of the pitch in a full run (the one constant a faster solve changes).
DEFAULT_N = 40
#: Control intervals of the pitch with ``--quick`` (a smoke test: not expected to verify).
QUICK_N = 10
#: Mesh of the planar comparator (full, quick) and its verification's largest mesh.
PLANAR_N, PLANAR_QUICK_N, PLANAR_MAX_N = 24, 16, 120
#: The finest pitch mesh the study refines to when an optimum fails verification.
MAX_N = 80
#: Radau degree of the pitch: degree 3 re-simulates 1.2 % apart at N = 40 (its collocation
#: error in the first intervals, amplified by the open-loop motion), degree 4 0.02 %
#: (docs/pitching_validation.md, the diagnosis).
DEGREE = 4
#: Weight of the control smoothing (``SpatialPitch(smoothing=...)``, units of 10 m/s on the
#: squared jumps of the scaled torques): it removes torque chattering between the bounds.
SMOOTHING = 1e-3
#: IPOPT settings of the first stage: its optimum is only the second stage's warm start, so
#: it stops at tol 1e-4 (measured: 89 iterations instead of 99 at 1e-8, and the second stage
#: 66 instead of 73, to an optimum 0.02 % apart, both verified). The adaptive barrier
#: parameter (IPOPT's default quality-function oracle) stays: a monotone one from 0.1, or the
#: probing or LOQO oracles, reach other local optima from the default guess (measured, issue
#: 20: 54.30, 43.98, 54.34 m/s against 55.46 m/s collocated).
FIRST_IPOPT = {"tol": 1e-4}
#: IPOPT settings of the second stage (the ranges and the rate guard held on the whole
#: motion, ``interior="bernstein"``): warm-started from the first stage's variables *and*
#: multipliers (``SpatialPitch.solve(multipliers=...)``, ``warm_start_init_point``: the dual
#: start IPOPT would otherwise compute afresh), the barrier parameter from 1e-6 decreasing
#: monotonically (the warm start is near the optimum), the start pushed little off its bounds
#: (primal and dual), and the solve stopped at IPOPT's acceptable level 1e-4 (its last 250
#: iterations at 1e-8 move the objective by 1e-4 of itself: measured, the docs) when 5
#: consecutive iterates reach it. Measured (issue 20, one BLAS thread): 26 iterations instead
#: of 88 (the variables alone, mu from 1e-5), to 55.322 m/s collocated instead of 55.310,
#: verified (10 consecutive acceptable iterates: 31 iterations, 55.322 m/s; mu from 1e-5 or
#: 1e-7 with the multipliers: 75 and 165 iterations); the arm-only pitch 36 instead of 47
#: iterations (it converges to tol), the same optimum.
REFINE_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-6, "bound_push": 1e-6, "bound_frac": 1e-6,
                "warm_start_init_point": "yes", "warm_start_bound_push": 1e-6,
                "warm_start_mult_bound_push": 1e-6,
                "acceptable_tol": 1e-4, "acceptable_iter": 5}
#: Verification of the pitch: the re-simulated release velocity within 1 % of the
#: collocated one (the planar verification's tolerance, ``VerifyOptions().tol``), the
#: angles within the ranges of motion to 0.005 rad and the rates within the rate guard to
#: 1 rad/s on the dense grid (the NLP bounds the nodes only).
REL_TOL, ROM_TOL, RATE_TOL = 0.01, 0.005, 1.0

DATA_SOURCE = ("The OpenBiomechanics Project, Driveline Baseball Research & Development "
               "(openbiomechanics.org, github.com/drivelineresearch/openbiomechanics, baseball_pitching/data), "
               "summarised in ocp/tasks/data/pitching_summary.csv")
#: The line every output derived from the data carries.
LICENCE_LINE = (f"Data values (the data_* columns) are derived from {DATA_SOURCE}; licence {LICENCE}, "
                f"with the source's additional restriction: {RESTRICTION}")


@dataclass(frozen=True)
class PitchRun:
    """A solved and verified pitch: the result, its problem, the NLP's size and build time."""

    result: object
    problem: PitchProblem
    N: int
    build_time: float
    n_variables: int
    n_constraints: int
    meshes: tuple = ()  # (N, verified, why) of every mesh tried, in order
    first_stage: object = None  # the first stage's result (bounds at the nodes only), unverified


def solve_pitch(N: int = DEFAULT_N, problem: PitchProblem | None = None, per_interval: int = 20,
                max_N: int | None = None) -> PitchRun:
    """Build the pitch NLP with ``N`` intervals and solve it from the default guess, verified;
    while the optimum fails :func:`pitch_status`, solve again on twice the intervals, up to
    ``max_N``.

    Each mesh is solved in two stages with degree :data:`DEGREE` and smoothing
    :data:`SMOOTHING`: first with the ranges of motion and the rate guard at the nodes only
    (from the default guess, IPOPT settings :data:`FIRST_IPOPT`), then, warm-started from
    that optimum (its variables and multipliers), with them held on the whole of every state polynomial
    (``interior="bernstein"``, IPOPT settings :data:`REFINE_IPOPT`): the second stage's
    optimum is the one verified.

    Parameters
    ----------
    N : int
        Control intervals of the first mesh (>= 2).
    problem : PitchProblem, optional
        Default ``PitchProblem()``: the data's median pitcher, the bounds of ``ocp.spatial.strengths``.
    per_interval : int
        Output points per interval of the CVODES re-simulation.
    max_N : int, optional
        The finest mesh tried (default ``N``: no refinement).

    Returns
    -------
    PitchRun
        The first verified mesh's solve, or the finest mesh's when none verified; ``meshes`` lists
        every mesh tried with its verification.
    """
    prob = PitchProblem() if problem is None else problem
    max_N = int(N) if max_N is None else int(max_N)
    if max_N < N:
        raise ValueError(f"max_N must be >= N = {N}, got {max_N}")
    meshes, n, build = [], int(N), 0.0
    while True:
        t0 = time.perf_counter()
        first = SpatialPitch(prob.chain, N=n, degree=DEGREE, smoothing=SMOOTHING, ipopt=FIRST_IPOPT)
        nlp = SpatialPitch(prob.chain, N=n, degree=DEGREE, smoothing=SMOOTHING, interior="bernstein",
                           ipopt=REFINE_IPOPT)
        build += time.perf_counter() - t0
        start, res = solve_stages(first, nlp, prob, per_interval=per_interval)
        ok, why = pitch_status(res)
        meshes.append((n, ok, why))
        if ok or 2 * n > max_N:
            return PitchRun(res, prob, n, build, nlp.n_w, nlp.n_g + nlp.n_interior, tuple(meshes), start)
        n *= 2


def solve_stages(first: SpatialPitch, nlp: SpatialPitch, prob: PitchProblem, guess=None,
                 per_interval: int = 20):
    """The study's two stages on one mesh: ``first`` (the bounds at the nodes) from ``guess``
    (default: its default guess), then ``nlp`` (the bounds on the
    whole polynomials) from the first's variables and multipliers (``REFINE_IPOPT`` is tuned for
    that dual warm start), verified.

    Parameters
    ----------
    first, nlp : SpatialPitch
        The two NLPs, of the same chain, mesh, degree and torque model.
    prob : PitchProblem
    guess : array_like, optional
        The first stage's start (the NLPs' variables, unscaled).
    per_interval : int
        Output points per interval of the second stage's re-simulation.

    Returns
    -------
    (PitchResult, PitchResult)
        The first stage's optimum (unverified) and the second's (verified).
    """
    start = first.solve(prob, guess=guess, verify=False)
    return start, nlp.solve(prob, guess=start.w, per_interval=per_interval, multipliers=start)


def pitch_status(result) -> tuple[bool, str]:
    """``(verified, why)``: IPOPT's success and the re-simulation within :data:`REL_TOL`,
    :data:`ROM_TOL` and :data:`RATE_TOL`."""
    c = result.check
    why = []
    if not result.success:
        why.append(f"IPOPT did not converge ({result.status})")
    if c.relative_difference > REL_TOL:
        why.append(f"re-simulated release velocity {c.release_velocity:.4g} m/s differs from the collocated "
                   f"{result.release_velocity:.4g} m/s by {100 * c.relative_difference:.3g} % "
                   f"(> {100 * REL_TOL:g} %)")
    if c.rom_violation > ROM_TOL:
        why.append(f"the re-simulated angles leave the ranges of motion by up to {c.rom_violation:.3g} rad "
                   f"(> {ROM_TOL:g})")
    if c.rate_violation > RATE_TOL:
        why.append(f"the re-simulated rates exceed the rate guard by up to {c.rate_violation:.3g} rad/s "
                   f"(> {RATE_TOL:g})")
    return (not why), ("verified" if not why else "; ".join(why))


#: The index of the first arm segment (the upper arm) in the pitcher chain: the segments before
#: it (pelvis, trunk) are held at their start posture by :func:`fixed_trunk_chain`.
ARM_FROM = 2


def fixed_trunk_chain(chain: SpatialChain, q_trunk, first: int = ARM_FROM) -> SpatialChain:
    """The chain's segments from ``first`` on, with the segments before it held at the
    angles ``q_trunk`` (rad, their coordinates) and removed: the base moves to joint
    ``first``'s centre there, and every remaining vector (axes, CMs, distal points, point
    masses) and inertia tensor is turned by that joint's parent orientation ``R0``
    (``R(R0 a, q) = R0 R(a, q) R0^T``), so the arm moves as in the full chain with the
    trunk fixed.

    Parameters
    ----------
    chain : SpatialChain
    q_trunk : array_like, rad
        The angles of the coordinates of segments ``0..first-1``.
    first : int
        The first segment kept (>= 1).
    """
    n_trunk = sum(chain.structure[:first])
    q_trunk = np.asarray(q_trunk, dtype=float)
    if q_trunk.shape != (n_trunk,):
        raise ValueError(f"q_trunk must hold {n_trunk} angles (the coordinates of segments 0..{first - 1})")
    dyn = SpatialDynamics(chain)
    q = np.concatenate([q_trunk, np.zeros(chain.nq - n_trunk)])
    R0 = dyn.orientation(q, np.zeros(chain.nq))["R"][first - 1]
    base = dyn.kinematics(q, np.zeros(chain.nq))["joints"][first]
    segs = []
    for s_ in chain.segments[first:]:
        j = s_.joint
        joint = SpatialJoint([R0 @ a for a in j.axes], j.name, j.coordinate_names)
        segs.append(SpatialSegment(joint, s_.mass, R0 @ s_.com, R0 @ s_.inertia @ R0.T, R0 @ s_.distal,
                                   s_.name))
    pms = tuple(SpatialPointMass(p.segment - first, R0 @ np.asarray(p.position), p.mass, p.name)
                for p in chain.point_masses if p.segment >= first)
    return SpatialChain(tuple(segs), gravity=chain.gravity, base=tuple(base), point_masses=pms)


def arm_only_problem(prob: PitchProblem | None = None, first: int = ARM_FROM) -> PitchProblem:
    """The pitch with the pelvis and the trunk held at their start posture: the arm's six
    rotations on a fixed trunk (:func:`fixed_trunk_chain`), the same bounds, start,
    release guess, horizon, rate guard and direction for the arm's coordinates."""
    prob = PitchProblem() if prob is None else prob
    k = sum(prob.chain.structure[:first])
    chain = fixed_trunk_chain(prob.chain, prob.start[:k], first)
    return PitchProblem(chain=chain, tau_max=prob.tau_max[k:], rom=prob.rom[k:], start=prob.start[k:],
                        horizon=prob.horizon, rate_limit=prob.rate_limit, direction=prob.direction,
                        release_guess=prob.release_guess[k:])


def solve_planar(N: int = PLANAR_N, max_N: int = PLANAR_MAX_N):
    """The planar comparator: the human study's male three-segment arm throwing a 0.145 kg
    ball with ideal torque sources, one solve from the default guess, verified (mesh
    refined up to ``max_N``). Returns ``(case, StrikeResult)``."""
    case = human.make_case("male", 3, "ball")
    prob = case.problems["ideal"]
    ocp = StrikeOCP(n_segments=3, N=N, actuators=prob.actuators)
    return case, ocp.solve(prob, verify=VerifyOptions(max_N=max_N))


def _peak(t, x):
    k = int(np.argmax(x))
    return float(x[k]), float(t[k])


def pitch_quantities(result) -> dict:
    """The model's quantities of :data:`ROWS` from a verified pitch's re-simulation."""
    traj = result.check.trajectory
    chain = traj.chain
    names = chain.coordinate_names
    sym = spatial_symbolic(chain.structure)
    wz = np.asarray(sym.orientation.map(len(traj.t))(traj.q.T, traj.qd.T, chain.param_vector())[2])
    seg_names = [s_.name for s_ in chain.segments]
    trunk_z = (wz[2].reshape(len(traj.t), chain.n)[:, seg_names.index("trunk")] if "trunk" in seg_names
               else None)

    def rate(name):
        return traj.qd[:, names.index(name)] if name in names else None

    out = {k: np.nan for k, *_ in ROWS}
    out["ball_speed"] = float(np.linalg.norm(traj.point_velocity("ball")[-1]))
    for key, series in (("pelvis_rotation", rate("pelvis_rotation")), ("torso_rotation", trunk_z),
                        ("elbow_extension", rate("elbow_flexion")),
                        ("shoulder_internal_rotation", rate("shoulder_rotation"))):
        if series is not None:  # not modelled: NaN
            out[f"peak_{key}_velocity"], out[f"time_peak_{key}"] = _peak(traj.t, series)
    out.update(_order(out))
    b = spatial_joint_power_budget(traj)
    for joint in ("elbow", "shoulder"):
        out[f"{joint}_transfer"] = b[f"transfer_{joint}_J"]
        out[f"{joint}_transfer_positive"] = b[f"transfer_positive_{joint}_J"]
        out[f"{joint}_generation"] = b[f"generation_{joint}_J"]
        out[f"{joint}_absorption"] = -b[f"absorption_{joint}_J"]
    out["release_time"] = float(traj.t[-1])
    return out


#: A coordinate within this of a range-of-motion bound at release counts as at the bound, rad (1 deg).
AT_BOUND_RAD = np.pi / 180.0


def release_posture(result, problem: PitchProblem) -> dict:
    """Where the re-simulated pitch releases: the coordinates at a range-of-motion bound
    (within :data:`AT_BOUND_RAD`) and the ball's position, m, ground frame (x forward from
    the chain's base, the mid-hip point for the pitcher).

    Returns
    -------
    dict
        ``at_bounds``: list of ``"<coordinate> (lower|upper)"``; ``ball_position_m``: (3,)
        list; ``angles_deg``: the release angles by coordinate.
    """
    traj = result.check.trajectory
    q = traj.q[-1]
    names = traj.chain.coordinate_names
    at = [f"{n} ({side})" for n, v, (lo, hi) in zip(names, q, problem.rom)
          for side, b in (("lower", lo), ("upper", hi)) if abs(v - b) <= AT_BOUND_RAD]
    pm = traj.chain.point("ball")
    sel = np.zeros(traj.chain.n)
    sel[pm.segment] = 1.0
    pos, _ = spatial_symbolic(traj.chain.structure).point_kinematics(q, traj.qd[-1], traj.chain.param_vector(),
                                                                     sel, np.asarray(pm.position))
    return {"at_bounds": at, "ball_position_m": np.asarray(pos).ravel().tolist(),
            "angles_deg": {n: float(np.degrees(v)) for n, v in zip(names, q)}}


def _order(q: dict) -> dict:
    t = q.get
    gap = t("time_peak_torso_rotation", np.nan) - t("time_peak_pelvis_rotation", np.nan)
    out = {"time_peak_pelvis_to_peak_torso": gap}
    out["pelvis_before_torso"] = (float(out["time_peak_pelvis_to_peak_torso"] > 0)
                                  if np.isfinite(out["time_peak_pelvis_to_peak_torso"]) else np.nan)
    times = [t(f"time_peak_{k}", np.nan) for k in ("pelvis_rotation", "torso_rotation",
                                                   "shoulder_internal_rotation", "elbow_extension")]
    times = [x for x in times if np.isfinite(x)]  # the rotations the model has, in this order
    out["proximal_to_distal"] = float(np.all(np.diff(times) > 0)) if len(times) > 1 else np.nan
    return out


def planar_quantities(res) -> dict:
    """The quantities of :data:`ROWS` the planar arm has (the others NaN: not modelled), from
    its re-simulation ``res.resim``: elbow extension = the relative angle's rate ``q2' -
    q1'`` (the elbow extends as ``q2 - q1`` grows to 0); the elbow is joint 2, the shoulder
    joint 1 (on the fixed trunk: nothing crosses it as transfer)."""
    tr = res.resim
    out = {k: np.nan for k, *_ in ROWS}
    out["ball_speed"] = float(np.linalg.norm(tr.point_velocity("ball")[-1]))
    ext = tr.qd[:, 1] - tr.qd[:, 0]
    out["peak_elbow_extension_velocity"], out["time_peak_elbow_extension"] = _peak(tr.t, ext)
    b = joint_power_budget(tr)
    series = joint_power(tr)
    for joint, j in (("elbow", 2), ("shoulder", 1)):
        p = series[f"power_force_joint{j}"] - series[f"power_moment_proximal_joint{j}"]
        out[f"{joint}_transfer"] = b[f"subchain{j}_force_transfer_J"] + b[f"subchain{j}_moment_transfer_J"]
        out[f"{joint}_transfer_positive"] = float(np.trapezoid(np.maximum(p.to_numpy(), 0.0), tr.t))
        out[f"{joint}_generation"] = b[f"generation_joint{j}_J"]
        out[f"{joint}_absorption"] = -b[f"absorption_joint{j}_J"]
    out["release_time"] = float(tr.t[-1])
    return out


#: The comparison's rows: (quantity, unit, the data summary's quantity or None, definition).
ROWS = (
    ("ball_speed", "m/s", "ball_speed", "ball speed at release"),
    ("peak_pelvis_rotation_velocity", "rad/s", "peak_pelvis_rotation_velocity",
     "largest forward pelvis rotation rate"),
    ("peak_torso_rotation_velocity", "rad/s", "peak_torso_rotation_velocity",
     "largest trunk angular velocity about the vertical (ground frame)"),
    ("peak_elbow_extension_velocity", "rad/s", "peak_elbow_extension_velocity", "largest elbow extension rate"),
    ("peak_shoulder_internal_rotation_velocity", "rad/s", "peak_shoulder_internal_rotation_velocity",
     "largest shoulder internal rotation rate"),
    ("time_peak_pelvis_rotation", "s", None, "time of the pelvis peak (from the start at rest)"),
    ("time_peak_torso_rotation", "s", None, "time of the torso peak"),
    ("time_peak_shoulder_internal_rotation", "s", None, "time of the shoulder internal rotation peak"),
    ("time_peak_elbow_extension", "s", None, "time of the elbow extension peak"),
    ("time_peak_pelvis_to_peak_torso", "s", "time_peak_pelvis_to_peak_torso",
     "torso peak time minus pelvis peak time"),
    ("pelvis_before_torso", "1 = yes", "time_peak_pelvis_to_peak_torso",
     "the pelvis peaks before the torso (data: the median timing > 0)"),
    ("proximal_to_distal", "1 = yes", None,
     "peaks in the order pelvis, torso, shoulder internal rotation, elbow extension"),
    ("elbow_transfer", "J", "elbow_transfer", "net energy transfer into the forearm across the elbow"),
    ("elbow_transfer_positive", "J", "elbow_transfer", "transfer into the forearm, positive part only"),
    ("elbow_generation", "J", "elbow_generation", "energy generated at the elbow"),
    ("elbow_absorption", "J", "elbow_absorption", "energy absorbed at the elbow (positive number)"),
    ("shoulder_transfer", "J", "shoulder_transfer",
     "net energy transfer into the upper arm across the shoulder"),
    ("shoulder_transfer_positive", "J", "shoulder_transfer", "transfer into the upper arm, positive part only"),
    ("shoulder_generation", "J", "shoulder_generation", "energy generated at the shoulder"),
    ("shoulder_absorption", "J", "shoulder_absorption", "energy absorbed at the shoulder (positive number)"),
    ("release_time", "s", None, "release time (the motion's duration from rest)"),
)


def comparison_table(pitch: dict, planar: dict, arm: dict | None = None,
                     muscle: dict | None = None) -> pd.DataFrame:
    """Model (pitch, planar arm) beside the data's quartiles, one row per :data:`ROWS` entry.

    Columns: ``quantity, unit, model_pitch, muscle_pitch`` (the muscle-driven pitch,
    :mod:`ocp.tasks.pitching_muscle`, NaN when not run), ``arm_only`` (the pitch with the trunk
    fixed, NaN when not run), ``planar_arm, data_q1, data_median, data_q3, data_min, data_max`` (the
    slowest and fastest of the measured pitches), ``data_column`` (``pitching_summary.csv``
    quantity and the source's column),
    ``data_licence``, ``definition``. Data cells are NaN where the summary has no such
    quantity; ``pelvis_before_torso``'s data cells are 1 where the timing quartile is > 0.
    """
    table = load_summary()
    rows = []
    for key, unit, data_key, meaning in ROWS:
        row = {"quantity": key, "unit": unit, "model_pitch": pitch.get(key, np.nan),
               "muscle_pitch": (muscle or {}).get(key, np.nan), "arm_only": (arm or {}).get(key, np.nan),
               "planar_arm": planar.get(key, np.nan),
               "data_q1": np.nan, "data_median": np.nan, "data_q3": np.nan, "data_min": np.nan,
               "data_max": np.nan, "data_column": "", "data_licence": "", "definition": meaning}
        if data_key is not None:
            vals = [float(table.loc[data_key, s]) for s in ("q1", "median", "q3", "min", "max")]
            if key == "pelvis_before_torso":
                vals = [float(v > 0) for v in vals]
            row.update(data_q1=vals[0], data_median=vals[1], data_q3=vals[2], data_min=vals[3],
                       data_max=vals[4],
                       data_column=f"{data_key} (source column {table.loc[data_key, 'source_column']})",
                       data_licence="CC BY-NC-SA 4.0, The OpenBiomechanics Project")
        rows.append(row)
    return pd.DataFrame(rows)
