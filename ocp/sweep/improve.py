"""Improving a sweep's optima after its chunks: neighbour passes in both directions, the audit.

After the chunks (:mod:`ocp.sweep.points`), each point's optimum is the best verified one
of its own search, warm-started only by the neighbours solved before it in its chunk. Then:

1. **neighbour passes**: every point is re-solved from the current optima of all its
   neighbours (both sides, across chunks; :func:`ocp.sweep.order.neighbours`), except the
   ones its own search was already warm-started from (:meth:`Improver.tried_in_chunk`: the
   same solve again), and a verified improvement by more than
   :data:`~ocp.sweep.stages.IMPROVEMENT` (relative) is adopted. A pass uses the optima
   as they were at its start (so its points are independent tasks, solved anywhere in any
   order), and the next pass re-solves only the points next to one that improved; at most
   ``neighbour_passes`` passes;
2. **audit**: at the audited points (:attr:`~ocp.sweep.Sweep.audited`) an independent full
   search (computed beside the chunks) is compared with the point's optimum; where it is
   faster by more than the same margin a warning says so and its optimum is adopted,
   then propagated by neighbour passes as in 1.

Every pass's records are kept in ``passes/<k>/`` (the audit's in ``audit/``), with the
inputs they were computed from: a resumed sweep reuses them and gives the same table.
"""

from __future__ import annotations

import math

from ocp.sweep.stages import _better


def _speed(rec: dict) -> float:
    """A record's verified speed (m/s), -inf when the point has no verified optimum."""
    r = rec["row"]
    return float(r["speed_final"]) if r["success"] and r["speed_final"] is not None else -math.inf


class Improver:
    """The neighbour passes and the audit of one sweep run (see the module docstring).

    Parameters
    ----------
    sweep : Sweep
    run : callable
        ``run(dir, tasks)`` runs tasks on the sweep's executor and returns this sweep's
        records in ``out/dir`` afterwards (those found and those computed), by point.
    task : callable
        ``task(kind, i, dir, **fields)``: the task dict of point ``i``.
    current : dict int -> dict
        Every point's record after its chunk (updated in place to the adopted ones).
    log : object with ``say(text)``
    """

    def __init__(self, sweep, run, task, current: dict, log):
        self.sweep, self.run, self.task, self.current, self.log = sweep, run, task, current, log
        self.source = {i: "points" for i in current}  # where each point's optimum was found
        self.chunk_records = dict(current)  # the records the chunks computed (or resumed)
        self.passes: list[dict] = []
        self.warnings: list[str] = []

    def neighbour_passes(self, changed: set) -> None:
        """Passes while some point improved (``changed``: the points whose optima are new)."""
        sw = self.sweep
        for _ in range(sw.neighbour_passes):
            if not changed:
                return
            k = len(self.passes) + 1
            d = f"passes/{k}"
            targets = {}
            for i in range(len(sw)):
                src = [j for j in sw.neighbours[i] if j in changed and self.current[j].get("warm")
                       and not self.tried_in_chunk(i, j)]
                if src:
                    targets[i] = src
            tasks = [self.task("pass", i, d, sources=[(j, self.current[j]) for j in src],
                               current_speed=_speed(self.current[i]), pass_=k)
                     for i, src in targets.items()]
            done = self.run(d, tasks)
            improved = {}
            for t in tasks:
                rec = done.get(t["point"])
                if rec is None or rec.get("inputs") != t["inputs"]:
                    raise RuntimeError(f"pass {k}: point {t['point']} has no record after the "
                                       "run; run the sweep again")
                if rec["improved"]:
                    improved[t["point"]] = rec["candidate"]
            for i, cand in improved.items():  # adopted after the pass: its tasks are independent
                self.log.say(f"pass {k}: point {i} {_speed(self.current[i]):.4f} -> "
                             f"{_speed(cand):.4f} m/s ({cand['row']['found_by']})")
                self.current[i], self.source[i] = cand, d
            self.passes.append({"pass": k, "re_solved": sorted(targets),
                                "improved": {str(i): _speed(c) for i, c in improved.items()}})
            self.log.say(f"pass {k}: {len(targets)} points re-solved from their neighbours' "
                         f"optima, {len(improved)} improved")
            changed = set(improved)

    def tried_in_chunk(self, i: int, j: int) -> bool:
        """Was point ``i``'s search already warm-started from ``j``'s current optimum?

        True when ``j``'s optimum is still the one its chunk found and ``i``'s chunk search
        used it as a warm start (``warm_from`` of ``i``'s record): re-solving ``i`` from it
        would repeat that solve (the same guess, mesh and NLP give the same iterate), and a
        warm start's optimum is always verified by the search, so it cannot beat ``i``'s
        current optimum. The first pass skips these (about half its solves: the neighbour
        solved before ``i`` in its chunk); measured in docs/sweeps.md."""
        if self.current[j] is not self.chunk_records.get(j) or i not in self.chunk_records:
            return False
        used = str(self.chunk_records[i]["row"].get("warm_from") or "").split()
        return str(j) in used

    def audit(self, audits: dict) -> dict[int, tuple[float, float]]:
        """Compare the audit's optima with the points'; adopt the faster ones.

        Returns
        -------
        dict int -> (audit speed m/s, relative gap)
            The gap is (audit - point) / audit, the point's speed before any adoption
            (NaN when either has no verified optimum).
        """
        out, adopted = {}, set()
        for i in self.sweep.audited:
            a = audits[i]
            sa, sp = _speed(a), _speed(self.current[i])
            gap = (sa - sp) / sa if math.isfinite(sa) and math.isfinite(sp) and sa else math.nan
            out[i] = (sa if math.isfinite(sa) else math.nan, gap)
            if math.isfinite(sa) and (not math.isfinite(sp) or _better(sa, sp)):
                text = (f"the audit ({self.sweep.audit_starts} starts, {self.sweep.audit_screen} "
                        f"screened) beats the sweep at point {i} "
                        f"({self.sweep._describe(self.sweep.values[i])}): {sa:.4f} m/s against "
                        + (f"{sp:.4f} m/s (gap {gap:.2e})" if math.isfinite(sp) else "no verified "
                           "optimum") + "; its optimum is adopted")
                self.warnings.append(text)
                self.log.say(f"WARNING: {text}")
                self.current[i], self.source[i] = a, "audit"
                adopted.add(i)
        self.neighbour_passes(adopted)
        return out
