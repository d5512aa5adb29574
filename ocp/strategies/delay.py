"""The delay search: the best onset of the distal agonists, by a grid and bounded Brent.

:func:`grid_then_brent` is the search itself, for any function of the delay (the human
strike's delay strategy, the rebuilt published model's); :func:`delay_search` applies it
to the delay strategy of a case (:func:`ocp.strategies.forward.forward_outcome`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from ocp.strategies.controls import onsets_of
from ocp.strategies.forward import forward_outcome, run_forward
from ocp.strategies.outcome import Outcome
from ocp.strategies.release import release

__all__ = ["DelaySearch", "grid_then_brent", "delay_search"]


@dataclasses.dataclass
class DelaySearch:
    """Result of :func:`grid_then_brent`.

    ``best`` is the evaluated delay with the largest value, ``seen`` every evaluation in
    order (delay -> value), ``converged`` whether Brent met its tolerance.
    """

    best: float
    seen: dict
    converged: bool


def grid_then_brent(fun, grid, *, xatol: float, maxiter: int | None = None) -> DelaySearch:
    """Maximise ``fun`` of one variable: evaluate it on ``grid``, then refine by bounded
    Brent (``scipy.optimize.minimize_scalar``) between the best grid point's neighbours.

    Every evaluation is memoised (``float`` keys); the result is the best of all of them,
    grid points included, so it is never below the best grid value.

    Parameters
    ----------
    fun : callable
        float -> float, the value to maximise (for instance a speed at release, m/s).
    grid : array_like
        Increasing points (for instance delays, s).
    xatol : float
        Brent's absolute tolerance, in the units of the grid.
    maxiter : int, optional
        Brent's iteration limit (scipy's default when omitted).

    Returns
    -------
    DelaySearch
    """
    seen = {}

    def f(d):
        d = float(d)
        if d not in seen:
            seen[d] = fun(d)
        return seen[d]

    vals = [f(d) for d in grid]
    k = int(np.argmax(vals))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    options = {"xatol": xatol} if maxiter is None else {"xatol": xatol, "maxiter": maxiter}
    r = minimize_scalar(lambda d: -f(d), bounds=(a, b), method="bounded", options=options)
    return DelaySearch(best=max(seen, key=seen.get), seen=seen, converged=bool(r.success))


def delay_search(case, kind: str, *, grid_points: int, maxiter: int, search_points: int,
                 n_out: int, log=None) -> Outcome:
    """The delay strategy at its optimal delay d.

    A grid of ``grid_points`` delays on [0, t_max] (the horizon's upper bound), then a
    bounded Brent search (xatol 1e-5 s) about the best grid point; each delay's value is
    the speed at release by the release rule (-inf when none is admissible). d = 0 is
    simultaneous activation without a lock.

    Parameters
    ----------
    case : ocp.tasks.human.Case or alike
    kind : {"muscle", "ideal"}
    grid_points, maxiter : int
        The grid's size and Brent's iteration limit.
    search_points, n_out : int
        As :func:`~ocp.strategies.forward.forward_outcome`.
    log : callable, optional
        Called with one line of progress.

    Returns
    -------
    Outcome
        The delay strategy at the best d; its ``search`` the table ``delay_s`` (s),
        ``speed_m_s`` (m/s), ``phase`` (``grid`` or ``refine``), sorted by delay.
    """
    problem = case.problems[kind]
    hi = problem.horizon_bounds[1]

    def speed(d):
        sim = run_forward(problem, onsets_of("delay", case.n, d), d, hi, search_points)
        sp = release(sim, problem)["speed"]
        return sp if np.isfinite(sp) else -np.inf

    grid = np.linspace(0.0, hi, grid_points)
    res = grid_then_brent(speed, grid, xatol=1e-5, maxiter=maxiter)
    seen, d_best = res.seen, res.best
    table = pd.DataFrame({"delay_s": list(seen), "speed_m_s": list(seen.values())})
    table["phase"] = ["grid" if any(abs(d - g) < 1e-15 for g in grid) else "refine"
                      for d in table["delay_s"]]
    table = table.sort_values("delay_s").reset_index(drop=True)
    out = forward_outcome(case, kind, "delay", d_best, search_points=search_points, n_out=n_out,
                          search=table)
    if log is not None:
        log(f"  {case.group:<18} delay{'_ideal' if kind == 'ideal' else '':<7} d* = {d_best:.4f} s "
            f"({len(seen)} simulations, Brent {'converged' if res.converged else 'stopped'}), "
            f"{out.speed:.3f} m/s at {out.t_release:.4f} s")
    return out
