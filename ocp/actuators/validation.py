"""Validation of actuator parameters: one rule per field (test, requirement, unit)."""

from __future__ import annotations

from typing import Callable, Mapping

from ocp.model import check_real as _real

__all__ = ["Rule", "check_value"]

#: A field's rule: (test of the float value, requirement text, unit text). A unit in parentheses
#: (``"(dimensionless)"``) is a dimensionless quantity described in words.
Rule = tuple[Callable[[float], bool], str, str]


def check_value(field_name: str, value, owner: str, rules: Mapping[str, Rule]) -> float:
    """``value`` as a finite float satisfying ``rules[field_name]``.

    Raises
    ------
    ValueError
        Naming ``owner`` and the field, e.g. ``"IdealTorque 'elbow': tau_max_pos must be >= 0 N m,
        got -1.0"`` (or ``"... must be finite, got nan"``).
    """
    what = f"{owner}: {field_name}"
    v = _real(value, what)
    test, req, unit = rules[field_name]
    if not test(v):
        raise ValueError(f"{what} must be {req} {unit}, got {v}")
    return v
