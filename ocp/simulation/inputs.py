"""Torque inputs for forward simulation: constant, sampled, or a function of time.

Every input is reduced, on each integration interval, to the affine form
``tau(t) = a + b t`` (exact for constant and piecewise-linear inputs), or, for
a function of time, to a CasADi expression ``tau(t)`` inside the ODE.
"""

from __future__ import annotations

import numbers
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

__all__ = ["Constant", "Piecewise", "TimeFunction", "as_input"]


def _float_array(name: str, value) -> np.ndarray:
    """``value`` as a float array; a TypeError naming ``name`` if it is not numeric."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected an array_like of numbers, got {value!r}") from exc


def _finite_list(v: np.ndarray) -> str:
    return str(v.tolist()) if v.size <= 8 else f"{v.size} values, first non-finite at index " \
        f"{int(np.flatnonzero(~np.isfinite(v.ravel()))[0])}"


@dataclass(frozen=True)
class Constant:
    """A constant torque vector, shape (n,), N m."""

    value: np.ndarray

    def __post_init__(self):
        v = _float_array("value", self.value)
        if v.ndim != 1:
            raise ValueError(f"value: expected a 1-D array (one torque per joint), got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"value: torques must be finite, got {_finite_list(v)}")
        object.__setattr__(self, "value", v)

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
        Finite, strictly increasing knot times.
    values : ndarray, shape (k, n) for ``"linear"``, or (k - 1, n) or (k, n)
        for ``"constant"`` (value on ``[t_j, t_{j+1})``; a last row is ignored), N m.
        Finite.
    kind : {"constant", "linear"}
        Zero-order hold or linear interpolation. Outside the knots the first or
        last value is held.

    Raises
    ------
    ValueError
        If a field is malformed; the message names the field.
    """

    t: np.ndarray
    values: np.ndarray
    kind: str = "constant"

    def __post_init__(self):
        t = _float_array("t", self.t)
        v = np.atleast_2d(_float_array("values", self.values))
        if self.kind not in ("constant", "linear"):
            raise ValueError(f"kind must be 'constant' or 'linear', got {self.kind!r}")
        if t.ndim != 1 or len(t) < 2:
            raise ValueError(f"t: knot times must be a 1-D array of >= 2 values, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ValueError(f"t: knot times must be finite, got {_finite_list(t)}")
        if np.any(np.diff(t) <= 0):
            j = int(np.flatnonzero(np.diff(t) <= 0)[0])
            raise ValueError(f"t: knot times must be strictly increasing, got t[{j}] = {t[j]} "
                             f">= t[{j + 1}] = {t[j + 1]}")
        if v.ndim != 2:
            raise ValueError("values: expected a 2-D array (rows at the knots, one column per joint), "
                             f"got shape {v.shape}")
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


_CALLABLE_HELP = ("use numpy ufuncs (np.sin, ...) or casadi functions (casadi.sin, ...); for branching "
                  "use casadi.if_else(t < t1, a, b) or a Piecewise input")


@contextmanager
def _numpy_on_symbols_silently():
    """Let numpy functions act on CasADi symbols without CasADi's FutureWarning.

    CasADi >= 3.8 answers ``np.sin(SX)`` (NEP-13 ``__array_ufunc__``) and
    ``np.hstack([SX, ...])`` (NEP-18 ``__array_function__``) in its "numpy mode" 0
    by returning the CasADi expression -- the 3.7 behaviour a time function relies
    on -- and emitting a ``FutureWarning`` ("casadi: a numpy function was called on a
    casadi value (issue #2959)") that announces a future change of result type.
    Mode -1 is the same legacy behaviour without that notice; it is set only while
    the user's function builds its expression and restored afterwards. (The mode is
    process-global: another thread using numpy on CasADi values meanwhile would see
    mode -1 too.)
    """
    opts = ca.GlobalOptions
    if not hasattr(opts, "setNumpyMode"):  # casadi < 3.8: legacy behaviour, no warning
        yield
        return
    mode = opts.getNumpyMode()
    opts.setNumpyMode(-1)
    try:
        yield
    finally:
        opts.setNumpyMode(mode)


def _sx_column(out) -> ca.SX:
    """The function's output (SX, DM, number, or a list/tuple/array of these) as a column."""
    if isinstance(out, (ca.SX, ca.DM)):
        return ca.vec(ca.SX(out))
    if isinstance(out, (numbers.Real, np.generic)):
        return ca.SX(float(out))
    if isinstance(out, ca.MX):
        raise TypeError("MX expressions are not supported; build the torque from the SX symbol t")
    if isinstance(out, np.ndarray) and out.dtype != object:
        return ca.SX(ca.DM(out.reshape(-1, 1).astype(float)))
    if isinstance(out, (list, tuple, np.ndarray)):  # element-wise: entries may be SX or numbers
        items = list(np.ravel(np.asarray(out, dtype=object))) if isinstance(out, np.ndarray) else out
        return ca.vertcat(*[_sx_column(o) for o in items]) if len(items) else ca.SX(0, 1)
    raise TypeError(f"expected CasADi expressions or numbers, got {type(out).__name__}")


def _has_nan_constant(expr: ca.SX) -> bool:
    """Whether the expression graph holds a NaN constant: ``float(SX)`` gives NaN, so
    ``math.sin(t)``, ``float(t)`` or ``np.array([...], dtype=float)`` leave one."""
    fun = ca.Function("tau", ca.symvar(expr), [expr])
    return any(fun.instruction_id(k) == ca.OP_CONST and np.isnan(fun.instruction_constant(k))
               for k in range(fun.n_instructions()))


@dataclass(frozen=True)
class TimeFunction:
    """Torques as a function of time, ``f(t) -> (n,)``, N m.

    ``f`` is called with a CasADi SX symbol ``t`` and its result is built into the
    ODE, exactly (it is not sampled). It may use arithmetic, numpy ufuncs and array
    functions (``np.sin``, ``np.exp``, ``np.where``, ``np.hstack``, ...) or CasADi
    functions (``casadi.sin``, ``casadi.if_else``, ...), and return a list, tuple or
    array of n expressions or numbers, or an SX vector. Python branching on ``t``
    (``if t < 0.1:``) and ``math`` functions cannot act on a symbol; they raise a
    TypeError that says so. ``f`` should be continuous: CVODES steps over a jump
    inside it with an error far above its tolerance; put jumps at the knots of a
    :class:`Piecewise` input, where the integration restarts.
    """

    f: Callable

    def __post_init__(self):
        if not callable(self.f):
            raise TypeError(f"f: expected a callable of t, got {type(self.f).__name__}")

    def expression(self, t: ca.SX, n: int | None = None) -> ca.SX:
        """``tau(t)`` as an SX column of ``n`` entries (any length when ``n`` is None).

        Raises
        ------
        TypeError
            If ``f`` cannot be evaluated on a CasADi symbol (Python branching on
            ``t``, ``math`` functions, conversion of ``t`` to float).
        ValueError
            If ``f`` does not return ``n`` values.
        """
        try:
            with _numpy_on_symbols_silently():
                out = self.f(t)
            expr = _sx_column(out)
        except Exception as exc:  # noqa: BLE001 - re-raised with guidance
            raise TypeError(f"torque: the function cannot be called with a CasADi symbol t "
                            f"(it failed with {exc!r}); {_CALLABLE_HELP}") from exc
        if _has_nan_constant(expr):
            raise TypeError("torque: the function converted the CasADi symbol t to a float: its "
                            "expression holds a NaN, as math.sin(t), float(t) or np.array(..., "
                            f"dtype=float) leave; {_CALLABLE_HELP}")
        if n is not None and expr.numel() != n:
            raise ValueError(f"torque: the function must return {n} values (one per joint), "
                             f"got {expr.numel()}")
        return expr

    def __call__(self, t) -> np.ndarray:
        """Torques at the times ``t``, shape (len(t), n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tt = ca.SX.sym("t")
        fun = ca.Function("tau", [tt], [self.expression(tt)])
        return np.asarray(fun.map(len(t))(t[None, :])).T

    def knots(self) -> np.ndarray:
        return np.empty(0)


def as_input(torque, n: int, t=None):
    """Normalise a torque specification to an input object.

    Parameters
    ----------
    torque : array_like, Constant, Piecewise, TimeFunction or callable
        An array of shape (n,) is a constant torque. An array of shape
        (len(t), n) holds samples at the times ``t``, linearly interpolated
        (``Piecewise(t, torque, "linear")``); for other sample times pass a
        :class:`Piecewise`. A callable becomes a :class:`TimeFunction`.
    n : int
        Number of actuated coordinates.
    t : array_like, shape (n_t,), optional
        Sample times of a sampled array (the simulation's output times).

    Raises
    ------
    ValueError
        If the array has another shape, non-finite values, or the input does not
        have n components; the message names ``torque`` and the accepted shapes.
    TypeError
        If ``torque`` is neither numeric nor an input object nor callable.
    """
    if isinstance(torque, (Constant, Piecewise, TimeFunction)):
        inp = torque
    elif callable(torque):
        inp = TimeFunction(torque)
    else:
        try:
            if torque is None:  # np.asarray(None, float) would be a silent NaN
                raise TypeError("None is not a torque")
            value = np.asarray(torque, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError("torque: expected an array_like of numbers, a Constant, Piecewise, "
                            f"TimeFunction or callable, got {torque!r}") from exc
        sampled = None if t is None else (len(t), n)
        if value.shape == (n,):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"torque: values must be finite, got {value.tolist()}")
            inp = Constant(value)
        elif sampled is not None and value.shape == sampled:
            bad = ~np.all(np.isfinite(value), axis=1)
            if np.any(bad):
                raise ValueError(f"torque: samples must be finite (non-finite at t = "
                                 f"{np.asarray(t, dtype=float)[bad][0]:g} s)")
            inp = Piecewise(t, value, "linear")
        else:
            accepted = f"({n},) for a constant torque"
            if sampled is not None:
                accepted += f", {sampled} for samples at the output times t (linearly interpolated)"
            raise ValueError(f"torque: expected {n} values (one per joint), got an array of shape "
                             f"{value.shape}; accepted shapes: {accepted}, or pass a Piecewise for "
                             "samples at other knots")
    if isinstance(inp, TimeFunction):  # call it once now: TypeError/ValueError at once
        inp.expression(ca.SX.sym("t"), n)
    if isinstance(inp, Constant) and inp.value.shape != (n,):
        raise ValueError(f"torque: expected {n} values (one per joint), got {inp.value.size}")
    if isinstance(inp, Piecewise) and inp.values.shape[1] != n:
        raise ValueError(f"torque: expected {n} columns (one per joint), got {inp.values.shape[1]}")
    return inp
