"""The report section "bounds made visible": per optimum, the bounds it sits at and what each
is worth, and its elasticities to the actuator parameters (markdown lines).

Reads :func:`ocp.analysis.active_bounds.active_bounds` and
:func:`ocp.analysis.elasticities.actuator_elasticities`; angles are shown in degrees (bounds and
derivatives per degree), every other quantity in its own unit. See docs/active_bounds.md.
"""

from __future__ import annotations

import math

import pandas as pd

from ocp.analysis.active_bounds import active_bounds
from ocp.analysis.elasticities import actuator_elasticities
from ocp.errors import FieldError
from ocp.optimal.sensitivity import sensitivities
from ocp.tasks.release_window import STARTS, WINDOW_UPPER, window_lines, window_row

__all__ = ["optimum_bounds_lines", "bounds_section", "human_bounds_section", "release_sentence",
           "driver_sentence", "limit_name"]

_DEG = math.pi / 180.0
#: Anatomical names of the range-of-motion sides of the package's joint angles
#: (:func:`ocp.tasks.human.ranges_of_motion`): the shoulder's angle is alpha (flexion =
#: 3 pi/2 - alpha), the elbow's alpha - beta (> 0 flexed).
_SIDE_NAMES = {("shoulder", "lower"): "flexion", ("shoulder", "upper"): "extension",
               ("elbow", "upper"): "flexion", ("elbow", "lower"): "extension"}
#: How the report names a release-window re-solve's start.
_START_WORDS = {"cold": "started from the optimum's controls",
                "warm": "the optimum continued, warm-started at it"}
#: The release-window step a sentence quotes, s.
WINDOW_STEP = 0.010


def limit_name(joint: str, side: str) -> str:
    """``"the elbow's flexion limit"`` (or ``"the wrist's upper limit"`` where the side has no
    fixed anatomical name)."""
    return f"the {joint}'s {_SIDE_NAMES.get((joint, side), side)} limit"


def _shown(row) -> tuple[str, str, float]:
    """Value, unit and derivative per shown unit (degrees for radians)."""
    if row.unit == "rad":
        return f"{math.degrees(row.value):.1f}", "deg", row.derivative * _DEG
    if row.unit == "rad/s":
        return f"{math.degrees(row.value):.0f}", "deg/s", row.derivative * _DEG
    if row.unit == "1":
        return f"{row.value:.4g}", "", row.derivative
    return f"{row.value:.4g}", row.unit, row.derivative


def _when(row) -> str:
    if not row.active:
        return "-"
    if row.side == "fixed" and row.kind.startswith("initial"):
        return "t = 0"
    if row.duration_s == 0:
        return f"touches at {row.t_first_s:.3f} s"
    return f"{row.t_first_s:.3f}-{row.t_last_s:.3f} s ({100 * row.fraction:.0f} %)"


def driver_sentence(bounds: pd.DataFrame) -> str:
    """One sentence naming the active ranges of motion, terminal bounds and rate limits of an
    optimum, each with when it binds and what 1 deg (1 deg/s) more range adds, ordered by
    ``|derivative|``."""
    rows = bounds[bounds.active & bounds.regular
                  & bounds.kind.isin(("range of motion", "release angle", "rate limit"))]
    if rows.empty:
        return "No range of motion, release angle or rate limit binds at this optimum."
    parts = []
    for r in rows.reindex(rows.derivative.abs().sort_values(ascending=False).index).itertuples():
        widen = (1.0 if r.side == "upper" else -1.0) * r.derivative * _DEG   # m/s per deg more
        if r.kind == "range of motion":
            what = limit_name(r.where, r.side)
        elif r.kind == "release angle":
            what = f"the {r.side} bound on {r.where} at release"
        else:
            what = f"the {r.where} rate limit ({r.side})"
        how = (f"touches it at {r.t_first_s:.3f} s" if r.duration_s == 0
               else f"binds for {100 * r.fraction:.0f} % of the strike")
        unit = "deg/s" if r.kind == "rate limit" else "deg"
        shown = (f"alpha = {math.degrees(r.value):.0f} deg, {270 - math.degrees(r.value):.0f} deg of "
                 "flexion" if (r.kind, r.where) == ("range of motion", "shoulder")
                 else f"{math.degrees(r.value):.0f} {unit}")
        parts.append(f"{what} ({shown}) {how}; 1 {unit} more range adds {widen:+.3f} m/s")
    return "Bounds that shape this optimum: " + "; ".join(parts) + "."


