"""The human strike report's section on the whip share as an interval (issue 18).

:func:`share_bounds_section` writes the table of every bounded optimum's ``[low, high]`` under
both splits (:func:`ocp.tasks.human_share.share_bounds_table`) and restates, from that table
alone, which conclusions about "how much is whip" survive the intervals
(:func:`interval_claims`): more or less than half whip, muscles against ideal torques, one split
against the other, shares outside [0, 1]. A bound that did not converge is "n/a" with its status.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ocp.tasks.human_share import SPLITS

__all__ = ["share_bounds_section", "interval_claims", "summary_bullet", "SPLIT_WORDS"]

#: The splits' names in sentences.
SPLIT_WORDS = {"segment_power": "segment-power split", "joint_power": "joint-power split"}


def _pct(x) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.0f} %"


def _converged(b: pd.DataFrame) -> pd.DataFrame:
    return b[np.isfinite(b["share_low"]) & np.isfinite(b["share_high"])]


def _n_of(k: int, n: int) -> str:
    return f"{k} of {n}"


def _half(b: pd.DataFrame) -> list[str]:
    """More or less than half whip, per split and kind of actuator."""
    out = []
    for s in SPLITS:
        for kind, word in (("muscle", "muscles"), ("ideal", "ideal torques")):
            B = b[(b["split"] == s) & (b["actuators"] == kind)]
            if B.empty:
                continue
            C = _converged(B)
            point_more = int((B["share_optimum"] > 0.5).sum())
            more, less = int((C["share_low"] > 0.5).sum()), int((C["share_high"] < 0.5).sum())
            open_ = len(C) - more - less
            txt = (f"- {SPLIT_WORDS[s].capitalize()}, {word}: the optima's own shares say more than "
                   f"half is whip in {_n_of(point_more, len(B))}; the intervals keep 'more than half' "
                   f"in {_n_of(more, len(C))} bounded optima and 'less than half' in "
                   f"{_n_of(less, len(C))}")
            txt += (f"; in {open_} the interval contains 50 %, so it cannot say which"
                    if open_ else "")
            txt += (f" (the intervals span {_pct(C['share_low'].min())} to {_pct(C['share_high'].max())})."
                    if len(C) else ".")
            if len(C) < len(B):
                txt += f" ({len(B) - len(C)} not bounded: no converged, verified interval.)"
            out.append(txt)
    return out


def _muscle_vs_ideal(b: pd.DataFrame) -> list[str]:
    """Whether the muscles' share is above the ideal torques' beyond the intervals."""
    out = []
    for s in SPLITS:
        pairs = []
        for _, G in b[b["split"] == s].groupby(["group", "joint"], sort=False):
            m, i = G[G["actuators"] == "muscle"], G[G["actuators"] == "ideal"]
            if len(m) == 1 and len(i) == 1:
                pairs.append((m.iloc[0], i.iloc[0]))
        if not pairs:
            continue
        point = sum(m.share_optimum > i.share_optimum for m, i in pairs)
        ok = [(m, i) for m, i in pairs if np.isfinite([m.share_low, m.share_high, i.share_low,
                                                       i.share_high]).all()]
        above = sum(m.share_low > i.share_high for m, i in ok)
        below = sum(m.share_high < i.share_low for m, i in ok)
        verdict = ("survives the intervals in every pair" if above == len(pairs) else
                   f"survives in {_n_of(above, len(pairs))} pairs; the intervals overlap in "
                   f"{len(ok) - above - below}" + (f", are reversed in {below}" if below else "")
                   + (f", and {len(pairs) - len(ok)} are not bounded" if len(ok) < len(pairs) else ""))
        out.append(f"- Muscles against ideal torques ({SPLIT_WORDS[s]}): the optima's shares put the "
                   f"muscles above the ideal torques in {_n_of(point, len(pairs))} arm-task-joint "
                   f"pairs; 'muscles whip more' {verdict}.")
    return out


def _splits(b: pd.DataFrame) -> list[str]:
    """Whether the two splits' shares of one optimum differ beyond their intervals."""
    pairs = []
    for _, G in b.groupby(["case", "joint"], sort=False):
        S = G.set_index("split")
        if all(s in S.index for s in SPLITS):
            pairs.append((S.loc[SPLITS[0]], S.loc[SPLITS[1]]))
    if not pairs:
        return []
    point = sum(j.share_optimum > sp.share_optimum for sp, j in pairs)
    ok = [(sp, j) for sp, j in pairs if np.isfinite([sp.share_low, sp.share_high, j.share_low,
                                                     j.share_high]).all()]
    above = sum(j.share_low > sp.share_high for sp, j in ok)
    below = sum(j.share_high < sp.share_low for sp, j in ok)
    return [f"- The two splits: at the optima the joint-power split counts more whip than the "
            f"segment-power split in {_n_of(point, len(pairs))} optima; beyond the intervals it does "
            f"in {_n_of(above, len(pairs))} and less in {_n_of(below, len(pairs))}; in "
            f"{len(ok) - above - below} the intervals overlap, so which split says more is not "
            "determined there."]


