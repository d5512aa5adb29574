"""``ocp.run.lanes``: make run's driver (parallel lanes of commands).

The commands here are tiny Python programs, so every test takes well under a second on
an idle machine; the signal test waits for a condition (the command's "ready" line), never
for a fixed time.
"""

from __future__ import annotations

import io
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ocp.run.lanes import Command, run_lanes

PY = sys.executable


def cmd(name, code):
    return Command(name, [PY, "-c", textwrap.dedent(code)])


def test_lines_prefixed_and_lanes_overlap(tmp_path):
    """Each output line carries its command's name; the two lanes run at the same time
    (lane b's command waits for a file that lane a's second command writes: run one after
    another, it would wait forever and the lane would fail). Catches: prefixes lost or
    swapped, lanes run serially, a lane's commands run out of order."""
    flag = tmp_path / "flag"
    out = io.StringIO()
    a1 = cmd("a1", "print('one'); print('two')")
    a2 = cmd("a2", f"open({str(flag)!r}, 'w').write('x'); print('wrote')")
    b = cmd("b", f"""
        import os, time
        t0 = time.monotonic()
        while not os.path.exists({str(flag)!r}):
            if time.monotonic() - t0 > 60: raise SystemExit(3)
            time.sleep(0.01)
        print('saw it')""")
    assert run_lanes([[a1, a2], [b]], out=out) == 0
    lines = out.getvalue().splitlines()
    assert "[a1] one" in lines and "[a1] two" in lines and "[a2] wrote" in lines and "[b] saw it" in lines
    assert lines.index("[a1] two") < lines.index("[a2] wrote")
    assert [c.status for c in (a1, a2, b)] == [0, 0, 0]


def test_a_failure_ends_its_lane_only():
    """A failing command stops its lane (the next command is not run), the other lane
    finishes, the status is 1 and the summary names the failure. Catches: a failure
    ignored (status 0), the rest of its lane run anyway, the other lane cancelled."""
    out = io.StringIO()
    bad, after = cmd("bad", "raise SystemExit(4)"), cmd("after", "print('ran')")
    other = cmd("other", "print('ok')")
    assert run_lanes([[bad, after], [other]], out=out) == 1
    assert bad.status == 4 and after.status is None and other.status == 0
    text = out.getvalue()
    assert "[after] ran" not in text and "[other] ok" in text
    assert "bad" in text.splitlines()[-1] and "exit status 4" in text.splitlines()[-1]


def test_bad_lanes_refused():
    with pytest.raises(ValueError, match="lanes"):
        run_lanes([])
    with pytest.raises(ValueError, match="unique"):
        run_lanes([[cmd("x", "pass")], [cmd("x", "pass")]])
    with pytest.raises(ValueError, match="argv"):
        Command("x", [])
    with pytest.raises(ValueError, match="grace_s"):
        run_lanes([[cmd("x", "pass")]], grace_s=0)


@pytest.mark.e2e
def test_ctrl_c_reaches_every_command_and_stops_the_lanes(tmp_path):
    """SIGINT to the driver is passed on once to each running command (here each prints
    what it got and exits 130 like a study), the lanes' later commands never start, and
    the driver exits 130. Catches: the signal not forwarded (the commands run on, the
    driver hangs), a lane going on to its next command, a wrong exit status."""
    prog = textwrap.dedent("""
        import sys
        from ocp.run.lanes import Command, run_lanes
        child = '''
        import sys, time
        print("ready", flush=True)
        try:
            while True: time.sleep(0.05)
        except KeyboardInterrupt:
            print("got SIGINT", flush=True); sys.exit(130)
        '''
        lanes = [[Command("s1", [sys.executable, "-c", child]),
                  Command("s2", [sys.executable, "-c", "print('s2 ran')"])],
                 [Command("s3", [sys.executable, "-c", child])]]
        sys.exit(run_lanes(lanes, grace_s=60))
    """)
    log = tmp_path / "log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([PY, "-c", prog], stdout=fh, stderr=subprocess.STDOUT,
                                cwd=Path(__file__).resolve().parents[1])
    t0 = time.monotonic()
    while log.read_text().count("] ready") < 2:  # both commands are running
        assert proc.poll() is None, log.read_text()
        assert time.monotonic() - t0 < 120, log.read_text()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, log.read_text()
    text = log.read_text()
    assert "[s1] got SIGINT" in text and "[s3] got SIGINT" in text
    assert "s2 ran" not in text and "stopped by signal SIGINT" in text


def test_make_run_runs_every_study():
    """Every study script is in one of make run's lanes, once, unless it is left out with a
    reason. Catches: a new study never run by make run, a study run twice."""
    import importlib.util

    here = Path(__file__).resolve().parents[1] / "studies"
    spec = importlib.util.spec_from_file_location("run_all", here / "run_all.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    in_lanes = [s for lane in mod.LANES for s in lane]
    assert len(in_lanes) == len(set(in_lanes))
    studies = {p.stem for p in here.glob("*.py")} - {"run_all"}
    assert set(in_lanes) | set(mod.NOT_RUN) == studies
    assert not set(in_lanes) & set(mod.NOT_RUN)
    assert all(why for why in mod.NOT_RUN.values())
