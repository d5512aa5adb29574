"""Study files: building the chain (``[model]``) and the actuators (``[actuators]``)."""

from __future__ import annotations

from ocp.studyfile.joints import joint_fields
from ocp.studyfile.schema import _ACTUATORS

__all__ = ["ModelBuilder"]


class ModelBuilder:
    """The part of :class:`ocp.studyfile.Study` that builds the arm and its actuators."""

    def _build_chain(self):
        from ocp.model import Chain, PointMass, Segment, de_leva_arm, paper_arm

        m = self.data["model"]
        if ("preset" in m) == ("segments" in m):
            self.fail("model", "preset", "give preset = \"paper\" | \"de_leva\" or explicit "
                      "[[model.segments]] (exactly one)")
        g = m.get("g_m_s2", 9.81)
        human = ("sex", "body_mass_kg", "height_m", "n_segments")
        if "preset" in m:
            if m["preset"] == "paper":
                extra = [k for k in human if k in m]
                if extra:
                    self.fail("model", extra[0], "only with preset = \"de_leva\" (the paper's arm "
                              "is fixed: Table 1)")
                base = paper_arm(g=g)
            else:
                m.setdefault("sex", "male")
                m.setdefault("n_segments", 2)
                try:
                    base = de_leva_arm(m["sex"], m.get("body_mass_kg"), m.get("height_m"),
                                       segments=m["n_segments"], g=g)
                except ValueError as exc:
                    self.fail("model", None, str(exc))
            if "coordinates" in m:
                self.fail("model", "coordinates", "only with explicit [[model.segments]]")
            segs, coords = base.segments, ()
        else:
            extra = [k for k in human if k in m]
            if extra:
                self.fail("model", extra[0], "only with preset = \"de_leva\"")
            segs = []
            for i, s in enumerate(m["segments"]):
                com = s.get("com_m", 0.5 * s["length_m"])
                try:
                    segs.append(Segment(s["length_m"], s["mass_kg"], com, s["inertia_kgm2"],
                                        name=s["name"]))
                except ValueError as exc:
                    self.fail(f"[[model.segments]] #{i + 1} ({s['name']})", None, str(exc))
            coords = tuple(m.get("coordinates", ()))
        names = [s.name for s in segs]
        if len(set(names)) != len(names):
            self.fail("[[model.segments]]", "name", f"segment names must be unique, got {names}")
        pms = []
        for i, p in enumerate(m.get("point_masses", [])):
            where = f"[[model.point_masses]] #{i + 1} ({p['name']})"
            k = p["segment"]
            if isinstance(k, str):
                if k not in names:
                    self.fail(where, "segment", f"no segment named {k!r}; segments: {names}")
                k = names.index(k)
            elif k >= len(segs):
                self.fail(where, "segment", f"index {k} out of range: the chain has {len(segs)} "
                          f"segments, 0..{len(segs) - 1} ({names})")
            d = segs[k].length if p["distance_m"] == "end" else p["distance_m"]
            try:
                pms.append(PointMass(k, d, p["mass_kg"], name=p["name"]))
            except ValueError as exc:
                self.fail(where, None, str(exc))
        try:
            return Chain(tuple(segs), g=g, coordinate_names=coords, point_masses=tuple(pms))
        except (ValueError, TypeError) as exc:
            self.fail("model", None, str(exc))

    @property
    def chain(self):
        """The arm, an :class:`ocp.model.Chain`."""
        return self._chain

    # -- actuators -----------------------------------------------------------------------
    def _build_actuators(self, a: dict, label: str):
        """``None`` for ideal torque limits (then the problem's ``tau_max``), else an ArmActuators."""
        from ocp.model.conventions import joint_names

        joints = list(joint_names(self._chain.n))
        if ("tau_max_Nm" in a) == ("preset" in a):
            self.fail(label, "tau_max_Nm", "give tau_max_Nm (ideal joint torques, N m) or "
                      "preset = \"default\" (muscle-like actuators), exactly one")
        if "tau_max_Nm" in a:
            extra = [k for k in ("ideal_Nm", "params", "strength", "a0") if k in a]
            if extra:
                self.fail(label, extra[0], "only with preset = \"default\" (ideal torque limits "
                          "have no other parameters)")
            if not a.get("joints"):
                return None
            from ocp.actuators import ArmActuators

            return self._with_joints(ArmActuators.ideal(self._tau_max(a, label), joints), a, label)
        from ocp.actuators import default_arm_actuators

        for k in ("sex", "forearm", "activation"):
            a.setdefault(k, _ACTUATORS[k].default)
        try:
            act = default_arm_actuators(a.get("sex", "male"), ideal=a.get("ideal_Nm"),
                                        segments=self._chain.n, forearm=a.get("forearm", "supinated"),
                                        activation=a.get("activation", "dynamics"))
        except ValueError as exc:
            self.fail(label, "ideal_Nm" if "joint" in str(exc) else "preset", str(exc))
        act = self._with_joints(act, a, label)
        if a.get("params"):
            try:
                act = act.with_params(a["params"])
            except (ValueError, KeyError) as exc:
                self.fail(label, "params", str(exc).strip("'\""))
        for j, f in (a.get("strength") or {}).items():
            if j not in joints:
                self.fail(label, "strength", f"unknown joint {j!r}; joints of this chain: {joints}")
            try:
                act = act.scaled(j, f)
            except ValueError as exc:
                self.fail(label, "strength", str(exc))
        return act

    def _with_joints(self, act, a: dict, label: str):
        """``act`` with the joints of ``[actuators.joints.<joint>]`` replaced: each built by
        :func:`ocp.actuators.registry.build_actuator` from its type and fields
        (:mod:`ocp.studyfile.joints`), then :meth:`ArmActuators.with_joint`."""
        from ocp.actuators.registry import build_actuator

        for j, spec in (a.get("joints") or {}).items():
            where = f"actuators.joints.{j}" if label == "actuators" else label
            if j not in act.names:
                self.fail(where, None, f"unknown joint {j!r}; joints of this chain: {list(act.names)}")
            try:
                type_name, fields, named = joint_fields(spec, j)
            except KeyError as exc:
                self.fail(where, "type", str(exc).strip("'\""))
            except ValueError as exc:
                self.fail(where, exc.args[0], exc.args[1])
            try:
                act = act.with_joint(build_actuator(type_name, j, fields))
            except (ValueError, TypeError) as exc:
                msg = str(exc)
                key = next((k for f, k in named.items() if f" {f} " in f" {msg} "), None)
                self.fail(where, key, msg + (f" (the study file's {key})" if key else ""))
        return act

    def _tau_max(self, a: dict, label: str):
        from ocp.model.conventions import joint_names

        joints = list(joint_names(self._chain.n))
        t = a["tau_max_Nm"]
        if isinstance(t, dict):
            unknown = [k for k in t if k not in joints]
            if unknown:
                self.fail(label, "tau_max_Nm", f"unknown joint {unknown[0]!r}; joints of this "
                          f"chain: {joints}")
            return tuple(float(t.get(j, 0.0)) for j in joints)
        if len(t) != len(joints):
            self.fail(label, "tau_max_Nm", f"expected {len(joints)} torque limits ({', '.join(joints)}"
                      f"), got {len(t)}")
        return tuple(float(v) for v in t)
