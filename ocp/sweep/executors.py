"""Executors of a sweep's chunks: local worker processes or a Dask ``distributed`` cluster.

(The ``"serial"`` executor is :func:`~ocp.sweep.points._solve_chunk` in the sweep's own
process, see :func:`~ocp.sweep.run.run_sweep`.) Both executors poll the output directory for
the records the workers write, so progress is reported point by point, and stop their
workers on any exception or interrupt (Ctrl-C, SIGTERM) with the completed points kept.
A local worker ignores SIGINT (the parent's to handle) and exits as soon as the sweep's
process is gone, even after a SIGKILL.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import sys
import threading
import time

from ocp.io import StudyError
from ocp.sweep.points import _solve_chunk
from ocp.sweep.records import _atomic_write, _new_records

#: Executors of :func:`~ocp.sweep.run.run_sweep`.
EXECUTORS = ("local", "dask", "serial")

#: Seconds between two looks at the output directory for new records.
_POLL_S = 0.25

#: Seconds between two checks, in a local worker, that the process which started it is alive.
_PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Stop this worker process as soon as ``parent`` (the sweep's process) is gone.

    A parent killed by SIGKILL cannot stop its workers, and a ``ProcessPoolExecutor``
    worker then waits for work forever (an orphan holding memory and a core's worth of
    solves). On Linux the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``);
    everywhere a daemon thread also polls the parent's pid every ``_PARENT_POLL_S`` s. The
    worker's files are written atomically, so stopping it at any moment loses only the point
    it was solving.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(_PARENT_POLL_S)

    if os.getppid() != parent:  # died before the death signal was set
        os._exit(1)
    threading.Thread(target=watch, name="ocp-sweep-parent-watch", daemon=True).start()


def _init_local_worker(parent: int | None = None):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler: just stop
    if parent is not None:
        _exit_with_parent(parent)


def _run_local(tasks, workers, out, stems, records, log, total, fp):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    ex = ProcessPoolExecutor(min(workers, len(tasks)), mp.get_context(),
                             initializer=_init_local_worker, initargs=(os.getpid(),))
    try:
        futures = [ex.submit(_solve_chunk, t) for t in tasks]
        pending = set(futures)
        while pending:
            time.sleep(_POLL_S)
            for rec in _new_records(out, stems, records, fp):
                records[rec["point"]] = rec
                log.point(rec, total)
            for f in [f for f in pending if f.done()]:
                pending.discard(f)
                try:
                    results = f.result()
                except BrokenProcessPool:
                    raise RuntimeError(
                        f"a worker process of the sweep died; the completed points are kept in "
                        f"{out / 'points'}: run the sweep again to compute the missing ones") from None
                for rec, _ in results:
                    if rec["point"] not in records:
                        records[rec["point"]] = rec
                        log.point(rec, total)
    except BaseException:
        procs = list(getattr(ex, "_processes", {}).values())
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)
        raise
    ex.shutdown(wait=True)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _run_dask(tasks, workers, scheduler, out, stems, records, log, total, fp):
    import logging

    from distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        # the workers ignore Ctrl-C (a terminal sends it to the whole process group): it is
        # this process's to handle, which closes the cluster; the scheduler's HTTP server
        # (started even without a dashboard) on a free port, not on a busy 8787 with a warning
        previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
        if previous is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the spawned workers
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR,
                                   scheduler_kwargs={"dashboard_address": ":0"})
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        client = Client(cluster)
        log.say(f"dask LocalCluster of {workers} worker processes at {cluster.scheduler_address}")
    else:
        client = _dask_connect(Client, scheduler)
    try:
        _check_dask_workers(client, scheduler or cluster.scheduler_address, log, scheduler is not None)
        # do the workers see the output directory? then they write the records themselves
        probe = out / "points" / f".probe-{secrets.token_hex(8)}"
        probe.write_text("")
        try:
            seen = client.run(os.path.exists, str(probe))
        finally:
            probe.unlink(missing_ok=True)
        shared = bool(seen) and all(seen.values())
        if not shared:
            log.say("the workers do not share the output directory: records are written here "
                    "as their chunks finish")
            tasks = [dict(t, out=None) for t in tasks]
        futures = [client.submit(_solve_chunk, t, key=f"ocp-sweep-{fp}-chunk-{t['chunk']}",
                                 pure=False) for t in tasks]
        pending = set(futures)
        alone_since, checked = None, time.monotonic()
        while pending:
            time.sleep(_POLL_S)
            if time.monotonic() - checked > 2.0:  # every worker gone: tasks would wait forever
                checked = time.monotonic()
                if client.nthreads():
                    alone_since = None
                elif alone_since is None:
                    alone_since = checked
                elif checked - alone_since > DASK_NO_WORKER_TIMEOUT_S:
                    raise RuntimeError(
                        f"no Dask worker left at {scheduler or cluster.scheduler_address} for "
                        f"{DASK_NO_WORKER_TIMEOUT_S:g} s (they died or left); the completed "
                        f"points are kept in {out / 'points'}: run the sweep again")
            if shared:
                for rec in _new_records(out, stems, records, fp):
                    records[rec["point"]] = rec
                    log.point(rec, total)
            for f in [f for f in pending if f.done()]:
                pending.discard(f)
                for rec, traj in f.result():
                    i = rec["point"]
                    if not shared:
                        if traj is not None:
                            _atomic_write(out / "trajectories" / f"{stems[i]}.csv", traj)
                        _atomic_write(out / "points" / f"{stems[i]}.json", json.dumps(rec, indent=1))
                    if i not in records:
                        records[i] = rec
                        log.point(rec, total)
    except BaseException:
        for f in locals().get("futures", ()):
            f.cancel()
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


#: Seconds to wait for an existing Dask scheduler to answer, and for it to have a worker.
DASK_CONNECT_TIMEOUT_S = 30.0
#: Seconds a Dask sweep waits, once every usable worker is gone, before giving up.
DASK_NO_WORKER_TIMEOUT_S = 60.0


def _dask_connect(Client, scheduler: str):
    """A client of the scheduler at ``scheduler``, or a one-line :class:`StudyError`."""
    try:
        return Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise StudyError(f"scheduler: cannot connect to the Dask scheduler at {scheduler!r} ({msg}; "
                         f"connections time out after {DASK_CONNECT_TIMEOUT_S:g} s): is it running, "
                         "and is the address tcp://host:port?") from None


def _check_dask_workers(client, address: str, log, existing: bool) -> list[str]:
    """The workers that import this version of ``ocp``; a :class:`StudyError` when none does.

    A worker that cannot import the package cannot even unpickle a task: Dask then closes
    it and reschedules the task elsewhere, so a cluster of such workers only would leave the
    sweep waiting forever. Each worker is asked for ``ocp.__version__`` (by ``eval`` of a
    string: a built-in, which any worker can unpickle). The others are reported; tasks are
    not pinned to the usable workers (Dask's own restarts give a worker a new address).
    """
    from ocp import __version__

    try:
        client.wait_for_workers(1, timeout=DASK_CONNECT_TIMEOUT_S)
    except TimeoutError:
        raise StudyError(f"scheduler: the Dask scheduler at {address} has no worker after "
                         f"{DASK_CONNECT_TIMEOUT_S:g} s; start some (dask worker {address})") from None
    answers = client.run(eval, "__import__('ocp.sweep').__version__", on_error="return")
    usable, bad = [], []
    for worker, answer in sorted(answers.items()):
        if isinstance(answer, BaseException):
            bad.append(f"{worker}: cannot import ocp.sweep ({type(answer).__name__}: {answer})")
        elif answer != __version__:
            bad.append(f"{worker}: ocp {answer}, this process has ocp {__version__}")
        else:
            usable.append(worker)
    if not usable:
        raise StudyError(f"scheduler: no worker of the Dask cluster at {address} can run the sweep: "
                         + "; ".join(bad) + "; install this package (the same version) where the "
                         "workers run")
    if existing or bad:
        log.say(f"dask cluster at {address}: {len(usable)} workers with ocp {__version__}"
                + (f"; {len(bad)} that cannot run the sweep: " + "; ".join(bad) if bad else ""))
    return usable

