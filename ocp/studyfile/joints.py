"""Study files: per-joint actuators of any registered type (``[actuators.joints.<joint>]``).

A joint's table names a type of :data:`ocp.actuators.registry.ACTUATOR_TYPES` and gives its
parameters in study-file form: the field name followed by its unit, as everywhere in a
study file (``_Nm``, ``_Nm_rad``, ``_Nms_rad``, ``_rad``, ``_s``...), read off the type's
registered parameter rules (``PARAM_RULES``: field -> test, requirement, unit), with a
``_deg`` (``_deg_s``) form for angles (rates) in radians. So a newly registered type is
usable from study files with no code here::

    [actuators.joints.elbow]
    type = "PassiveJoint"          # ocp.actuators.passive.PassiveJoint
    stiffness_Nm_rad = 2.0         # field stiffness, N m/rad
    damping_Nms_rad = 0.1          # field damping, N m s/rad
    rest_angle_deg = 20.0          # field rest_angle, rad (given in degrees)
"""

from __future__ import annotations

import math

from ocp.studyfile.checks import _Bad, _isnum

__all__ = ["study_keys", "check_joints", "joint_fields"]


def _suffix(unit: str) -> str:
    """The key suffix of a unit text: ``"N m/rad"`` -> ``"_Nm_rad"``; ``""`` for a
    dimensionless field (units given in parentheses, or ``"-"``)."""
    if not unit or unit.startswith("(") or unit == "-":
        return ""
    return "_" + unit.replace(" ", "").replace("/", "_")


def study_keys(cls) -> dict[str, tuple[str, float]]:
    """Study-file key -> (constructor field, factor to the field's unit) of an actuator type
    (a class registered in :mod:`ocp.actuators.registry`), from its ``PARAM_RULES``."""
    keys = {}
    for field, (_test, _req, unit) in cls.PARAM_RULES.items():
        keys[field + _suffix(unit)] = (field, 1.0)
        if unit in ("rad", "rad/s"):
            keys[field + _suffix(unit).replace("rad", "deg")] = (field, math.pi / 180.0)
    return keys


def check_joints(v):
    """The checker of ``[actuators] joints``: a table of joint tables, each with its ``type``
    (the fields are checked when the actuators are built, against the type's rules)."""
    if not isinstance(v, dict) or not v:
        raise _Bad(f"expected tables [actuators.joints.<joint>], each with a type, got {v!r}")
    for j, t in v.items():
        if not isinstance(t, dict) or not isinstance(t.get("type"), str):
            raise _Bad(f"{j}: expected a table with type = \"<actuator type>\" (e.g. \"PassiveJoint\") "
                       f"and its parameters, got {t!r}")
    return v


def joint_fields(spec: dict, joint: str) -> tuple[str, dict, dict]:
    """The type name, the constructor fields (library units) and field -> key of a joint table.

    Raises
    ------
    KeyError
        An unknown type (the registry's message, listing the known ones).
    ValueError
        ``(key, message)``: an unknown key or a value that is not a finite number.
    """
    from ocp.actuators.registry import actuator_type

    type_name = spec["type"]
    cls = actuator_type(type_name)
    keys = study_keys(cls)
    fields, named = {}, {}
    for k, v in spec.items():
        if k == "type":
            continue
        if k == "source" and isinstance(v, str):
            fields["source"] = v
            continue
        if k not in keys:
            raise ValueError(k, f"unknown key for a {type_name}; its keys: {', '.join(keys)} "
                             "(units in the names)")
        if not _isnum(v) or not math.isfinite(v):
            raise ValueError(k, f"expected a finite number, got {v!r}")
        field, factor = keys[k]
        if field in fields:
            raise ValueError(k, f"{field} is given twice ({named[field]} and {k}): give one")
        fields[field], named[field] = float(v) * factor, k
    return type_name, fields, named
