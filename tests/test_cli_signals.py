"""The ``ocp`` command under Ctrl-C and SIGTERM: an interrupt that CasADi swallows inside
IPOPT still stops the run (:class:`ocp.run.cli._InterruptGuard`), and a run stopped by a
signal exits at once with its status, writing nothing.

These tests hold whatever the suite inherited: a background job (``cmd &``, CI runners)
starts with SIGINT ignored, so the in-process tests install Python's
:func:`signal.default_int_handler` for their duration (the :func:`sigint_raises`
fixture) and the subprocess ones restore SIGINT's default in the child. They wait for
conditions with deadlines (a line on the child's stdout, CPU time the child spent after
it), never for fixed times, and kill what they started when they fail.
"""

import os
import queue
import signal
import subprocess
import sys
import threading
import time

import pytest
from test_cli import ENV, TINY, write

from ocp.io import atomic_output_dir

pytestmark = pytest.mark.e2e

#: Longest wait for a condition (s): far above what a loaded machine needs (seconds), so a
#: failure means the condition never came, not that the machine was slow.
DEADLINE_S = 120.0


@pytest.fixture
def sigint_raises():
    """SIGINT raises KeyboardInterrupt in this process for the test (Python's own handler),
    whatever the suite was started with; the previous handler is restored after it."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _long_ipopt():
    """An IPOPT solve that runs until its iteration limit (an unattainable tolerance): a few
    tenths of a second, nearly all of it inside CasADi."""
    import casadi as ca

    x = ca.MX.sym("x", 2000)
    nlp = {"x": x, "f": ca.sumsqr(ca.sin(x) - 0.3) + ca.sum1(x ** 4)}
    return ca.nlpsol("S", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": 0, "ipopt.tol": 1e-30,
                                         "ipopt.acceptable_iter": 0, "ipopt.max_iter": 10 ** 6})


def _wait_for_cpu(pid: int, seconds: float, deadline_s: float) -> bool:
    """Wait until process ``pid`` has spent ``seconds`` more CPU time (user + system) than now:
    it is computing (here: inside IPOPT), whatever the machine's load."""
    import psutil

    proc = psutil.Process(pid)

    def cpu():
        t = proc.cpu_times()
        return t.user + t.system

    start, end = cpu(), time.monotonic() + deadline_s
    while time.monotonic() < end:
        if cpu() - start >= seconds:
            return True
        time.sleep(0.05)  # polling interval of the condition
    return False


def test_ctrl_c_inside_ipopt_is_not_swallowed(sigint_raises):
    """CasADi catches the KeyboardInterrupt raised while IPOPT runs (the solve just ends early):
    within the guard the next Python call raises it again. Without the guard the loop ran all
    its solves and ``ocp run`` went on to the next start.

    The signal is sent once the first solve computes (the condition, waited for by a thread
    with a deadline: the process spent 0.1 s of CPU time after the solve began); it lands in
    that solve or a later one, and the loop must stop there, long before its 20 solves."""
    from ocp.run.cli import _InterruptGuard

    solver, statuses, before = _long_ipopt(), [], (sys.gettrace(), sys.getprofile())
    started, done = threading.Event(), threading.Event()

    def interrupt():
        if started.wait(DEADLINE_S) and _wait_for_cpu(os.getpid(), 0.1, DEADLINE_S) \
                and not done.is_set():
            os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=interrupt, daemon=True)
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            with _InterruptGuard():
                for _ in range(20):  # ~5 s in all
                    started.set()
                    solver(x0=5.0)
                    statuses.append(solver.stats()["return_status"])
    finally:
        done.set()
        started.set()
        sender.join(DEADLINE_S)  # it ends once the process computed (at once after the loop)
    assert len(statuses) < 20  # stopped at the interrupted solve, not after the loop
    assert (sys.gettrace(), sys.getprofile()) == before  # the guard's trace and profile are gone


def test_interrupt_wrapped_in_another_error_is_still_the_interrupt(sigint_raises):
    """CasADi turns an exception a Python callback raised into a RuntimeError: after a Ctrl-C
    the guard reports the interrupt (exit 130), not an unexpected error (exit 1)."""
    from ocp.run.cli import _InterruptGuard

    def casadi_like():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10 ** 7):
                sum(range(10))
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error in Function::call: KeyboardInterrupt") from exc

    with pytest.raises(KeyboardInterrupt):
        with _InterruptGuard():
            casadi_like()
    with pytest.raises(RuntimeError, match="no signal"):  # other errors are left alone
        with _InterruptGuard():
            raise RuntimeError("no signal")


