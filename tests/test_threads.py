"""The linear algebra runs on one thread unless the user asks otherwise (ocp.threads).

Why it matters: a threaded BLAS splits its sums by thread, so IPOPT's path and even the local
optimum it reaches depend on the machine's cores (measured on the spatial pitch: 95 against
118 iterations, 54.30 against 55.57 m/s). These tests read the thread count back from the
libraries themselves, so they fail if the setting is lost (not called at import, the wrong
symbol, a library not found)."""

import ctypes
import glob
import os
import subprocess
import sys
from pathlib import Path

import casadi
import pytest

import ocp  # noqa: F401  (import sets the threads)
from ocp.io import versions
from ocp.threads import blas_threads, limit_threads

OPENBLAS = sorted(glob.glob(str(Path(casadi.__file__).parent / "libcasadi-tp-openblas.so*")))


def _openblas_threads() -> int:
    lib = ctypes.CDLL(OPENBLAS[0])
    lib.openblas_get_num_threads.restype = ctypes.c_int
    return lib.openblas_get_num_threads()


@pytest.mark.skipif(not OPENBLAS, reason="this CasADi build has no bundled OpenBLAS")
def test_import_sets_one_openblas_thread_and_records_it():
    assert _openblas_threads() == 1
    assert blas_threads() == 1
    assert versions()["blas_threads"] == 1
    assert os.environ["OMP_NUM_THREADS"] == "1"


@pytest.mark.skipif(not OPENBLAS, reason="this CasADi build has no bundled OpenBLAS")
def test_limit_threads_changes_the_library_and_back():
    try:
        assert limit_threads(2) == 2
        assert _openblas_threads() == 2
        assert versions()["blas_threads"] == 2
    finally:
        limit_threads(1)
    assert _openblas_threads() == 1


@pytest.mark.skipif(not OPENBLAS, reason="this CasADi build has no bundled OpenBLAS")
def test_environment_override_in_a_fresh_process():
    code = ("import casadi, ctypes, glob, pathlib, ocp.io; "
            "p = sorted(glob.glob(str(pathlib.Path(casadi.__file__).parent / "
            "'libcasadi-tp-openblas.so*')))[0]; "
            "print(ctypes.CDLL(p).openblas_get_num_threads(), ocp.io.versions()['blas_threads'])")
    env = {**os.environ, "OCP_BLAS_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["2", "2"]


def test_bad_thread_setting_names_the_variable():
    env = {**os.environ, "OCP_BLAS_THREADS": "many"}
    out = subprocess.run([sys.executable, "-c", "import ocp"], env=env, capture_output=True, text=True)
    assert out.returncode != 0
    assert "OCP_BLAS_THREADS" in out.stderr and "positive integer" in out.stderr
    # a variable set for other tools is named as itself
    env = {k: v for k, v in os.environ.items() if k not in ("OCP_BLAS_THREADS", "OPENBLAS_NUM_THREADS")}
    env["OMP_NUM_THREADS"] = "0"
    out = subprocess.run([sys.executable, "-c", "import ocp"], env=env, capture_output=True, text=True)
    assert out.returncode != 0 and "OMP_NUM_THREADS must be" in out.stderr
    assert "OCP_BLAS_THREADS must" not in out.stderr
    with pytest.raises(ValueError, match="at least 1"):
        limit_threads(0)
