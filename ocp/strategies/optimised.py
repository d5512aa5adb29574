"""The optimised strategy: excitations (or ideal torques) free, by seeded multi-start.

Direct collocation (:class:`~ocp.optimal.strike.StrikeOCP`) with a free final time (the
release), the delay strategy's excitation profile as one more start, every optimum
verified by CVODES re-simulation (:class:`~ocp.optimal.strike.VerifyOptions`).
"""

from __future__ import annotations

import numpy as np

from ocp.optimal.search import multistart
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.strategies.controls import mesh_controls, onsets_of
from ocp.strategies.forward import VERIFY_TOL
from ocp.strategies.outcome import Outcome
from ocp.strategies.release import rom_exit

__all__ = ["optimise"]


def optimise(case, kind: str, ocp: StrikeOCP, pool, *, n_starts: int, n_screen: int,
             n_verify: int, max_N: int, seed, warm: Outcome, log=None) -> Outcome:
    """Excitations (or ideal torques) free: seeded multi-start with the delay strategy's
    profile as an extra start, verified by CVODES re-simulation.

    Parameters
    ----------
    case : ocp.tasks.human.Case or alike
    kind : {"muscle", "ideal"}
    ocp : StrikeOCP
        The transcription (its mesh ``N``).
    pool : WorkerPool or None
        Parallel workers of ``multistart``.
    n_starts, n_screen, n_verify : int
        Seeded starts, screened profiles and candidates verified (``multistart``).
    max_N : int
        The verification's largest mesh.
    seed : int or numpy.random.SeedSequence
    warm : Outcome
        The delay strategy at its optimum: its profile (delay, release time, s) is a start.
    log : callable, optional
        Called with one line of progress.

    Returns
    -------
    Outcome
        Released at the free final time (s); speed the CVODES re-simulation's (m/s).

    Raises
    ------
    RuntimeError
        When no optimum could be re-simulated.
    """
    problem = case.problems[kind]
    U = mesh_controls(problem.actuators, onsets_of("delay", case.n, warm.delay), warm.t_release,
                      ocp.N)
    w0 = ocp.guess_from_controls(problem, warm.t_release, U, ocp.N, free_time=True)
    r = multistart(ocp, problem, n_starts=n_starts, seed=seed, warm=[w0], n_verify=n_verify,
                   n_screen=n_screen, verify=VerifyOptions(max_N=max_N), progress=True,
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
                  r.status, r.message, rom=rom_exit(r.resim, problem, VERIFY_TOL * width), result=r)
    if log is not None:
        log(f"  {case.group:<18} {out.name:<13} {out.speed:.3f} m/s (collocation {r.speed_final:.3f}) "
            f"at {out.t_release:.4f} s, {r.status}, N = {r.N}")
    return out
