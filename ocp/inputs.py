"""Torque inputs for forward simulation: constant, sampled, or a function of time.

Every input is reduced, on each integration interval, to the affine form
``tau(t) = a + b t`` (exact for constant and piecewise-linear inputs), or, for
a function of time, to a CasADi expression ``tau(t)`` inside the ODE.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

__all__ = ["Constant", "Piecewise", "TimeFunction", "as_input"]


@dataclass(frozen=True)
class Constant:
    """A constant torque vector, shape (n,), N m."""

    value: np.ndarray

    def knots(self) -> np.ndarray:
        return np.empty(0)

    def affine(self, t_mid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients ``(a, b)``, each (n, len(t_mid)), of ``tau = a + b t``."""
        a = np.repeat(self.value[:, None], len(t_mid), axis=1)
        return a, np.zeros_like(a)

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(t)
        return np.repeat(self.value[None, :], len(t), axis=0)


@dataclass(frozen=True)
class Piecewise:
    """Sampled torques between knots.

    Parameters
    ----------
    t : ndarray, shape (k,), s
        Increasing knot times.
    values : ndarray, shape (k, n) for ``"linear"``, or (k - 1, n) or (k, n)
        for ``"constant"`` (value on ``[t_j, t_{j+1})``; a last row is ignored), N m.
    kind : {"constant", "linear"}
        Zero-order hold or linear interpolation. Outside the knots the first or
        last value is held.
    """

    t: np.ndarray
    values: np.ndarray
    kind: str = "constant"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        v = np.atleast_2d(np.asarray(self.values, dtype=float))
        if self.kind not in ("constant", "linear"):
            raise ValueError(f"kind must be 'constant' or 'linear', got {self.kind!r}")
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("t: knot times must be a 1-D strictly increasing array of >= 2 values")
        need = (len(t),) if self.kind == "linear" else (len(t) - 1, len(t))
        if v.shape[0] not in need:
            raise ValueError(
                f"values: expected {' or '.join(map(str, need))} rows for {len(t)} knots "
                f"({self.kind}), got {v.shape[0]}"
            )
        if not np.all(np.isfinite(v)):
            raise ValueError("values: torques must be finite")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)

    def knots(self) -> np.ndarray:
        return self.t

    def _segment(self, t_mid):
        return np.clip(np.searchsorted(self.t, t_mid, side="right") - 1, 0, len(self.t) - 2)

    def affine(self, t_mid):
        t_mid = np.asarray(t_mid, dtype=float)
        j = self._segment(t_mid)
        if self.kind == "constant":
            a = self.values[j].T
            return a, np.zeros_like(a)
        t0, t1 = self.t[j], self.t[j + 1]
        v0, v1 = self.values[j], self.values[j + 1]
        b = ((v1 - v0) / (t1 - t0)[:, None])
        a = v0 - b * t0[:, None]
        outside = (t_mid < self.t[0]) | (t_mid > self.t[-1])
        if np.any(outside):  # hold the end values
            held = np.where((t_mid < self.t[0])[:, None], self.values[0], self.values[-1])
            a[outside], b[outside] = held[outside], 0.0
        return a.T, b.T

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        a, b = self.affine(t)
        return (a + b * t[None, :]).T


@dataclass(frozen=True)
class TimeFunction:
    """Torques as a function of time, ``f(t) -> (n,)``, N m.

    ``f`` is called once with a CasADi symbol, so it must use operations that
    CasADi understands (arithmetic, ``casadi.sin``, ``casadi.if_else``, ...;
    numpy ufuncs such as ``np.sin`` also dispatch to CasADi).
    """

    f: Callable

    def expression(self, t: ca.SX, n: int) -> ca.SX:
        try:
            out = self.f(t)
            expr = ca.vertcat(*[ca.SX(o) if not isinstance(o, ca.SX) else o for o in out]) \
                if isinstance(out, (list, tuple)) else ca.SX(out)
        except Exception as exc:  # noqa: BLE001 - re-raised with guidance
            raise TypeError(
                "torque function must accept a CasADi symbol t and return n expressions "
                f"(use casadi.sin, casadi.if_else, ...): calling it failed with {exc!r}"
            ) from exc
        if expr.numel() != n:
            raise ValueError(f"torque function must return {n} values, got {expr.numel()}")
        return ca.reshape(expr, n, 1)

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tt = ca.SX.sym("t")
        fun = ca.Function("tau", [tt], [self.expression(tt, self._n(tt))])
        return np.asarray(fun.map(len(t))(t[None, :])).T

    def _n(self, tt):
        out = self.f(tt)
        return len(out) if isinstance(out, (list, tuple)) else ca.SX(out).numel()

    def knots(self) -> np.ndarray:
        return np.empty(0)


def as_input(torque, n: int):
    """Normalise a torque specification to an input object.

    Parameters
    ----------
    torque : array_like of n floats, Constant, Piecewise, TimeFunction or callable
    n : int
        Number of actuated coordinates.
    """
    if isinstance(torque, (Constant, Piecewise, TimeFunction)):
        inp = torque
    elif callable(torque):
        inp = TimeFunction(torque)
    else:
        value = np.asarray(torque, dtype=float).reshape(-1)
        if value.shape != (n,):
            raise ValueError(f"torque: expected {n} values (one per joint), got {value.size}")
        if not np.all(np.isfinite(value)):
            raise ValueError("torque: values must be finite")
        inp = Constant(value)
    if isinstance(inp, Piecewise) and inp.values.shape[1] != n:
        raise ValueError(f"torque: expected {n} columns, got {inp.values.shape[1]}")
    return inp
