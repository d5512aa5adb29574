"""Study files: the reference strike (``[reference]``), the initial state and the strike
problem of a task (``[task]``, a scenario), with the library's refusals reported at the key
they came from."""

from __future__ import annotations

import math

import numpy as np

from ocp.studyfile.checks import _isnum
from ocp.tasks.reference import EventNotFound, Reference, reference_strike

__all__ = ["TaskBuilder"]


def _radians(table: dict, stem: str, rate: bool = False):
    """The value of ``stem_deg`` / ``stem_rad`` (or ``_deg_s`` / ``_rad_s``) in radians."""
    d, r = (f"{stem}_deg_s", f"{stem}_rad_s") if rate else (f"{stem}_deg", f"{stem}_rad")
    if d in table:
        return _deg_to_rad(table[d])
    return table.get(r)


def _looks_like_radians(v) -> bool:
    """Whether an angle setting's numbers all lie within one turn in radians (and not all 0)."""
    vals = []

    def walk(x):
        if isinstance(x, dict):
            for y in x.values():
                walk(y)
        elif isinstance(x, list):
            for y in x:
                walk(y)
        elif _isnum(x) and math.isfinite(x):
            vals.append(abs(x))
    walk(v)
    return bool(vals) and max(vals) > 0 and max(vals) <= 2 * math.pi


def _deg_to_rad(v):
    if isinstance(v, dict):
        return {k: _deg_to_rad(x) for k, x in v.items()}
    if isinstance(v, list):
        return [float(np.radians(x)) for x in v]
    if isinstance(v, str):
        return v
    return float(np.radians(v))


