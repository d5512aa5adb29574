"""The ``ocp`` command: run, sweep, animate and check study files.

Usage::

    ocp run STUDY.toml [--out DIR] [--force] [--quick] [--workers N] [--strict] [--quiet]
    ocp sweep SWEEP.toml [--out DIR] [--workers N] [--scheduler ADDRESS]
                         [--executor {local,dask,serial}] [--quick] [--quiet]
    ocp animate RESULT [--out PATH] [--fps F] [--duration S] [--format {auto,gif,mp4}]
                       [--no-trail] [--quiet]
    ocp check STUDY.toml [STUDY.toml ...] [--resolved]

Exit status (:data:`EXIT_CODES`): 0 success; 1 an unexpected error (a bug: the traceback
is printed); 2 a usage error (bad arguments, a missing or invalid study file, an
unwritable ``--out``: reported in one line before any computing); 3 with ``--strict``,
results written but not every optimum verified; 130 interrupted (Ctrl-C), 143 terminated
(SIGTERM): no results written, earlier ones left unchanged.

The command line is built with :mod:`argparse` (standard library): no dependency to
install, sub-commands with their own ``--help``, and the same behaviour as the study
scripts, which use it too. See docs/cli.md.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from ocp.io import EXIT_INTERRUPTED, EXIT_TERMINATED, EXIT_USAGE, StudyError, _Terminated, run_study

__all__ = ["main", "entry", "build_parser", "EXIT_CODES", "EXIT_OK", "EXIT_ERROR", "EXIT_UNVERIFIED"]

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_UNVERIFIED = 3

#: Exit status of every ``ocp`` command and what it means.
EXIT_CODES = {
    EXIT_OK: "success (ocp check: every file is valid)",
    EXIT_ERROR: "unexpected error (a bug; the traceback is printed)",
    EXIT_USAGE: "usage error: bad arguments, missing or invalid study file, unwritable --out "
                "(one line on stderr, before any computing)",
    EXIT_UNVERIFIED: "--strict only: results written, but not every optimum is verified",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C): no results written, earlier results unchanged (a "
                      "sweep keeps its completed points: run it again to finish)",
    EXIT_TERMINATED: "terminated (SIGTERM): no results written, earlier results unchanged",
}

_EPILOG = "exit status:\n" + "\n".join(f"  {k:>3}  {v}" for k, v in EXIT_CODES.items())


class _InterruptGuard:
    """Make a Ctrl-C (or SIGTERM) that CasADi swallows stop the run all the same.

    CasADi checks for signals from inside IPOPT (``PyErr_CheckSignals``): the Python
    handler's ``KeyboardInterrupt`` (or the SIGTERM handler's exception) is caught there
    as a C++ ``KeyboardInterruptException``, the solve returns early as a failed start,
    and the multi-start goes on to the next start, so a Ctrl-C did not stop ``ocp run``.
    Within this context the SIGINT and SIGTERM handlers, once their exception is raised,
    arm a trace function: at every Python function call, unless that exception is being
    handled there (it propagates), the same kind of exception is raised again, from Python
    code, until one propagates (a Python callback CasADi makes, such as its output written
    to a Python stream, swallows it too); then the trace function removes itself, so the
    cleanup code handling the interrupt runs undisturbed. The guard is removed on exit.
    """

    _SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self._previous = {}
        self._armed = False
        self._trace = self._profile = None
        self._received: BaseException | None = None  # the signal's exception, once raised

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in self._SIGNALS:
            prev = signal.getsignal(sig)
            if callable(prev):  # a Python handler that raises (SIG_IGN / SIG_DFL are left alone)
                self._previous[sig] = prev
                signal.signal(sig, self._wrap(prev))
        return self

    def __exit__(self, exc_type, exc, tb):
        self._disarm()
        for sig, prev in self._previous.items():
            signal.signal(sig, prev)
        got = self._received
        if got is not None and exc is not None and not isinstance(exc, type(got)):
            # the interrupt came back as another error (CasADi wraps what a callback raised
            # in a RuntimeError): it is still the interrupt
            raise type(got)() from exc
        return False

    def _disarm(self):
        if self._armed:
            self._armed = False
            sys.setprofile(self._profile)
            sys.settrace(self._trace)

    def _wrap(self, previous):
        def handler(signum, frame):
            try:
                previous(signum, frame)
            except BaseException as exc:
                self._received = exc
                self._arm(exc, sys._getframe())
                raise
        return handler

    def _arm(self, exc: BaseException, handler_frame):
        if self._armed:
            return
        self._armed, self._trace, self._profile = True, sys.gettrace(), sys.getprofile()
        raised = [exc]

        def trace(frame, event, arg):
            if event != "call" or frame is handler_frame or frame.f_back is handler_frame:
                return None  # the handlers themselves
            e = sys.exc_info()[1]
            while e is not None:  # it propagates: the code here is handling it
                if any(e is x for x in raised):
                    self._disarm()
                    return None
                e = e.__context__
            # swallowed (by CasADi): raise it again, here (Python unsets a trace function
            # that raises: the profile function below sets it again until one propagates)
            raised.append(type(exc)())
            raise raised[-1]

        def profile(frame, event, arg):  # never raises (Python would unset it)
            if self._armed and sys.gettrace() is not trace:
                sys.settrace(trace)

        sys.setprofile(profile)
        sys.settrace(trace)


def _version() -> str:
    from ocp import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    """The ``ocp`` argument parser with its sub-commands (run, sweep, animate, check)."""
    fmt = argparse.RawDescriptionHelpFormatter
    ap = argparse.ArgumentParser(
        prog="ocp", formatter_class=fmt, epilog=_EPILOG,
        description="Optimal-control studies of planar striking arms, from TOML study files "
                    "(schema: docs/study_files.md; commands: docs/cli.md).")
    ap.add_argument("--version", action="version", version=f"ocp {_version()}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    WHICH_OPTIMUM = {False: "an", True: "a point's"}

    def common(p, sweep=False):
        p.add_argument("study", type=Path, metavar="SWEEP.toml" if sweep else "STUDY.toml",
                       help="the study file")
        p.add_argument("--out", type=Path, default=None, help=(
            "result directory (default results/<study name>/, or results/quick/<study name>/ with "
            "--quick, under the current directory): a new or empty folder, or an earlier run of this "
            "sweep, which is resumed in place (each point is written as soon as it is solved; only "
            "the missing points are computed)") if sweep else (
            "result directory (default results/<study name>/, or results/quick/<study name>/ with "
            "--quick, under the current directory): a new or empty folder, or with --force an "
            "earlier result of this study, replaced only when the run succeeds; a folder of other "
            "files is refused (a sweep study resumes its earlier run in place)"))
        p.add_argument("--quick", action="store_true",
                       help="a smoke run: the [search.quick] settings (few starts, coarse mesh)")
        p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                       help="parallel worker processes (default the file's [search] workers, else the "
                            "machine's cores, at most the number of starts; the result is the same)")
        p.add_argument("--quiet", "-q", action="store_true",
                       help="no progress bars nor step lines: only the result directory's path")
        p.add_argument("--strict", action="store_true",
                       help=f"exit with status {EXIT_UNVERIFIED} when "
                            f"{WHICH_OPTIMUM[sweep]} optimum is not verified")

    p = sub.add_parser("run", formatter_class=fmt, epilog=_EPILOG,
                       help="run a study file (forward, optimal, scenarios or sweep)",
                       description="Run a study file and write its result directory (summary CSV, "
                                   "trajectories, figures, report.md, the resolved study file, "
                                   "package versions).")
    common(p)
    p.add_argument("--force", action="store_true",
                   help="replace an earlier result of the same study at --out (without it, such a "
                        "folder is refused before any computing); never a folder of other files")
    p = sub.add_parser("sweep", formatter_class=fmt, epilog=_EPILOG,
                       help="run a parameter sweep (a study file of kind \"sweep\")",
                       description="Run a parameter sweep: one verified optimum per point, "
                                   "resumable (run again to compute only the missing points).")
    common(p, sweep=True)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of a running Dask scheduler (tcp://host:port): the points run on "
                        "that cluster (executor dask)")
    p.add_argument("--executor", choices=("local", "dask", "serial"), default=None,
                   help="local worker processes (default), a Dask cluster (a LocalCluster of "
                        "--workers workers without --scheduler), or serially in this process")
    p = sub.add_parser("animate", formatter_class=fmt, epilog=_EPILOG,
                       help="animate a trajectory CSV or every trajectory of a result directory",
                       description="Animate strikes: stick figure, hand trail and a speed trace; a GIF "
                                   "always, an MP4 with --format mp4 when ffmpeg is installed.")
    p.add_argument("result", type=Path, metavar="RESULT",
                   help="a trajectory CSV, or a result directory (every trajectory in it)")
    p.add_argument("--out", type=Path, default=None,
                   help="output file or directory (default beside the source)")
    p.add_argument("--fps", type=_positive_float, default=None,
                   help="playback frames per second (GIF: at most 50)")
    p.add_argument("--duration", type=_positive_float, default=None, metavar="S",
                   help="playback length of each animation, s (default: slow motion within 5 s)")
    p.add_argument("--format", dest="fmt", choices=("auto", "gif", "mp4"), default="auto",
                   help="auto (default): a GIF always and an MP4 beside it when ffmpeg is installed; "
                        "gif only; mp4 only (needs ffmpeg)")
    p.add_argument("--no-trail", dest="trail", action="store_false", help="do not draw the hand's path")
    p.add_argument("--select", action="append", default=None, metavar="PATTERN",
                   help="in a result directory, only the trajectories whose file name matches this "
                        "glob pattern (e.g. 'male_2seg_*'); repeatable")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p = sub.add_parser("check", formatter_class=fmt, epilog=_EPILOG,
                       help="validate study files without running them",
                       description="Validate study files: every table and key, and the problems they "
                                   "build (nothing is solved). Prints one line per file.")
    p.add_argument("studies", type=Path, nargs="+", metavar="STUDY.toml", help="study files")
    p.add_argument("--resolved", action="store_true",
                   help="print each file resolved (every default filled in) as TOML")
    return ap


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _load(path: Path):
    from ocp.studyfile import StudyFileError, load_study

    try:
        return load_study(path)
    except StudyFileError as exc:
        raise StudyError(str(exc)) from None


def _cmd_run(args, sweep: bool) -> int:
    from ocp.run.runner import run_study_file

    study = _load(args.study)
    if sweep and study.kind != "sweep":
        raise StudyError(f"{args.study}: [study] kind: ocp sweep runs sweep studies (kind = "
                         f"\"sweep\"), this one is {study.kind!r}: use ocp run")
    try:
        res = run_study_file(study, args.out, quick=args.quick, workers=args.workers,
                             executor=getattr(args, "executor", None),
                             scheduler=getattr(args, "scheduler", None), progress=not args.quiet,
                             log=(lambda _m: None) if args.quiet else None,
                             force=getattr(args, "force", False))
    except (KeyboardInterrupt, _Terminated) as exc:
        if study.kind != "sweep":
            raise
        return _sweep_stopped(args, exc)
    if args.quiet:
        print(res.out, flush=True)  # where the results went: the one line of a quiet run
    if not res.all_verified:
        sys.stderr.write(f"ocp: warning: not every optimum is verified; see {res.out / 'report.md'}\n"
                         if study.kind != "sweep" else
                         "ocp: warning: not every sweep point's optimum is verified; see the table\n")
        if args.strict:
            return EXIT_UNVERIFIED
    return EXIT_OK


def _sweep_stopped(args, exc: BaseException) -> int:
    """A sweep stopped by Ctrl-C or SIGTERM: one line, and 130 or 143.

    This is a Python function on purpose: being called while the interrupt is handled is
    what tells :class:`_InterruptGuard` that the interrupt reached Python, so that it stops
    raising it again (with only C calls in the handler, the guard would raise it at the next
    Python call, in the guard's own exit, and the command would die of the interrupt with
    tracebacks instead of returning its status).
    """
    how = "interrupted" if isinstance(exc, KeyboardInterrupt) else "terminated"
    sys.stderr.write(f"\nocp {args.command}: {how}; the points completed so far are kept: run "
                     "the same command again to compute only the missing ones\n")
    return EXIT_INTERRUPTED if isinstance(exc, KeyboardInterrupt) else EXIT_TERMINATED


def _cmd_animate(args) -> int:
    src = args.result
    if not src.exists():
        raise StudyError(f"{src}: no such file or directory (give a trajectory CSV or a result "
                         "directory)")
    if src.is_file() and src.suffix.lower() != ".csv":
        raise StudyError(f"{src}: expected a trajectory CSV (.csv) or a result directory")
    try:
        from ocp.figures.animate import animate
    except ImportError as exc:
        raise StudyError(f"ocp animate needs ocp.figures.animate, which cannot be imported here ({exc})") \
            from None
    try:
        paths = animate(src, out=args.out, fps=args.fps, fmt=args.fmt, duration=args.duration,
                        trail=args.trail, progress=not args.quiet, select=args.select)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        msg = str(exc)
        raise StudyError(msg if msg.startswith(str(src)) else f"{src}: {msg}") from None
    if args.quiet:  # otherwise animate() has listed each file it wrote (standard error)
        for p in paths:
            print(p)
    return EXIT_OK


def _cmd_check(args) -> int:
    from ocp.studyfile import StudyFileError, load_study

    bad = 0
    for path in args.studies:
        try:
            study = load_study(path)
        except StudyFileError as exc:
            sys.stderr.write(f"ocp check: error: {exc}\n")
            bad += 1
            continue
        print(f"{path}: ok: {_describe(study)}")
        if args.resolved:
            print(study.to_toml())
    return EXIT_USAGE if bad else EXIT_OK


def _describe(study) -> str:
    ch = study.chain
    what = f"{study.kind} study {study.name!r}, {ch.n} segments ({ch.total_mass:.3g} kg)"
    if study.kind == "forward":
        s = study.data["simulation"]
        return f"{what}, {s['duration_s']:g} s simulation, events {s['events']}"
    probs = study.problems()
    act = next(iter(probs.values())).actuators
    what += ", ideal torque limits" if act is None else f", actuators ({len(act.control_names)} controls)"
    if study.kind == "scenarios":
        return f"{what}, {len(probs)} scenarios: {', '.join(probs)}"
    if study.kind == "sweep":
        axes, points = study.sweep_spec()
        n = len(points) if points is not None else 1
        if axes is not None:
            for v in axes.values():
                n *= len(v)
        names = list(axes) if axes is not None else sorted({k for p in points for k in p})
        return f"{what}, {n} points over {', '.join(names)}"
    return f"{what}, {next(iter(probs.values()))!r}"


def main(argv=None) -> int:
    """Run the ``ocp`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        See :data:`EXIT_CODES`.
    """
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2)
        return int(exc.code or 0)

    def dispatch(_argv) -> int:
        if args.command == "check":
            return _cmd_check(args)
        with _InterruptGuard():
            if args.command == "animate":
                return _cmd_animate(args)
            return _cmd_run(args, sweep=args.command == "sweep")

    return run_study(dispatch, None, name=f"ocp {args.command}")


def entry():
    """The console script ``ocp`` and ``python -m ocp``: :func:`main`, then
    :func:`ocp.io.exit_process` (the process ends with the status even if a worker thread's
    shutdown hangs after a signal)."""
    from ocp.io import exit_process

    exit_process(main())


if __name__ == "__main__":
    entry()