def _outside(b: pd.DataFrame) -> list[str]:
    C = _converged(b)
    neg, over = C[C["share_low"] < 0], C[C["share_high"] > 1]
    if neg.empty and over.empty:
        return ["- Every interval lies within [0, 1]."]
    parts = []
    if len(over):
        parts.append(f"{len(over)} reach above 100 % (to {_pct(over['share_high'].max())}: near-"
                     "optimal strikes whose distal torques take energy out of the sub-chain)")
    if len(neg):
        parts.append(f"{len(neg)} reach below 0 % (to {_pct(neg['share_low'].min())}: the joint "
                     "force takes energy back to the segment above)")
    return [f"- Of {len(C)} bounded intervals, " + " and ".join(parts) + ": within "
            f"{100 * C['eps'].iloc[0]:g} % of the optimum's speed the strike can move a large "
            "amount of energy in and out through the distal joint."]


def summary_bullet(bounds: pd.DataFrame) -> list[str]:
    """One bullet for the report's summary: the range of the elbow's intervals per kind of
    actuator and split (empty when nothing was bounded)."""
    C = _converged(bounds[bounds["joint"] == 2]) if len(bounds) else bounds
    if C.empty:
        return []
    parts = []
    for kind, word in (("muscle", "with muscles"), ("ideal", "with ideal torques")):
        K = C[C["actuators"] == kind]
        spans = [f"{_pct(K[K['split'] == s]['share_low'].min())} to "
                 f"{_pct(K[K['split'] == s]['share_high'].max())} ({SPLIT_WORDS[s]})"
                 for s in SPLITS if (K["split"] == s).any()]
        if spans:
            parts.append(f"{word} " + " and ".join(spans))
    return [f"- **The whip share as an interval**: over the strikes within "
            f"{100 * C['eps'].iloc[0]:g} % of each optimum's speed, the elbow's whip share ranges "
            + "; ".join(parts) + " (section 'How much is whip' below says which conclusions survive)."]


def interval_claims(bounds: pd.DataFrame) -> list[str]:
    """Sentences on which conclusions about the whip share survive its intervals.

    Parameters
    ----------
    bounds : DataFrame
        :func:`ocp.tasks.human_share.share_bounds_table` (columns ``case``, ``group``,
        ``actuators``, ``joint``, ``split``, ``eps``, ``share_low``, ``share_optimum``,
        ``share_high``; NaN bounds count as not bounded).

    Returns
    -------
    list of str
        Markdown bullets: more or less than half whip (per split and kind of actuator), muscles
        against ideal torques, one split against the other, shares outside [0, 1].
    """
    if bounds.empty:
        return []
    return _half(bounds) + _muscle_vs_ideal(bounds) + _splits(bounds) + _outside(bounds)


