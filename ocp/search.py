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

import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from .strike import StrikeOCP, StrikeResult

__all__ = ["torque_profiles", "multistart", "distinct_optima", "Progress", "WorkerPool"]

_WORKER_OCP: StrikeOCP | None = None


def _init_worker(config: dict):
    global _WORKER_OCP
    _WORKER_OCP = StrikeOCP(**config)


def _solve_start(args):
    chain, guess, problem = args
    try:
        return _WORKER_OCP.solve(chain, guess=guess, verify=False, **problem), None
    except RuntimeError as exc:
        return None, str(exc)


class WorkerPool:
    """Processes that each build the strike NLP once and solve starts in parallel.

    Parameters
    ----------
    ocp : StrikeOCP
        The builder whose settings (N, roots, degree, control, solver options) the
        workers copy; each worker builds its own NLP once and reuses it.
    workers : int
        Number of processes (the machine's cores by default).
    """

    def __init__(self, ocp: StrikeOCP, workers: int | None = None):
        self.workers = workers or mp.cpu_count()
        config = dict(n_segments=ocp.n, N=ocp.N, roots=ocp.roots, degree=ocp.degree,
                      control=ocp.control, solver_options=ocp.solver_settings.to_dict(),
                      derivatives=ocp.derivatives)
        self.executor = ProcessPoolExecutor(self.workers, mp.get_context("fork"),
                                            initializer=_init_worker, initargs=(config,))

    def map(self, chain, guesses, problem):
        """Solve every guess (unverified); yields (result or None, error or None) in order."""
        return self.executor.map(_solve_start, [(chain, g, problem) for g in guesses])

    def close(self):
        self.executor.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Progress:
    """A minimal progress bar on stderr (no dependency), silent when disabled."""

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
                         f"best {self.best:7.3f} m/s  {time.perf_counter() - self.t0:5.1f} s")
        if self.k >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def torque_profiles(n_starts: int, N: int, tau_max, seed: int, n_control: int | None = None,
                    max_switches: int = 3, max_levels: int = 6):
    """Seeded torque profiles for the multi-start, with their kinds.

    Parameters
    ----------
    n_starts : int
        Number of profiles (the first is always the free-strike profile).
    N : int
        Mesh intervals.
    tau_max : (nu,) N m
    seed : int
    n_control : int, optional
        Columns per profile (N for piecewise-constant, N + 1 for linear controls).
    max_switches : int
        Most switches of a bang-bang profile (0 to this many, uniformly).
    max_levels : int
        Most levels of a random piecewise profile (2 to this many).

    Returns
    -------
    list of (kind, ndarray (nu, n_control))
    """
    rng = np.random.default_rng(seed)
    tau_max = np.asarray(tau_max, float)
    nu = tau_max.size
    m = n_control or N
    s = (np.arange(m) + 0.5) / m  # normalised interval midpoints
    out = []
    U0 = np.zeros((nu, m))
    U0[0] = tau_max[0]
    out.append(("simulation", U0))
    for i in range(1, n_starts):
        kind = "bang" if i % 2 == 1 else "random"
        U = np.zeros((nu, m))
        for a in range(nu):
            if tau_max[a] == 0:
                continue
            if kind == "bang":
                sw = np.sort(rng.uniform(0, 1, rng.integers(0, max_switches + 1)))
                sign = rng.choice([-1.0, 1.0]) * (-1.0) ** np.searchsorted(sw, s)
                U[a] = tau_max[a] * sign
            else:
                levels = rng.uniform(-1, 1, rng.integers(2, max_levels + 1))
                U[a] = tau_max[a] * levels[np.minimum((s * levels.size).astype(int), levels.size - 1)]
        out.append((kind, U))
    return out


def _compress(U: np.ndarray, T: float):
    """Piecewise-constant mesh profile (nu, N) -> knots and values of its constant runs."""
    N = U.shape[1]
    change = np.flatnonzero(np.any(np.diff(U, axis=1) != 0, axis=0)) + 1
    starts = np.concatenate([[0], change])
    knots = np.concatenate([starts / N * T, [T]])
    return knots, U[:, starts].T


