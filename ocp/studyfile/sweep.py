"""Study files: checking a sweep's grid or points (``[sweep]``) against its base problem."""

from __future__ import annotations

import math

import numpy as np

from ocp.studyfile.checks import _Bad, _isnum, _num, _nums

__all__ = ["SweepBuilder"]


class SweepBuilder:
    """The part of :class:`ocp.studyfile.Study` that checks a sweep study's points."""

    # -- sweep -----------------------------------------------------------------------------
    def _check_sweep(self):
        sw = self.data["sweep"]
        if ("grid" in sw) == ("points" in sw):
            self.fail("sweep", "grid", "give grid = {parameter = [values]} or points = [{...}], "
                      "exactly one")
        axes, points = None, None
        if "grid" in sw:
            g = sw["grid"]
            if not isinstance(g, dict) or not g:
                self.fail("sweep", "grid", f"expected a table {{parameter = [values]}}, got {g!r}")
            axes = {}
            for name, vals in g.items():
                if isinstance(vals, dict):
                    extra = sorted(set(vals) - {"start", "stop", "num"})
                    if extra or len(vals) != 3:
                        self.fail("sweep", f"grid.{name}", "a range is {start = ..., stop = ..., "
                                  f"num = ...}} (num >= 2 values, stop included), got {vals!r}")
                    for key, check in (("start", _num()), ("stop", _num()),
                                       ("num", _num(2, integer=True))):
                        try:
                            check(vals[key])
                        except _Bad as exc:
                            self.fail("sweep", f"grid.{name}.{key}", str(exc))
                    vals = [float(v) for v in np.linspace(vals["start"], vals["stop"], vals["num"])]
                try:
                    _nums()(vals)
                except _Bad as exc:
                    self.fail("sweep", f"grid.{name}", f"{exc}; give a list of values or "
                              "{start, stop, num}")
                axes[name] = [float(v) for v in vals]
            names = list(axes)
        else:
            p = sw["points"]
            if not isinstance(p, list) or not p or not all(isinstance(x, dict) and x for x in p):
                self.fail("sweep", "points", "expected a non-empty list of tables [{parameter = "
                          "value, ...}, ...]")
            for i, pt in enumerate(p):
                for k, v in pt.items():
                    if not _isnum(v) or not math.isfinite(v):
                        self.fail("sweep", f"points[{i}].{k}", f"expected a finite number, got {v!r}")
            points = [{k: float(v) for k, v in pt.items()} for pt in p]
            names = sorted({k for pt in points for k in pt})
        base = self.problem()
        try:
            from ocp.optimal.parameters import parameter_names, set_parameter
        except ImportError:  # the parameters module is not installed: names are checked by the sweep
            return axes, points
        from ocp.optimal.parameters import get_parameter

        known = parameter_names(base)
        for nm in names:
            if nm not in known:
                try:  # the parameters module's message: a close name, or why this problem lacks it
                    get_parameter(base, nm)
                    why = ""
                except (ValueError, KeyError) as exc:
                    why = str(exc.args[0] if exc.args else exc).split("; this problem's parameters")[0]
                    why = why.replace(f"unknown parameter {nm!r}", "").strip()
                self.fail("sweep", ("grid." if axes is not None else "points.") + nm,
                          "unknown parameter for this problem" + (f" {why}" if why else "")
                          + f"; its parameters: {', '.join(known)}")
        for pt in (points or [{k: v[0] for k, v in axes.items()}, {k: v[-1] for k, v in axes.items()}]):
            prob = base
            for k, v in pt.items():
                try:
                    prob = set_parameter(prob, k, v)
                except ValueError as exc:
                    self.fail("sweep", ("grid." if axes is not None else "points.") + k,
                              f"value {v!r}: {exc}")
        try:  # everything else the sweep checks (distinct values, every point's problem)
            from ocp.sweep import Sweep
        except ImportError:
            return axes, points
        try:
            Sweep(base=base, axes=axes, points=points)
        except ValueError as exc:
            self.fail("sweep", "grid" if axes is not None else "points", str(exc))
        return axes, points

    def sweep_spec(self) -> tuple[dict | None, list | None]:
        """``(axes, points)`` of a sweep study (one of them None), values as floats."""
        if self.kind != "sweep":
            raise ValueError(f"sweep_spec: this is a {self.kind!r} study")
        return self._sweep_points
