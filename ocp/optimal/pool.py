"""Worker processes that each build the strike NLP once and solve in parallel.

A :class:`WorkerPool` copies a :class:`~ocp.optimal.strike.StrikeOCP`'s settings
into each worker, which builds its own NLP once; only problems, guesses and
results travel. :meth:`WorkerPool.run` maps any module-level task
``task(ocp, args)`` over the workers (the worker's own ``StrikeOCP`` as first
argument), so the search and the continuation add tasks without this module
knowing them.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ocp.optimal.guesses import screen
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.results import StrikeResult
from ocp.optimal.strike import StrikeOCP, VerifyOptions

__all__ = ["WorkerPool"]

_WORKER_OCP: StrikeOCP | None = None


def _init_worker(config: dict):
    global _WORKER_OCP
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler: just stop
    _WORKER_OCP = StrikeOCP(**config)


def _mesh_of(guess) -> int | None:
    """A warm start is solved on its own mesh (no resampling loss), others on the default."""
    return guess.N if isinstance(guess, StrikeResult) and guess.torques is not None else None


def _call(task_args):
    task, args = task_args
    return task(_WORKER_OCP, args)


def _solve_start(ocp: StrikeOCP, args):
    problem, guess = args
    try:
        return ocp.solve(problem, guess=guess, N=_mesh_of(guess), verify=False), None
    except RuntimeError as exc:
        return None, str(exc)


def _screen_chunk(ocp: StrikeOCP, args):
    problem, profiles = args
    return screen(problem, profiles)


def _refine_one(ocp: StrikeOCP, args):
    result, options = args
    return ocp.refine(result, options)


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
        return self.run(_solve_start, [(problem, g) for g in guesses])

    def screen(self, problem: StrikeProblem, profiles) -> np.ndarray:
        """:func:`screen` of ``profiles`` split over the workers (the same scores)."""
        profiles = list(profiles)
        if not profiles:
            return np.zeros(0)
        chunks = np.array_split(np.arange(len(profiles)), min(len(profiles), 4 * self.workers))
        parts = self.run(_screen_chunk, [(problem, [profiles[i] for i in c]) for c in chunks])
        return np.concatenate(list(parts))

    def refine(self, results, options: VerifyOptions | None = None):
        """:meth:`StrikeOCP.refine` of each result in the workers; returns the verified
        results in order (the same as the serial refinements)."""
        return list(self.run(_refine_one, [(r, options) for r in results]))

    def run(self, task, args_list):
        """``task(ocp, args)`` for each ``args`` in the workers (``ocp``: the worker's own
        built :class:`StrikeOCP`); yields the results in order. ``task`` must be a
        module-level function (it is pickled by name)."""
        return self.executor.map(_call, [(task, a) for a in args_list])

    def close(self):
        """Finish the running tasks and stop the workers."""
        self.executor.shutdown(wait=True, cancel_futures=True)

    def terminate(self):
        """Stop the workers at once (after Ctrl-C or an error): no waiting on their tasks."""
        procs = list((getattr(self.executor, "_processes", None) or {}).values())
        manager = getattr(self.executor, "_executor_manager_thread", None)
        self.executor.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():  # ignored SIGTERM: no waiting at the interpreter's exit
                proc.kill()
                proc.join(timeout=5)
        if manager is not None and manager.is_alive():
            manager.join(timeout=5)  # it sees the workers gone and ends; never left for exit

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.terminate()