def share_bounds_section(T: pd.DataFrame, bounds: pd.DataFrame, eps: float) -> list[str]:
    """The report's section "How much is whip: the share as an interval" (markdown lines).

    Parameters
    ----------
    T : DataFrame
        ``strategies.csv`` (columns ``case``, ``arm``, ``segments``, ``task``, ``base_strategy``,
        ``physical`` and the ``share_bounds_status`` columns of
        :func:`ocp.tasks.human_share.bounds_columns`).
    bounds : DataFrame
        :func:`ocp.tasks.human_share.share_bounds_table`.
    eps : float
        The study's ``--share-eps`` (0: the section says the bounds were off).
    """
    L = ["## How much is whip: the share as an interval", ""]
    if eps == 0:
        return L + ["Not computed (`--share-eps 0`).", ""]
    # an empty table (no optimum of the bounded arms, e.g. --segments 3 with the default
    # --share-segments 2) has object columns: numbers as floats for the isfinite tests
    bounds = bounds.astype({c: float for c in ("share_low", "share_high", "share_optimum")
                            if c in bounds.columns})
    L += [f"An optimum's whip share belongs to that optimum, not to the task. For every optimised "
          f"strike, `ocp.optimal.share_bounds.share_bounds` finds the least and the greatest share "
          f"among strikes of the same problem that reach at least {100 * (1 - eps):g} % of its speed "
          f"(eps = {eps:g}): two NLPs with the share as objective, warm-started at the optimum, each "
          "bound's strike verified by re-simulation (docs/whip_share_bounds.md). The bounds are "
          "local (IPOPT stays near the optimum). The shares here are the NLP's quadrature; the "
          "optimum's share in the tables above is computed on the 1001-point re-simulation and "
          "differs from it by the trapezoidal rule's error at the control steps (up to about 1 "
          "point of %). Columns `whip_share_<split>[_joint3]_low/high` and `share_bounds_status` of "
          "`strategies.csv`, all numbers in `share_bounds.csv`.", "",
          "| arm | task | actuators | sub-chain | split | low | optimum | high | width (points) | "
          "physical | status |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    info = T.set_index("case")
    for r in bounds.itertuples():
        i = info.loc[r.case]
        width = r.share_high - r.share_low
        L.append(f"| {i['arm']} ({i['segments']}) | {i['task']} | {r.actuators} | {r.joint_name} | "
                 f"{r.split.replace('_', ' ')} | {_pct(r.share_low)} | {_pct(r.share_optimum)} | "
                 f"{_pct(r.share_high)} | {'n/a' if not np.isfinite(width) else f'{100 * width:.0f}'} | "
                 f"{'yes' if bool(i['physical']) else 'NON-PHYSICAL'} | {r.status} |")
    if bounds.empty:
        L.append("| (none bounded) | | | | | | | | | | |")
    L += ["", "What survives the intervals:", ""] + interval_claims(bounds)
    bad = bounds[~(np.isfinite(bounds["share_low"]) & np.isfinite(bounds["share_high"]))]
    if len(bad):
        L.append("- Not converged or not verified (reported as n/a, never as a number): "
                 + "; ".join(f"{r.case} {r.joint_name} {r.split.replace('_', ' ')} ({r.status})"
                             for r in bad.itertuples()) + ".")
    opt = T[T["base_strategy"] == "optimised"]
    left = [(c, st) for c, n, st in zip(opt["case"], opt["segments"], opt["share_bounds_status"])
            if str(st).startswith("not bounded")]
    for j in (3,):
        col = f"share_bounds_status_joint{j}"
        if col in opt:
            left += [(f"{c} (wrist)", st) for c, st in zip(opt["case"], opt[col])
                     if str(st).startswith("not bounded")]
    if left:
        L.append(f"- Left out: {len(left)} optimised sub-chains were not bounded ("
                 + "; ".join(f"{c}: {st}" for c, st in left) + "). `--share-segments` chooses the "
                 "arms whose optima are bounded; on three segments one call takes minutes "
                 "(docs/whip_share_bounds.md).")
    return L + [""]
