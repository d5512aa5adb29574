"""Continuation over a family of nested strike problems.

Many questions compare strikes whose problems are *nested*: a larger elbow-torque
limit, or no range of motion, only enlarges the set of admissible strikes, so
its optimum can only be faster. A multi-start per problem alone may miss that
(each search is local); continuation passes the optima along the nesting:

* **up**: each problem is multi-started with the verified optima of the problems
  nested in it as extra (warm) starts;
* **down**: each problem is re-solved from the optimum of the next larger one
  (torques clipped to its own limits); the result is kept when it is verified
  and better;
* **nesting**: when a search ends below the verified optimum of a problem nested in
  it (for instance because a warm start's re-solve failed verification on the meshes
  allowed), that nested strike -- feasible here, and verified -- is the result
  (:func:`adopt_nested`), so the optimum never falls as the limits grow.

:func:`solve_family` runs both passes; :func:`improve_from` is one down step.
Returned results are new records: the starts table and the search summary of a
problem gain one row per down step, and ``starts_converged`` is always the count
of converged rows of that table.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from ocp.optimal.guesses import seed_sequence
from ocp.optimal.pool import WorkerPool
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.results import StrikeResult
from ocp.optimal.search import multistart
from ocp.optimal.strike import StrikeOCP, VerifyOptions

__all__ = ["improve_from", "adopt_nested", "solve_family"]


def improve_from(ocp: StrikeOCP, current: StrikeResult, guess: StrikeResult, kind: str,
                 verify: VerifyOptions | None = None) -> StrikeResult:
    """Re-solve ``current.problem`` from ``guess``; keep the better verified optimum.

    Parameters
    ----------
    ocp : StrikeOCP
    current : StrikeResult
        A multi-start result (with ``starts`` and ``search``).
    guess : StrikeResult
        The optimum of a neighbouring problem, used as the initial guess.
    kind : str
        Label of the new row of the starts table (for instance ``"down-from-opt_elbow_30"``).
    verify : VerifyOptions, optional

    Returns
    -------
    StrikeResult
        ``current`` or the new optimum, whichever is verified and better, with the
        new start appended to ``starts`` and counted in ``search``.
    """
    if current.starts is None or current.search is None:
        raise ValueError("improve_from: `current` must come from ocp.multistart (starts and search)")
    cand = ocp.solve(current.problem, guess=guess, N=guess.N, verify=verify or VerifyOptions())
    start = len(current.starts)
    row = pd.DataFrame([{"start": start, "kind": kind, "converged": cand.converged,
                         "status": cand.solver_status, "speed": cand.speed_final,
                         "cost": cand.cost, "iterations": cand.iterations,
                         "solve_time_s": cand.solve_time,
                         "verified": cand.success if cand.converged else pd.NA}])
    table = pd.concat([current.starts, row.astype({"verified": "boolean"})], ignore_index=True)
    better = cand.success and (not current.success or cand.cost < current.cost - 1e-9)
    s = current.search
    cands = s.candidates
    if cand.converged:
        cands = cands + (dict(start=start, kind=kind, speed_unverified=cand.speed_final,
                              status=cand.status, speed=cand.speed_final,
                              resim_rel_error=cand.verification.resim_rel_error,
                              state_rel_dev=cand.verification.state_rel_dev, N=cand.N),)
    kept = cand if better else current
    msg = s.message if not better else (
        f"best verified optimum {cand.speed_final:.3f} m/s from start {start} ({kind}), "
        f"improving on {current.speed_final:.3f} m/s")
    summary = dataclasses.replace(
        s, n_starts=len(table), starts_converged=int(table["converged"].sum()),
        verifications=s.verifications + int(cand.converged), candidates=cands,
        rejected=s.rejected + int(cand.converged and not cand.success),
        chosen_start=start if better else s.chosen_start, message=msg)
    message = kept.message if not better else f"{cand.message} [search: {msg}]"
    return dataclasses.replace(kept, starts=table, search=summary, message=message)


def _feasible_for(result: StrikeResult, problem: StrikeProblem, tol: float = 1e-6) -> bool:
    """Whether ``result``'s strike satisfies ``problem``'s torque limits and ranges of
    motion (on its collocation trajectory) and starts from the same state."""
    if result.torques is None or result.trajectory is None:
        return False
    if not np.allclose(result.problem.x0, problem.x0) or result.problem.chain != problem.chain:
        return False
    if result.problem.objective != problem.objective or result.problem.weights.tolist() != \
            problem.weights.tolist() or result.problem.target_vector().tolist() != \
            problem.target_vector().tolist():
        return False
    lo_T, hi_T = problem.horizon_bounds
    if not lo_T - tol <= result.horizon <= hi_T + tol:
        return False
    if result.problem.actuators != problem.actuators:
        return False  # other actuator parameters: the same controls make another strike
    lb, ub = problem.control_bounds()
    if np.any(result.torques < lb - tol) or np.any(result.torques > ub + tol):
        return False
    q = result.trajectory.q
    jang = np.column_stack([q[:, 0], q[:, :-1] - q[:, 1:]])
    lo, hi = problem.joint_bounds("path")
    if np.any(jang < lo - tol) or np.any(jang > hi + tol):
        return False
    if problem.has_terminal_constraints and not result.problem.has_terminal_constraints:
        return False
    return True


def adopt_nested(current: StrikeResult, nested: StrikeResult, kind: str) -> StrikeResult:
    """The nested problem's verified strike, when it beats ``current`` and is feasible for
    ``current.problem``; otherwise ``current``. Either way one row is added to the starts
    table (``kind``, for instance ``"nested-opt_elbow_15"``)."""
    if current.starts is None or current.search is None:
        raise ValueError("adopt_nested: `current` must come from ocp.multistart (starts and search)")
    usable = nested.success and _feasible_for(nested, current.problem) and (
        not current.success or nested.cost < current.cost - 1e-9)
    if not usable:
        return current
    start = len(current.starts)
    row = pd.DataFrame([{"start": start, "kind": kind, "converged": True,
                         "status": nested.solver_status, "speed": nested.speed_final,
                         "cost": nested.cost, "iterations": 0, "solve_time_s": 0.0,
                         "verified": True}]).astype({"verified": "boolean"})
    table = pd.concat([current.starts, row], ignore_index=True)
    s = current.search
    msg = (f"best verified strike {nested.speed_final:.3f} m/s is the nested problem's optimum "
           f"({kind}): feasible here, and no verified optimum of this search beat it "
           f"(best {current.speed_final:.3f} m/s)")
    summary = dataclasses.replace(s, n_starts=len(table), starts_converged=int(table["converged"].sum()),
                                  chosen_start=start, message=msg)
    return dataclasses.replace(nested, problem=current.problem, starts=table, search=summary,
                               message=f"{nested.message} [search: {msg}]")


def solve_family(ocp: StrikeOCP, problems: Mapping[str, StrikeProblem], order: Sequence[str],
                 warm_from: Mapping[str, Sequence[str]], down_from: Mapping[str, str] | None = None,
                 *, seed=0, n_starts: int = 24, n_screen: int = 0, n_verify: int = 4,
                 verify: VerifyOptions | None = None, pool: WorkerPool | None = None,
                 progress: bool = False, log: Callable[[str], None] | None = None
                 ) -> dict[str, StrikeResult]:
    """Multi-start every problem of a nested family with continuation up and down.

    Parameters
    ----------
    ocp : StrikeOCP
        Built once, shared by every solve.
    problems : mapping name -> StrikeProblem
    order : sequence of str
        Solve order of the up pass; a problem's warm sources must come before it.
    warm_from : mapping name -> names
        Problems nested in each problem, whose optima warm-start it (up pass).
    down_from : mapping name -> name, optional
        For the down pass: the larger problem whose optimum re-starts each problem,
        visited in reverse ``order``.
    seed : int or numpy.random.SeedSequence
        Root of the random streams; problem ``i`` of ``order`` uses child stream ``i``.
    n_starts, n_screen, n_verify, verify, pool, progress
        As in :func:`ocp.optimal.search.multistart`.
    log : callable, optional
        Receives one line per problem and per improvement.

    Returns
    -------
    dict name -> StrikeResult
    """
    missing = [n for n in order if n not in problems]
    if missing:
        raise ValueError(f"order: unknown problem names {missing}; known: {sorted(problems)}")
    say = log or (lambda _m: None)
    best: dict[str, StrikeResult] = {}
    for i, name in enumerate(order):
        sources = list(warm_from.get(name, ()))
        late = [s for s in sources if s not in best]
        if late:
            raise ValueError(f"warm_from[{name!r}]: {late} come after {name!r} in `order`")
        warm = [best[s] for s in sources if best[s].success]
        r = multistart(ocp, problems[name], n_starts=n_starts, n_screen=n_screen,
                       seed=seed_sequence(seed, i), warm=warm, n_verify=n_verify, verify=verify,
                       pool=pool, progress=progress, label=name)
        for src in sources:
            adopted = adopt_nested(r, best[src], f"nested-{src}")
            if adopted is not r:
                say(f"  {name}: search best {r.speed_final:.3f} m/s is below the nested {src} "
                    f"({best[src].speed_final:.3f} m/s, feasible here): that strike is kept")
                r = adopted
        best[name] = r
        say(f"  {name:<22} {r.speed_final:7.3f} m/s  {r.status}  N = {r.N}  "
            f"({r.search.starts_converged}/{r.search.n_starts} starts converged, "
            f"{r.search.rejected} rejected by verification)")
    down = _down_chains(order, down_from or {})
    # independent chains run in the pool's workers at once (the same steps as serially)
    done = _improve_chains(pool, down, best, verify) if pool is not None and len(down) > 1 else None
    for name in reversed(list(order)):
        higher = (down_from or {}).get(name)
        if higher is None:
            continue
        prev = best[name]
        if done is not None:
            if name not in done:
                continue
            new = done[name]
        else:
            if not best[higher].success:
                continue
            new = improve_from(ocp, prev, best[higher], f"down-from-{higher}", verify)
        if new.search.chosen_start != prev.search.chosen_start:
            say(f"  down pass: {name} {prev.speed_final:.3f} -> {new.speed_final:.3f} m/s "
                f"(warm start from {higher})")
        best[name] = new
    return best


def _down_chains(order, down_from) -> list[list[tuple[str, str]]]:
    """The down pass's ``(name, higher)`` steps in visiting order (reverse ``order``), split
    into chains: a step joins the chain of its ``higher`` problem when that one is re-solved
    in the pass too (it uses its new result), else it starts a chain."""
    chains, where = [], {}
    for name in reversed(list(order)):
        higher = down_from.get(name)
        if higher is None:
            continue
        if higher in where:
            where[name] = where[higher]
            chains[where[name]].append((name, higher))
        else:
            where[name] = len(chains)
            chains.append([(name, higher)])
    return chains


def _improve_chain(ocp: StrikeOCP, args) -> dict:
    """The down-pass steps of one chain of nested problems (a :class:`WorkerPool` task)."""
    steps, best, verify = args
    out = {}
    for name, higher in steps:
        src = out.get(higher, best[higher])
        if src.success:
            out[name] = improve_from(ocp, out.get(name, best[name]), src, f"down-from-{higher}", verify)
    return out


def _improve_chains(pool: WorkerPool, chains, best: dict, verify: VerifyOptions | None = None) -> dict:
    """The down pass of :func:`solve_family`, one chain per worker task.

    ``chains``: lists of ``(name, higher)`` steps, each chain independent of the others
    and its steps in order; ``best``: the results by name. Returns the new results by
    name (the same as the serial steps of :func:`improve_from`)."""
    out: dict = {}
    for part in pool.run(_improve_chain, [
            (steps, {k: best[k] for st in steps for k in st}, verify) for steps in chains]):
        out.update(part)
    return out
