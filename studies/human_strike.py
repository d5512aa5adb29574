"""The human strike: whip or control, for a human arm with muscle-like limits.

A forward (+x) strike in the sagittal plane with a de Leva (1996) arm, male and female,
driven at every joint by Hill-type torque generators with activation dynamics and the
package's default (published) strengths, within the AAOS ranges of motion, gravity on.
Two tasks: the hand's forward velocity at release, and the forward velocity of a
0.145 kg ball held in the hand. Four strategies, each at its optimum:

1. ``free_whip``: shoulder agonists fully excited from t = 0, distal muscles relaxed
   (forward simulation);
2. ``delay``: shoulder agonists from t = 0, the distal joint(s) locked until a delay d and
   their agonists fully excited from d; d by a grid and ``scipy.optimize.minimize_scalar``
   over forward simulations; ``simultaneous`` (d = 0, no lock) is its baseline;
3. ``optimised``: excitations free (activation dynamics), seeded multi-start of direct
   collocation, verified by CVODES re-simulation;
4. the same four with ideal torque sources at the isometric strengths (``*_ideal``): no
   torque-velocity limit, instant activation -- what the muscle properties cost.

Every strategy is evaluated with the same release rule (the release time within the
bounds that maximises the objective, with the upper arm not past the forward horizontal
and the joints within their ranges of motion up to release; the optimiser's free final
time is that rule). For each strategy the forearm's (and hand's) energy is split into the
energy arriving through the joint force from the segment above (the whip) and the
distal muscles' own work (control). A published optimal-throwing model, Alexander's
(1991) underarm throw with torque-velocity-limited joints, is rebuilt with the package.

Usage::

    python studies/human_strike.py [--out DIR] [--quick] [--starts K] [--seed S]
                                   [--workers W] [--segments {auto,2,3,2+3}]

Outputs (atomically, in ``--out``, default ``results/human_strike/``, or
``results/quick/human_strike/`` with ``--quick``): ``strategies.csv``,
``trajectories/<case>.csv``, ``energy/<case>.csv``, ``delay_search/<group>.csv``,
``starts/<case>.csv``, ``published_model.csv``, figures (PNG), ``summary.json`` and
``report.md`` (docs/human_strike.md). Exit status 0, 2 on a usage error (for instance
an unwritable ``--out``, found before any computing), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the study writes PNG files
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ocp.actuators import (
    DEFAULT_PARAMETERS,
    ArmActuators,
    IdealTorque,
    JointActuator,
    TorqueGenerator,
    default_arm_actuators,
)
from ocp.analysis import deceleration_causes, energy_budget, energy_flow, strike_metrics
from ocp.figures.plotting import torque_histories
from ocp.io import atomic_output_dir, check_writable, default_output, run_study, versions, write_json
from ocp.model import DE_LEVA_REFERENCE, Chain, PointMass, Segment, de_leva_arm, human_rom
from ocp.model.conventions import joint_names
from ocp.model.dynamics import dynamics_for
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.search import WorkerPool, multistart, seed_sequence
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.simulate.forward import simulate
from ocp.simulate.inputs import Piecewise
from ocp.simulate.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]
STUDY = "human_strike"

# --------------------------------------------------------------------------------------
# the task, stated once (docs/human_strike.md)
# --------------------------------------------------------------------------------------
SHOULDER0_DEG = 100.0   # upper arm 10 deg in front of the vertical (alpha from the backward horizontal)
ELBOW0_RAD = 2.0        # elbow flexed 2.0 rad (114.6 deg): the forearm behind the head
WRIST0_RAD = 0.5        # 3 segments: the wrist cocked, extended 0.5 rad (28.6 deg)
FOREARM = "pronated"    # 3 segments: palm leading, wrist flexion turns the hand forward
HORIZON = (0.05, 0.40)  # s: bounds of the release time
RELEASE_ALPHA_MAX = math.pi   # rad: at release the upper arm has not passed the forward horizontal
SHOULDER_FLEXION_MAX_DEG = 180.0  # AAOS: the upper arm never goes behind the vertical
BALL_MASS = 0.145       # kg: a baseball
DIRECTION = (1.0, 0.0)  # forward horizontal
TASKS = ("hand", "ball")
ARMS = ("male", "female")
KINDS = ("muscle", "ideal")
FORWARD = ("free_whip", "simultaneous", "delay")
STRATEGIES = FORWARD + ("optimised",)
TOL = 0.01              # verification tolerance (relative), as VerifyOptions

DEFAULTS = {
    "full": dict(arms=ARMS, N=24, starts=10, screen=150, n_verify=2, max_N=120, delay_grid=33,
                 delay_maxiter=20, search_points=601, n_out=1001, alex_N=40, alex_starts=6, alex_grid=30,
                 N_3seg=24, starts_3seg=4, screen_3seg=60),
    "quick": dict(arms=("male",), N=20, starts=3, screen=20, n_verify=1, max_N=80, delay_grid=9,
                  delay_maxiter=8, search_points=401, n_out=1001, alex_N=30, alex_starts=2, alex_grid=12,
                  N_3seg=16, starts_3seg=2, screen_3seg=10),
}

#: Every parameter of the task with its source (the report's table).
TASK_SOURCES = {
    "arm segments": "de Leva (1996) Table 4 via ocp.model.de_leva_arm, reference subjects "
                    "(male 73.0 kg, 1.741 m; female 61.9 kg, 1.735 m); transverse radii of gyration",
    "joint actuators": "ocp.actuators.default_arm_actuators: Hill-type flexor/extensor torque "
                       "generators, activation dynamics; sources per row in summary.json "
                       "(actuator_table) and docs/actuators.md",
    "elbow range": "AAOS 0-150 deg (ocp.model.human_rom; Norkin & White Table A.1)",
    "wrist range": "AAOS flexion 80, extension 70 deg (ocp.model.human_rom, forearm pronated)",
    "shoulder range": "AAOS flexion <= 180 deg (Norkin & White Table A.1): alpha >= pi/2 along the "
                      "path; extension side irrelevant here (alpha <= 3 pi/2)",
    "ball mass": "0.145 kg, a baseball (the task brief's value)",
    "initial posture": "chosen here: upper arm 100 deg from the backward horizontal (shoulder flexion "
                       "170 deg), elbow flexed 2.0 rad, at rest, muscles relaxed (a = 0)",
    "release bounds": "chosen here: 0.05-0.40 s; alpha <= pi at release",
    "gravity": "9.81 m/s^2 (ocp.model.G_EARTH)",
}

#: Published human values the report compares with (found with the search tool; see
#: docs/references.md).
LITERATURE = [
    dict(what="overarm baseball pitch, collegiate pitchers, ball speed", low=33.3, high=37.4,
         unit="m/s", source="Kageyama et al. (2014), J Sports Sci Med 13:742-750 (low/high "
         "velocity groups, 33.3 +/- 0.8 and 37.4 +/- 0.8 m/s)"),
    dict(what="team-handball 7 m throw, elite, ball speed", low=19.2, high=21.1, unit="m/s",
         source="'Gender differences in the kinematics and ball velocity of overarm throwing in "
         "elite team handball players', J Sports Sci 2012;30(8):807-813, doi:10.1080/"
         "02640414.2012.671529 (female 19.2, male 21.1 m/s)"),
    dict(what="volleyball spike, collegiate (female / male), ball speed", low=17.8, high=22.4,
         unit="m/s", source="Alexander & Honish, 'An Analysis of the Volleyball Jump Serve' "
         "(Univ. Manitoba), citing Tant et al. (1993); elite international spikes 27 m/s "
         "(Coleman 1993)"),
    dict(what="volleyball spike, elite international, ball speed", low=27.0, high=27.0,
         unit="m/s", source="as above (Coleman 1993, via Alexander & Honish)"),
    dict(what="baseball pitch, peak elbow extension velocity", low=2100.0, high=2700.0,
         unit="deg/s", source="'Arm acceleration' (elbow biomechanics text at alpfmedical.info): "
         "2100-2700 deg/s halfway through arm acceleration; elbow extensors 'unlikely to shorten "
         "fast enough'; a pitcher with a paralysed triceps threw at > 80 % of his speed (Roberts)"),
]


# --------------------------------------------------------------------------------------
# arms, actuators, problems
# --------------------------------------------------------------------------------------
def wrist_support() -> tuple[bool, str]:
    """Whether the package has default wrist actuators (three-segment arms)."""
    try:
        act = default_arm_actuators("male", segments=3, forearm=FOREARM)
        de_leva_arm("male", segments=3)
        human_rom(3, forearm=FOREARM)
    except (TypeError, ValueError, KeyError) as exc:
        return False, f"ocp.actuators.default_arm_actuators has no wrist actuators ({exc})"
    if act.n != 3:
        return False, f"default_arm_actuators(segments=3) returned {act.n} joints"
    return True, "default_arm_actuators(sex, segments=3, forearm=...) has wrist actuators"


def muscle_actuators(sex: str, n: int) -> ArmActuators:
    if n == 2:
        return default_arm_actuators(sex)
    return default_arm_actuators(sex, segments=n, forearm=FOREARM)


def ideal_actuators(act: ArmActuators) -> ArmActuators:
    """Ideal torque sources at the isometric strengths of ``act``'s generators: no
    torque-velocity limit, instant activation (IdealTorque, tau_max_pos/neg = tau_iso)."""
    vals = act.unpack(act.default_params())
    out = []
    for j in act.joints:
        (_, lp, _), (_, ln, _) = j.generators
        out.append(IdealTorque(j.name, vals[f"{j.name}.{lp}.tau_iso"], vals[f"{j.name}.{ln}.tau_iso"]))
    return ArmActuators(out)


@dataclasses.dataclass
class Case:
    """One arm and task: the chain, and the strike problem with either kind of actuators."""

    sex: str
    n: int
    task: str
    chain: Chain
    problems: dict

    @property
    def group(self) -> str:
        return f"{self.sex}_{self.n}seg_{self.task}"


def initial_angles(n: int) -> tuple[float, ...]:
    q1 = math.radians(SHOULDER0_DEG)
    q = [q1, q1 - ELBOW0_RAD]
    if n == 3:
        q.append(q[1] - WRIST0_RAD)  # joint angle q2 - q3 = +WRIST0: extension (pronated)
    return tuple(q)


def ranges_of_motion(n: int) -> dict:
    rom = human_rom(n) if n == 2 else human_rom(n, forearm=FOREARM)
    # flexion angle = 3 pi/2 - alpha (hanging: alpha = 3 pi/2, forward horizontal: pi, overhead: pi/2)
    out = {"shoulder": (1.5 * math.pi - math.radians(SHOULDER_FLEXION_MAX_DEG), 1.5 * math.pi)}
    for name, r in zip(joint_names(n)[1:], rom[1:]):
        out[name] = tuple(r)
    return out


def make_case(sex: str, n: int, task: str) -> Case:
    base = de_leva_arm(sex, segments=n)
    if task == "ball":
        chain = Chain(base.segments, g=base.g, coordinate_names=base.coordinate_names,
                      point_masses=(PointMass(n - 1, float(base.lengths[-1]), BALL_MASS, "ball"),))
        kw = dict(objective="point_speed", point="ball")
    else:
        chain, kw = base, dict(objective="hand_speed")
    act = muscle_actuators(sex, n)
    problems = {}
    for kind, a in (("muscle", act), ("ideal", ideal_actuators(act))):
        problems[kind] = StrikeProblem(
            chain, horizon=HORIZON, actuators=a, direction=DIRECTION,
            x0=initial_angles(n) + (0.0,) * n, rom=ranges_of_motion(n),
            terminal_bounds={chain.coordinate_names[0]: (-np.inf, RELEASE_ALPHA_MAX)}, **kw)
    return Case(sex, n, task, chain, problems)


# --------------------------------------------------------------------------------------
# controls of the forward strategies
# --------------------------------------------------------------------------------------
def agonist_index(act: ArmActuators) -> list[int]:
    """Index of each joint's agonist control (the positive generator, or the ideal torque):
    the generator that turns the distal segment forward."""
    idx, k = [], 0
    for j in act.joints:
        idx.append(k)
        k += 1 if isinstance(j, IdealTorque) else 2
    return idx


def agonist_vector(act: ArmActuators, joints) -> np.ndarray:
    """Controls with the agonists of ``joints`` at their upper bound, everything else at rest."""
    lb, ub = act.control_bounds()
    u = np.clip(0.0, lb, ub)
    for j in joints:
        k = agonist_index(act)[j]
        u[k] = ub[k]
    return u


def onsets_of(strategy: str, n: int, d: float = 0.0) -> list[float]:
    """Onset time of each joint's agonist (s); inf: never."""
    if strategy == "free_whip":
        return [0.0] + [math.inf] * (n - 1)
    if strategy == "simultaneous":
        return [0.0] * n
    return [0.0] + [float(d)] * (n - 1)


