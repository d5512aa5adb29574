"""Global search for multimodal strike problems: a seeded multi-start.

Strategy (documented in :func:`multistart`): initial guesses are forward
simulations of torque profiles on the mesh --

1. ``simulation``: the free strike's profile (full shoulder torque, no elbow torque);
2. ``bang``: bang-bang profiles, each actuator at +-limit with 0 to 3 switches at
   random instants;
3. ``random``: piecewise-constant profiles with 2 to 6 random levels per actuator;
4. ``warm``: solutions of neighbouring problems (for instance the same strike at
   the next lower torque limit: continuation), clipped to this problem's limits.

Every start is solved without verification; the best converged optima are then
verified by re-simulation (refining the mesh if needed) and the best verified
one is returned, with the table of all starts.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
import pandas as pd

from ocp.optimal.guesses import (  # noqa: F401  (re-exported: the search's public names)
    _seed_record,
    distinct_optima,
    screen,
    seed_sequence,
    torque_profiles,
)
from ocp.optimal.pool import WorkerPool, _mesh_of
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.results import SearchSummary, StrikeResult
from ocp.optimal.strike import StrikeOCP, VerifyOptions

__all__ = ["torque_profiles", "multistart", "distinct_optima", "Progress", "WorkerPool",
           "seed_sequence", "screen", "moved_by_refinement", "MOVED_RTOL"]

STRATEGY = ("seeded multi-start: free-strike profile, bang-bang (0-3 switches), random piecewise "
            "levels (2-6), screened profiles, warm starts from neighbouring solutions")


class Progress:
    """A minimal progress bar on stderr (no dependency), silent when disabled.

    The best value shown while starts run is the best *converged* speed, not yet
    verified; :meth:`note` prints the verdict line after verification.
    """

    def __init__(self, total: int, label: str, enabled: bool = True, width: int = 24):
        self.total, self.label, self.enabled, self.width = total, label, enabled, width
        self.k, self.t0, self.best = 0, time.perf_counter(), float("nan")
        self.tty = sys.stderr.isatty()  # redraw in place on a terminal, else one line at the end

    def update(self, best: float | None = None):
        self.k += 1
        if best is not None:
            self.best = best
        if not self.enabled or (not self.tty and self.k < self.total):
            return
        done = int(self.width * self.k / max(self.total, 1))
        bar = "#" * done + "-" * (self.width - done)
        sys.stderr.write(f"{chr(13) if self.tty else ''}  {self.label:<22} [{bar}] {self.k}/{self.total} "
                         f"best converged {self.best:7.3f} m/s (unverified)  "
                         f"{time.perf_counter() - self.t0:5.1f} s")
        if self.k >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def note(self, text: str):
        """One line under the bar (the verification verdict)."""
        if self.enabled:
            sys.stderr.write(f"  {self.label:<22} {text}\n")
            sys.stderr.flush()


def _guesses(ocp: StrikeOCP, problem: StrikeProblem, n_starts, n_screen, ss, shape, pool=None):
    """The seeded starts: (kind, torque profile) pairs; screening adds the best-scored
    (screened in the ``pool``'s workers when given: the same scores)."""
    bounds = problem.control_bounds()
    nU = ocp.n_controls(ocp.N)
    guesses = torque_profiles(n_starts, ocp.N, None, seed_sequence(ss, 0), nU, bounds=bounds, **shape)
    if n_screen > 0 and ocp.control == "constant" and n_starts > 1:
        bank = torque_profiles(n_screen + 1, ocp.N, None, seed_sequence(ss, 1), nU, bounds=bounds,
                               **shape)[1:]
        profiles = [U for _, U in bank]
        sc = screen(problem, profiles) if pool is None else pool.screen(problem, profiles)
        n_keep = (2 * (n_starts - 1)) // 3
        best_idx = np.argsort(-sc, kind="stable")[:n_keep]
        screened = [(f"screened-{bank[i][0]}", bank[i][1]) for i in best_idx]
        guesses = guesses[:1] + screened + guesses[1:n_starts - n_keep]
    return guesses


def multistart(ocp: StrikeOCP, problem: StrikeProblem, *, n_starts: int = 24, seed=0, warm=(),
               n_verify: int = 4, max_verifications: int | None = None, n_screen: int = 0,
               verify: VerifyOptions | None = None, progress: bool = False, label: str = "",
               pool: WorkerPool | None = None, max_switches: int = 3,
               max_levels: int = 6) -> StrikeResult:
    """Solve a strike problem from many starts and return the best verified optimum.

    Strategy: every start is solved on the builder's mesh without verification;
    the converged optima are ranked by the NLP objective, and the best
    ``n_verify`` distinct ones, plus every converged warm start, are verified by
    re-simulation (refining the mesh as :class:`~ocp.optimal.strike.VerifyOptions` says);
    the best *verified* one is returned. A candidate that fails verification is
    rejected (and counted in ``search.rejected``); when none passes, more
    candidates are tried, up to ``max_verifications`` in all.

    Parameters
    ----------
    ocp : StrikeOCP
        Built once; every start re-solves the same NLP.
    problem : StrikeProblem
    n_starts : int
        Generated starts (see :func:`torque_profiles`), the first being the
        forward-simulation guess.
    seed : int or numpy.random.SeedSequence
        Root of the random streams: generated profiles and screened profiles use
        independent child streams (:func:`seed_sequence`).
    warm : sequence of StrikeResult
        Extra starts from neighbouring solutions (continuation), each solved on its own
        mesh (so a nested problem's verified optimum is a feasible start, not resampled).
    n_verify : int
        How many of the best distinct converged optima are verified.
    max_verifications : int, optional
        Cap on verifications (default ``2 n_verify + len(warm)``).
    n_screen : int
        When > 0 (piecewise-constant controls), this many seeded bang-bang and random
        profiles are scored by a cheap forward simulation (:func:`screen`) and the best
        two thirds of the starts are taken from them; the rest stay unscreened random
        profiles for diversity.
    verify : VerifyOptions, optional
        Verification settings (default :class:`~ocp.optimal.strike.VerifyOptions`).
    progress : bool
        Show a progress bar and the verification verdict on stderr.
    label : str
        Name shown on the progress bar.
    pool : WorkerPool, optional
        Solve the starts in parallel processes (same NLP settings as ``ocp``);
        results are identical to the serial run, in the same order.
    max_switches, max_levels : int
        Shape of the generated profiles (see :func:`torque_profiles`).

    Returns
    -------
    StrikeResult
        The best verified optimum; if none passed, the best candidate with status
        ``"verification_failed"``; if no start converged, ``"solver_failed"`` (with
        no trajectory when no start could even be solved). ``starts`` holds one row
        per start (``start, kind, converged, status, speed, cost, iterations,
        solve_time_s, verified``) and ``search`` the :class:`SearchSummary`.
    """
    if not isinstance(problem, StrikeProblem):
        raise TypeError(f"multistart: expected a StrikeProblem, got {type(problem).__name__}")
    for name, v, lo in (("n_starts", n_starts, 1), ("n_verify", n_verify, 1), ("n_screen", n_screen, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    warm = list(warm)
    cap = 2 * n_verify + len(warm) if max_verifications is None else max_verifications
    if isinstance(cap, bool) or not isinstance(cap, (int, np.integer)) or cap < 1:
        raise ValueError(f"max_verifications must be an integer >= 1, got {max_verifications!r}")
    opts = verify or VerifyOptions()
    ss = seed_sequence(seed)
    shape = dict(max_switches=max_switches, max_levels=max_levels)
    guesses = _guesses(ocp, problem, n_starts, n_screen, ss, shape, pool)
    guesses += [("warm", w) for w in warm]
    bar = Progress(len(guesses), label or "multistart", progress)
    if pool is not None:
        outcomes = pool.map(problem, [g for _, g in guesses])
    else:
        def serial():
            for _, g in guesses:
                try:
                    yield ocp.solve(problem, guess=g, N=_mesh_of(g), verify=False), None
                except RuntimeError as exc:  # a guess whose simulation failed
                    yield None, str(exc)
        outcomes = serial()
    rows, results = [], {}
    best = -np.inf
    for i, ((kind, _), (r, err)) in enumerate(zip(guesses, outcomes)):
        if r is None:
            rows.append(dict(start=i, kind=kind, converged=False, status=f"guess failed: {err}",
                             speed=np.nan, cost=np.nan, iterations=0, solve_time_s=0.0))
            bar.update()
            continue
        rows.append(dict(start=i, kind=kind, converged=r.converged, status=r.solver_status,
                         speed=r.speed_final, cost=r.cost, iterations=r.iterations,
                         solve_time_s=r.solve_time))
        results[i] = r
        if r.converged:
            best = max(best, r.speed_final)
        bar.update(best if np.isfinite(best) else None)
    table = pd.DataFrame(rows)
    table["verified"] = pd.Series([pd.NA] * len(table), dtype="boolean")

    conv = sorted((i for i, r in results.items() if r.converged), key=lambda i: results[i].cost)
    # warm starts (continuation) are always verified too: they carry the nesting of the
    # problems (a larger torque limit can only do better), so they must not be lost
    warm_conv = [i for i in conv if guesses[i][0] == "warm"]
    order = conv[:n_verify] + [i for i in warm_conv if i not in conv[:n_verify]] \
        + [i for i in conv[n_verify:] if i not in warm_conv]
    chosen: StrikeResult | None = None
    chosen_i, tried, rejected, seen, cands = -1, 0, 0, [], []
    last_failed: StrikeResult | None = None
    # the candidates verified whatever happens: the first n_verify + warm distinct ones (up
    # to the cap); with a pool they are refined in parallel, then taken in the same order
    first, costs = [], []
    for i in order:
        c = results[i].cost
        if any(abs(c - s) <= 1e-6 * max(abs(s), 1e-9) for s in costs):
            continue
        if len(first) >= min(cap, n_verify + len(warm_conv)):
            break
        costs.append(c)
        first.append(i)
    refined = {}
    if pool is not None and len(first) > 1:
        refined = dict(zip(first, pool.refine([results[i] for i in first], opts)))
    for i in order:
        r = results[i]
        if any(abs(r.cost - c) <= 1e-6 * max(abs(c), 1e-9) for c in seen):
            continue  # the same optimum as one verified already
        if tried >= cap or (tried >= n_verify + len(warm_conv) and chosen is not None):
            break
        seen.append(r.cost)
        tried += 1
        v = refined[i] if i in refined else ocp.refine(r, opts)
        table.loc[i, "verified"] = v.success
        cands.append(dict(start=i, kind=guesses[i][0], speed_unverified=r.speed_final,
                          status=v.status, speed=v.speed_final,
                          resim_rel_error=v.verification.resim_rel_error,
                          state_rel_dev=v.verification.state_rel_dev, N=v.N,
                          moved=moved_by_refinement(r, v)))
        if v.success:
            if chosen is None or v.cost < chosen.cost:
                chosen, chosen_i = v, i
        else:
            rejected += 1
            if last_failed is None or v.cost < last_failed.cost:
                last_failed = v
    first = table.iloc[0]
    n_conv = int(table["converged"].sum())
    summary = dict(strategy=STRATEGY, n_starts=len(table), starts_converged=n_conv,
                   seed=_seed_record(ss), n_verify=n_verify, verifications=tried,
                   candidates=tuple(cands), rejected=rejected,
                   moved=sum(1 for c in cands if c["moved"]),
                   distinct_optima=tuple(distinct_optima(table.loc[table["converged"], "speed"])),
                   first_start_speed=float(first["speed"]) if first["converged"] else float("nan"),
                   first_start_converged=bool(first["converged"]))
    rej = [c for c in cands if c["status"] != "verified"]
    rej_txt = "; ".join(f"{c['speed_unverified']:.3f} m/s from start {c['start']} rejected "
                        f"(re-simulation error {c['resim_rel_error']:.1%}, state deviation "
                        f"{c['state_rel_dev']:.1%} at N = {c['N']})" for c in rej)
    moved = [c for c in cands if c["moved"]]
    moved_txt = "; ".join(f"{c['speed_unverified']:.3f} m/s from start {c['start']} moved when "
                          f"its mesh was refined to N = {c['N']}: {c['speed']:.3f} m/s"
                          for c in moved)
    if chosen is not None:
        msg = (f"best verified optimum {chosen.speed_final:.3f} m/s from start {chosen_i} "
               f"({guesses[chosen_i][0]}); {n_conv}/{len(table)} starts converged, "
               f"{tried} verified" + (f"; {rej_txt}" if rej else "")
               + (f"; {moved_txt}" if moved else ""))
        out = chosen
    elif last_failed is not None:
        msg = (f"no candidate passed verification ({tried} tried, cap {cap}): {rej_txt}; "
               "the speeds are discretisation artefacts: try a finer mesh or a larger max_N")
        out, chosen_i = last_failed, int(cands[0]["start"])
    else:
        failed = [results[i] for i in results]
        why = (f"none of the {len(table)} starts converged" if failed else
               f"every one of the {len(table)} starts failed before IPOPT ({rows[0]['status']})")
        msg = f"{why}; try more starts, another seed or more iterations"
        if failed:
            out = min(failed, key=lambda r: r.cost)
            out = dataclasses.replace(out, message=f"{why}: {out.message}")
        else:
            out = _empty_result(ocp, problem, msg)
    search = SearchSummary(**summary, chosen_start=chosen_i, message=msg)
    bar.note(("verified " if chosen is not None else "") + msg)
    return dataclasses.replace(out, search=search, starts=table,
                               message=f"{out.message} [search: {msg}]")


#: Relative change of a start's objective on mesh refinement above which it counts as
#: moved (:attr:`~ocp.optimal.results.SearchSummary.moved`): 1e-4, far above IPOPT's
#: convergence tolerance (a re-solve on the same mesh reproduces the value to ~1e-8) and
#: far below the verification tolerance (1e-2), so every change refinement makes counts.
MOVED_RTOL = 1e-4


def _objective_value(res: StrikeResult) -> float:
    """The value the problem optimises: the final time for ``"min_time"``, the NLP cost
    for ``"min_effort"``, else the final (directional) speed, m/s."""
    obj = res.problem.objective
    if obj == "min_time":
        return float(res.horizon)
    if obj == "min_effort":
        return float(res.cost)
    return float(res.speed_final)


def moved_by_refinement(before: StrikeResult, after: StrikeResult,
                        rtol: float = MOVED_RTOL) -> bool:
    """Whether refinement changed a start's optimum: ``after`` is on another mesh than
    ``before`` and its objective value differs by more than ``rtol`` relative."""
    if after.N == before.N:
        return False
    a, b = _objective_value(before), _objective_value(after)
    if not (np.isfinite(a) and np.isfinite(b)):
        return False
    return abs(b - a) > rtol * max(abs(a), abs(b), 1e-12)


def _empty_result(ocp: StrikeOCP, problem: StrikeProblem, msg: str) -> StrikeResult:
    return StrikeResult(
        problem=problem, status="solver_failed", message=msg, converged=False,
        solver_status="no start solved", iterations=0, build_time=0.0, solve_time=0.0,
        cost=float("nan"), horizon=problem.nominal_horizon, cm_speed_final=float("nan"),
        hand_speed_final=float("nan"), speed_final=float("nan"), torques=None, trajectory=None, N=ocp.N,
        degree=ocp.degree, roots=ocp.roots, control=ocp.control)
