"""One thread in the linear algebra: the numbers do not depend on the machine's cores.

CasADi's build ships OpenBLAS (loaded with ``import casadi``) and an OpenMP runtime (loaded
with the IPOPT plugin, for MUMPS). Both start one thread per core by default. The sums in a
threaded BLAS call are split by thread, so a factorisation's rounding, and with it IPOPT's
path, depends on the number of cores: measured on the spatial pitch of
``ocp.spatial.pitch`` (N = 40, degree 3), 95 iterations to 54.30 m/s with two threads and
118 iterations to 55.57 m/s with one, two local optima of the same NLP. With one thread the
same machine gave the same wall time at half the CPU time (the problems here are too small
for threads to pay), and two studies running side by side (``make run``'s lanes) no longer
compete for the cores with their BLAS threads.

:func:`limit_threads` (called when this module is imported, which ``import ocp`` does first)
sets both to one thread: it sets the environment variables for libraries not loaded yet
(``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``) and calls ``openblas_set_num_threads`` /
``omp_set_num_threads`` in the libraries already loaded. A value the user set in the
environment is kept (``OCP_BLAS_THREADS`` overrides both), so ``OCP_BLAS_THREADS=2`` restores
threading; :func:`blas_threads` reports what is in effect, and every result's provenance
records it.
"""

from __future__ import annotations

import ctypes
import glob
import os
from pathlib import Path

__all__ = ["limit_threads", "blas_threads", "THREAD_VARIABLES"]

#: The environment variables that set the threads of OpenBLAS and of the OpenMP runtime.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")

_state: dict = {"threads": None}


def _requested() -> int:
    source, raw = "OCP_BLAS_THREADS", os.environ.get("OCP_BLAS_THREADS")
    if raw is None:
        for name in THREAD_VARIABLES:
            if os.environ.get(name):
                source, raw = name, os.environ[name]
                break
    if raw is None:
        return 1
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"the environment variable {source} must be a positive integer (the threads of "
                         f"the linear algebra), got {raw!r}: unset it for one thread")
    return n


def _casadi_libraries(pattern: str) -> list[str]:
    try:
        import importlib.util
        spec = importlib.util.find_spec("casadi")
    except (ImportError, ValueError):
        return []
    if spec is None or not spec.submodule_search_locations:
        return []
    folder = Path(list(spec.submodule_search_locations)[0])
    return sorted(glob.glob(str(folder / pattern)))


def _loaded(path: str) -> bool:
    real = os.path.realpath(path)
    try:
        with open("/proc/self/maps") as f:
            return any(real in line for line in f)
    except OSError:  # not Linux: load it, which is harmless
        return True


def _call(paths: list[str], symbol: str, n: int) -> bool:
    done = False
    for path in paths:
        if not _loaded(path):
            continue
        try:
            lib = ctypes.CDLL(path)
            getattr(lib, symbol)(ctypes.c_int(n))
            done = True
        except (OSError, AttributeError):
            continue
    return done


def limit_threads(n: int | None = None) -> int:
    """Set OpenBLAS and OpenMP to ``n`` threads (default: ``OCP_BLAS_THREADS``, else the
    environment's ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS``, else 1).

    Parameters
    ----------
    n : int, optional
        Threads, at least 1.

    Returns
    -------
    int
        The number of threads set.
    """
    n = _requested() if n is None else int(n)
    if n < 1:
        raise ValueError(f"threads must be at least 1, got {n}")
    for name in THREAD_VARIABLES:  # for the libraries loaded later
        os.environ[name] = str(n)
    _call(_casadi_libraries("libcasadi-tp-openblas.so*"), "openblas_set_num_threads", n)
    _call(_casadi_libraries("libgomp*.so*"), "omp_set_num_threads", n)
    _state["threads"] = n
    return n


def blas_threads() -> int | None:
    """The threads :func:`limit_threads` set (None if it has not run)."""
    return _state["threads"]


limit_threads()  # at import, before anything of ocp loads the linear algebra
