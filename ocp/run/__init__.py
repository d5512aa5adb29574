"""Running studies: the ``ocp`` command (:mod:`ocp.run.cli`), a study file's run
(:mod:`ocp.run.runner`) and the pipelines it shares with the scripts in ``studies/``:
:mod:`ocp.run.forward`, :mod:`ocp.run.strikes`, :mod:`ocp.run.sweeps` (writers in
:mod:`ocp.run.common`, reports in :mod:`ocp.run.reports`).

Names are imported on first use, so that ``ocp --help`` stays fast.
"""

from __future__ import annotations

import importlib

_NAMES = {
    "run_study_file": "ocp.run.runner", "RunResult": "ocp.run.common",
    "default_out": "ocp.run.common", "default_workers": "ocp.run.common",
    "write_strike_files": "ocp.run.common", "save_figure": "ocp.run.common",
    "run_forward": "ocp.run.forward", "write_forward_files": "ocp.run.forward",
    "save_forward_figures": "ocp.run.forward", "straight_pose": "ocp.run.forward",
    "stroke_end": "ocp.run.forward",
    "Alone": "ocp.run.strikes", "solve_strikes": "ocp.run.strikes", "run_strikes": "ocp.run.strikes",
    "solve_sweep": "ocp.run.sweeps", "run_sweep_study": "ocp.run.sweeps",
    "mass_points": "ocp.run.sweeps", "against_trend": "ocp.run.sweeps",
    "main": "ocp.run.cli", "EXIT_CODES": "ocp.run.cli",
}

__all__ = sorted(_NAMES)


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module(_NAMES[name]), name)
    raise AttributeError(f"module 'ocp.run' has no attribute {name!r}")