class TaskBuilder:
    """The part of :class:`ocp.studyfile.Study` that builds the reference strike and the
    strike problems."""

    # -- reference -----------------------------------------------------------------------
    def reference(self) -> Reference | None:
        """The reference strike (``[reference]``), simulated once
        (:func:`ocp.tasks.reference.reference_strike`); None without one."""
        r = self.data.get("reference")
        if not r:
            return None
        if self._reference is not None:
            return self._reference
        from ocp.simulation.forward import EVENTS

        n = self._chain.n
        if r["event"] not in EVENTS:
            self.fail("reference", "event", f"unknown event {r['event']!r}; events: {sorted(EVENTS)}")
        if len(r["torque_Nm"]) != n:
            self.fail("reference", "torque_Nm", f"expected {n} torques, one per segment, got "
                      f"{len(r['torque_Nm'])}")
        q0, qd0 = self._initial(self.data["task"], "task")
        try:
            self._reference = reference_strike(
                self._chain, r["torque_Nm"], q0, qd0, convention=r["convention"], event=r["event"],
                search_s=r["search_s"], n_points=r["n_points"], name=r["name"])
        except EventNotFound as exc:
            self.fail("reference", "search_s", f"{exc}; raise search_s or change the torques")
        except ValueError as exc:
            self.fail("reference", None, str(exc))
        return self._reference

    # -- the task --------------------------------------------------------------------------
    def _initial(self, t: dict, label: str):
        n = self._chain.n
        big = [v for v in t.get("q0_rad", ()) if abs(v) > 2 * math.pi]
        if big:
            self.fail(label, "q0_rad", f"{big[0]!r} rad is beyond one turn (2 pi rad): did you give "
                      f"degrees? write q0_deg = {t['q0_rad']!r}, or convert them to radians")
        q0 = _radians(t, "q0")
        qd0 = _radians(t, "qd0", rate=True)
        if q0 is None:
            q0 = [math.pi / 4] + [0.0] * (n - 1)
        if qd0 is None:
            qd0 = None
        for nm, v in (("q0", q0), ("qd0", qd0)):
            if v is not None and len(v) != n:
                key = next((k for k in t if k.startswith(nm + "_")), nm)
                self.fail(label, key, f"expected {n} values, one per segment "
                          f"({', '.join(self._chain.coordinate_names)}), got {len(v)}")
        return list(q0), None if qd0 is None or not any(qd0) else list(qd0)

    def _build_problem(self, t: dict, act, label: str, act_table: dict | None = None,
                       act_label: str = "actuators"):
        from ocp.model import human_rom
        from ocp.optimal.problem import StrikeProblem

        n = self._chain.n
        if ("horizon_s" in t) == ("horizon_ref" in t):
            self.fail(label, "horizon_s", "give horizon_s (s) or horizon_ref (multiples of the "
                      "reference strike's event instant), exactly one")
        if "horizon_ref" in t or t.get("hand_target_m") == "reference":
            ref = self.reference()
            if ref is None:
                key = "horizon_ref" if "horizon_ref" in t else "hand_target_m"
                self.fail(label, key, "refers to the reference strike, but the file has no "
                          "[reference] table")
        if "horizon_s" in t:
            h = t["horizon_s"]
            horizon = float(h) if _isnum(h) else (float(h[0]), float(h[1]))
        else:
            h = t["horizon_ref"]
            horizon = h * ref.t_ref if _isnum(h) else (h[0] * ref.t_ref, h[1] * ref.t_ref)
        if t["objective"] == "min_time":
            if _isnum(horizon):
                self.fail(label, "horizon_s" if "horizon_s" in t else "horizon_ref",
                          "objective \"min_time\" minimises the final time: give a free final time "
                          "[lo, hi], not a fixed one")
            if not any(t.get(k) for k in ("final_speed_m_s", "hand_target_m", "straight",
                                          "terminal_bounds_deg", "terminal_bounds_rad")):
                self.fail(label, "objective", "\"min_time\" needs something to reach at the final "
                          "time (final_speed_m_s, hand_target_m, straight or terminal_bounds_deg); "
                          "without it the fastest strike is the lower bound of horizon")
        q0, qd0 = self._initial(t, label)
        x0 = tuple(q0) + (tuple(qd0) if qd0 is not None else (0.0,) * n)
        rom = _radians(t, "rom")
        if rom == "human":
            if n not in (2, 3):
                self.fail(label, "rom_deg" if "rom_deg" in t else "rom_rad",
                          "\"human\" needs a 2- or 3-segment arm")
            # the wrist's sign follows the one forearm setting of the file ([actuators] forearm),
            # as the preset's wrist actuator does: supinated unless the file says pronated
            forearm = (act_table if act_table is not None else self.data.get("actuators", {})).get(
                "forearm", "supinated")
            rom = {j: b for j, b in zip(("elbow", "wrist"), human_rom(n, forearm=forearm)[1:])}
        tb = _radians(t, "terminal_bounds")
        target = t.get("hand_target_m")
        if target == "reference":
            target = ref.hand
        kw = dict(horizon=horizon, objective=t["objective"], x0=x0, rom=rom,
                  straight=t["straight"], hand_target=None if target is None else tuple(target),
                  regularisation=t["regularisation"], rate_limit=t["rate_limit_rad_s"],
                  point=t.get("point"), direction=None if "direction" not in t else tuple(t["direction"]),
                  final_speed=t.get("final_speed_m_s"), terminal_bounds=tb,
                  release_angle=_radians(t, "release_angle"))
        src = act_table if act_table is not None else self.data.get("actuators", {})
        if act is None:
            kw["tau_max"] = self._tau_max(src, act_label)
        else:
            kw["actuators"] = act
            if src.get("a0") is not None:
                kw["a0"] = tuple(src["a0"])
        try:
            return StrikeProblem(self._chain, **kw)
        except (ValueError, TypeError) as exc:
            msg = str(exc)
            field = getattr(exc, "field", None)  # ocp.errors.FieldError: the StrikeProblem field
            keys = {"horizon": ("horizon_s", "horizon_ref"), "x0": ("q0_deg", "q0_rad", "qd0_deg_s",
                    "qd0_rad_s"), "rom": ("rom_deg", "rom_rad"), "terminal_bounds":
                    ("terminal_bounds_deg", "terminal_bounds_rad"), "hand_target": ("hand_target_m",),
                    "final_speed": ("final_speed_m_s",), "rate_limit": ("rate_limit_rad_s",),
                    "point": ("point",), "direction": ("direction",), "objective": ("objective",),
                    "release_angle": ("release_angle_deg", "release_angle_rad")}
            key = next((k for k in keys.get(field, ()) if k in t), None)
            if key is not None and msg.startswith(f"{field}: "):
                msg = msg[len(field) + 2:]  # the key names the field already
            if key is not None and key.endswith("_deg") and _looks_like_radians(t[key]):
                msg += (f" (every value of {key} is within 2 pi: if they are radians, write "
                        f"{key[:-4]}_rad instead)")
            if key is not None and key.endswith("_rad") and "give degrees" in msg:
                msg += f"; in a study file, write {key[:-4]}_deg = ... instead"
            if field in ("tau_max", "a0", "actuators"):
                self.fail(act_label, {"tau_max": "tau_max_Nm", "a0": "a0"}.get(field), msg)
            self.fail(label, key, msg)
