"""Argument checking of :func:`ocp.simulation.forward.simulate`: each argument validated at
once, before integrating, with a message that names it."""

from __future__ import annotations

import numbers

import numpy as np

from ocp.model.conventions import joint_names
from ocp.simulation.events import EVENTS
from ocp.simulation.inputs import Piecewise


def _vector(name, value, n):
    """A finite (n,) float vector; (n, 1) and (1, n) are accepted as vectors."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected an array_like of numbers, got {value!r}") from exc
    if v.ndim == 0 or v.size != n or sum(d != 1 for d in v.shape) > 1:
        raise ValueError(f"{name}: expected {n} values (shape ({n},)), got shape {v.shape}")
    v = v.reshape(-1)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: values must be finite, got {v.tolist()}")
    return v


def _output_times(value):
    try:
        t = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"t: expected an array_like of numbers, got {value!r}") from exc
    if t.ndim != 1:
        raise ValueError(f"t: output times must be a 1-D array, got shape {t.shape}")
    if t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
        raise ValueError("t: output times must be finite and strictly increasing (>= 2 values)")
    return t


def _tolerance(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: must be a finite number > 0, got {value!r}")
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return float(value)


def _step_limit(value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"max_num_steps: must be an integer >= 1, got {value!r}")
    if not (np.isfinite(value) and float(value).is_integer() and value >= 1):
        raise ValueError(f"max_num_steps: must be an integer >= 1, got {value!r}")
    return int(value)


def _event_names(events):
    if isinstance(events, str):
        raise TypeError("events: expected a sequence of event names such as ('straight',), "
                        f"got the string {events!r}")
    events = tuple(events)
    for ev in events:
        if not isinstance(ev, str) or ev not in EVENTS:
            raise ValueError(f"events: unknown event {ev!r}; known: {sorted(EVENTS)}")
    return events


def _locks(locked, n, qd0, t) -> np.ndarray:
    """Release time of each joint (``t[0]`` when not locked), validated."""
    release = np.full(n, t[0])
    if locked is None:
        return release
    if not hasattr(locked, "items"):
        raise TypeError(f"locked: expected a mapping joint name -> release time (s), got {locked!r}")
    names = joint_names(n)
    theta_d = np.r_[qd0[0], np.diff(qd0)]
    for name, when in locked.items():
        if name not in names:
            raise ValueError(f"locked: unknown joint {name!r}; joints: {list(names)}")
        when = _tolerance(f"locked[{name!r}]", when) if when != 0 else 0.0
        j = names.index(name)
        if abs(theta_d[j]) > 1e-12:
            raise ValueError(f"locked: the {name} moves at {theta_d[j]:.3g} rad/s at t[0]; a "
                             "locked joint must start at rest relative to its proximal segment")
        release[j] = max(float(when), t[0])
    return release


def _torque_samples(inp, t):
    """Torque values at the output times (the value after a jump at a knot)."""
    if isinstance(inp, Piecewise):
        a, b = inp.affine(t)
        return (a + b * t[None, :]).T
    return inp(t)
