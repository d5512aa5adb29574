"""The release rule: when a forward-simulated strike lets go.

The one definition used for every forward strategy (and for the rebuilt published model):
the release time maximises the objective among the admissible instants -- within the
problem's horizon bounds, its terminal bounds satisfied at that instant, and (by default)
every joint within its range of motion from rest up to it: the optimiser's own
constraints. The best output sample is refined by bounded Brent on the simulation's exact
states (``SimulationResult.state_at``), the admissibility boundaries by root finding.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ocp.model.conventions import joint_names
from ocp.model.dynamics import dynamics_for
from ocp.optimal.problem import StrikeProblem

__all__ = ["joint_angles", "objective_speed", "rom_sides", "ROM_SIDES", "rom_exit", "release"]


def joint_angles(q) -> np.ndarray:
    """Joint angles of the problem's convention: the shoulder's q1, then q_{j-1} - q_j (rad).

    Parameters
    ----------
    q : array_like, (n_t, n) or (n,)
        Segment angles, rad.

    Returns
    -------
    ndarray, (n_t, n), rad
    """
    q = np.atleast_2d(q)
    return np.column_stack([q[:, 0], q[:, :-1] - q[:, 1:]])


def objective_speed(problem: StrikeProblem, q, qd) -> np.ndarray:
    """The objective: the point's velocity along the problem's direction (or its speed), m/s.

    Parameters
    ----------
    problem : StrikeProblem
    q, qd : array_like, (n_t, n) or (n,)
        Segment angles (rad) and angular velocities (rad/s).

    Returns
    -------
    ndarray, (n_t,), m/s
    """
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


def rom_sides(forearm: str = "pronated") -> dict:
    """What leaving a joint's range below its lower / above its upper bound means.

    Joint angles of :func:`ocp.model.human_rom`: > 0 flexed for the elbow; for the wrist
    > 0 is extension with the forearm pronated, flexion with it supinated.

    Returns
    -------
    dict
        joint name -> (below the lower bound, above the upper bound), in words.
    """
    return {"shoulder": ("behind the vertical (flexion > 180 deg)", "below hanging"),
            "elbow": ("hyperextension", "beyond full flexion"),
            "wrist": (("beyond full flexion", "beyond full extension") if forearm == "pronated"
                      else ("beyond full extension", "beyond full flexion"))}


#: :func:`rom_sides` of the pronated forearm (the human strike's).
ROM_SIDES = rom_sides("pronated")


def rom_exit(traj, problem: StrikeProblem, tol: float = 1e-9, sides: dict | None = None) -> dict:
    """First instant a joint leaves its range of motion by more than ``tol`` along ``traj``.

    Parameters
    ----------
    traj : Trajectory or SimulationResult
        Sampled states (``t``, ``q``).
    problem : StrikeProblem
        Its path bounds of the joint angles (:meth:`StrikeProblem.joint_bounds`).
    tol : float
        Allowed excess, rad.
    sides : dict, optional
        Words for each side (:func:`rom_sides`; default :data:`ROM_SIDES`).

    Returns
    -------
    dict
        ``t`` (s), ``joint`` (name), ``side`` (words) and ``worst_deg`` (the largest
        excess over the whole trajectory, deg); NaN / '' / 0 when it never leaves.
    """
    sides = ROM_SIDES if sides is None else sides
    lo, hi = problem.joint_bounds("path")
    ja = joint_angles(traj.q)
    bad = (ja < lo - tol) | (ja > hi + tol)
    if not bad.any():
        return {"t": float("nan"), "joint": "", "side": "", "worst_deg": 0.0}
    k = int(np.flatnonzero(bad.any(axis=1))[0])
    j = int(np.flatnonzero(bad[k])[0])
    over = np.maximum(lo - ja, ja - hi)
    name = joint_names(problem.n)[j]
    below, above = sides[name]
    side = below if ja[k, j] < lo[j] else above
    return {"t": float(traj.t[k]), "joint": name, "side": side,
            "worst_deg": float(np.degrees(np.max(over)))}


def release(sim, problem: StrikeProblem, respect_rom: bool = True) -> dict:
    """The release time that maximises the objective on a forward simulation.

    Admissible: t within the horizon bounds, the terminal bounds satisfied at t, and (with
    ``respect_rom``) every joint within its range of motion on [0, t] -- the optimiser's
    constraints. The best output sample is refined with ``minimize_scalar`` on the exact
    states (``state_at``), admissibility boundaries by ``brentq``.

    Parameters
    ----------
    sim : ocp.simulation.forward.SimulationResult
        The forward simulation (its output grid ``t``, s, and exact ``state_at``).
    problem : StrikeProblem
        Objective, horizon bounds (s), terminal bounds and ranges of motion (rad).
    respect_rom : bool
        Whether the ranges of motion up to release count.

    Returns
    -------
    dict
        ``t`` (release time, s), ``speed`` (the objective there, m/s) and ``bound``
        (what decides it: ``interior maximum``, ``horizon lower bound``, ``horizon upper
        bound``, ``range of motion``, ``terminal bound (alpha <= pi)``, ``end of
        simulation``); ``t`` and ``speed`` NaN, ``bound`` ``no admissible release`` when
        no output sample is admissible.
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
