"""Running a checked study file: what ``ocp run`` and ``ocp sweep`` do.

:func:`run_study_file` takes a :class:`ocp.studyfile.Study` (from
:func:`ocp.studyfile.load_study`) and writes one result directory, like the scripts in
``studies/`` do: checked for writing before any computing, written into a temporary
directory moved into place only when everything succeeded (``ocp.io``), so a failed or
interrupted run leaves earlier results untouched.

Every result directory holds ``study.toml`` (the resolved study file: every default
filled in), ``study_source.toml`` (the file as given), ``summary.json`` (settings, seeds,
problems, results, package versions) and ``report.md``; then, by kind:

* ``forward``: ``trajectory.csv``, ``events.csv``, ``event_states.csv``, ``summary.csv``,
  optionally ``long_run.csv`` and ``joint_angle_extrema.csv``, figures;
* ``optimal`` and ``scenarios``: ``summary.csv`` (one row per strike),
  ``trajectories/<name>.csv`` (the CVODES re-simulation of each optimum),
  ``collocation/<name>.csv``, ``starts/``, ``interaction/``, ``energy/``, figures;
  optionally ``animations/`` and ``sensitivities/``;
* ``sweep``: what :func:`ocp.sweep.run_sweep` writes, plus the files above.

The kinds' pipelines are :mod:`ocp.run.forward`, :mod:`ocp.run.strikes` and
:mod:`ocp.run.sweeps`; the study scripts in ``studies/`` call the same solvers and writers.

See docs/cli.md and docs/study_files.md.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

from ocp.io import StudyError, check_output, check_writable, result_owner
from ocp.run.common import RunResult, default_out, default_workers
from ocp.run.forward import run_forward
from ocp.run.strikes import run_strikes
from ocp.run.sweeps import run_sweep_study
from ocp.studyfile import Study

__all__ = ["run_study_file", "check_out", "default_out", "default_workers", "RunResult"]


def run_study_file(study: Study, out: str | Path | None = None, *, quick: bool = False,
                   workers: int | None = None, executor: str | None = None,
                   scheduler: str | None = None, progress: bool = True,
                   log: Callable[[str], None] | None = None, force: bool = False) -> RunResult:
    """Run a study and write its result directory.

    Parameters
    ----------
    study : Study
        From :func:`ocp.studyfile.load_study`.
    out : str or Path, optional
        Result directory (default :func:`default_out`), checked by :func:`check_out` before any
        computing: a new or empty folder, or an earlier result of this study (replaced
        atomically only with ``force``; a sweep's earlier run is resumed in place).
    quick : bool
        A smoke run: the search settings of ``[search.quick]`` (or
        :data:`ocp.studyfile.QUICK_SEARCH`), figures at 70 dpi; a sweep keeps the first
        and last value of each axis (or the first two points).
    workers : int, optional
        Processes solving starts (optimal, scenarios) or sweep points; default the file's
        (``[search] workers``, ``[sweep] workers``), else :func:`default_workers` for strikes
        and the sweep's own default for sweeps.
    executor : {"local", "dask", "serial"}, optional
        Sweeps only: overrides the file's; ``scheduler`` implies ``"dask"``.
    scheduler : str, optional
        Sweeps only: address of a running Dask scheduler.
    progress : bool
        Progress bars on stderr.
    log : callable, optional
        Receives one line per step (default: print to stdout).
    force : bool
        Replace an earlier result of the same study at ``out`` (``ocp run --force``).

    Returns
    -------
    RunResult

    Raises
    ------
    ocp.io.StudyError
        An unwritable ``out`` (before any computing) or an output the installed package
        cannot make.
    """
    say = log or (lambda msg: print(msg, flush=True))
    out = Path(out) if out is not None else default_out(study, quick)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise StudyError(f"--workers must be a positive integer, got {workers!r}")
    if study.kind != "sweep" and (executor is not None or scheduler is not None):
        raise StudyError(f"--executor and --scheduler are for sweep studies; {study.file} is a "
                         f"{study.kind!r} study")
    _check_optional_modules(study)
    out = check_out(study, out, force=force)  # before any computing
    t0 = time.perf_counter()
    say(f"ocp: {study.kind} study {study.name!r} from {study.file} -> {out}"
        + (" (quick)" if quick else ""))
    run = {"forward": run_forward, "optimal": run_strikes, "scenarios": run_strikes,
           "sweep": run_sweep_study}[study.kind]
    res = run(study, out, quick=quick, workers=workers, executor=executor, scheduler=scheduler,
              progress=progress, say=say)
    say(f"ocp: wrote {out} in {time.perf_counter() - t0:.1f} s")
    return res


def check_out(study: Study, out: str | Path, force: bool = False) -> Path:
    """Check, before any computing, that ``study``'s result may be written at ``out``.

    Forward and strike studies (:func:`ocp.io.check_output`): a new or empty folder, or an
    earlier result of the same study when ``force``; never a folder holding the study file,
    the user's own files or another study's result, nor the current directory or one
    holding it (the result replaces its folder). A sweep resumes in place: an earlier run of
    the same sweep (its marker, or its ``sweep.json``, whose fingerprint
    :func:`ocp.sweep.run_sweep` checks) is continued whatever ``force`` says.

    Parameters
    ----------
    study : Study
    out : str or Path
        The result directory (relative paths: from the current directory).
    force : bool
        Whether an earlier result of the same study may be replaced.

    Returns
    -------
    Path
        ``out``, resolved.

    Raises
    ------
    ocp.io.StudyError
        Saying what the folder holds and what to do.
    """
    res = Path(out).expanduser().resolve()
    protect = [study.file] if Path(study.file).is_file() else []
    if study.kind == "sweep":
        if (res / "sweep.json").is_file() and result_owner(res) is None:  # a run from before the marker
            for p in protect:
                if res in Path(p).resolve().parents:
                    raise StudyError(f"cannot write results to {res}: it holds {Path(p).resolve()}, an "
                                     "input of this run; choose another --out (a new folder)")
            return check_writable(res)
        return check_output(res, study.name, replace=True, protect=protect)
    cwd = Path.cwd().resolve()
    if res == cwd or res in cwd.parents:
        raise StudyError(f"cannot write results to {res}: it is the current directory"
                         + ("" if res == cwd else " or holds it")
                         + f", which a result replaces as a whole; choose a new folder, e.g. --out "
                         f"results/{study.name}")
    return check_output(res, study.name, replace=force, protect=protect)


def _check_optional_modules(study: Study):
    """Outputs asking for modules this installation lacks fail before any computing."""
    o = study.data.get("outputs", {})
    need = []
    if o.get("animation"):
        need.append(("ocp.figures.animate", "[outputs] animation = true"))
    if o.get("sensitivities") or study.data.get("sweep", {}).get("sensitivities"):
        need.append(("ocp.optimal.sensitivity", "sensitivities = true"))
    if study.kind == "sweep":
        need.append(("ocp.sweep", "a sweep study"))
    import importlib

    for mod, why in need:
        try:
            importlib.import_module(mod)
        except ImportError as exc:
            raise StudyError(f"{study.file}: {why} needs {mod}, which cannot be imported here "
                             f"({exc})") from None
