"""How an optimum moves with its release window: the window's price and a re-solve at a longer one.

An optimum of a free final time that releases at the window's upper bound (the human study's
0.4 s) is the window's, not the arm's, unless the task limits the strike's duration. Two numbers
say how much: the bound's *price*, d v* / d T_ub (its multiplier, from
:func:`ocp.analysis.active_bounds.active_bounds`, checked against finite differences in
tests/test_release_window.py), and a *re-solve* with the upper bound moved out (default 0.5 s),
started at the optimum and verified like every optimum, with its speed, release time and
both whip shares (segment power and joint power, :func:`ocp.optimal.share_bounds.trajectory_share`
on a CVODES re-simulation) beside the optimum's. See docs/active_bounds.md.

Two starts answer two questions. ``start="cold"`` (the default) solves the longer window from the
optimum's controls with IPOPT's default start, free to reach another local optimum: what a longer
window gives from here. ``start="warm"`` continues the optimum itself: its own decision vector,
IPOPT in its barrier's end game as for the warm re-solves of :mod:`ocp.optimal.sensitivity`
(tens of iterations); it stays with the nearest local optimum, which can be a poorer one
(docs/activation_drive.md: both measured on the human study's and a test arm's optima).
"""

from __future__ import annotations

import math

from ocp.errors import FieldError
from ocp.optimal.sensitivity import _warm
from ocp.optimal.share_bounds import SPLITS, share_resim, trajectory_share
from ocp.optimal.verification import VerifyOptions

__all__ = ["WINDOW_UPPER", "WINDOW_COLUMNS", "window_resolve", "window_row", "window_lines"]

#: The longer window's upper bound of the re-solve, s.
WINDOW_UPPER = 0.5
#: How :func:`window_resolve` starts: from the optimum with IPOPT warm, or cold from its controls.
STARTS = ("cold", "warm")
#: Keys of a :func:`window_resolve` row, in the report's order.
WINDOW_COLUMNS = ("label", "window_s", "release_s", "price_m_s_per_s", "speed_m_s",
                  "share_segment_power", "share_joint_power", "window_upper_s", "release_new_s",
                  "speed_new_m_s", "share_segment_power_new", "share_joint_power_new", "status")


def _shares(ocp, res, joint: int) -> dict:
    tr = share_resim(ocp, res)
    return {s: trajectory_share(tr, s, joint) for s in SPLITS}


def _continued(ocp, result, problem, verify: VerifyOptions):
    """``problem`` solved on ``result``'s mesh from ``result``'s own decision vector with IPOPT
    warm (:data:`ocp.optimal.sensitivity.WARM_START`), then verified (and refined) like
    :meth:`~ocp.optimal.strike.StrikeOCP.solve`; None where that cannot start or converge."""
    nlp, inputs, fresh = ocp._problem_nlp(problem, result.N)
    if result.w is None or result.w.shape != (nlp.layout.size,):
        return None
    raw = _warm(nlp).solve(w0=result.w, **inputs)
    if not raw.success:
        return None
    res = ocp._result(problem, nlp, raw, build_time=nlp.build_time if fresh else 0.0)
    return ocp.refine(res, verify)


def window_resolve(ocp, result, price: float, upper: float = WINDOW_UPPER, *, label: str = "",
                   joint: int = 2, verify: VerifyOptions | None = None,
                   start: str = "cold") -> dict:
    """Re-solve an optimum with its release window's upper bound moved to ``upper``.

    Parameters
    ----------
    ocp : StrikeOCP
        The builder that solved ``result``.
    result : StrikeResult
        A converged optimum of a free final time.
    price : float
        d v* / d T_ub of the optimum, m/s per s (the ``horizon.upper`` row of
        :func:`~ocp.analysis.active_bounds.active_bounds`; 0 when the bound is inactive).
    upper : float
        The new upper bound of the final time, s; larger than the old one.
    label : str
        The optimum's name (the row's ``label``).
    joint : int
        The joint (1-based) whose distal sub-chain's shares are given (default the elbow, 2).
    verify : VerifyOptions, optional
        How the re-solve is verified (default :class:`VerifyOptions`).
    start : {"cold", "warm"}
        ``"cold"`` (default): the solve of :meth:`~ocp.optimal.strike.StrikeOCP.solve` from the
        optimum's controls (IPOPT's default start, free to reach another local optimum);
        ``"warm"``: the optimum continued into the longer window from its own decision vector
        with IPOPT in its barrier's end game (module docstring: it stays with the nearest local
        optimum), and the cold solve should that not converge.

    Returns
    -------
    dict
        :data:`WINDOW_COLUMNS`: the old window (s), release time (s), price (m/s per s), speed
        (m/s, collocation) and both shares (1) of the optimum; the same of the re-solve
        (``*_new``); ``status`` (the re-solve's: ``"success"`` when it converged and was
        verified; otherwise its values are NaN and the status says why).

    Raises
    ------
    FieldError
        A fixed final time (field ``"horizon"``), ``upper`` not beyond the old bound (field
        ``"upper"``) or an unknown ``start`` (field ``"start"``).
    """
    problem = result.problem
    lo, hi = problem.horizon_bounds
    if not problem.free_time:
        raise FieldError("horizon", "window_resolve: the optimum has a fixed final time; its "
                                    "horizon's price is the whole answer")
    if not (isinstance(upper, (int, float)) and math.isfinite(upper) and upper > hi):
        raise FieldError("upper", f"upper: expected a window's upper bound beyond {hi:g} s, got "
                                  f"{upper!r}")
    if start not in STARTS:
        raise FieldError("start", f"start: expected one of {STARTS}, got {start!r}")
    old = _shares(ocp, result, joint)
    row = dict(label=label, window_s=hi, release_s=float(result.horizon), price_m_s_per_s=float(price),
               speed_m_s=float(result.speed_final), share_segment_power=old["segment_power"],
               share_joint_power=old["joint_power"], window_upper_s=float(upper))
    longer, verify = problem.replace(horizon=(lo, float(upper))), verify or VerifyOptions()
    new = _continued(ocp, result, longer, verify) if start == "warm" else None
    if new is None:
        new = ocp.solve(longer, guess=result, N=result.N, verify=verify)
    if new.success:
        sh = _shares(ocp, new, joint)
        row.update(release_new_s=float(new.horizon), speed_new_m_s=float(new.speed_final),
                   share_segment_power_new=sh["segment_power"],
                   share_joint_power_new=sh["joint_power"], status="success")
    else:
        row.update(release_new_s=math.nan, speed_new_m_s=math.nan, share_segment_power_new=math.nan,
                   share_joint_power_new=math.nan, status=f"{new.status}: {new.message}")
    return {k: row[k] for k in WINDOW_COLUMNS}