def test_interrupt_guard_raises_once(sigint_raises):
    """An interrupt that propagates normally is not raised a second time in the cleanup code
    that handles it (a finally block calling Python functions)."""
    from ocp.run.cli import _InterruptGuard

    done = []

    def cleanup():
        done.append("cleanup")

    def work():
        return sum(range(100))

    with pytest.raises(KeyboardInterrupt):
        with _InterruptGuard():
            try:
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(10 ** 7):
                    work()
            finally:
                cleanup()
                done.append("finally")
    assert done == ["cleanup", "finally"]


def test_the_signal_tests_hold_when_the_suite_ignores_sigint(tmp_path):
    """The tests above, in a pytest started with SIGINT ignored (as a background job is): they
    passed only in a terminal before the fixture."""
    p = subprocess.run(
        [sys.executable, "-c", "import signal, subprocess, sys; signal.signal(signal.SIGINT, "
         "signal.SIG_IGN); sys.exit(subprocess.call([sys.executable, '-m', 'pytest', '-p', "
         "'no:xdist', '-p', 'no:cacheprovider', '-q', sys.argv[1], '-k', 'ctrl_c or interrupt']))",
         __file__], capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=DEADLINE_S)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    assert "3 passed" in p.stdout


class _Lines:
    """The lines a child writes to ``stream``, read by a thread: :meth:`wait_for` waits for
    one containing a text, with a deadline (reading the pipe directly would block forever
    on a child that hangs without writing)."""

    def __init__(self, stream):
        self._q: queue.Queue = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, args=(stream,), daemon=True).start()

    def _read(self, stream):
        for line in stream:
            self._q.put(line)
        self._q.put(None)

    def wait_for(self, text: str, deadline_s: float) -> bool:
        end = time.monotonic() + deadline_s
        while (left := end - time.monotonic()) > 0:
            try:
                line = self._q.get(timeout=left)
            except queue.Empty:
                break
            if line is None:  # the child closed its stdout (it ended)
                return False
            self.seen.append(line)
            if text in line:
                return True
        return False


@pytest.mark.parametrize("signame, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_signal_during_a_run_exits_at_once_and_writes_nothing(tmp_path, signame, code):
    # 200 starts on N = 120 solved in this process, nearly all the time inside IPOPT: minutes
    # if the signal were swallowed
    f = write(tmp_path, TINY.replace("n_starts = 2", "n_starts = 200").replace("N = 12", "N = 120")
              .replace("max_N = 48", "max_N = 240"))
    out = tmp_path / "out"
    with atomic_output_dir(out, study="tiny", producer="test") as tmp:  # an earlier result
        (tmp / "earlier.txt").write_text("earlier results")
    err = open(tmp_path / "stderr.txt", "w")
    p = subprocess.Popen([sys.executable, "-m", "ocp", "run", str(f), "--out", str(out), "--force",
                          "--workers", "1"],
                         stdout=subprocess.PIPE, stderr=err, text=True, env=ENV, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        lines = _Lines(p.stdout)
        assert lines.wait_for("starts on N", DEADLINE_S), (  # the multi-start begins
            "".join(lines.seen)[-2000:] + (tmp_path / "stderr.txt").read_text()[-2000:])
        # inside IPOPT: the child computes (0.5 s of CPU after the line, whatever the load)
        assert _wait_for_cpu(p.pid, 0.5, DEADLINE_S), "the run did not compute after the line"
        p.send_signal(getattr(signal, signame))
        t0 = time.perf_counter()
        rc = p.wait(timeout=DEADLINE_S)
        err.flush()
        assert rc == code, (tmp_path / "stderr.txt").read_text()[-3000:]  # what went wrong
        # a few seconds at most (the solve being interrupted stops at IPOPT's next check)
        assert time.perf_counter() - t0 < 10
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(DEADLINE_S)
        err.close()
    last = (tmp_path / "stderr.txt").read_text().strip().splitlines()[-1]
    assert last.startswith("ocp run: " + ("interrupted" if code == 130 else "terminated"))
    assert (out / "earlier.txt").read_text() == "earlier results"  # left unchanged
    assert sorted(x.name for x in tmp_path.iterdir() if x.name.startswith(".")) == []  # no .tmp-/.old-
