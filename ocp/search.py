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
import multiprocessing as mp
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from .problem import StrikeProblem
from .results import SearchSummary, StrikeResult
from .strike import StrikeOCP, VerifyOptions

__all__ = ["torque_profiles", "multistart", "distinct_optima", "Progress", "WorkerPool",
           "seed_sequence", "screen"]

_WORKER_OCP: StrikeOCP | None = None
STRATEGY = ("seeded multi-start: free-strike profile, bang-bang (0-3 switches), random piecewise "
            "levels (2-6), screened profiles, warm starts from neighbouring solutions")


def seed_sequence(seed, *key: int) -> np.random.SeedSequence:
    """An independent random stream: ``seed`` (int or SeedSequence) extended by ``key``.

    ``seed_sequence(s, i)`` is the i-th child stream of ``s`` (NumPy's spawn-key
    mechanism), so streams of different keys never overlap, and the call does not
    change ``seed`` (unlike :meth:`numpy.random.SeedSequence.spawn`).
    """
    if isinstance(seed, np.random.SeedSequence):
        base, entropy = tuple(seed.spawn_key), seed.entropy
    else:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer or a SeedSequence, got {seed!r}")
        base, entropy = (), int(seed)
    return np.random.SeedSequence(entropy, spawn_key=base + tuple(int(k) for k in key))


def _seed_record(ss: np.random.SeedSequence) -> dict:
    return {"entropy": int(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]}


def _init_worker(config: dict):
    global _WORKER_OCP
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler: just stop
    _WORKER_OCP = StrikeOCP(**config)


def _mesh_of(guess) -> int | None:
    """A warm start is solved on its own mesh (no resampling loss), others on the default."""
    return guess.N if isinstance(guess, StrikeResult) and guess.torques is not None else None


def _solve_start(args):
    problem, guess = args
    try:
        return _WORKER_OCP.solve(problem, guess=guess, N=_mesh_of(guess), verify=False), None
    except RuntimeError as exc:
        return None, str(exc)


def _screen_chunk(args):
    problem, profiles = args
    return screen(problem, profiles)


def _refine_one(args):
    result, options = args
    return _WORKER_OCP.refine(result, options)


def _improve_chain(args):
    """The down-pass steps of one chain of nested problems (see ocp.continuation)."""
    from .continuation import improve_from

    steps, best, verify = args
    out = {}
    for name, higher in steps:
        src = out.get(higher, best[higher])
        if src.success:
            out[name] = improve_from(_WORKER_OCP, out.get(name, best[name]), src,
                                     f"down-from-{higher}", verify)
    return out