def control_input(act: ArmActuators, onsets, t_end: float):
    times = sorted({0.0} | {o for o in onsets if 0.0 < o < t_end})
    rows = [agonist_vector(act, [j for j, o in enumerate(onsets) if o <= t]) for t in times]
    if len(times) == 1:
        return rows[0]
    return Piecewise(np.r_[times, t_end], np.array(rows))


def mesh_controls(act: ArmActuators, onsets, T: float, N: int) -> np.ndarray:
    """The same profile on an N-interval mesh over [0, T] (nu, N): a start for the optimiser."""
    mids = (np.arange(N) + 0.5) * T / N
    return np.array([agonist_vector(act, [j for j, o in enumerate(onsets) if o <= t])
                     for t in mids]).T


def run_forward(problem: StrikeProblem, onsets, lock_until: float, t_end: float, n_out: int,
                rtol: float = 1e-10, method: str = "adams"):
    """Forward simulation of a strategy from the problem's initial state, CVODES."""
    n = problem.n
    x0 = np.asarray(problem.x0)
    locked = ({nm: lock_until for nm in joint_names(n)[1:]} if lock_until > 0 else None)
    return simulate(problem.chain, np.linspace(0.0, t_end, n_out),
                    control_input(problem.actuators, onsets, t_end), x0[:n], x0[n:],
                    actuators=problem.actuators, a0=problem.a0, locked=locked, events=(),
                    rtol=rtol, atol=rtol, method=method)


# --------------------------------------------------------------------------------------
# the release rule
# --------------------------------------------------------------------------------------
def joint_angles(q) -> np.ndarray:
    """Joint angles of the problem's convention: the shoulder's q1, then q_{j-1} - q_j (rad)."""
    q = np.atleast_2d(q)
    return np.column_stack([q[:, 0], q[:, :-1] - q[:, 1:]])


def objective_speed(problem: StrikeProblem, q, qd) -> np.ndarray:
    """The objective: the point's velocity along the direction (or its speed), m/s."""
    seg, dist = problem.speed_point()
    vel = dynamics_for(problem.chain).point(np.atleast_2d(q), np.atleast_2d(qd), seg, dist)[1]
    if problem.direction is None:
        return np.linalg.norm(vel, axis=1)
    return vel @ np.asarray(problem.direction)


def _margins(problem: StrikeProblem):
    """(path margin, terminal margin) functions of q (n_t, n): >= 0 when satisfied, rad."""
    lo, hi = problem.joint_bounds("path")
    names = list(problem.chain.coordinate_names)
    jn = list(joint_names(problem.n))
    term = [(names.index(nm), None, a, b) if nm in names else (None, jn.index(nm), a, b)
            for nm, a, b in problem.terminal_bounds or ()]

    def path(q):
        ja = joint_angles(q)
        with np.errstate(invalid="ignore"):
            return np.min(np.minimum(ja - lo, hi - ja), axis=1)

    def terminal(q):
        q = np.atleast_2d(q)
        ja = joint_angles(q)
        m = np.full(q.shape[0], np.inf)
        for i, j, a, b in term:
            v = q[:, i] if i is not None else ja[:, j]
            m = np.minimum(m, np.minimum(v - a, b - v))
        return m

    return path, terminal


#: What leaving a joint's range below its lower / above its upper bound means (joint angles
#: of ocp.model.human_rom: > 0 flexed for the elbow; for the wrist > 0 is extension with the
#: forearm pronated, flexion with it supinated).
ROM_SIDES = {"shoulder": ("behind the vertical (flexion > 180 deg)", "below hanging"),
             "elbow": ("hyperextension", "beyond full flexion"),
             "wrist": (("beyond full flexion", "beyond full extension") if FOREARM == "pronated"
                       else ("beyond full extension", "beyond full flexion"))}


def rom_exit(traj, problem: StrikeProblem, tol: float = 1e-9) -> dict:
    """First instant a joint leaves its range of motion by more than ``tol`` (rad) along
    ``traj`` (sampled), which joint and on which side; NaN/'' when it never does."""
    lo, hi = problem.joint_bounds("path")
    ja = joint_angles(traj.q)
    bad = (ja < lo - tol) | (ja > hi + tol)
    if not bad.any():
        return {"t": float("nan"), "joint": "", "side": "", "worst_deg": 0.0}
    k = int(np.flatnonzero(bad.any(axis=1))[0])
    j = int(np.flatnonzero(bad[k])[0])
    over = np.maximum(lo - ja, ja - hi)
    name = joint_names(problem.n)[j]
    below, above = ROM_SIDES[name]
    side = below if ja[k, j] < lo[j] else above
    return {"t": float(traj.t[k]), "joint": name, "side": side,
            "worst_deg": float(np.degrees(np.max(over)))}


def release(sim, problem: StrikeProblem, respect_rom: bool = True) -> dict:
    """The release time that maximises the objective on a forward simulation.

    Admissible: t within the horizon bounds, the terminal bounds satisfied at t, and (with
    ``respect_rom``) every joint within its range of motion on [0, t] -- the optimiser's
    constraints. The best output sample is refined with ``minimize_scalar`` on the exact
    states (``state_at``), admissibility boundaries by ``brentq``.
    """
    n, t = problem.n, sim.t
    lo, hi = problem.horizon_bounds
    path, terminal = _margins(problem)

    def state(tt):
        x = sim.state_at(float(tt))
        return x[None, :n], x[None, n:]

    def v_at(tt):
        return float(objective_speed(problem, *state(tt))[0])

    def crossing(fun, a, b):
        return brentq(lambda tt: float(fun(state(tt)[0])[0]), a, b, xtol=1e-12)

    v = objective_speed(problem, sim.q, sim.qd)
    pm, tm = path(sim.q), terminal(sim.q)
    t_exit = math.inf
    if respect_rom and (pm < 0).any():
        k = int(np.flatnonzero(pm < 0)[0])
        t_exit = crossing(path, t[k - 1], t[k]) if k > 0 else t[0]
    ok = (t >= lo - 1e-12) & (t <= hi + 1e-12) & (t <= t_exit) & (tm >= 0)
    if not ok.any():
        return {"t": float("nan"), "speed": float("nan"), "bound": "no admissible release"}
    k = int(np.flatnonzero(ok)[np.argmax(v[ok])])

    def edge(i_out, i_in):
        """The admissible end of the interval between samples i_in (ok) and i_out, and why."""
        if i_out < 0 or i_out >= t.size:
            return t[i_in], "end of simulation"
        if ok[i_out]:
            return t[i_out], "sample"
        a, b = sorted((t[i_in], t[i_out]))
        if t[i_out] < lo:
            return lo, "horizon lower bound"
        if t[i_out] > hi:
            return hi, "horizon upper bound"
        if t[i_out] > t_exit:
            return t_exit, "range of motion"
        return crossing(terminal, a, b), "terminal bound (alpha <= pi)"

    a, why_a = edge(k - 1, k)
    b, why_b = edge(k + 1, k)
    cands = [(v_at(a), a, why_a), (v_at(b), b, why_b)]
    if b > a:
        r = minimize_scalar(lambda tt: -v_at(tt), bounds=(a, b), method="bounded",
                            options={"xatol": 1e-9})
        cands.append((-float(r.fun), float(r.x), "interior maximum"))
    sp, tr, why = max(cands, key=lambda c: c[0])
    if why == "sample":
        why = "interior maximum"
    return {"t": tr, "speed": sp, "bound": why}


# --------------------------------------------------------------------------------------
# the strategies
# --------------------------------------------------------------------------------------
@dataclasses.dataclass
class Outcome:
    """One strategy at its optimum, with the trajectory from rest to release."""

    case: Case
    strategy: str
    kind: str
    traj: object
    t_release: float
    speed: float
    bound: str
    status: str
    message: str
    delay: float = float("nan")
    lock_until: float = 0.0
    speed_ignoring_rom: float = float("nan")
    t_release_ignoring_rom: float = float("nan")
    rom: dict = dataclasses.field(default_factory=dict)
    result: object = None          # the StrikeResult of an optimised strategy
    search: pd.DataFrame | None = None

    @property
    def name(self) -> str:
        return f"{self.strategy}_ideal" if self.kind == "ideal" else self.strategy

    @property
    def label(self) -> str:
        return f"{self.case.group}_{self.name}"


def forward_outcome(case: Case, kind: str, strategy: str, d: float, cfg: dict,
                    search: pd.DataFrame | None = None) -> Outcome:
    """A forward strategy at delay d: released by the rule, re-simulated from rest to
    release (n_out points) and checked against a BDF run at 100 times tighter tolerance."""
    problem = case.problems[kind]
    ons = onsets_of(strategy, case.n, d)
    lock = d if strategy == "delay" else 0.0
    hi = problem.horizon_bounds[1]
    sim = run_forward(problem, ons, lock, hi, cfg["search_points"])
    rel = release(sim, problem)
    free = release(sim, problem, respect_rom=False)
    rom = rom_exit(sim, problem)
    if not np.isfinite(rel["t"]):
        # no admissible release: a joint leaves its range before the earliest release time;
        # the trajectory is kept up to that instant (or the window's end), the speed is NaN
        t_end = rom["t"] if np.isfinite(rom["t"]) and rom["t"] > 0 else hi
        traj = run_forward(problem, ons, lock, t_end, cfg["n_out"])
        msg = (f"the {rom['joint']} leaves its range ({rom['side']}) at {rom['t']:.4f} s, before the "
               f"earliest release time {problem.horizon_bounds[0]} s; the trajectory is saved up to "
               "that instant")
        return Outcome(case, strategy, kind, traj, float("nan"), float("nan"), "none",
                       "no admissible release", msg, delay=d if strategy == "delay" else float("nan"),
                       lock_until=lock, speed_ignoring_rom=free["speed"],
                       t_release_ignoring_rom=free["t"], rom=rom, search=search)
    traj = run_forward(problem, ons, lock, rel["t"], cfg["n_out"])
    check = run_forward(problem, ons, lock, rel["t"], 3, rtol=1e-12, method="bdf")
    v_traj = float(objective_speed(problem, traj.q[-1], traj.qd[-1])[0])
    v_chk = float(objective_speed(problem, check.q[-1], check.qd[-1])[0])
    err = abs(v_traj - v_chk) / max(abs(v_chk), 1e-9)
    status = "verified" if err <= TOL and abs(v_traj - rel["speed"]) <= TOL * abs(v_chk) else \
        "verification_failed"
    msg = (f"forward simulation (CVODES Adams, rtol 1e-10); speed at release {v_traj:.6f} m/s, "
           f"BDF rtol 1e-12 re-run {v_chk:.6f} m/s (relative difference {err:.1e}); release "
           f"{rel['t']:.5f} s ({rel['bound']})")
    return Outcome(case, strategy, kind, traj, rel["t"], v_traj, rel["bound"], status, msg,
                   delay=d if strategy == "delay" else float("nan"), lock_until=lock,
                   speed_ignoring_rom=free["speed"], t_release_ignoring_rom=free["t"], rom=rom,
                   search=search)