def release_sentence(bounds: pd.DataFrame) -> str:
    """Whether the release window cuts the optimum, what a longer one would give, and what to
    do about it."""
    win = bounds[bounds.kind == "release window"].set_index("side")
    T = bounds.attrs["horizon"]
    if "fixed" in win.index:
        d = win.loc["fixed", "derivative"]
        return (f"The horizon is fixed at {T:.3f} s; {1e3 * WINDOW_STEP:.0f} ms more would change the "
                f"optimum by {d * WINDOW_STEP:+.3f} m/s.")
    lo, hi = win.loc["lower", "value"], win.loc["upper", "value"]
    for side, b, more in (("upper", hi, 1.0), ("lower", lo, -1.0)):
        if win.loc[side, "active"]:
            d = win.loc[side, "derivative"]
            gain = more * d * WINDOW_STEP
            head = (f"The release window cuts this optimum: it releases at the window's {side} bound, "
                    f"{b:.3f} s, and a window {1e3 * WINDOW_STEP:.0f} ms "
                    f"{'longer' if more > 0 else 'earlier'} would give {gain:+.3f} m/s "
                    f"(d speed / d bound {d:.3g} m/s per s, elasticity {win.loc[side, 'elasticity']:.3f}).")
            if gain <= 0:
                return head + " Widening it would not help: the bound only marks where the optimum sits."
            return head + (" Keep the bound only if the task itself limits the strike's duration (a "
                           "strike that must land within it); otherwise the optimum is the window's, "
                           f"not the arm's: widen the window (for instance to {1.5 * b:.2f} s) and "
                           "re-solve.")
    return (f"The release window does not bind: release at {T:.3f} s, inside [{lo:.3f}, {hi:.3f}] s "
            "(its prices are 0).")


def optimum_bounds_lines(label: str, bounds: pd.DataFrame, elasticities: pd.DataFrame | None = None,
                         n_top: int = 8) -> list[str]:
    """Markdown for one optimum: the active bounds table, the drivers, the release window and
    the ``n_top`` largest actuator elasticities.

    Parameters
    ----------
    label : str
        The optimum's name (a heading).
    bounds : DataFrame
        :func:`ocp.analysis.active_bounds.active_bounds` of the optimum.
    elasticities : DataFrame, optional
        :func:`ocp.analysis.elasticities.actuator_elasticities` of the optimum.
    n_top : int
        Rows of the elasticity table.

    Returns
    -------
    list of str
    """
    speed = bounds.attrs["optimum"]
    L = [f"### {label}", "",
         f"Optimum {speed:.3f} m/s at {bounds.attrs['horizon']:.3f} s (N = {bounds.attrs['N']}). "
         f"Active bounds (within {bounds.attrs['tolerance']:.0e} of the bound, relative):", "",
         "| bound | kind | value | when | d speed / d bound | elasticity | method |",
         "|---|---|---|---|---|---|---|"]
    act = bounds[bounds.active]
    for r in act.itertuples():
        val, unit, d = _shown(r)
        note = "" if r.regular else " (one-sided: dependent constraints)"
        per = f"m/s per {unit}" if unit else "m/s per unit"
        L.append(f"| `{r.bound}` | {r.kind} | {val} {unit} | {_when(r)} | {d:+.4g} {per}{note} "
                 f"| {r.elasticity:+.4f} | {r.method} |")
    L += ["", driver_sentence(bounds), "", release_sentence(bounds), ""]
    if elasticities is not None and len(elasticities):
        L += [f"Largest elasticities to the actuator parameters (of {len(elasticities)}):", "",
              "| parameter | value | unit | d speed / d parameter | elasticity |", "|---|---|---|---|---|"]
        for r in elasticities.head(n_top).itertuples():
            L.append(f"| `{r.parameter}` | {r.value:.4g} | {r.unit} | {r.derivative:+.4g} | "
                     f"{r.elasticity:+.4f} |")
        L.append("")
    return L


