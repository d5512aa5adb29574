"""The actuator types by name: for study files and JSON metadata (``"type"`` of ``to_dict``).

:data:`ACTUATOR_TYPES` maps a type name to its class (an implementation of
:class:`ocp.actuators.protocol.Actuator`); :data:`PARAMETER_RULES` collects every registered type's
parameter rules (field -> test, requirement, unit), from which :func:`parameter_unit` reads a
field's unit. Adding a type: write its module, then add one :func:`register_actuator_type` line at
the end of this file (and re-export the class from :mod:`ocp.actuators`).
"""

from __future__ import annotations

from typing import Mapping

from ocp.actuators.ideal import IdealTorque
from ocp.actuators.joint import JointActuator
from ocp.actuators.passive import PassiveJoint
from ocp.actuators.protocol import Actuator
from ocp.actuators.validation import Rule

__all__ = ["ACTUATOR_TYPES", "PARAMETER_RULES", "register_actuator_type", "actuator_type",
           "build_actuator", "parameter_unit"]

#: type name -> class, in registration order.
ACTUATOR_TYPES: dict[str, type] = {}
#: field -> (test, requirement text, unit) of every registered type's parameters.
PARAMETER_RULES: dict[str, Rule] = {}

_MEMBERS = ("controls", "states", "parameters", "generator_labels", "expressions", "with_values",
            "strength_parameters", "describe", "to_dict", "from_dict", "PARAM_RULES",
            "allows_zero_strength")


def register_actuator_type(name: str, cls: type) -> type:
    """Register ``cls`` (implementing :class:`~ocp.actuators.protocol.Actuator`) as ``name``.

    ``name`` must be the ``"type"`` that ``cls.to_dict`` writes (``cls.type_name``). Its
    ``PARAM_RULES`` join :data:`PARAMETER_RULES`; a field another type registered already must have
    the same requirement and unit.

    Raises
    ------
    TypeError
        If ``cls`` lacks a member of the protocol.
    ValueError
        If ``name`` is taken by another class, differs from ``cls.type_name``, or a field's rule
        conflicts with a registered one.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"actuator type name must be a non-empty string, got {name!r}")
    missing = [m for m in _MEMBERS if not hasattr(cls, m)]
    if missing:
        raise TypeError(f"actuator type {name!r}: {cls!r} lacks {missing} of ocp.actuators.protocol.Actuator")
    if getattr(cls, "type_name", name) != name:
        raise ValueError(f"actuator type {name!r}: {cls.__name__}.type_name is {cls.type_name!r}")
    if ACTUATOR_TYPES.get(name, cls) is not cls:
        raise ValueError(f"actuator type {name!r} is already registered as {ACTUATOR_TYPES[name].__name__}")
    for f, rule in cls.PARAM_RULES.items():
        if f in PARAMETER_RULES and PARAMETER_RULES[f][1:] != rule[1:]:
            raise ValueError(f"actuator type {name!r}: parameter field {f!r} {rule[1:]} conflicts with "
                             f"the registered {PARAMETER_RULES[f][1:]}")
    ACTUATOR_TYPES[name] = cls
    for f, rule in cls.PARAM_RULES.items():
        PARAMETER_RULES.setdefault(f, rule)
    return cls


def actuator_type(name: str) -> type:
    """The class registered as ``name`` (KeyError listing the known names otherwise)."""
    try:
        return ACTUATOR_TYPES[name]
    except KeyError:
        raise KeyError(f"unknown actuator type {name!r}; known: {list(ACTUATOR_TYPES)}") from None


def build_actuator(type_name: str, joint: str, fields: Mapping | None = None) -> Actuator:
    """An actuator of type ``type_name`` for ``joint`` from its constructor fields, e.g.
    ``build_actuator("PassiveJoint", "elbow", {"stiffness": 2.0, "damping": 0.1})`` (what a study
    file's per-joint table becomes; then ``ArmActuators.with_joint``).

    Raises
    ------
    KeyError
        For an unknown type name.
    ValueError
        For unknown or invalid fields, naming the type, the joint and the field.
    """
    cls = actuator_type(type_name)
    try:
        return cls(joint, **dict(fields or {}))
    except TypeError as exc:
        raise ValueError(f"{type_name} {joint!r}: {exc}") from None


def parameter_unit(field: str) -> str:
    """The unit text of parameter ``field`` (the last part of a parameter name, e.g. ``"tau_iso"``
    -> ``"N m"``; dimensionless ones are described in parentheses). KeyError if no registered type
    has that field."""
    return PARAMETER_RULES[field][2]


register_actuator_type("IdealTorque", IdealTorque)
register_actuator_type("JointActuator", JointActuator)
register_actuator_type("PassiveJoint", PassiveJoint)