def delay_search(case: Case, kind: str, cfg: dict, log) -> Outcome:
    """The delay strategy: grid over d in [0, t_max] then a bounded Brent search about the
    best grid point; d = 0 is simultaneous activation without a lock."""
    problem = case.problems[kind]
    hi = problem.horizon_bounds[1]
    seen = {}

    def f(d):
        d = float(np.clip(d, 0.0, hi))
        if d not in seen:
            sim = run_forward(problem, onsets_of("delay", case.n, d), d, hi, cfg["search_points"])
            sp = release(sim, problem)["speed"]
            seen[d] = sp if np.isfinite(sp) else -np.inf
        return seen[d]

    grid = np.linspace(0.0, hi, cfg["delay_grid"])
    vals = np.array([f(d) for d in grid])
    k = int(np.argmax(vals))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    r = minimize_scalar(lambda d: -f(d), bounds=(a, b), method="bounded",
                        options={"xatol": 1e-5, "maxiter": cfg["delay_maxiter"]})
    d_best = max(seen, key=seen.get)
    table = pd.DataFrame({"delay_s": list(seen), "speed_m_s": list(seen.values())})
    table["phase"] = ["grid" if any(abs(d - g) < 1e-15 for g in grid) else "refine"
                      for d in table["delay_s"]]
    table = table.sort_values("delay_s").reset_index(drop=True)
    out = forward_outcome(case, kind, "delay", d_best, cfg, table)
    log(f"  {case.group:<18} delay{'_ideal' if kind == 'ideal' else '':<7} d* = {d_best:.4f} s "
        f"({len(seen)} simulations, Brent {'converged' if r.success else 'stopped'}), "
        f"{out.speed:.3f} m/s at {out.t_release:.4f} s")
    return out


def optimise(case: Case, kind: str, ocp: StrikeOCP, pool, cfg: dict, seed, warm: Outcome,
             log) -> Outcome:
    """Excitations (or ideal torques) free: seeded multi-start with the delay strategy's
    profile as an extra start, verified by CVODES re-simulation."""
    problem = case.problems[kind]
    n_starts, n_screen = ((cfg["starts"], cfg["screen"]) if case.n == 2 else
                          (cfg["starts_3seg"], cfg["screen_3seg"]))
    U = mesh_controls(problem.actuators, onsets_of("delay", case.n, warm.delay), warm.t_release,
                      ocp.N)
    w0 = ocp.guess_from_controls(problem, warm.t_release, U, ocp.N, free_time=True)
    r = multistart(ocp, problem, n_starts=n_starts, seed=seed, warm=[w0], n_verify=cfg["n_verify"],
                   n_screen=n_screen, verify=VerifyOptions(max_N=cfg["max_N"]), progress=True,
                   label=f"{case.group} {kind}", pool=pool)
    if r.resim is None:
        raise RuntimeError(f"{case.group} optimised ({kind}): {r.status}: {r.message}")
    v = r.verification
    lo, hi = problem.horizon_bounds
    bound = ("free final time, at its upper bound" if r.horizon >= hi * (1 - 1e-4) else
             "free final time, at its lower bound" if r.horizon <= lo * (1 + 1e-4) else "free final time")
    # the re-simulation may pass a range by up to the verification tolerance: 1 % of the
    # smallest finite range counts as within
    lo_r, hi_r = problem.joint_bounds("path")
    width = np.where(np.isfinite(hi_r - lo_r), hi_r - lo_r, np.inf).min()
    out = Outcome(case, "optimised", kind, r.resim, float(r.horizon), float(v.speed_resim), bound,
                  r.status, r.message, rom=rom_exit(r.resim, problem, TOL * width), result=r)
    log(f"  {case.group:<18} {out.name:<13} {out.speed:.3f} m/s (collocation {r.speed_final:.3f}) "
        f"at {out.t_release:.4f} s, {r.status}, N = {r.N}")
    return out


# --------------------------------------------------------------------------------------
# energy: whip (joint force) or control (distal muscles)
# --------------------------------------------------------------------------------------
def actuator_torques(traj, act: ArmActuators) -> np.ndarray:
    """Joint torques (n_t, n) of the actuators alone, from the recorded controls and
    activations; differs from ``traj.tau`` only where a lock holds a joint."""
    nt = traj.t.size
    x = (np.column_stack([traj.extra[nm] for nm in act.state_names]) if act.n_states
         else np.zeros((nt, 0)))
    u = np.column_stack([traj.extra[nm] for nm in act.control_names])
    th, thd = act.joint_coordinates(traj.q, traj.qd)
    return act.evaluate(x, u, th, thd)["tau"]


def lumped_trajectory(traj):
    """The trajectory on the chain with its point masses lumped into their segments.

    ``ocp.analysis.energy_flow`` takes each segment's own mass and inertia but the lumped
    CM's velocity (``Chain.masses`` are the segments' own, the kinematics the dynamics'
    lumped ones), so with a ball in the hand its sub-chain energies miss the ball and
    their rates are not the energies' derivatives. On the lumped chain (the same
    dynamics, exactly) every term is consistent and the sub-chain energies include the
    ball.
    """
    ch = traj.chain
    if not ch.point_masses:
        return traj
    segs = [Segment(float(L), float(m), float(c), float(i), s.name)
            for L, m, c, i, s in zip(ch.lengths, ch.lumped_masses, ch.lumped_coms,
                                     ch.lumped_inertias, ch.segments)]
    lumped = Chain(segs, g=ch.g, coordinate_names=ch.coordinate_names)
    return Trajectory.from_states(lumped, traj.t, traj.q, traj.qd, traj.tau, work=traj.work,
                                  convention=traj.convention, extra=traj.extra)


def energy_analysis(traj, act: ArmActuators) -> tuple[pd.DataFrame, dict]:
    """Energy flow per joint and its budget from rest to release, with the torque on each
    distal sub-chain split into the actuators' part and a lock's holding moment.

    For joint j >= 2 (sub-chain j = segments j..n: the forearm and hand for j = 2):
    gain = transfer through the joint force + lock moment's work + actuators' work on the
    sub-chain (the last two are energy_budget's ``subchain{j}_torque_work_J``).
    """
    traj = lumped_trajectory(traj)
    n = traj.chain.n
    ef = energy_flow(traj, per_joint=True)
    bud = energy_budget(traj, per_joint=True)
    tau_a = actuator_torques(traj, act)
    tau_lock = traj.tau - tau_a
    t = traj.t

    def cum(y):
        return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])

    for j in range(2, n + 1):
        p_lock = tau_lock[:, j - 1] * traj.qd[:, j - 1]
        p_tr = ef[f"power_transfer_joint{j}"].to_numpy()
        p_act = ef[f"subchain{j}_torque_power"].to_numpy() - p_lock
        e = ef[f"subchain{j}_energy"].to_numpy()
        ef[f"power_lock_on_subchain{j}"] = p_lock
        ef[f"power_actuators_on_subchain{j}"] = p_act
        ef[f"cum_transfer_joint{j}_J"] = cum(p_tr)
        ef[f"cum_lock_on_subchain{j}_J"] = cum(p_lock)
        ef[f"cum_actuators_on_subchain{j}_J"] = cum(p_act)
        ef[f"subchain{j}_energy_gain_J"] = e - e[0]
        gain = bud[f"subchain{j}_energy_gain_J"]
        lock = float(np.trapezoid(p_lock, t))
        actw = bud[f"subchain{j}_torque_work_J"] - lock
        tr = bud[f"transfer_joint{j}_J"]
        bud[f"lock_work_on_subchain{j}_J"] = lock
        bud[f"actuator_work_on_subchain{j}_J"] = actw
        bud[f"lock_share_joint{j}"] = lock / gain if gain else float("nan")
        bud[f"actuator_share_joint{j}"] = actw / gain if gain else float("nan")
        bud[f"whip_share_joint{j}"] = (tr + lock) / gain if gain else float("nan")
        bud[f"balance_residual_joint{j}_J"] = gain - (tr + lock + actw)
    for j in range(1, n + 1):
        ef[f"cum_work_joint{j}_J"] = cum(ef[f"power_joint{j}"].to_numpy())
    return ef, bud


def onset_times(traj, act: ArmActuators) -> list[float]:
    """First time each joint's agonist control reaches half its upper bound (s); NaN if never."""
    ub = act.control_bounds()[1]
    out = []
    for k in agonist_index(act):
        u = traj.extra[act.control_names[k]]
        hit = np.flatnonzero(u >= 0.5 * ub[k])
        out.append(float(traj.t[hit[0]]) if hit.size else float("nan"))
    return out


def timing(traj, act: ArmActuators) -> dict:
    """Onsets, peaks of the segments' angular speeds, joint velocities, what decelerates."""
    n = traj.chain.n
    names = traj.chain.coordinate_names
    m = strike_metrics(traj)
    dec = deceleration_causes(traj)
    out = {}
    ons = onset_times(traj, act)
    for j in range(n):
        out[f"t_onset_joint{j + 1}_s"] = ons[j]
    for j in range(2, n + 1):
        out[f"onset_delay_joint{j}_s"] = ons[j - 1] - ons[0]
    for i, nm in enumerate(names):
        out[f"t_peak_seg{i + 1}_s"] = m[f"t_peak_{nm}_dot"]
        out[f"peak_seg{i + 1}_rad_s"] = m[f"peak_{nm}_dot"]
    out["proximal_to_distal"] = m["proximal_to_distal"]
    th, thd = act.joint_coordinates(traj.q, traj.qd)
    for j in range(2, n + 1):  # positive theta_j' turns the distal segment forward (agonist)
        out[f"peak_joint{j}_forward_velocity_deg_s"] = float(np.degrees(thd[:, j - 1].max()))
        rel = np.degrees(traj.q[:, j - 2] - traj.q[:, j - 1])
        out[f"joint{j}_angle_release_deg"] = float(rel[-1])
        out[f"joint{j}_angle_max_deg"] = float(rel.max())
        out[f"joint{j}_angle_min_deg"] = float(rel.min())
    tau1 = traj.tau[:, 0]
    rev = np.flatnonzero((tau1[:-1] > 0) & (tau1[1:] < 0))
    out["t_shoulder_reversal_s"] = float(traj.t[rev[0] + 1]) if rev.size else float("nan")
    out["t_shoulder_last_reversal_s"] = float(traj.t[rev[-1] + 1]) if rev.size else float("nan")
    out["shoulder_torque_min_Nm"] = float(tau1.min())
    out["shoulder_torque_release_Nm"] = float(tau1[-1])
    out["countermovement_deg"] = float(np.degrees(traj.q[0, 0] - traj.q[:, 0].min()))
    out["deceleration_seg1"] = dec["verdict"]
    if n > 2:
        out["deceleration_seg2"] = dec["segments"][names[1]]["verdict"]
    out["active_deceleration_seg1"] = m["active_deceleration"]
    return out


# --------------------------------------------------------------------------------------
# the published model: Alexander (1991), underarm throw, rebuilt
# --------------------------------------------------------------------------------------
#: Alexander's underarm throw as parameterised in the course code kuo-courses/hw08-w20
#: (rununderarmthrowopt.m, citing Alexander 1991, J theor Biol 150:349-372). Dimensionless:
#: lengths in units of s, masses of M (body mass), time of sqrt(s/g), torques of M g s;
#: gravity neglected (the code multiplies g by 0; its notebook says Alexander's model
#: has none). Real units in the code's comment: s = 0.44 m, M = 70 kg, g = 9.81 m/s^2.
ALEXANDER = dict(G=3.0, w_max=8.0, T_max=0.7, l_ua=0.8, l_fa=0.8, r_ua=0.41, r_fa=0.28,
                 m_ua=0.033, m_fa=0.021, m_ball=0.011, t_max=1.4, s_m=0.44, M_kg=70.0, g=9.81)