def bounds_section(entries, title: str = "## Bounds made visible", n_top: int = 8,
                   window_upper: float | None = WINDOW_UPPER, window_start: str = "cold") -> list[str]:
    """The report section for several optima.

    Parameters
    ----------
    entries : iterable of (str, StrikeOCP, StrikeResult)
        Label, the builder that solved the optimum, the optimum.
    title : str
        The section's heading.
    n_top : int
        Elasticity rows per optimum.
    window_upper : float or None
        The optima that release at their window's upper bound are re-solved with the bound at
        this time, s (:func:`ocp.tasks.release_window.window_resolve`; default 0.5 s); ``None``:
        no re-solve.
    window_start : {"cold", "warm"}
        How those re-solves start (:func:`~ocp.tasks.release_window.window_resolve`'s ``start``:
        default ``"cold"``, from the optimum's controls; ``"warm"``, the optimum continued).

    Returns
    -------
    list of str
        Markdown lines; an optimum whose bounds cannot be priced (a failed re-solve) gets one
        line saying why. The last subsection ("Release window") lists, per optimum with a free
        release time, the window's price, and for those at its upper bound the re-solve's
        speed, release time and both whip shares.

    Raises
    ------
    FieldError
        An unknown ``window_start`` (field ``"window_start"``).
    """
    if window_start not in STARTS:
        raise FieldError("window_start", f"window_start: expected one of {STARTS}, got {window_start!r}")
    L = [title, "",
         "Per optimum: the bounds it sits at (ranges of motion, release window, fixed initial "
         "posture, control and activation bounds, rate limits, the release angle), when, and the "
         "derivative of the optimal speed with respect to each (envelope theorem, one warm "
         "re-solve: docs/active_bounds.md), then the largest elasticities to the actuator "
         "parameters.", ""]
    window = []
    for label, ocp, result in entries:
        try:
            sens = sensitivities(ocp, result)
            b = active_bounds(ocp, result, table=sens)
            e = actuator_elasticities(ocp, result, table=sens)
        except ValueError as exc:
            L += [f"### {label}", "", f"Bounds not priced: {exc}", ""]
            continue
        L += optimum_bounds_lines(label, b, e, n_top)
        row = None if window_upper is None else window_row(ocp, result, b, window_upper,
                                                           label=label, start=window_start)
        if row is not None:
            window.append(row)
    if window_upper is not None:
        n_at = sum(math.isfinite(r["window_upper_s"]) for r in window)
        L += ["### Release window", "",
              f"Per optimum with a free release time: the price of the window's upper bound (d v* "
              f"/ d T_ub, its multiplier; 0 inside the window), and for the {n_at} of {len(window)} "
              f"that release at the bound a re-solve with the window up to {window_upper:g} s "
              f"({_START_WORDS[window_start]}, verified), with the elbow's whip shares of both "
              "(CVODES re-simulations).", ""] + window_lines(window)
    return L


def human_bounds_section(outcomes, ocps: dict, n_top: int = 8,
                         window_upper: float | None = WINDOW_UPPER,
                         window_start: str = "cold") -> list[str]:
    """:func:`bounds_section` of the human study's optimised outcomes.

    Parameters
    ----------
    outcomes : iterable of ocp.strategies.outcome.Outcome
        The study's outcomes; those with a ``result`` (the optimised strategy) are reported.
    ocps : dict
        ``(segments, kind) -> StrikeOCP``, the builders that solved them (studies/human_strike.py).
    n_top, window_upper, window_start
        As for :func:`bounds_section`.
    """
    entries = [(o.label, ocps[(o.case.n, o.kind)], o.result) for o in outcomes
               if getattr(o, "result", None) is not None]
    return bounds_section(entries, n_top=n_top, window_upper=window_upper, window_start=window_start)
