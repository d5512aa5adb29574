"""Study outputs: atomic result directories, provenance metadata, and the study entry point.

* :func:`atomic_output_dir`: results appear complete or not at all;
* :func:`check_output`: the output place is checked before any computing, and a
  folder that is not an earlier result of the same study is never replaced;
* :func:`check_writable`: the same check of the file system alone;
* :func:`write_json`: strict JSON (NaN and infinities become ``null``);
* :func:`write_csv`, :func:`write_json` with ``timings=`` (an :class:`ocp.timings.Timings`):
  the timing fields go to the result's ``timings.json`` instead;
* :func:`run_study`: runs a study's ``main`` with one-line errors and Ctrl-C handling
  (exit status 130, results left as they were).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import shutil
import sys
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np

__all__ = ["atomic_output_dir", "check_output", "check_writable", "result_owner", "RESULT_MARKER",
           "default_output", "versions", "write_json", "write_csv", "thin_rows", "to_json_safe",
           "RESULT_DIGITS", "TRAJECTORY_ROWS", "compact_png",
           "run_study", "exit_process", "StudyError", "EXIT_INTERRUPTED", "EXIT_TERMINATED", "EXIT_USAGE"]

#: Exit status of a study interrupted by Ctrl-C (128 + SIGINT), and of a usage error.
EXIT_INTERRUPTED = 130
EXIT_USAGE = 2


EXIT_TERMINATED = 143  # 128 + SIGTERM


class _Terminated(BaseException):
    """Raised by the SIGTERM handler of :func:`run_study`."""


class StudyError(Exception):
    """An error a study reports in one line (bad option, unwritable output)."""


def default_output(root: str | Path, study: str, quick: bool) -> Path:
    """Where a study writes by default: ``results/<study>/``, or for a ``--quick`` smoke
    run ``results/quick/<study>/`` (never over the full results)."""
    return Path(root) / "results" / ("quick" if quick else "") / study


def check_writable(out: str | Path, option: str = "--out") -> Path:
    """Check, before any computing, that a result directory can be written at ``out``.

    Creates the parent directory if needed and writes a probe file beside ``out``
    (where :func:`atomic_output_dir` will write). Raises :class:`StudyError` with one
    line saying what to do (``option``: the option that named ``out``). Returns ``out``
    resolved.
    """
    out = _not_under_a_file(out, option)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=f".probe-{out.name}-", dir=out.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise StudyError(f"cannot write results to {out}: {exc.strerror or exc}; "
                         f"choose another {option}") from None
    if out.exists() and not os.access(out, os.W_OK | os.X_OK):
        raise StudyError(f"cannot replace {out}: permission denied; choose another {option}")
    return out


#: The file that marks a directory as a result of this package (written by
#: :func:`atomic_output_dir`): JSON ``{"study": name, "producer": what wrote it}``.
RESULT_MARKER = ".ocp-result.json"

_LISTED = 6  # entries named when refusing a folder


def _not_under_a_file(out: str | Path, option: str) -> Path:
    """``out`` resolved, or a :class:`StudyError` when it is a file or lies under one."""
    out = Path(out).expanduser().resolve()
    blocker = _parent_file(out)
    if blocker is not None:
        raise StudyError(f"cannot write results to {out}: {blocker} is a file, not a directory; "
                         f"choose another {option}")
    if out.exists() and not out.is_dir():
        raise StudyError(f"cannot write results to {out}: it exists and is not a directory; "
                         f"choose another {option}")
    return out


def _parent_file(out: Path) -> Path | None:
    """The first existing ancestor of ``out`` that is a file (then ``out`` cannot exist)."""
    for anc in reversed(out.parents):
        if anc.exists() and not anc.is_dir():
            return anc
    return None


def result_owner(out: str | Path) -> dict | None:
    """What wrote the result directory ``out``: ``{"study": ..., "producer": ...}``.

    Read from its :data:`RESULT_MARKER`, or for results written before the marker
    existed, from the ``study`` field of its ``summary.json`` (producer ``None``).
    ``None`` when ``out`` is not a result directory of this package.
    """
    out = Path(out)
    for name, key in ((RESULT_MARKER, None), ("summary.json", "study")):
        f = out / name
        if not f.is_file():
            continue
        try:
            data = json.loads(f.read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            continue
        if isinstance(data, dict) and isinstance(data.get("study"), str):
            return {"study": data["study"], "producer": data.get("producer") if key is None else None}
    return None


def _listing(out: Path) -> str:
    names = sorted(p.name + ("/" if p.is_dir() else "") for p in out.iterdir())
    more = f", ... ({len(names)} entries)" if len(names) > _LISTED else ""
    return ", ".join(names[:_LISTED]) + more


def check_output(out: str | Path, study: str, *, replace: bool = True, protect=(),
                 option: str = "--out") -> Path:
    """Check, before any computing, that a result of ``study`` may be written at ``out``.

    ``out`` is resolved (``.`` and relative paths work). Accepted: a new path, an empty
    directory, or an earlier result of the same ``study`` (its :data:`RESULT_MARKER`, or
    a ``summary.json`` naming it) when ``replace`` is true. Refused with a
    :class:`StudyError` that says what the folder holds and how to proceed: a file; a
    path under a file; a folder holding any of ``protect`` (for instance the study file
    itself, whatever ``replace`` says); a non-empty folder that is not a result of
    ``study``; an earlier result when ``replace`` is false (``ocp run`` without
    ``--force``). Then the file system is checked as by :func:`check_writable`.

    Parameters
    ----------
    out : str or Path
        The result directory.
    study : str
        The study's name (as its ``summary.json`` and marker record it).
    replace : bool
        Whether an earlier result of the same study may be replaced.
    protect : iterable of paths
        Files a result must never replace (the run's own inputs).
    option : str
        The option that named ``out``, for the messages.

    Returns
    -------
    Path
        ``out``, resolved.
    """
    out = _not_under_a_file(out, option)
    if out.is_dir():
        for p in protect:
            p = Path(p).expanduser().resolve()
            if p == out or out in p.parents:
                raise StudyError(f"cannot write results to {out}: it holds {p}, an input of this run, "
                                 f"which results never replace; choose another {option} (a new folder)")
        if any(out.iterdir()):
            owner = result_owner(out)
            if owner is None or owner["study"] != study:
                what = (f"the results of another study ({owner['study']!r})" if owner is not None
                        else f"files that are not results of this package ({_listing(out)})")
                raise StudyError(f"cannot write results to {out}: it holds {what}, which a run never "
                                 f"deletes; choose an empty or new {option}")
            if not replace:
                raise StudyError(f"{out} holds an earlier result of study {study!r}; give --force to "
                                 f"replace it, or choose another {option}")
    return check_writable(out, option)


#: Seconds an exiting process may spend in the interpreter's shutdown (joining worker
#: threads and processes) before :func:`exit_process` ends it.
EXIT_GRACE_S = 10.0


def exit_process(code: int, grace_s: float = EXIT_GRACE_S):
    """End the process with ``code``, whatever its worker threads do: the script entry.

    ``sys.exit(code)`` runs the interpreter's shutdown, which joins executor threads
    (``concurrent.futures`` at exit); after a signal those may wait for worker processes
    that are already gone, and the process never ends. A daemon timer started here ends
    it with ``os._exit(code)`` (streams flushed) if the shutdown has not finished after
    ``grace_s`` seconds; a normal shutdown finishes first and the timer dies with it.
    Use it in ``if __name__ == "__main__"`` blocks, never in library code.
    """
    import threading

    def force():
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(code)

    timer = threading.Timer(grace_s, force)
    timer.daemon = True
    timer.start()
    sys.exit(code)


def run_study(main, argv=None, name: str | None = None) -> int:
    """Run a study's ``main(argv)`` as a command: its exit status, errors in one line.

    Ctrl-C prints one line and returns 130, SIGTERM 143 (results already in place are
    untouched: they are only ever replaced atomically at the end; worker processes are
    stopped); a :class:`StudyError` prints ``name: error: ...`` and returns 2.
    """
    import signal

    name = name or Path(sys.argv[0]).stem

    def on_term(signum, frame):  # SIGTERM: clean up (workers, temporary files) like Ctrl-C
        raise _Terminated()

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        return main(argv)
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{name}: interrupted; no results written, existing results left "
                         "unchanged\n")
        return EXIT_INTERRUPTED
    except _Terminated:
        sys.stderr.write(f"\n{name}: terminated; no results written, existing results left "
                         "unchanged\n")
        return EXIT_TERMINATED
    except StudyError as exc:
        sys.stderr.write(f"{name}: error: {exc}\n")
        return EXIT_USAGE
    finally:
        signal.signal(signal.SIGTERM, previous)


def compact_png(path: str | Path) -> None:
    """Rewrite a figure as a 256-colour palette PNG (about a quarter of the bytes of
    matplotlib's RGBA output for line plots, indistinguishable on screen); a file Pillow
    cannot read is left as it is."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    try:
        with Image.open(path) as im:
            im.load()
            rgb = im.convert("RGB")
    except (OSError, UnidentifiedImageError):
        return
    rgb.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(path, format="PNG", optimize=True)


@contextlib.contextmanager
def atomic_output_dir(out: str | Path, study: str | None = None, producer: str | None = None,
                      compact_figures: bool = True):
    """Yield a temporary directory that replaces ``out`` only if the block succeeds.

    With ``study``, the result gets its :data:`RESULT_MARKER` (``study`` and
    ``producer``), by which :func:`check_output` recognises it later. ``out`` is
    resolved first (``.`` works). Check ``out`` with :func:`check_output` before
    computing: this function replaces whatever is there. With ``compact_figures`` the
    result's PNG figures are stored as palette PNGs (:func:`compact_png`) before the move.

    The temporary directory is a sibling of ``out`` (same file system), so the
    final move is a rename; on any exception (Ctrl-C included) it is deleted and
    ``out`` is left as it was. The result directory gets the usual permissions
    (``0777`` less the umask), and if the final rename fails the previous results
    are put back.
    """
    out = Path(out).expanduser().resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{out.name}-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private (0700)
    try:
        if study is not None:
            (tmp / RESULT_MARKER).write_text(json.dumps({"study": study, "producer": producer}) + "\n")
        yield tmp
        if compact_figures:
            for png in sorted(tmp.rglob("*.png")):
                compact_png(png)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".old-{out.name}-{tmp.name[-8:]}")
        out.rename(old)
    try:
        tmp.rename(out)
    except BaseException:
        if old is not None:
            old.rename(out)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def versions() -> dict:
    """Versions of Python and the packages a result depends on, and the linear algebra's
    threads (``blas_threads``, :mod:`ocp.threads`: the optima can depend on them)."""
    out = {"python": platform.python_version()}
    for pkg in ("ocp", "casadi", "numpy", "pandas", "matplotlib", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    from ocp.threads import blas_threads
    out["blas_threads"] = blas_threads()
    return out


#: Significant digits of the floats in result tables and summaries (:func:`write_csv`,
#: ``write_json(..., digits=RESULT_DIGITS)``): more than any result carries (solver
#: tolerances 1e-8 to 1e-10), far fewer bytes than the 17 of a full repr.
RESULT_DIGITS = 10

#: Most rows of a strike's trajectory table in a result (every k-th row of the integrator's
#: output and the last, :func:`thin_rows`): enough to redraw every figure and to check a
#: strike by eye; the figures and every number of a result are computed on the full output.
TRAJECTORY_ROWS = 101


def _round(x: float, digits: int | None) -> float:
    return x if digits is None or x == 0.0 else float(f"{x:.{digits}g}")


def to_json_safe(o, digits: int | None = None):
    """``o`` with numpy values, tuples and paths converted and NaN/inf as None.

    With ``digits``, floats are rounded to that many significant digits."""
    if isinstance(o, dict):
        return {str(k): to_json_safe(v, digits) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [to_json_safe(v, digits) for v in o]
    if isinstance(o, np.ndarray):
        return to_json_safe(o.tolist(), digits)
    if isinstance(o, np.generic):
        return to_json_safe(o.item(), digits)
    if isinstance(o, float):
        return _round(o, digits) if math.isfinite(o) else None
    if isinstance(o, Path):
        return str(o)
    if o is None or isinstance(o, (str, int, bool)):
        return o
    if hasattr(o, "to_dict"):
        return to_json_safe(o.to_dict(), digits)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path: str | Path, data: dict, digits: int | None = None,
               timings=None) -> None:
    """Write ``data`` as indented, strict JSON (numpy values converted, NaN as null).

    ``digits``: round floats to that many significant digits (results: ``RESULT_DIGITS``);
    ``None`` keeps every digit (records read back for computing, such as sweep points).
    ``timings``: the result's :class:`ocp.timings.Timings`; its timing fields of ``data`` (at
    any depth) go there instead of into the file."""
    if timings is not None:
        data = timings.take_json(data, path)
    Path(path).write_text(json.dumps(to_json_safe(data, digits), indent=2, allow_nan=False) + "\n")


def thin_rows(df, max_rows: int):
    """Every k-th row of ``df`` and its last, at most ``max_rows`` rows (rows unchanged).

    A trajectory written for plotting and checking keeps its first and last instant and
    evenly spaced rows of the integrator's output between them; every kept row is a row
    of ``df``, so its numbers are the computed ones, not interpolated."""
    n = len(df)
    if max_rows < 2:
        raise ValueError(f"max_rows must be >= 2, got {max_rows!r}")
    if n <= max_rows:
        return df
    k = math.ceil((n - 1) / (max_rows - 1))
    idx = list(range(0, n - 1, k)) + [n - 1]
    return df.iloc[idx]


def write_csv(df, path: str | Path, *, digits: int = RESULT_DIGITS, max_rows: int | None = None,
              timings=None) -> None:
    """Write a result table: floats with ``digits`` significant digits, no index.

    ``max_rows``: thin a long trajectory to at most that many of its own rows
    (:func:`thin_rows`). ``timings``: the result's :class:`ocp.timings.Timings`; the table's timing
    columns go there instead of into the file."""
    if max_rows is not None:
        df = thin_rows(df, max_rows)
    if timings is not None:
        df = timings.take_table(df, path)
    df.to_csv(path, index=False, float_format=f"%.{digits}g")