#: The course code's documented results (comment at the end of rununderarmthrowopt):
#: the optimal-delay throw 8.66966 (all three fmincon algorithms), and its spline
#: optimisations of the elbow alone / both joints, best 8.87026 / 8.80693.
ALEXANDER_DOCUMENTED = {"delay": 8.66966, "spline_elbow_best": 8.87026, "spline_both_best": 8.80693,
                        "spline_all_range": (8.48988, 8.87026)}
ALEXANDER_SOURCE = ("kuo-courses/hw08-w20, rununderarmthrowopt.m (A. Kuo's course code, 'the "
                    "underarm throwing model by Alexander'), parameters and documented results; "
                    "equations in AlexanderThrowingModels.nb of the same repository; the model of "
                    "Alexander, R. McN. (1991), Optimum timing of muscle activation for simple "
                    "models of throwing, J theor Biol 150:349-372 (the paper itself not read)")


def alexander_chain_and_actuators(smoothing: float = 0.01):
    P = ALEXANDER
    chain = Chain((Segment(P["l_ua"], P["m_ua"], P["r_ua"], 0.0, "upper_arm"),
                   Segment(P["l_fa"], P["m_fa"], P["r_fa"], 0.0, "forearm_hand")), g=0.0,
                  point_masses=(PointMass(1, P["l_fa"], P["m_ball"], "ball"),))

    def gen(name, tau):
        return TorqueGenerator(name, tau_iso=tau, w_max=P["w_max"], curvature=P["G"], ecc_plateau=1.0,
                               smoothing=smoothing, activation="direct", source=ALEXANDER_SOURCE)

    # the negative generators are absent in the model (torques >= 0): a token 1e-9 M g s
    act = ArmActuators([
        JointActuator("shoulder", gen("shoulder", P["T_max"]), gen("shoulder (absent)", 1e-9), "extension"),
        JointActuator("elbow", gen("elbow", P["T_max"]), gen("elbow (absent)", 1e-9), "extension")])
    return chain, act


def alexander_problem(smoothing: float = 0.01) -> StrikeProblem:
    chain, act = alexander_chain_and_actuators(smoothing)
    return StrikeProblem(chain, horizon=(0.05, ALEXANDER["t_max"]), actuators=act,
                         objective="point_speed", point="ball", x0=(0.0, 0.0, 0.0, 0.0),
                         terminal_bounds={"alpha": (-np.inf, math.pi)})


def alexander_reference(d: float) -> float:
    """Independent port of the course code's equations (sharp Hill curve, its formula also
    for lengthening): the maximal ball speed of the delay throw, scipy (rtol 1e-11)."""
    P = ALEXANDER
    lua, lfa, rua, rfa = P["l_ua"], P["l_fa"], P["r_ua"], P["r_fa"]
    mua, mfa, mb = P["m_ua"], P["m_fa"], P["m_ball"]
    G, wm, Tm = P["G"], P["w_max"], P["T_max"]
    h = lua * (lfa * mb + mfa * rfa)
    M11, M22 = mb * lua**2 + mfa * lua**2 + mua * rua**2, mb * lfa**2 + mfa * rfa**2

    def T(w):
        return Tm * (wm - w) / (wm + G * w) if w < wm else 0.0

    def phase1(t, x):
        a = T(x[2]) / (M11 + 2 * h + M22)
        return [x[2], x[3], a, a]

    def phase2(t, x):
        q1, q2, u1, u2 = x
        Ts, Te = T(u1), T(u2 - u1)
        c, s = math.cos(q1 - q2), math.sin(q1 - q2)
        M = np.array([[M11, h * c], [h * c, M22]])
        ud = np.linalg.solve(M, [Ts - Te - s * h * u2**2, Te + s * h * u1**2])
        return [u1, u2, ud[0], ud[1]]

    def shoulder_180(t, x):
        return x[0] - math.pi
    shoulder_180.terminal, shoulder_180.direction = True, 1

    def speed(x):
        q1, q2, u1, u2 = x
        return math.hypot(u1 * lua * math.sin(q1) + u2 * lfa * math.sin(q2),
                          u1 * lua * math.cos(q1) + u2 * lfa * math.cos(q2))

    kw = dict(rtol=1e-11, atol=1e-12, dense_output=True, events=shoulder_180)
    s1 = solve_ivp(phase1, (0.0, d), [0.0, 0.0, 0.0, 0.0], **kw)
    sols = [s1]
    if s1.status == 0:
        sols.append(solve_ivp(phase2, (d, P["t_max"]), s1.y[:, -1], **kw))
    best = 0.0
    for s in sols:
        tt = np.linspace(s.t[0], s.t[-1], 2001)
        sp = np.array([speed(s.sol(x)) for x in tt])
        k = int(np.argmax(sp))
        a, b = tt[max(k - 1, 0)], tt[min(k + 1, tt.size - 1)]
        r = minimize_scalar(lambda x, s=s: -speed(s.sol(x)), bounds=(a, b), method="bounded",
                            options={"xatol": 1e-10})
        best = max(best, sp[k], -float(r.fun))
    return best


def _best_delay(f, grid) -> float:
    """The delay maximising ``f`` (memoised in its ``seen`` dict): the grid, then Brent."""
    vals = [f(float(d)) for d in grid]
    k = int(np.argmax(vals))
    minimize_scalar(lambda d: -f(float(d)), bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]),
                    method="bounded", options={"xatol": 1e-6})
    return max(f.seen, key=f.seen.get)


def _memo(fun):
    seen = {}

    def f(d):
        if d not in seen:
            seen[d] = fun(d)
        return seen[d]
    f.seen = seen
    return f


def alexander_study(cfg: dict, seed, log) -> dict:
    """Rebuild the published model: its delay optimum with the package's forward simulation
    (lock, direct activation, smooth Hill curve at the default smoothing 0.01 and at 0.001),
    an exact port of its equations, and the package's optimiser with both joints free."""
    P = ALEXANDER
    grid = np.linspace(0.02, 1.0, cfg["alex_grid"])  # the course code's sweep: 30 points
    pkg = {}
    for eps in (0.01, 0.001):
        problem = alexander_problem(eps)
        pkg[eps] = _memo(lambda d, p=problem: release(run_forward(p, [0.0, d], d, P["t_max"], 1401),
                                                      p)["speed"])
        pkg[eps].delay = _best_delay(pkg[eps], grid)
    ref = _memo(alexander_reference)
    ref.delay = _best_delay(ref, grid)
    sweep = pd.DataFrame({"delay": grid, "speed_package": [pkg[0.01](float(d)) for d in grid],
                          "speed_package_smoothing_0.001": [pkg[0.001](float(d)) for d in grid],
                          "speed_reference": [ref(float(d)) for d in grid]})
    # the package's optimiser: both activations free in [0, 1] (torques 0..T_max times f_v)
    problem = alexander_problem()
    ocp = StrikeOCP(N=cfg["alex_N"], actuators=problem.actuators)
    opt = multistart(ocp, problem, n_starts=cfg["alex_starts"], seed=seed, n_verify=3,
                     n_screen=cfg["screen"], verify=VerifyOptions(max_N=4 * cfg["alex_N"]),
                     progress=True, label="Alexander 1991")
    doc = ALEXANDER_DOCUMENTED["delay"]
    v_pkg, v_sharp, v_ref = (pkg[0.01].seen[pkg[0.01].delay], pkg[0.001].seen[pkg[0.001].delay],
                             ref.seen[ref.delay])
    out = {
        "source": ALEXANDER_SOURCE, "parameters": dict(P), "documented": ALEXANDER_DOCUMENTED,
        "delay_package": pkg[0.01].delay, "speed_package": v_pkg,
        "delay_package_smoothing_0.001": pkg[0.001].delay, "speed_package_smoothing_0.001": v_sharp,
        "delay_reference": ref.delay, "speed_reference": v_ref,
        "rel_diff_package_vs_documented": v_pkg / doc - 1,
        "rel_diff_package_smoothing_0.001_vs_documented": v_sharp / doc - 1,
        "rel_diff_reference_vs_documented": v_ref / doc - 1,
        "optimised_speed": float(opt.verification.speed_resim) if opt.verification else float("nan"),
        "optimised_status": opt.status, "optimised_horizon": float(opt.horizon),
        "optimised_message": opt.message, "velocity_unit_m_s": math.sqrt(P["g"] * P["s_m"]),
        "time_unit_s": math.sqrt(P["s_m"] / P["g"]), "sweep": sweep,
    }
    log(f"  Alexander (1991): optimal delay {pkg[0.01].delay:.4f} -> {v_pkg:.5f} (package), "
        f"{pkg[0.001].delay:.4f} -> {v_sharp:.5f} (package, smoothing 0.001), {ref.delay:.4f} -> "
        f"{v_ref:.5f} (exact port), documented {doc}; optimiser {out['optimised_speed']:.4f} "
        f"({opt.status})")
    return out


# --------------------------------------------------------------------------------------
# rows and figures
# --------------------------------------------------------------------------------------
def outcome_row(o: Outcome, budget: dict, tim: dict) -> dict:
    n = o.case.n
    tr = o.traj
    row = dict(case=o.label, group=o.case.group, arm=o.case.sex, segments=n, task=o.case.task,
               strategy=o.name, base_strategy=o.strategy, actuators=o.kind,
               body_mass_kg=DE_LEVA_REFERENCE[o.case.sex][0], height_m=DE_LEVA_REFERENCE[o.case.sex][1],
               objective="ball forward velocity" if o.case.task == "ball" else "hand forward velocity",
               speed_forward_m_s=o.speed, hand_speed_m_s=float(tr.hand_speed[-1]),
               release_time_s=o.t_release, release_bound=o.bound, delay_s=o.delay,
               lock_until_s=o.lock_until, status=o.status, success=o.status == "verified",
               speed_ignoring_rom_m_s=o.speed_ignoring_rom,
               release_time_ignoring_rom_s=o.t_release_ignoring_rom,
               leaves_rom=bool(np.isfinite(o.rom.get("t", np.nan))),
               t_leaves_rom_s=o.rom.get("t", np.nan), rom_joint=o.rom.get("joint", ""),
               rom_side=o.rom.get("side", ""), rom_worst_deg=o.rom.get("worst_deg", 0.0),
               alpha_release_rad=float(tr.q[-1, 0]),
               max_work_energy_residual_J=float(np.abs(tr.work_energy_residual).max()))
    r = o.result
    if r is not None:
        v, s = r.verification, r.search
        row.update(speed_collocation_m_s=r.speed_final, resim_rel_error=v.resim_rel_error,
                   state_rel_dev=v.state_rel_dev, mesh_intervals=r.N, iterations=r.iterations,
                   starts=s.n_starts, starts_converged=s.starts_converged, starts_rejected=s.rejected,
                   distinct_optima=len(s.distinct_optima),
                   solve_time_s=float(r.starts["solve_time_s"].sum()))
    else:
        row.update(speed_collocation_m_s=np.nan, resim_rel_error=np.nan, state_rel_dev=np.nan,
                   mesh_intervals=0, iterations=0, starts=0, starts_converged=0, starts_rejected=0,
                   distinct_optima=0, solve_time_s=0.0)
    # the brief's names for the forearm (sub-chain 2: forearm and hand)
    row.update(forearm_energy_gain_J=budget["subchain2_energy_gain_J"],
               transfer_to_forearm_J=budget["transfer_joint2_J"],
               lock_work_on_forearm_J=budget["lock_work_on_subchain2_J"],
               distal_muscle_work_on_forearm_J=budget["actuator_work_on_subchain2_J"],
               whip_share=budget["whip_share_joint2"], control_share=budget["actuator_share_joint2"])
    row.update({k: v for k, v in budget.items()})
    row.update(tim)
    row["message"] = o.message
    return row


