"""The flat actuator parameter vector: named scalar entries, packed and unpacked in one place."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ocp.actuators.validation import Rule, check_value

__all__ = ["ParamLayout"]


class ParamLayout:
    """Named scalar entries of the flat actuator parameter vector: the one place that packs it.

    Parameters
    ----------
    names : sequence of str
    defaults : sequence of float
    rules : sequence of str
        The validation rule (a key of ``table``) of each entry.
    table : mapping str -> Rule, optional
        The rules by key (test, requirement, unit); default: every registered actuator type's
        (:data:`ocp.actuators.registry.PARAMETER_RULES`).
    """

    def __init__(self, names: Sequence[str], defaults: Sequence[float], rules: Sequence[str],
                 table: Mapping[str, Rule] | None = None):
        if table is None:
            from ocp.actuators.registry import PARAMETER_RULES as table
        self.names = tuple(names)
        self.index = {nm: i for i, nm in enumerate(self.names)}
        if len(self.index) != len(self.names):
            raise ValueError(f"parameter names must be unique, got {self.names}")
        self.defaults = np.asarray(defaults, float)
        self.rules = tuple(rules)
        self.size = len(self.names)
        unknown = sorted(set(self.rules) - set(table))
        if unknown:
            raise ValueError(f"parameter rules {unknown} are not in the rule table {sorted(table)}")
        self.table = dict(table)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("table")  # rules hold functions: looked up again when unpickled
        return state

    def __setstate__(self, state: dict) -> None:
        from ocp.actuators.registry import PARAMETER_RULES

        self.__dict__.update(state)
        self.table = {r: PARAMETER_RULES[r] for r in self.rules if r in PARAMETER_RULES}

    def _idx(self, name: str) -> int:
        try:
            return self.index[name]
        except KeyError:
            raise KeyError(f"unknown actuator parameter {name!r}; known: {list(self.names)}") from None

    def get(self, p, name: str):
        """Entry ``name`` of ``p`` (numpy or casadi)."""
        return p[self._idx(name)]

    def pack(self, values: Mapping[str, float] | None = None, base=None) -> np.ndarray:
        """Parameter vector: ``base`` (default: the defaults) with ``values`` replaced, validated."""
        p = self.defaults.copy() if base is None else np.array(base, float).reshape(-1)
        if p.size != self.size:
            raise ValueError(f"base: expected {self.size} parameters, got {p.size}")
        for name, v in (values or {}).items():
            i = self._idx(name)
            p[i] = check_value(self.rules[i], v, f"parameter {name!r}", self.table)
        return p

    def unpack(self, p) -> dict[str, float]:
        """``{name: value}`` of a numeric parameter vector."""
        p = np.asarray(p, float).reshape(-1)
        if p.size != self.size:
            raise ValueError(f"p: expected {self.size} parameters, got {p.size}")
        return {nm: float(v) for nm, v in zip(self.names, p)}
