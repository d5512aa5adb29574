"""Run study commands in parallel lanes: ``make run``'s driver.

A *lane* is a list of commands run one after another; the lanes run at the same time. Two
lanes on two cores fill each other's idle time: a study's serial phases (a delay search, a
report, its figures) leave a core free that the other lane's solves use. Every study
writes only its own result folder, so the lanes never touch each other's files, and the
numbers do not depend on the order or the load (no solver option depends on time).

* Every line a command prints is printed here with its name in front (``[sweeps] ...``).
* A command that fails ends its lane (the lane's later commands do not run); the other
  lanes go on; the exit status is then 1 and the summary names the failure.
* Ctrl-C (SIGINT), SIGTERM or SIGHUP: the signal is passed on once to every running
  command (each runs in its own process group, so a terminal's Ctrl-C reaches it only
  through here), which stops its workers and leaves its results as they were. A command
  still running ``grace_s`` later is killed with its whole process group. The exit status
  is 128 + the signal's number.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

__all__ = ["Command", "run_lanes", "GRACE_S"]

#: seconds a command has to end after the signal was passed on, before it is killed
GRACE_S = 30.0


@dataclass
class Command:
    """One command of a lane.

    Parameters
    ----------
    name : str
        Its label in the output (``[name] ...``) and in the summary.
    argv : list of str
        The command (``argv[0]`` an executable, looked up on ``PATH``).
    """

    name: str
    argv: list
    status: int | None = field(default=None, init=False)
    wall_s: float = field(default=float("nan"), init=False)

    def __post_init__(self):
        if not self.name or not isinstance(self.name, str):
            raise ValueError("Command.name: a non-empty string, the command's label")
        if not self.argv or not all(isinstance(a, str) for a in self.argv):
            raise ValueError(f"Command.argv of {self.name!r}: a non-empty list of strings")


def _pump(proc, name: str, out, lock) -> None:
    """Copy the command's output to ``out`` line by line, each line with ``[name]`` in front."""
    for raw in iter(proc.stdout.readline, b""):
        line = raw.decode(errors="replace").rstrip("\r\n")
        with lock:
            out.write(f"[{name}] {line}\n")
            out.flush()


class _Lanes:
    def __init__(self, lanes, env, out, grace_s):
        self.lanes, self.env, self.out, self.grace_s = lanes, env, out, grace_s
        self.lock = threading.Lock()
        self.running: dict[str, subprocess.Popen] = {}
        self.signum: int | None = None
        self.cond = threading.Condition()

    def say(self, msg: str) -> None:
        with self.lock:
            self.out.write(msg + "\n")
            self.out.flush()

    def lane(self, cmds) -> None:
        for c in cmds:
            with self.cond:
                if self.signum is not None:
                    return
                t0 = time.perf_counter()
                proc = subprocess.Popen(c.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, env=self.env, start_new_session=True)
                self.running[c.name] = proc
            self.say(f"[{c.name}] started: {' '.join(c.argv)}")
            pump = threading.Thread(target=_pump, args=(proc, c.name, self.out, self.lock), daemon=True)
            pump.start()
            c.status = proc.wait()
            pump.join()
            c.wall_s = time.perf_counter() - t0
            with self.cond:
                self.running.pop(c.name, None)
                self.cond.notify_all()
            verdict = ("done" if c.status == 0 else f"stopped by the signal (exit status {c.status})"
                       if self.signum is not None else f"FAILED (exit status {c.status})")
            self.say(f"[{c.name}] {verdict} in {c.wall_s:.1f} s")
            if c.status != 0:
                return

    def forward(self, signum: int) -> None:
        """Pass the signal on once to every running command (SIGHUP as SIGTERM)."""
        with self.cond:
            if self.signum is not None:
                return
            self.signum = signum
            sig = signal.SIGINT if signum == signal.SIGINT else signal.SIGTERM
            for proc in self.running.values():
                if proc.poll() is None:
                    os.killpg(proc.pid, sig)

    def kill_all(self) -> None:
        with self.cond:
            for proc in self.running.values():
                if proc.poll() is None:
                    try:
                        os.killpg(proc.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass


def run_lanes(lanes: list, *, env: dict | None = None, out=None, grace_s: float = GRACE_S) -> int:
    """Run lanes of commands at the same time; the commands of a lane one after another.

    Parameters
    ----------
    lanes : list of list of Command
        The lanes.
    env : dict, optional
        The commands' environment (default: this process's).
    out : file, optional
        Where their output goes, line by line with the command's name in front (default
        ``sys.stdout``).
    grace_s : float
        Seconds a command has to end after a signal was passed on before it is killed (s).

    Returns
    -------
    int
        0 when every command succeeded, 1 when one failed, ``128 + signal`` after a signal.
    """
    if not lanes or not all(isinstance(lane, list) and lane for lane in lanes):
        raise ValueError("lanes: a non-empty list of non-empty lists of Command")
    names = [c.name for lane in lanes for c in lane]
    if len(set(names)) != len(names):
        raise ValueError(f"lanes: command names must be unique, got {names}")
    if grace_s <= 0:
        raise ValueError(f"grace_s: a positive number of seconds, got {grace_s}")
    run = _Lanes(lanes, env, out or sys.stdout, float(grace_s))
    sigs = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
    previous = {s: signal.signal(s, lambda signum, frame: run.forward(signum)) for s in sigs}
    t0 = time.perf_counter()
    try:
        threads = [threading.Thread(target=run.lane, args=(lane,), daemon=True) for lane in lanes]
        for t in threads:
            t.start()
        while any(t.is_alive() for t in threads):
            for t in threads:
                t.join(timeout=0.2)  # short joins: the main thread stays free for the signal handlers
            if run.signum is not None:
                deadline = time.monotonic() + run.grace_s
                while any(t.is_alive() for t in threads) and time.monotonic() < deadline:
                    for t in threads:
                        t.join(timeout=0.2)
                if any(t.is_alive() for t in threads):
                    run.say(f"still running {run.grace_s:.0f} s after the signal: killing "
                            + ", ".join(run.running))
                    run.kill_all()
                    for t in threads:
                        t.join(timeout=5)
                break
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    cmds = [c for lane in lanes for c in lane]
    run.say(f"lanes: {time.perf_counter() - t0:.1f} s in all; " + "; ".join(
        f"{c.name} " + ("not run" if c.status is None else
                        f"{c.wall_s:.1f} s" + ("" if c.status == 0 else f" (exit status {c.status})"))
        for c in cmds))
    if run.signum is not None:
        run.say(f"lanes: stopped by signal {signal.Signals(run.signum).name}; results of the "
                "interrupted studies left as they were")
        return 128 + run.signum
    return 0 if all(c.status == 0 for c in cmds) else 1