def screen(chain, x0, T, profiles, objective: str = "cm_speed", rom=None,
           rtol: float = 1e-6) -> np.ndarray:
    """Score torque profiles by forward simulation (cheap, loose tolerance).

    Score: the objective's speed at ``T`` (m/s), minus 20 m/s per radian by which the
    relative elbow angle leaves ``rom`` on a 41-point grid. Profiles whose
    simulation fails score ``-inf``.
    """
    from .inputs import Piecewise
    from .simulate import simulate

    n = chain.n
    t_out = np.linspace(0.0, T, 41)
    scores = np.full(len(profiles), -np.inf)
    for i, U in enumerate(profiles):
        knots, vals = _compress(U, T)
        try:
            sim = simulate(chain, t_out, Piecewise(knots, vals) if len(knots) > 2 else vals[0],
                           x0[:n], x0[n:], events=(), rtol=rtol, atol=rtol)
        except RuntimeError:
            continue
        sp = sim.hand_speed[-1] if objective == "hand_speed" else sim.cm_speed[-1]
        pen = 0.0
        if rom is not None:
            rel = sim.relative_angle
            pen = np.maximum(rom[0] - rel, 0).max() + np.maximum(rel - rom[1], 0).max()
        scores[i] = sp - 20.0 * pen
    return scores


def distinct_optima(values, rel_tol: float = 1e-3) -> list[float]:
    """Distinct values (descending) among ``values``, merging those within ``rel_tol``."""
    out: list[float] = []
    for v in sorted((float(v) for v in values if np.isfinite(v)), reverse=True):
        if not out or abs(v - out[-1]) > rel_tol * max(abs(out[-1]), 1e-9):
            out.append(v)
    return out


