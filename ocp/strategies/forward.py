"""The forward strategies: free whip, simultaneous activation, delay with a locked joint.

Each is a forward simulation (CVODES) from the problem's initial state with every joint's
agonist fully on from its onset (:mod:`ocp.strategies.controls`); the delay strategy holds
the distal joints locked at their initial angle until its delay d
(``simulate(..., locked=...)``). The strike is released by :func:`ocp.strategies.release.release`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.model.conventions import joint_names
from ocp.optimal.problem import StrikeProblem
from ocp.simulation.forward import simulate
from ocp.strategies.controls import control_input, onsets_of
from ocp.strategies.outcome import Outcome
from ocp.strategies.release import objective_speed, release, rom_exit

__all__ = ["VERIFY_TOL", "run_forward", "forward_outcome"]

#: Verification tolerance (relative), as ``VerifyOptions``.
VERIFY_TOL = 0.01


def run_forward(problem: StrikeProblem, onsets, lock_until: float, t_end: float, n_out: int,
                rtol: float = 1e-10, method: str = "adams"):
    """Forward simulation of a strategy from the problem's initial state, CVODES.

    Parameters
    ----------
    problem : StrikeProblem
        Chain, actuators, initial state and activations.
    onsets : sequence of float
        Onset of each joint's agonist, s (:func:`~ocp.strategies.controls.onsets_of`).
    lock_until : float
        The distal joints are locked at their initial angle until then, s (0: never).
    t_end : float
        End of the simulation, s.
    n_out : int
        Output samples on [0, t_end].
    rtol : float
        Relative (and absolute) tolerance of CVODES.
    method : {"adams", "bdf"}

    Returns
    -------
    ocp.simulation.forward.SimulationResult
    """
    n = problem.n
    x0 = np.asarray(problem.x0)
    locked = ({nm: lock_until for nm in joint_names(n)[1:]} if lock_until > 0 else None)
    return simulate(problem.chain, np.linspace(0.0, t_end, n_out),
                    control_input(problem.actuators, onsets, t_end), x0[:n], x0[n:],
                    actuators=problem.actuators, a0=problem.a0, locked=locked, events=(),
                    rtol=rtol, atol=rtol, method=method)


def forward_outcome(case, kind: str, strategy: str, d: float, *, search_points: int, n_out: int,
                    search: pd.DataFrame | None = None) -> Outcome:
    """A forward strategy at delay d: released by the rule, re-simulated from rest to
    release (``n_out`` points) and checked against a BDF run at 100 times tighter tolerance.

    Parameters
    ----------
    case : ocp.tasks.human.Case or alike
        ``case.problems[kind]`` is the problem, ``case.n`` its segments.
    kind : {"muscle", "ideal"}
    strategy : {"free_whip", "simultaneous", "delay"}
    d : float
        The delay strategy's delay (its distal joints locked until then), s; ignored otherwise.
    search_points : int
        Output samples of the release search on the whole horizon.
    n_out : int
        Samples of the saved trajectory from rest to release.
    search : DataFrame, optional
        The delay search's table, kept in the outcome.

    Returns
    -------
    Outcome
        Status ``verified`` (the BDF re-run's speed within :data:`VERIFY_TOL`),
        ``verification_failed`` or ``no admissible release`` (NaN speed; the trajectory is
        saved up to the instant a joint leaves its range).
    """
    problem = case.problems[kind]
    ons = onsets_of(strategy, case.n, d)
    lock = d if strategy == "delay" else 0.0
    hi = problem.horizon_bounds[1]
    sim = run_forward(problem, ons, lock, hi, search_points)
    rel = release(sim, problem)
    free = release(sim, problem, respect_rom=False)
    rom = rom_exit(sim, problem)
    if not np.isfinite(rel["t"]):
        # no admissible release: a joint leaves its range before the earliest release time;
        # the trajectory is kept up to that instant (or the window's end), the speed is NaN
        t_end = rom["t"] if np.isfinite(rom["t"]) and rom["t"] > 0 else hi
        traj = run_forward(problem, ons, lock, t_end, n_out)
        msg = (f"the {rom['joint']} leaves its range ({rom['side']}) at {rom['t']:.4f} s, before the "
               f"earliest release time {problem.horizon_bounds[0]} s; the trajectory is saved up to "
               "that instant")
        return Outcome(case, strategy, kind, traj, float("nan"), float("nan"), "none",
                       "no admissible release", msg, delay=d if strategy == "delay" else float("nan"),
                       lock_until=lock, speed_ignoring_rom=free["speed"],
                       t_release_ignoring_rom=free["t"], rom=rom, search=search)
    traj = run_forward(problem, ons, lock, rel["t"], n_out)
    check = run_forward(problem, ons, lock, rel["t"], 3, rtol=1e-12, method="bdf")
    v_traj = float(objective_speed(problem, traj.q[-1], traj.qd[-1])[0])
    v_chk = float(objective_speed(problem, check.q[-1], check.qd[-1])[0])
    err = abs(v_traj - v_chk) / max(abs(v_chk), 1e-9)
    ok = err <= VERIFY_TOL and abs(v_traj - rel["speed"]) <= VERIFY_TOL * abs(v_chk)
    status = "verified" if ok else "verification_failed"
    msg = (f"forward simulation (CVODES Adams, rtol 1e-10); speed at release {v_traj:.6f} m/s, "
           f"BDF rtol 1e-12 re-run {v_chk:.6f} m/s (relative difference {err:.1e}); release "
           f"{rel['t']:.5f} s ({rel['bound']})")
    return Outcome(case, strategy, kind, traj, rel["t"], v_traj, rel["bound"], status, msg,
                   delay=d if strategy == "delay" else float("nan"), lock_until=lock,
                   speed_ignoring_rom=free["speed"], t_release_ignoring_rom=free["t"], rom=rom,
                   search=search)