def stick_panels(outs: list[Outcome], title: str, n_frames: int = 12):
    """Stick figures of each strategy from rest to release, equal axes (m)."""
    k = len(outs)
    cols = min(k, 4)
    rows = int(np.ceil(k / cols))
    lim = 1.15 * float(np.sum(outs[0].traj.chain.lengths))
    ys = np.concatenate([o.traj.kin["joints"][..., 1].ravel() for o in outs])
    ylo, yhi = max(-lim, ys.min() - 0.15 * lim), min(lim, ys.max() + 0.15 * lim)
    fig, axs = plt.subplots(rows, cols, figsize=(3.6 * cols, (3.0 * (yhi - ylo) / (2 * lim) + 1.1) * rows
                                                 + 0.4), squeeze=False)
    cmap = plt.get_cmap("viridis")
    for ax, o in zip(axs.flat, outs):
        tr = o.traj
        idx = np.linspace(0, tr.t.size - 1, n_frames).round().astype(int)
        for j, i in enumerate(idx):
            xy = tr.kin["joints"][i]
            ax.plot(xy[:, 0], xy[:, 1], "-", color=cmap(j / (n_frames - 1)), lw=1.0)
        xy = tr.kin["joints"][-1]
        ax.plot(xy[:, 0], xy[:, 1], "-o", color="crimson", lw=2.0, ms=3, label="release")
        ax.plot(tr.kin["hand"][:, 0], tr.kin["hand"][:, 1], color="0.6", lw=0.8, label="hand path")
        ax.plot(0, 0, "ks", ms=5)
        ya = ylo + 0.08 * (yhi - ylo)
        ax.annotate("", xy=(0.9 * lim, ya), xytext=(0.5 * lim, ya),
                    arrowprops=dict(arrowstyle="->", color="0.4"))
        ax.text(0.5 * lim, ya + 0.04 * (yhi - ylo), "forward (+x)", fontsize=7, color="0.4")
        ax.set_aspect("equal")
        ax.set_xlim(-lim, lim)
        ax.set_ylim(ylo, yhi)
        ax.set_title(f"{o.name}\n{o.speed:.2f} m/s at t = {o.t_release:.3f} s" if np.isfinite(o.speed)
                     else f"{o.name}\nno admissible release ({o.rom['joint']} leaves its range "
                          f"at {o.rom['t']:.3f} s)", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
    for ax in list(axs.flat)[k:]:
        ax.axis("off")
    axs.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def controls_figure(outs: list[Outcome], title: str):
    """Agonist and antagonist activations (muscles) or torque fractions (ideal), and the
    joint torques, of each strategy over time."""
    fig, axs = plt.subplots(len(outs), 2, figsize=(11, 2.3 * len(outs)), squeeze=False)
    for r, o in enumerate(outs):
        act = o.case.problems[o.kind].actuators
        tr = o.traj
        ax = axs[r, 0]
        if act.n_states:
            for nm in act.state_names:
                ax.plot(tr.t, tr.extra[nm], lw=1.2, label=nm[:-2] if nm.endswith(".a") else nm)
            ax.set_ylabel("activation (0-1)")
        else:
            ub = act.control_bounds()[1]
            lb = act.control_bounds()[0]
            for i, nm in enumerate(act.control_names):
                u = tr.extra[nm]
                ax.plot(tr.t, np.where(u >= 0, u / ub[i], -u / lb[i]), lw=1.2,
                        label=f"{nm} (+: agonist, -: antagonist)")
            ax.set_ylabel("torque / tau_iso (-)")
        if o.lock_until > 0:
            ax.axvline(o.lock_until, color="k", ls=":", lw=1, label="lock released")
        ax.set_title(f"{o.name}: {'activations' if act.n_states else 'ideal torques'}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="best")
        ax = axs[r, 1]
        for j, nm in enumerate(joint_names(o.case.n)):
            ax.plot(tr.t, tr.tau[:, j], lw=1.2, label=f"{nm} torque")
        ax.set_ylabel("joint torque (N m)")
        ax.set_title(f"{o.name}: joint torques (a lock's holding torque while locked)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="best")
    for ax in axs[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def speed_figure(outs: list[Outcome], searches: dict, title: str):
    """The objective (forward velocity) over time of each strategy with its release marked,
    and the delay searches (speed at release against the delay)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for o in outs:
        p = o.case.problems[o.kind]
        v = objective_speed(p, o.traj.q, o.traj.qd)
        ls = "--" if o.kind == "ideal" else "-"
        line, = a1.plot(o.traj.t, v, ls, lw=1.3, label=o.name)
        a1.plot(o.t_release, o.speed, "o", color=line.get_color(), ms=5)
    a1.set_xlabel("t (s)")
    a1.set_ylabel("forward velocity of the objective point (m/s)")
    a1.set_title("from rest to release (dot)", fontsize=9)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7)
    for kind, tab in searches.items():
        a2.plot(tab["delay_s"], tab["speed_m_s"], ".-" if kind == "muscle" else ".--", label=kind)
    a2.set_xlabel("delay d of the distal agonists (s)")
    a2.set_ylabel("forward velocity at release (m/s)")
    a2.set_title("delay strategy: 1-D search (d = 0: simultaneous)", fontsize=9)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def energy_figure(outs: list[Outcome], frames: dict, title: str):
    """Energy flow per joint: cumulative work of each joint's actuators and the energy the
    distal sub-chain(s) receive through the joint force, lock and distal muscles (J)."""
    n = outs[0].case.n
    fig, axs = plt.subplots(len(outs), n, figsize=(5.2 * n, 2.3 * len(outs)), squeeze=False)
    for r, o in enumerate(outs):
        ef = frames[o.label]
        t = ef["t"]
        ax = axs[r, 0]
        for j in range(1, n + 1):
            ax.plot(t, ef[f"cum_work_joint{j}_J"], lw=1.2, label=f"work of {joint_names(n)[j - 1]} torque")
        ax.plot(t, ef["subchain1_energy"] - ef["subchain1_energy"].iloc[0], "k:", lw=1,
                label="arm energy gain")
        ax.set_title(f"{o.name}: joint work", fontsize=9)
        ax.set_ylabel("J")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
        for j in range(2, n + 1):
            ax = axs[r, j - 1]
            ax.plot(t, ef[f"subchain{j}_energy_gain_J"], "k", lw=1.6, label="energy gain")
            ax.plot(t, ef[f"cum_transfer_joint{j}_J"], lw=1.2, label="through the joint force (whip)")
            ax.plot(t, ef[f"cum_lock_on_subchain{j}_J"], lw=1.2, label="lock's holding moment")
            ax.plot(t, ef[f"cum_actuators_on_subchain{j}_J"], lw=1.2,
                    label="distal muscles or torques (control)")
            part = "forearm + hand" if j == 2 else "hand"
            ax.set_title(f"{o.name}: energy into the {part}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6)
    for ax in axs[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def answer_figure(table: pd.DataFrame):
    """The answer: forward speed at release of every strategy, per arm and task, with the
    published ranges of ball speeds."""
    groups = list(dict.fromkeys(table["group"]))
    names = list(dict.fromkeys(table["strategy"]))
    fig, ax = plt.subplots(figsize=(max(9, 1.9 * len(groups)), 5))
    w = 0.8 / len(names)
    cmap = plt.get_cmap("tab10")
    for i, nm in enumerate(names):
        vals = [table[(table["group"] == g) & (table["strategy"] == nm)]["speed_forward_m_s"].mean()
                for g in groups]
        x = np.arange(len(groups)) + (i - (len(names) - 1) / 2) * w
        ax.bar(x, vals, w, label=nm, color=cmap(i % 4), hatch="//" if nm.endswith("_ideal") else None,
               alpha=0.6 if nm.endswith("_ideal") else 1.0)
        for xi, v in zip(x, vals):
            if not np.isfinite(v):
                ax.text(xi, 0.3, "no admissible release", rotation=90, fontsize=6, ha="center",
                        va="bottom")
    for lit, c in zip(LITERATURE[:3], ("0.3", "0.55", "0.75")):
        ax.axhspan(lit["low"], lit["high"], color=c, alpha=0.25, lw=0)
        ax.text(len(groups) - 0.45, lit["high"], lit["what"].split(",")[0], fontsize=7, va="bottom",
                ha="right")
    ax.set_xticks(np.arange(len(groups)), groups, fontsize=8)
    ax.set_ylabel("forward velocity at release (m/s)")
    ax.set_title("Whip or control: forward speed at release (bands: published human ball speeds, "
                 "whole-body throws)", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------
def _f(x, fmt=".2f"):
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, fmt)


def summary_lines(T: pd.DataFrame, segments) -> list[str]:
    """The answer in a few sentences, every number from the table."""
    out = []
    speeds = T.pivot_table(index="group", columns="strategy", values="speed_forward_m_s", sort=False)
    shares = T.pivot_table(index="group", columns="strategy", values="whip_share", sort=False)

    def rng(v, fmt=".0f", pct=False):
        v = pd.Series(v).dropna() * (100 if pct else 1)
        lo, hi = format(v.min(), fmt), format(v.max(), fmt)
        return (lo if lo == hi else f"{lo}-{hi}") + (" %" if pct else "")

    for n in segments:
        rows = [g for g in speeds.index if f"_{n}seg_" in g]
        S, W = speeds.loc[rows], shares.loc[rows]
        arm = ("two-segment arm (forearm and hand one segment)" if n == 2
               else "three-segment arm (with the hand)")
        out.append(
            f"- **{arm.capitalize()}, muscles**: the optimised strike reaches {rng(S['optimised'], '.1f')} "
            f"m/s forward at release (hand and ball, {' and '.join(dict.fromkeys(T['arm']))} arm). The "
            f"delay strategy falls {rng(1 - S['delay'] / S['optimised'], '.0f', True)} short of it, "
            f"simultaneous activation {rng(1 - S['simultaneous'] / S['optimised'], '.0f', True)}, and "
            "the free whip reaches only "
            f"{rng(S['free_whip'] / S['optimised'], '.0f', True)} of it. In the optimised strike "
            f"{rng(W['optimised'], '.0f', True)} of the forearm-and-hand's energy gain arrives through "
            "the elbow's joint force (the whip) and the rest is the distal muscles' work (control).")
        out.append(
            f"- **{arm.capitalize()}, ideal torques** at the same isometric strengths: "
            f"{rng(S['optimised_ideal'], '.1f')} m/s optimised, "
            f"{rng(S['optimised_ideal'] / S['optimised'], '.1f')} times the muscles'; the whip share "
            f"falls to {rng(W['optimised_ideal'], '.0f', True)}. The difference is the torque-velocity "
            "limit: a muscle's torque falls as its joint speeds up, so its work on a fast segment is "
            "small; the energy passed through the joint force has no such limit.")
    if 3 in segments and 2 in segments:
        gain = []
        for g in speeds.index:
            if "_3seg_" in g:
                g2 = g.replace("_3seg_", "_2seg_")
                if g2 in speeds.index:
                    gain.append(speeds.loc[g, "optimised"] / speeds.loc[g2, "optimised"] - 1)
        h = T[(T["segments"] == 3) & (T["strategy"] == "optimised")]
        out.append(f"- The hand segment adds {rng(gain, '.0f', True)} to the optimised muscle strike; its "
                   f"energy arrives {rng(h['whip_share_joint3'], '.0f', True)} through the wrist's joint "
                   "force: the hand is whipped, the wrist muscles add almost nothing net.")
    ball = T[(T["task"] == "ball") & (T["actuators"] == "muscle")]["speed_forward_m_s"]
    out.append(f"- Ball speeds with muscles, {rng(ball, '.1f')} m/s, are far below published whole-body "
               "throws and spikes (17.8-37.4 m/s): the model is an arm alone in one plane.")
    return out


def write_report(path: Path, table: pd.DataFrame, alex: dict, cfg: dict, args, wall: float,
                 wrist: tuple, segments: tuple, acts: dict):
    T = table
    L = ["# The human strike: whip or control, for a human arm with muscle-like limits", ""]
    if args.quick:
        L += ["**Quick mode**: one arm, few starts, a coarse mesh and a coarse delay grid; the numbers "
              "are a smoke test, not results.", ""]
    L += ["## Summary", ""] + summary_lines(T, segments) + [""]
    L += [
        f"Wall time of this run: **{wall:.0f} s** on {cfg['workers']} worker process(es) "
        f"({os.cpu_count()} cores visible).", "",
        "## What was computed", "",
        "A planar arm (de Leva 1996 segments, shoulder fixed, no trunk) strikes forward (+x) in "
        "the sagittal plane. Every joint is driven by the package's Hill-type torque generators "
        "(flexors and extensors, torque-velocity curve, first-order activation dynamics with "
        "15 ms / 60 ms time constants) at their default, published strengths; gravity acts.",
        f"Start: at rest, muscles relaxed, upper arm {SHOULDER0_DEG:.0f} deg from the backward "
        f"horizontal (10 deg in front of the vertical, shoulder flexion 170 deg), elbow flexed "
        f"{ELBOW0_RAD:.1f} rad ({math.degrees(ELBOW0_RAD):.0f} deg), the forearm behind the head"
        + (f"; with the hand, the wrist extended {WRIST0_RAD} rad ({math.degrees(WRIST0_RAD):.0f} "
           "deg, forearm pronated: the palm leads)" if 3 in segments else "") + ".",
        "Task: maximise the forward (+x) velocity of the hand (task `hand`) or of a 0.145 kg ball "
        "held at the hand (task `ball`, a point mass at the distal end) at release; release time "
        f"free in [{HORIZON[0]}, {HORIZON[1]}] s; at release the upper arm may not have passed the "
        "forward horizontal (alpha <= pi); along the way the joints stay in their ranges of motion "
        "(elbow 0-150 deg, AAOS; shoulder flexion <= 180 deg, i.e. alpha >= pi/2"
        + ("; wrist 80 deg flexion, 70 deg extension" if 3 in segments else "") + ").",
        "",
        "Strategies (each at its optimum; rows of `strategies.csv`):",
        "",
        "- `free_whip`: shoulder agonists (the positive generator, which swings the arm forward) "
        "fully excited from t = 0, the distal muscles relaxed: a forward simulation.",
        "- `simultaneous`: every agonist fully excited from t = 0 (the delay strategy at d = 0).",
        "- `delay`: shoulder agonists from t = 0, the distal joint(s) locked at their initial angle "
        "until d, then their agonists fully excited (`simulate(..., locked=...)`); d from a "
        f"{cfg['delay_grid']}-point grid on [0, {HORIZON[1]}] s and a bounded Brent search "
        "(`scipy.optimize.minimize_scalar`) about the best grid point.",
        f"- `optimised`: the excitations free (activation dynamics), a seeded multi-start "
        f"({cfg['starts']} starts on 2 segments"
        + (f", {cfg['starts_3seg']} on 3" if 3 in segments else "")
        + f", {cfg['screen']} screened profiles, the delay strategy's profile as one more start) of "
        f"Radau-3 collocation on N = {cfg['N']} intervals; each optimum verified by CVODES "
        f"re-simulation (mesh doubled up to N = {cfg['max_N']} until speed and states agree to 1 %).",
        "- `*_ideal`: the same four with ideal torque sources at the generators' isometric "
        "strengths (`IdealTorque(tau_max_pos, tau_max_neg) = tau_iso` of the positive and negative "
        "generator): no torque-velocity limit, instant activation.",
        "",
        "Release rule, the same for all: the forward-simulated strategies are released at the "
        "time that maximises the objective among the admissible times (within the bounds, "
        "alpha <= pi, every joint within its range up to then: the optimiser's own constraints), "
        f"found on a {1e3 * HORIZON[1] / (cfg['search_points'] - 1):.2f} ms grid and refined on the "
        "exact CVODES states (Brent; boundaries by root finding); the optimiser's release is its "
        "free final time. Forward strategies are checked by re-running the released strike with "
        "CVODES BDF at rtol 1e-12 (status `verified` when the speeds agree to 1 %).",
        "",
    ]
    bad = T[T["status"] != "verified"]
    L += [f"Status: {int((T['status'] == 'verified').sum())} of {len(T)} strategy rows are "
          "`verified`." + ("" if bad.empty else " NOT verified: " + "; ".join(
              f"{r.case} ({r.status}: {r.message})" for r in bad.itertuples()))]
    if 3 not in segments:
        why = ("quick mode runs two segments only" if wrist[0] else wrist[1])
        L += ["", f"Three-segment arm (with the hand): not run ({why})."]
    L += ["", "## The answer: forward speed at release (m/s)", "",
          "| arm | task | " + " | ".join(STRATEGIES) + " | " +
          " | ".join(s + "_ideal" for s in STRATEGIES) + " |",
          "|---|---|" + "---|" * (2 * len(STRATEGIES))]
    for _, G in T.groupby("group", sort=False):
        S = G.set_index("strategy")
        vals = [_f(S.loc[s, "speed_forward_m_s"]) for s in STRATEGIES] + \
               [_f(S.loc[s + "_ideal", "speed_forward_m_s"]) for s in STRATEGIES]
        L.append(f"| {G['arm'].iloc[0]} ({G['segments'].iloc[0]} seg.) | {G['task'].iloc[0]} | "
                 + " | ".join(vals) + " |")
    L += ["", "Release times (s), the constraint that decides them, and the optimal delays:", "",
          "| arm | task | strategy | release (s) | decided by | delay d* (s) | hand speed (m/s) | status |",
          "|---|---|---|---|---|---|---|---|"]
    for r in T.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {_f(r.release_time_s, '.4f')} | "
                 f"{r.release_bound} | {_f(r.delay_s, '.4f')} | {r.hand_speed_m_s:.2f} | {r.status} |")
    # orderings
    L += ["", "Orderings (the claim tested by `tests/test_study_human_strike.py`, 1 % slack: the "
          "verification tolerance):", ""]
    for g, G in T.groupby("group", sort=False):
        S = G.set_index("strategy")["speed_forward_m_s"]
        for sfx in ("", "_ideal"):
            o, d, s, f = (S[k + sfx] for k in ("optimised", "delay", "simultaneous", "free_whip"))
            ok = o >= 0.99 * d and (not np.isfinite(s) or d >= 0.99 * s)
            L.append(f"- {g}{sfx or ' (muscles)'}: optimised {o:.2f} >= delay {d:.2f} >= simultaneous "
                     + (f"{s:.2f} m/s" if np.isfinite(s) else "(no admissible release)")
                     + f": {'yes' if ok else 'NO'}; free whip "
                     + (f"{f:.2f} m/s ({100 * (f / o - 1):+.0f} % relative to the optimum)."
                        if np.isfinite(f) else "no admissible release."))
    mus = T[T["actuators"] == "muscle"].set_index("case")
    ide = T[T["actuators"] == "ideal"].set_index("case")
    ratio = [ide.loc[c + "_ideal", "speed_forward_m_s"] / mus.loc[c, "speed_forward_m_s"]
             for c in mus.index if c + "_ideal" in ide.index]
    opt_m = T[(T["strategy"] == "optimised")]
    opt_i = T[(T["strategy"] == "optimised_ideal")]
    L += ["", "## What the muscle properties cost", "",
          f"Ideal torque sources at the same isometric strengths give {np.nanmin(ratio):.1f}-"
          f"{np.nanmax(ratio):.1f} "
          "times the muscles' speed, strategy by strategy. The optimised strikes: muscles "
          f"{opt_m['speed_forward_m_s'].min():.1f}-{opt_m['speed_forward_m_s'].max():.1f} m/s, ideal "
          f"{opt_i['speed_forward_m_s'].min():.1f}-{opt_i['speed_forward_m_s'].max():.1f} m/s. The "
          "difference is the torque-velocity curve (a generator's torque falls to zero at its maximal "
          "shortening velocity, 16-19 rad/s at the shoulder and elbow of the default table) and, "
          "less, the activation delay.", ""]
    # what the optimiser does
    om = T[T["strategy"] == "optimised"]
    at_hi = om[om["release_bound"].str.contains("upper bound")]
    L += ["## What the optimised muscle strike does", "",
          "| arm | task | countermovement (deg) | shoulder agonist onset (s) | elbow agonist onset (s) "
          "| release (s) | last shoulder reversal + to - (s) | shoulder torque at release (N m) | peak "
          "elbow extension (deg/s) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in om.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.countermovement_deg:.1f} | "
                 f"{_f(r.t_onset_joint1_s, '.3f')} | {_f(r.t_onset_joint2_s, '.3f')} | "
                 f"{r.release_time_s:.3f} | {_f(r.t_shoulder_last_reversal_s, '.3f')} | "
                 f"{r.shoulder_torque_release_Nm:.1f} | {r.peak_joint2_forward_velocity_deg_s:.0f} |")
    cm = om[om["countermovement_deg"] > 1.0]
    at_rom = cm[cm["countermovement_deg"] >= SHOULDER0_DEG - (270.0 - SHOULDER_FLEXION_MAX_DEG) - 0.2]
    brake = om[om["shoulder_torque_release_Nm"] < 0]
    fast = om[om["peak_joint2_forward_velocity_deg_s"] > math.degrees(acts["elbow_wmax"])]
    L += ["", f"- Countermovement: {len(cm)} of {len(om)} optimised muscle strikes first swing the upper "
          "arm back (by the angle in the table; gravity pulls the forearm, behind the head, down and "
          "back) before the forward swing"
          + (f" ({', '.join(cm['group'])})" if 0 < len(cm) < len(om) else "")
          + f"; {len(at_rom)} of them as far as the shoulder's range allows (alpha = pi/2, 180 deg of "
          "flexion): the range of motion limits the countermovement.",
          f"- Braking: {len(brake)} of {len(om)} end with a negative shoulder torque (the antagonist "
          "braking the upper arm at release).",
          f"- {len(at_hi)} of {len(om)} release at the window's upper bound ({HORIZON[1]} s): with more "
          "time the strike would gain a little.",
          f"- {len(fast)} of {len(om)} reach a peak elbow extension velocity above the elbow extensors' "
          f"maximal shortening velocity ({math.degrees(acts['elbow_wmax']):.0f} deg/s), where the "
          "extensors can add no torque: that part of the extension is the joint force's (whip).", ""]
    # literature
    L += ["## Against published human strikes and throws", "",
          "| what | published | unit | source |", "|---|---|---|---|"]
    for lit in LITERATURE:
        rng = f"{lit['low']:g}" if lit["low"] == lit["high"] else f"{lit['low']:g}-{lit['high']:g}"
        L.append(f"| {lit['what']} | {rng} | {lit['unit']} | {lit['source']} |")
    ball = T[(T["task"] == "ball") & (T["actuators"] == "muscle")]
    pk = T[T["strategy"] == "optimised"]["peak_joint2_forward_velocity_deg_s"]
    L += ["", f"The muscle-driven arm throws the ball at {ball['speed_forward_m_s'].min():.1f}-"
          f"{ball['speed_forward_m_s'].max():.1f} m/s: well below every published throw and spike "
          "(17.8-37.4 m/s). That is expected of this model, not a contradiction: the published "
          "speeds come from whole-body movements (run-up or stride, trunk rotation, shoulder "
          "internal rotation, a wrist snap), and the arm alone, in one plane, with only "
          "flexion/extension at the shoulder and elbow, has none of them. Peak elbow extension "
          f"velocities of the optimised muscle strikes: {pk.min():.0f}-{pk.max():.0f} deg/s, against "
          "2100-2700 deg/s in pitching; the default elbow extensors' maximal shortening velocity is "
          f"{math.degrees(acts['elbow_wmax']):.0f} deg/s, so any faster elbow extension is passive, as "
          "the pitching literature says of the real elbow (a pitcher with a paralysed triceps threw "
          "at more than 80 % of his speed).", ""]
    # energy
    L += ["## Whip or control: where the forearm's energy comes from", "",
          "From rest to release (J; trapezoidal integrals of `ocp.analysis.energy_flow` on the saved "
          "trajectory). The forearm-and-hand sub-chain's energy gain = the energy arriving through "
          "the elbow's joint force from the upper arm (the whip, `transfer_joint2_J`) + a lock's "
          "holding moment (delay strategy, while the elbow is locked: also energy from the upper "
          "arm, through the locked joint) + the distal muscles' work on the sub-chain (control). "
          "`elbow joint work` is the elbow muscles' own mechanical work (torque times joint "
          "velocity). With a ball the forearm includes it: the energy analysis runs on the chain "
          "with the ball lumped into its segment, because `ocp.analysis.energy_flow` mixes a "
          "segment's own mass with the lumped CM's velocity and so misses point masses.", "",
          "| arm | task | strategy | shoulder work | elbow joint work | forearm gain | via joint force "
          "| via lock | via distal muscles | whip share | control share |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    TS = T[np.isfinite(T["speed_forward_m_s"])]  # the strikes (rows with an admissible release)
    for r in TS.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {r.work_joint1_J:.1f} | "
                 f"{r.work_joint2_J:.1f} | {r.forearm_energy_gain_J:.1f} | {r.transfer_to_forearm_J:.1f} | "
                 f"{r.lock_work_on_forearm_J:.1f} | {r.distal_muscle_work_on_forearm_J:.1f} | "
                 f"{100 * r.whip_share:.0f} % | {100 * r.control_share:.0f} % |")
    if 3 in segments:
        h = TS[TS["segments"] == 3]
        L += ["", "Hand (sub-chain 3) of the three-segment arm:", "",
              "| arm | task | strategy | hand gain | via wrist joint force | via lock | via wrist muscles |",
              "|---|---|---|---|---|---|---|"]
        for r in h.itertuples():
            L.append(f"| {r.arm} | {r.task} | {r.strategy} | {r.subchain3_energy_gain_J:.2f} | "
                     f"{r.transfer_joint3_J:.2f} | {r.lock_work_on_subchain3_J:.2f} | "
                     f"{r.actuator_work_on_subchain3_J:.2f} |")
    def share_range(name):
        v = 100 * T[(T["strategy"] == name) & np.isfinite(T["speed_forward_m_s"])]["whip_share"]
        lo, hi = round(v.min()), round(v.max())
        return f"{name} {lo} %" if lo == hi else f"{name} {lo} to {hi} %"

    L += ["", "- With muscles: whip share (joint force + lock) "
          + ", ".join(share_range(s) for s in STRATEGIES) + ".",
          "- With ideal torques: whip share " + ", ".join(share_range(s + "_ideal") for s in STRATEGIES)
          + ".",
          "- A share above 100 % means the distal muscles took energy out of the forearm (negative "
          "work: braking, or an antagonist burst), below 0 % that the joint force took energy back "
          "to the upper arm.", ""]
    # timing
    L += ["## Timing: onsets, sequence, what decelerates the upper arm", "",
          "Onset: first time a joint's agonist excitation (ideal: torque) reaches half its maximum. "
          "Peaks: largest absolute angular velocity of each segment on [0, release]. Deceleration: "
          "`ocp.analysis.deceleration_causes` of the upper arm after its angular-speed peak "
          "(`passive`: the motion-dependent coupling with the forearm decelerates it while the "
          "applied torques push it on; `active`: the torques brake it).", "",
          "| arm | task | strategy | elbow onset - shoulder onset (s) | t peak upper arm (s) | t peak "
          "forearm (s) | proximal-to-distal | peak elbow ext. (deg/s) | elbow at release (deg flexion) "
          "| upper-arm deceleration |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in TS.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {_f(r.onset_delay_joint2_s, '.4f')} | "
                 f"{r.t_peak_seg1_s:.4f} | {r.t_peak_seg2_s:.4f} | {'yes' if r.proximal_to_distal else 'no'} | "
                 f"{r.peak_joint2_forward_velocity_deg_s:.0f} | {r.joint2_angle_release_deg:.0f} | "
                 f"{r.deceleration_seg1} |")
    L += ["", "A segment whose angular speed still grows at release has its 'peak' at release; "
          "proximal-to-distal then means the upper arm peaked first.", ""]
    # ROM
    fw = T[T["base_strategy"].isin(FORWARD)]
    L += ["## Ranges of motion in the forward simulations", "",
          "A forward simulation does not enforce the ranges of motion (a relaxed elbow has no stop "
          "in the model). Over the whole window (0 to 0.40 s) of each forward-simulated strategy, "
          "and from rest to release (elbow range 0 to 150 deg of flexion):", "",
          "| arm | task | strategy | leaves its range in the window | when (s) | which joint, side "
          "| release (s) | elbow flexion before release, min-max (deg) | speed if ranges were ignored "
          "(m/s) | at (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in fw.itertuples():
        L.append(f"| {r.arm} ({r.segments}) | {r.task} | {r.strategy} | {'yes' if r.leaves_rom else 'no'} | "
                 f"{_f(r.t_leaves_rom_s, '.4f')} | {r.rom_joint} {r.rom_side} | "
                 f"{_f(r.release_time_s, '.4f')} | {r.joint2_angle_min_deg:.0f}-{r.joint2_angle_max_deg:.0f} | "
                 f"{_f(r.speed_ignoring_rom_m_s)} | {_f(r.release_time_ignoring_rom_s, '.4f')} |")
    L += ["", "The release rule keeps every released strike within the ranges (as the optimiser "
          "must); the 'ignored' columns show what an elbow without a stop would add.", ""]
    # published model
    a = alex
    vu = a["velocity_unit_m_s"]
    L += ["## A published optimal-throwing model rebuilt with the package", "",
          "**Alexander (1991), the underarm throw**: two segments driven by shoulder and elbow "
          "torque generators with Hill's torque-velocity relation; the shoulder maximal from the "
          "start, the elbow locked straight and then maximal after a delay. The paper itself, and so "
          "its own printed numbers, were not available here. Its parameters and a documented result "
          "were found in public course code that re-implements it. Source: " + ALEXANDER_SOURCE
          + ". What is reproduced is that code's documented result, not a number read in Alexander "
          "(1991). Chowdhary & Challis (2001, J Theor Biol 211:39-53) and Herring & Chapman (1992) "
          "were looked for too; their parameters and results were not found in public text, so they "
          "were not rebuilt.", "",
          "| parameter | value (dimensionless) |", "|---|---|"]
    for k, lab in (("l_ua", "upper-arm length (s)"), ("l_fa", "forearm length, shoulder to ball (s)"),
                   ("r_ua", "upper-arm point mass at (s)"), ("r_fa", "forearm point mass at (s)"),
                   ("m_ua", "upper-arm mass (M)"), ("m_fa", "forearm mass (M)"),
                   ("m_ball", "ball mass (M)"), ("T_max", "isometric torque, both joints (M g s)"),
                   ("w_max", "maximal angular velocity, both joints (sqrt(g/s))"),
                   ("G", "Hill curvature"), ("t_max", "simulated time (sqrt(s/g))")):
        L.append(f"| {lab} | {ALEXANDER[k]:g} |")
    L += ["", "Segments are point masses (no moments of inertia), gravity is neglected, the throw "
          "starts straight and at rest (both angles 0), the ball speed is the maximum before the "
          "shoulder reaches 180 deg. Rebuilt: `Chain` of two point-mass segments with the ball as a "
          "`PointMass`, g = 0; `TorqueGenerator`s with `activation='direct'` (instant, as in the "
          "model), tau_iso = 0.7, w_max = 8, G = 3, eccentric plateau 1 (no eccentric gain) and "
          "absent negative generators (1e-9); the lock by `simulate(..., locked={'elbow': d})`; "
          "release by the rule above with terminal alpha <= pi; d by the code's 30-point sweep on "
          "[0.02, 1] and Brent.", "",
          "| | optimal delay (sqrt(s/g)) | ball speed (sqrt(g s)) | in m/s (s = 0.44 m) | vs documented |",
          "|---|---|---|---|---|",
          f"| documented (course code) | not stated | {ALEXANDER_DOCUMENTED['delay']} | "
          f"{ALEXANDER_DOCUMENTED['delay'] * vu:.2f} | - |",
          f"| exact port of its equations (scipy, sharp curve) | {a['delay_reference']:.4f} | "
          f"{a['speed_reference']:.5f} | {a['speed_reference'] * vu:.2f} | "
          f"{100 * a['rel_diff_reference_vs_documented']:+.2f} % |",
          f"| rebuilt with the package (default smoothing 0.01, lock) | {a['delay_package']:.4f} | "
          f"{a['speed_package']:.5f} | {a['speed_package'] * vu:.2f} | "
          f"{100 * a['rel_diff_package_vs_documented']:+.2f} % |",
          f"| rebuilt with the package, smoothing 0.001 | {a['delay_package_smoothing_0.001']:.4f} | "
          f"{a['speed_package_smoothing_0.001']:.5f} | {a['speed_package_smoothing_0.001'] * vu:.2f} | "
          f"{100 * a['rel_diff_package_smoothing_0.001_vs_documented']:+.2f} % |",
          f"| the package's optimiser, both torques free | free time {a['optimised_horizon']:.3f} | "
          f"{a['optimised_speed']:.4f} ({a['optimised_status']}) | {a['optimised_speed'] * vu:.2f} | "
          f"{100 * (a['optimised_speed'] / ALEXANDER_DOCUMENTED['delay'] - 1):+.1f} % |", "",
          f"The course code's own spline optimisations reached {ALEXANDER_DOCUMENTED['spline_all_range'][0]}-"
          f"{ALEXANDER_DOCUMENTED['spline_all_range'][1]} (10 knots, fmincon); direct collocation with "
          "both torques free is a larger search space, and its optimum is, as it must be, above the "
          "delay throw.", "",
          "The exact port reproduces the documented number to "
          f"{abs(a['rel_diff_reference_vs_documented']):.1e} (relative): the parameters and equations "
          "were read right. The package's rebuild differs from it only by the smoothing of the "
          "torque-velocity curve's corner at w_max (docs/actuators.md: at most smoothing x ln 2 of "
          "tau_iso): the shoulder spends most of this throw near its maximal velocity, so the smooth "
          f"curve's small torque there adds {100 * a['rel_diff_package_vs_documented']:+.2f} % at the "
          f"default smoothing 0.01 and {100 * a['rel_diff_package_smoothing_0.001_vs_documented']:+.2f} % "
          "at 0.001 (the difference shrinks in proportion to the smoothing). Tolerances of the test: "
          "1e-4 for the port (the documented value has six digits and came from ode45 at its default "
          "RelTol 1e-3 and fminsearch's TolX 1e-4, which these two agree far better than), 0.25 % for "
          "the package at smoothing 0.001 and 1.5 % at the default smoothing (about 1.3 x the "
          "smoothing, as measured).", ""]
    # conventions and limits
    L += ["## The shoulder's agonist", "",
          "The forward-and-down swing from 170 deg of flexion is shoulder *extension* (with the "
          "subject facing +x, hanging is alpha = 3 pi/2 and forward flexion decreases alpha), so "
          "the shoulder's agonist here is its extensor group "
          f"({acts['shoulder_pos_tau']:.1f} N m isometric for the male arm; the flexors, "
          f"{acts['shoulder_neg_tau']:.1f} N m, oppose the swing). docs/actuators.md gives the "
          "label of every joint's positive generator and the test that checks it.", "",
          "## Limits", "",
          "- Planar: flexion/extension in one sagittal plane; no shoulder internal rotation, "
          "horizontal adduction, pronation or wrist ulnar deviation, which carry much of a real "
          "throw's speed.",
          "- No trunk, pelvis or legs: the shoulder is fixed in space, so none of the whole-body "
          "kinetic chain (stride, trunk rotation) is available; speeds are those of an arm alone.",
          "- Torque generators instead of muscles: one flexor and one extensor per joint, no "
          "biarticular muscles, no tendon elasticity or stretch-shortening storage, no torque-angle "
          "relation (the default table has none mapped), eccentric torque up to the plateau only.",
          "- The male strengths are one elite gymnast's (with an elite tennis player's elbow), the "
          "female ones population data or derived (docs/actuators.md); the two arms are not "
          "comparable people.",
          "- Activation dynamics with typical (not measured) time constants; excitations bounded in "
          "[0, 1], no co-contraction cost.",
          "- The ball is a point mass fixed at the hand (the third metacarpal head), released "
          "instantly.",
          "- The initial posture and the release bounds are choices stated above, not measurements.",
          "", "## Files", "",
          "`strategies.csv` (one row per arm x task x strategy), `trajectories/<case>.csv`, "
          "`energy/<case>.csv`, `delay_search/<group>_<kind>.csv`, `starts/<case>.csv`, "
          "`published_model.csv`, `summary.json`, figures `answer.png` and `figures/` (stick "
          "figures, controls and torques, speeds and delay searches, energy flow per group). Columns "
          "and units: docs/human_strike.md."]
    path.write_text("\n".join(L) + "\n")


def actuator_table(sexes, segments) -> list[dict]:
    """The default-parameter rows used (docs/actuators.md), plus the ideal sources' box."""
    joints = set(joint_names(max(segments)))
    return [dataclasses.asdict(r) for r in DEFAULT_PARAMETERS if r.sex in sexes and r.joint in joints]


# --------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default results/human_strike/, or "
                         "results/quick/human_strike/ with --quick)")
    ap.add_argument("--quick", action="store_true",
                    help="one arm, few starts, coarse mesh (a smoke test, about a minute)")
    ap.add_argument("--starts", type=int, default=None, help="multi-start starts per problem")
    ap.add_argument("--seed", type=int, default=2026, help="base seed of the multi-starts (>= 0)")
    ap.add_argument("--workers", type=int, default=None,
                    help="parallel processes for the multi-starts (default: all cores)")
    ap.add_argument("--arms", choices=("male", "female", "male+female"), default=None,
                    help="de Leva presets to run (default both; --quick: male)")
    ap.add_argument("--segments", choices=("auto", "2", "3", "2+3"), default="auto",
                    help="arm segments: 2, 3 (with the hand, needs wrist actuators) or both; auto: "
                         "2 (and 3 in a full run when the wrist actuators exist)")
    args = ap.parse_args(argv)
    cfg = dict(DEFAULTS["quick" if args.quick else "full"])
    if args.starts is not None:
        if args.starts < 1:
            ap.error("--starts must be >= 1")
        cfg["starts"] = cfg["starts_3seg"] = args.starts
    if args.seed < 0:
        ap.error("--seed must be >= 0")
    if args.workers is not None and args.workers < 1:
        ap.error("--workers must be >= 1")
    if args.arms is not None:
        cfg["arms"] = tuple(args.arms.split("+"))
    wrist = wrist_support()
    if args.segments == "auto":
        segments = (2, 3) if (wrist[0] and not args.quick) else (2,)
    else:
        segments = tuple(int(s) for s in args.segments.split("+"))
        if 3 in segments and not wrist[0]:
            ap.error(f"--segments {args.segments}: {wrist[1]}")
    out = args.out or default_output(ROOT, STUDY, args.quick)
    check_writable(out)  # before any computing
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)

    workers = args.workers or os.cpu_count() or 1
    cfg["workers"] = workers
    cfg["segments"] = list(segments)
    log(f"{STUDY}: {'quick' if args.quick else 'full'} run, segments {segments}, {cfg} -> {out}")
    root = seed_sequence(args.seed)
    all_keys = [(s, n, task, kind) for s in ARMS for n in (2, 3) for task in TASKS for kind in KINDS]
    cases = [make_case(s, n, task) for s in cfg["arms"] for n in segments for task in TASKS]
    ocps, pools = {}, {}
    outcomes: list[Outcome] = []
    searches = {}
    try:
        for case in cases:
            for kind in KINDS:
                outs = [forward_outcome(case, kind, s, 0.0, cfg) for s in ("free_whip", "simultaneous")]
                for o in outs:
                    log(f"  {case.group:<18} {o.name:<13} {o.speed:.3f} m/s at {o.t_release:.4f} s "
                        f"({o.bound})")
                dl = delay_search(case, kind, cfg, log)
                searches[(case.group, kind)] = dl.search
                key = (case.n, kind)
                if key not in ocps:
                    ocps[key] = StrikeOCP(n_segments=case.n, N=cfg["N"] if case.n == 2 else cfg["N_3seg"],
                                          actuators=case.problems[kind].actuators)
                    pools[key] = WorkerPool(ocps[key], workers) if workers > 1 else None
                seed = seed_sequence(root, all_keys.index((case.sex, case.n, case.task, kind)))
                op = optimise(case, kind, ocps[key], pools[key], cfg, seed, dl, log)
                outcomes += outs + [dl, op]
        alex = alexander_study(cfg, seed_sequence(root, len(all_keys)), log)
    finally:
        for p in pools.values():
            if p is not None:
                p.close()

    order = {(s + ("_ideal" if k == "ideal" else "")): i
             for i, (k, s) in enumerate((k, s) for k in KINDS for s in STRATEGIES)}
    outcomes.sort(key=lambda o: (cases.index(o.case), order[o.name]))
    rows, frames = [], {}
    for o in outcomes:
        act = o.case.problems[o.kind].actuators
        ef, bud = energy_analysis(o.traj, act)
        frames[o.label] = ef
        rows.append(outcome_row(o, bud, timing(o.traj, act)))
    table = pd.DataFrame(rows)
    table = table[[c for c in table.columns if c != "message"] + ["message"]]  # 3-segment columns too
    m_act = muscle_actuators("male", 2)
    mv = m_act.unpack(m_act.default_params())
    acts = {"elbow_wmax": mv["elbow.extension.w_max"], "shoulder_pos_tau": mv["shoulder.extension.tau_iso"],
            "shoulder_neg_tau": mv["shoulder.flexion.tau_iso"]}

    log("analysed every strategy; writing")
    with atomic_output_dir(out) as tmp:
        for sub in ("trajectories", "energy", "delay_search", "starts", "figures"):
            (tmp / sub).mkdir()
        table.to_csv(tmp / "strategies.csv", index=False)
        for o in outcomes:
            o.traj.to_dataframe().to_csv(tmp / "trajectories" / f"{o.label}.csv", index=False)
            frames[o.label].to_csv(tmp / "energy" / f"{o.label}.csv", index=False)
            if o.result is not None:
                o.result.starts.to_csv(tmp / "starts" / f"{o.label}.csv", index=False)
        for (g, kind), tab in searches.items():
            tab.to_csv(tmp / "delay_search" / f"{g}_{kind}.csv", index=False)
        alex["sweep"].to_csv(tmp / "published_model.csv", index=False)
        dpi = 40 if args.quick else 80
        figs = {"answer.png": lambda: answer_figure(table)}  # drawn, saved and closed one by one
        for case in (cases[:1] if args.quick else cases):  # quick: one group's figures (smoke test)
            outs = [o for o in outcomes if o.case is case]
            g = case.group
            figs[f"figures/sticks_{g}.png"] = lambda o=outs, g=g: stick_panels(o, f"{g}: from rest to release")
            figs[f"figures/controls_{g}.png"] = lambda o=outs, g=g: controls_figure(
                o, f"{g}: activations and joint torques")
            figs[f"figures/torques_{g}.png"] = lambda o=outs, g=g: torque_histories(
                {x.name: x.traj for x in o}, "free_whip", f"{g}: joint torques")
            figs[f"figures/speeds_{g}.png"] = lambda o=outs, g=g: speed_figure(
                o, {k: searches[(g, k)] for k in KINDS}, f"{g}: forward velocity and delay search")
            figs[f"figures/energy_{g}.png"] = lambda o=outs, g=g: energy_figure(
                o, frames, f"{g}: energy flow per joint")
        fig_times = {}
        for fname, draw in figs.items():
            t_fig = time.perf_counter()
            fig = draw()
            fig.savefig(tmp / fname, dpi=dpi)
            plt.close(fig)
            fig_times[fname] = time.perf_counter() - t_fig
        log(f"figures written ({len(figs)}): " + ", ".join(f"{k.split('/')[-1]} {v:.1f} s"
                                                          for k, v in fig_times.items()))
        write_report(tmp / "report.md", table, alex, cfg, args, time.perf_counter() - t0, wrist,
                     segments, acts)
        write_json(tmp / "summary.json", {
            "study": STUDY, "quick": args.quick, "wall_time_s": time.perf_counter() - t0,
            "settings": cfg,
            "seed": {"base": args.seed, "streams": "SeedSequence(base) child i for the i-th (arm, "
                     "segments, task, actuators) of " + str(all_keys) + "; Alexander's optimiser the "
                     f"child {len(all_keys)}"},
            "three_segments": {"available": wrist[0], "why": wrist[1], "run": 3 in segments},
            "task": {"initial_shoulder_deg": SHOULDER0_DEG, "initial_elbow_flexion_rad": ELBOW0_RAD,
                     "initial_wrist_extension_rad": WRIST0_RAD, "forearm": FOREARM,
                     "horizon_s": list(HORIZON), "release_alpha_max_rad": RELEASE_ALPHA_MAX,
                     "direction": list(DIRECTION), "ball_mass_kg": BALL_MASS,
                     "a0": "relaxed (0)", "sources": TASK_SOURCES},
            "arms": {c.group: {"chain": c.chain.to_dict(),
                               "body_mass_kg": DE_LEVA_REFERENCE[c.sex][0],
                               "height_m": DE_LEVA_REFERENCE[c.sex][1],
                               "problems": {k: p.to_dict() for k, p in c.problems.items()}}
                     for c in cases},
            "actuator_table": actuator_table(cfg["arms"], segments),
            "ideal_actuators": {c.group: c.problems["ideal"].actuators.to_dict() for c in cases},
            "solver": next(iter(ocps.values())).solver_settings.to_dict(),
            "meshes": {f"{n}seg_{k}": o.config() for (n, k), o in ocps.items()},
            "verification": dataclasses.asdict(VerifyOptions(max_N=cfg["max_N"])),
            "release_rule": "forward strategies: argmax of the objective over admissible output "
                            "times (horizon bounds, terminal bounds, ranges of motion up to release), "
                            "refined by Brent on state_at; optimiser: free final time",
            "optimised": {o.label: {"status": o.status, "message": o.message,
                                    "verification": o.result.verification,
                                    "search": o.result.search, "settings": o.result.settings}
                          for o in outcomes if o.result is not None},
            "published_model": {k: v for k, v in alex.items() if k != "sweep"},
            "literature": LITERATURE,
            "versions": versions(),
        })
    log(f"wrote {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(run_study(main))