def multistart(ocp: StrikeOCP, chain, *, n_starts: int = 24, seed: int = 0, warm=(),
               n_verify: int = 4, n_screen: int = 0, max_N: int = 400, progress: bool = False,
               label: str = "", pool: WorkerPool | None = None, max_switches: int = 3,
               max_levels: int = 6, **problem) -> StrikeResult:
    """Solve a strike problem from many starts and return the best verified optimum.

    Parameters
    ----------
    ocp : StrikeOCP
        Built once; every start re-solves the same NLP.
    chain : Chain
    n_starts : int
        Generated starts (see :func:`torque_profiles`), the first being the
        forward-simulation guess.
    seed : int
        Seed of the random profiles.
    warm : sequence of StrikeResult
        Extra starts from neighbouring solutions (continuation).
    n_verify : int
        How many of the best distinct converged optima are verified (with mesh
        refinement); the best that passes is returned.
    n_screen : int
        When > 0 (speed objectives without terminal constraints), this many seeded
        bang-bang and random profiles are scored by a cheap forward simulation
        (:func:`screen`) and the best two thirds of the starts are taken from them;
        the rest stay unscreened random profiles for diversity.
    progress : bool
        Show a progress bar on stderr.
    max_N : int
        Finest mesh that verification may refine to.
    max_switches, max_levels : int
        Shape of the generated profiles (see :func:`torque_profiles`).
    pool : WorkerPool, optional
        Solve the starts in parallel processes (same NLP settings as ``ocp``);
        results are identical to the serial run, in the same order.
    **problem
        Keyword arguments of :meth:`StrikeOCP.solve` (horizon, tau_max, objective, ...).

    Returns
    -------
    StrikeResult
        The best verified optimum, ``starts`` holding one row per start
        (``start, kind, success, status, speed, cost, iterations, solve_time_s``)
        and ``settings["search"]`` the strategy used.
    """
    if n_starts < 1:
        raise ValueError(f"n_starts must be >= 1, got {n_starts}")
    tau_max = np.asarray(problem["tau_max"], float)
    nU = ocp.nlp(ocp.N).layout.shapes["U"][1]
    shape = dict(max_switches=max_switches, max_levels=max_levels)
    guesses = [(k, U) for k, U in torque_profiles(n_starts, ocp.N, tau_max, seed, nU, **shape)]
    if n_screen > 0 and ocp.control == "constant":
        x0 = np.asarray(problem.get("x0") if problem.get("x0") is not None
                        else [np.pi / 4, 0, 0, 0], float)
        T = float(np.mean(np.atleast_1d(problem["horizon"])))
        screened_pool = torque_profiles(n_screen + 1, ocp.N, tau_max, seed + 7919, nU, **shape)[1:]
        sc = screen(chain, x0, T, [U for _, U in screened_pool],
                    problem.get("objective", "cm_speed"), problem.get("rom"))
        n_keep = (2 * (n_starts - 1)) // 3
        best_idx = np.argsort(-sc)[:n_keep]
        screened = [(f"screened-{screened_pool[i][0]}", screened_pool[i][1]) for i in best_idx]
        guesses = guesses[:1] + screened + guesses[1:n_starts - n_keep]
    guesses += [("warm", w) for w in warm]
    speed_key = "hand_speed_final" if problem.get("objective") == "hand_speed" else "cm_speed_final"
    bar = Progress(len(guesses), label or "multistart", progress)
    rows, results, kinds = [], [], []
    best = -np.inf
    if pool is not None:
        outcomes = pool.map(chain, [g for _, g in guesses], problem)
    else:
        def serial():
            for _, g in guesses:
                try:
                    yield ocp.solve(chain, guess=g, verify=False, **problem), None
                except RuntimeError as exc:  # a guess whose simulation failed
                    yield None, str(exc)
        outcomes = serial()
    for i, ((kind, _), (r, err)) in enumerate(zip(guesses, outcomes)):
        if r is None:
            rows.append(dict(start=i, kind=kind, success=False, status=f"guess failed: {err}",
                             speed=np.nan, cost=np.nan, iterations=0, solve_time_s=0.0))
            bar.update()
            continue
        spd = getattr(r, speed_key)
        rows.append(dict(start=i, kind=kind, success=r.success, status=r.status, speed=spd,
                         cost=r.cost, iterations=r.iterations, solve_time_s=r.solve_time))
        results.append(r)
        kinds.append(kind)
        if r.success:
            best = max(best, spd)
        bar.update(best if np.isfinite(best) else None)
    table = pd.DataFrame(rows)
    ok = [r for r in results if r.success]
    cands = ok or results
    cands.sort(key=lambda r: r.cost)  # the NLP objective: lower is better
    # warm starts (continuation) are always verified too: they carry the nesting of the
    # problems (a larger torque limit can only do better), so they must not be lost
    warm_ok = [r for r, k in zip(results, kinds) if k == "warm" and r.success]
    cands = cands[:n_verify] + [r for r in warm_ok if r not in cands[:n_verify]] + cands[n_verify:]
    chosen, tried, v = None, 0, None
    seen: list[float] = []
    for r in cands:
        if any(abs(r.cost - c) <= 1e-6 * max(abs(c), 1e-9) for c in seen):
            continue
        seen.append(r.cost)
        tried += 1
        v = ocp.refine(r, chain, max_N=max_N)
        if v.success and v.verification.get("passed") and \
                (chosen is None or v.cost < chosen.cost):
            chosen = v
        if tried >= n_verify + len(warm_ok) and chosen is not None:
            break
    if chosen is None:  # nothing passed: return the best attempt, flagged by its verification
        chosen = v
    chosen.starts = table
    conv = table[table["success"]]
    chosen.settings["search"] = {
        "strategy": "seeded multi-start: free-strike profile, bang-bang (0-3 switches), "
                    "random piecewise levels (2-6), warm starts from neighbouring solutions",
        "n_starts": int(len(table)), "seed": seed, "n_verify": n_verify,
        "starts_converged": int(len(conv)),
        "distinct_optima": distinct_optima(conv["speed"]),
        "first_start_speed": float(table["speed"].iloc[0]),
        "first_start_success": bool(table["success"].iloc[0]),
    }
    return chosen