def window_row(ocp, result, bounds, upper: float = WINDOW_UPPER, *, label: str = "",
               joint: int = 2, start: str = "cold") -> dict | None:
    """The release-window row of one optimum: :func:`window_resolve` when it releases at the
    window's upper bound, otherwise its price (0), release time, speed and shares with the
    re-solve's columns NaN and the status ``"inside the window: not re-solved"``.

    Parameters
    ----------
    ocp, result
        As for :func:`window_resolve`.
    bounds : DataFrame
        :func:`ocp.analysis.active_bounds.active_bounds` of ``result`` (its ``horizon.upper``
        row gives the price and whether it binds).
    upper, label, joint, start
        As for :func:`window_resolve`.

    Returns
    -------
    dict or None
        :data:`WINDOW_COLUMNS`; ``None`` for a fixed final time (no window).
    """
    up = bounds[bounds.bound == "horizon.upper"]
    if not result.problem.free_time or not len(up):
        return None
    price = float(up.derivative.iloc[0])
    if bool(up.active.iloc[0]):
        return window_resolve(ocp, result, price, upper, label=label, joint=joint, start=start)
    old = _shares(ocp, result, joint)
    row = dict(label=label, window_s=result.problem.horizon_bounds[1],
               release_s=float(result.horizon), price_m_s_per_s=price,
               speed_m_s=float(result.speed_final), share_segment_power=old["segment_power"],
               share_joint_power=old["joint_power"], window_upper_s=math.nan,
               release_new_s=math.nan, speed_new_m_s=math.nan, share_segment_power_new=math.nan,
               share_joint_power_new=math.nan, status="inside the window: not re-solved")
    return {k: row[k] for k in WINDOW_COLUMNS}


def window_lines(rows) -> list[str]:
    """Markdown: one table row per optimum of :func:`window_row` (none: one sentence)."""
    rows = list(rows)
    if not rows:
        return ["No optimum with a free release time.", ""]
    L = ["| optimum | window | release | d v* / d T_ub | speed | shares (segment / joint power) | "
         "longer window | release | speed | shares | status |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not math.isfinite(r["window_upper_s"]):
            L.append(f"| {r['label']} | {r['window_s']:.2f} s | {r['release_s']:.3f} s | "
                     f"{r['price_m_s_per_s']:+.3g} m/s per s | {r['speed_m_s']:.3f} m/s | "
                     f"{r['share_segment_power']:.3f} / {r['share_joint_power']:.3f} | - | - | - | "
                     f"- | inside the window |")
            continue
        L.append(f"| {r['label']} | {r['window_s']:.2f} s | {r['release_s']:.3f} s | "
                 f"{r['price_m_s_per_s']:+.3g} m/s per s | {r['speed_m_s']:.3f} m/s | "
                 f"{r['share_segment_power']:.3f} / {r['share_joint_power']:.3f} | "
                 f"{r['window_upper_s']:.2f} s | {r['release_new_s']:.3f} s | "
                 f"{r['speed_new_m_s']:.3f} m/s | {r['share_segment_power_new']:.3f} / "
                 f"{r['share_joint_power_new']:.3f} | {r['status'].split(':')[0]} |")
    return L + [""]