class WorkerPool:
    """Processes that each build the strike NLP once and solve starts in parallel.

    Parameters
    ----------
    ocp : StrikeOCP
        The builder whose settings (N, roots, degree, control, solver options) the
        workers copy; each worker builds its own NLP once and reuses it. Only
        problems and guesses travel to the workers, never a built solver.
    workers : int, optional
        Number of processes (the machine's cores by default).
    start_method : {"fork", "spawn", "forkserver"}, optional
        Multiprocessing start method; default the platform's.

    Workers ignore Ctrl-C; the parent process handles it and shuts the pool down.
    """

    def __init__(self, ocp: StrikeOCP, workers: int | None = None, start_method: str | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        self.workers = workers or mp.cpu_count()
        self.executor = ProcessPoolExecutor(self.workers, mp.get_context(start_method),
                                            initializer=_init_worker, initargs=(ocp.config(),))

    def map(self, problem: StrikeProblem, guesses):
        """Solve every guess (unverified); yields (result or None, error or None) in order."""
        return self.executor.map(_solve_start, [(problem, g) for g in guesses])

    def screen(self, problem: StrikeProblem, profiles) -> np.ndarray:
        """:func:`screen` of ``profiles`` split over the workers (the same scores)."""
        profiles = list(profiles)
        if not profiles:
            return np.zeros(0)
        chunks = np.array_split(np.arange(len(profiles)), min(len(profiles), 4 * self.workers))
        parts = self.executor.map(_screen_chunk, [(problem, [profiles[i] for i in c]) for c in chunks])
        return np.concatenate(list(parts))

    def refine(self, results, options: VerifyOptions | None = None):
        """:meth:`StrikeOCP.refine` of each result in the workers; returns the verified
        results in order (the same as the serial refinements)."""
        return list(self.executor.map(_refine_one, [(r, options) for r in results]))

    def improve_chains(self, chains, best: dict, verify: VerifyOptions | None = None) -> dict:
        """The down pass of :func:`ocp.continuation.solve_family`, one chain per task.

        ``chains``: lists of ``(name, higher)`` steps, each chain independent of the others
        and its steps in order; ``best``: the results by name. Returns the new results by
        name (the same as the serial steps: :func:`ocp.continuation.improve_from`)."""
        out: dict = {}
        for part in self.executor.map(_improve_chain, [
                (steps, {k: best[k] for st in steps for k in st}, verify) for steps in chains]):
            out.update(part)
        return out

    def close(self):
        """Finish the running tasks and stop the workers."""
        self.executor.shutdown(wait=True, cancel_futures=True)

    def terminate(self):
        """Stop the workers at once (after Ctrl-C or an error): no waiting on their tasks."""
        procs = list(getattr(self.executor, "_processes", {}).values())
        self.executor.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(timeout=5)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.terminate()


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


def torque_profiles(n_starts: int, N: int, tau_max, seed, n_control: int | None = None,
                    max_switches: int = 3, max_levels: int = 6, bounds=None):
    """Seeded control profiles for the multi-start, with their kinds.

    Parameters
    ----------
    n_starts : int
        Number of profiles (the first is always the free-strike profile: the first
        control at its upper bound -- full shoulder torque or shoulder flexors fully
        active -- and the others at rest).
    N : int
        Mesh intervals.
    tau_max : (nu,) N m, or None
        Symmetric torque limits ``[-tau_max, tau_max]``; or give ``bounds``.
    seed : int or numpy.random.SeedSequence
        Seed of the random profiles (see :func:`seed_sequence` for independent streams).
    n_control : int, optional
        Columns per profile (N for piecewise-constant, N + 1 for linear controls).
    max_switches : int
        Most switches of a bang-bang profile (0 to this many, uniformly).
    max_levels : int
        Most levels of a random piecewise profile (2 to this many).
    bounds : (ndarray (nu,), ndarray (nu,)), optional
        Lower and upper bounds of each control (activations in [0, 1], ...).

    Returns
    -------
    list of (kind, ndarray (nu, n_control))
        Bang-bang profiles switch each control between its bounds; random profiles
        hold uniform levels between them. A control with equal bounds stays there.
    """
    rng = np.random.default_rng(seed)
    if bounds is None:
        tau_max = np.asarray(tau_max, float)
        lb, ub = -tau_max, tau_max
    else:
        lb, ub = (np.asarray(b, float).reshape(-1) for b in bounds)
    nu = lb.size
    m = n_control or N
    s = (np.arange(m) + 0.5) / m  # normalised interval midpoints
    rest = np.clip(0.0, lb, ub)
    out = []
    U0 = np.repeat(rest[:, None], m, axis=1)
    U0[0] = ub[0]
    out.append(("simulation", U0))
    for i in range(1, n_starts):
        kind = "bang" if i % 2 == 1 else "random"
        U = np.repeat(rest[:, None], m, axis=1)
        for a in range(nu):
            if lb[a] == ub[a]:
                continue
            sym = lb[a] == -ub[a]  # symmetric: ub * level, as the levels are drawn
            if kind == "bang":
                sw = np.sort(rng.uniform(0, 1, rng.integers(0, max_switches + 1)))
                sign = rng.choice([-1.0, 1.0]) * (-1.0) ** np.searchsorted(sw, s)
                U[a] = ub[a] * sign if sym else np.where(sign > 0, ub[a], lb[a])
            else:
                levels = rng.uniform(-1, 1, rng.integers(2, max_levels + 1))
                lev = levels[np.minimum((s * levels.size).astype(int), levels.size - 1)]
                U[a] = ub[a] * lev if sym else lb[a] + 0.5 * (lev + 1) * (ub[a] - lb[a])
        out.append((kind, U))
    return out


def _compress(U: np.ndarray, T: float):
    """Piecewise-constant mesh profile (nu, N) -> knots and values of its constant runs."""
    N = U.shape[1]
    change = np.flatnonzero(np.any(np.diff(U, axis=1) != 0, axis=0)) + 1
    starts = np.concatenate([[0], change])
    knots = np.concatenate([starts / N * T, [T]])
    return knots, U[:, starts].T


def screen(problem: StrikeProblem, profiles, rtol: float = 1e-6) -> np.ndarray:
    """Score torque profiles by forward simulation (cheap, loose tolerance).

    Score: the objective's speed at the nominal final time (m/s; the objective point's
    speed or its component along the direction), minus 20 m/s per radian by which any
    joint angle leaves its range of motion on a 41-point grid. Profiles whose
    simulation fails score ``-inf``.
    """
    from .inputs import Piecewise
    from .simulate import simulate
    from .strike import strike_functions

    chain, n = problem.chain, problem.n
    x0, T = np.asarray(problem.x0), problem.nominal_horizon
    lo, hi = problem.joint_bounds("path")
    point = strike_functions(n).point
    p, target = chain.param_vector(), problem.target_vector()
    t_out = np.linspace(0.0, T, 41)
    scores = np.full(len(profiles), -np.inf)
    for i, U in enumerate(profiles):
        knots, vals = _compress(U, T)
        try:
            sim = simulate(chain, t_out, Piecewise(knots, vals) if len(knots) > 2 else vals[0],
                           x0[:n], x0[n:], events=(), rtol=rtol, atol=rtol,
                           actuators=problem.actuators, a0=problem.a0)
        except RuntimeError:
            continue
        vel = np.asarray(point(np.r_[sim.q[-1], sim.qd[-1]], p, target)[1]).ravel()
        sp = vel @ np.asarray(problem.direction) if problem.direction else np.linalg.norm(vel)
        jang = np.column_stack([sim.q[:, 0], sim.q[:, :-1] - sim.q[:, 1:]])
        pen = (np.maximum(lo - jang, 0).max(axis=0) + np.maximum(jang - hi, 0).max(axis=0)).sum()
        scores[i] = sp - 20.0 * pen
    return scores


def distinct_optima(values, rel_tol: float = 1e-3) -> list[float]:
    """Distinct values (descending) among ``values``, merging those within ``rel_tol``."""
    out: list[float] = []
    for v in sorted((float(v) for v in values if np.isfinite(v)), reverse=True):
        if not out or abs(v - out[-1]) > rel_tol * max(abs(out[-1]), 1e-9):
            out.append(v)
    return out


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
    re-simulation (refining the mesh as :class:`~ocp.strike.VerifyOptions` says);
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
        Verification settings (default :class:`~ocp.strike.VerifyOptions`).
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
                          state_rel_dev=v.verification.state_rel_dev, N=v.N))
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
                   moved=sum(1 for c in cands if c["status"] == "verified"
                             and abs(c["speed"] - c["speed_unverified"]) > 0.01 * abs(c["speed"])),
                   distinct_optima=tuple(distinct_optima(table.loc[table["converged"], "speed"])),
                   first_start_speed=float(first["speed"]) if first["converged"] else float("nan"),
                   first_start_converged=bool(first["converged"]))
    rej = [c for c in cands if c["status"] != "verified"]
    rej_txt = "; ".join(f"{c['speed_unverified']:.3f} m/s from start {c['start']} rejected "
                        f"(re-simulation error {c['resim_rel_error']:.1%}, state deviation "
                        f"{c['state_rel_dev']:.1%} at N = {c['N']})" for c in rej)
    moved = [c for c in cands if c["status"] == "verified"
             and abs(c["speed"] - c["speed_unverified"]) > 0.01 * abs(c["speed"])]
    moved_txt = "; ".join(f"{c['speed_unverified']:.3f} m/s from start {c['start']} was a "
                          f"discretisation artefact of the search mesh: refined to N = {c['N']} it "
                          f"became {c['speed']:.3f} m/s" for c in moved)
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


def _empty_result(ocp: StrikeOCP, problem: StrikeProblem, msg: str) -> StrikeResult:
    return StrikeResult(
        problem=problem, status="solver_failed", message=msg, converged=False,
        solver_status="no start solved", iterations=0, build_time=0.0, solve_time=0.0,
        cost=float("nan"), horizon=problem.nominal_horizon, cm_speed_final=float("nan"),
        hand_speed_final=float("nan"), speed_final=float("nan"), torques=None, trajectory=None, N=ocp.N,
        degree=ocp.degree, roots=ocp.roots, control=ocp.control)
