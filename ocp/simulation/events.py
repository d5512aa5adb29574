"""Events of a forward simulation: built-in event functions and their location.

An event is a scalar function ``g(q, q', q'', p)`` of the state; its sign changes between
output points are found on the integrator's grid and each crossing is located by a
safeguarded Newton iteration on the end time of one integration interval (to
:data:`_EVENT_TOL` s), in the integrator's own solution.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.codegen import Evaluator
from ocp.model.dynamics import symbolic_dynamics
from ocp.simulation.ode import _symbols, _xdot

__all__ = ["EVENTS"]

def _cm_speed_rate(q, qd, qdd, p):
    """d/dt (|v|^2 / 2) of the distal CM: zero at a local extremum of its speed."""
    n = q.numel()
    v = symbolic_dynamics(n).kinematics(q, qd, p)[2][:, -1]
    acc = ca.jtimes(v, q, qd) + ca.jtimes(v, qd, qdd)
    return ca.dot(v, acc)


#: Built-in events: name -> (function of (q, qd, qdd, p) giving a scalar, direction).
#: direction +1 counts upward crossings only, -1 downward, 0 both.
EVENTS = {
    # arm straight: alpha - beta = 0 (last two segments for longer chains)
    "straight": (lambda q, qd, qdd, p: q[-2] - q[-1], 0),
    # extremum of the joint angle: alpha_dot - beta_dot = 0
    "joint_extremum": (lambda q, qd, qdd, p: qd[-2] - qd[-1], 0),
    # local maximum of the distal CM speed
    "cm_speed_peak": (_cm_speed_rate, -1),
}
for _i in range(8):  # peaks of each segment's angular velocity: qdd_i crosses 0 downward
    EVENTS[f"q{_i + 1}_dot_peak"] = ((lambda i: lambda q, qd, qdd, p: qdd[i])(_i), -1)

_EVENT_TOL = 1e-12  # s, Newton stopping tolerance on the event time


@lru_cache(maxsize=None)
def _event_function(model, name, time_function=None):
    """Event value ``g`` and its time derivative, as a function of ``(x, u, t, p)``.

    ``time_function`` is the TimeFunction input, if any (its ``f(t)`` then
    replaces the affine ``u``).
    """
    g_of, _ = EVENTS[name]
    x, u, t, p = _symbols(model)
    val = (time_function.expression(t, model.nu) if time_function is not None
           else u[:model.nu] + u[model.nu:] * t)
    xdot = _xdot(model, x, val, p)
    lay = model.layout
    q, qd, qdd = x[lay.q], x[lay.qd], xdot[lay.qd]
    g = g_of(q, qd, qdd, p[lay.chain_params])
    gdot = ca.jtimes(g, x, xdot) + ca.jacobian(g, t)
    return ca.Function(f"event_{name}", [x, u, t, p], [g, gdot])


@lru_cache(maxsize=128)
def _mapped_event(model, name, time_function, size):
    """The event value ``g`` of :func:`_event_function` over ``size`` samples (p shared)."""
    fun = _event_function(model, name, time_function)
    return Evaluator(fun.map(f"event_{name}_map{size}", "serial", size, [3], []), (0,))


def _locate_events(events, models, distinct, seg_of, X, AB, grid, p, tf, step_to) -> dict:
    """Times of each event in ``events`` (name -> ndarray, s) on one simulation's grid.

    ``models``: the model of each input segment, ``distinct`` each once; ``seg_of``: the
    input segment of each grid interval; ``X`` the states on ``grid``, ``AB`` the affine
    input coefficients per input segment, ``p`` the parameters, ``tf`` the TimeFunction
    input (or None); ``step_to(k, h)`` the state after ``h`` s of grid interval ``k``.
    """
    found = {}
    m = grid.size - 1
    model_of = np.array([distinct.index(mod) for mod in models])[seg_of]  # per grid interval
    U = AB[:, seg_of].T  # one row per grid interval: CasADi's column-major (2 nu, m)
    for ev in events:
        direction = EVENTS[ev][1]
        gl, gr = np.empty(m), np.empty(m)
        funs = {}
        for i, mod in enumerate(distinct):
            idx = np.flatnonzero(model_of == i)
            funs[mod] = _event_function(mod, ev, tf)
            if not idx.size:
                continue
            mapped = _mapped_event(mod, ev, tf, idx.size)
            gl[idx] = mapped({0: X[:, idx].T, 1: U[idx], 2: grid[idx], 3: p})[0].ravel()
            gr[idx] = mapped({0: X[:, idx + 1].T, 1: U[idx], 2: grid[idx + 1], 3: p})[0].ravel()
        cross = (gl * gr < 0) | ((gr == 0) & (gl != 0))
        if direction > 0:
            cross &= gr > gl
        elif direction < 0:
            cross &= gr < gl
        found[ev] = np.array([_refine(funs[models[seg_of[k]]], step_to, grid, U[k], p, k,
                                      gl[k], gr[k]) for k in np.flatnonzero(cross)])
    return found


def _refine(fun, step_to, grid, uu, p, k, gl, gr):
    """Safeguarded Newton on the end time of one integration interval."""
    dt = grid[k + 1] - grid[k]
    lo, hi = 0.0, dt
    h = dt * gl / (gl - gr)
    for _ in range(60):
        xh = step_to(k, h)
        tt = grid[k] + h
        g, gdot = (float(v) for v in fun(xh, uu, tt, p))
        if np.sign(g) == np.sign(gl):
            lo = h
        else:
            hi = h
        h_new = h - g / gdot if gdot != 0 else 0.5 * (lo + hi)
        if not lo <= h_new <= hi:
            h_new = 0.5 * (lo + hi)
        if abs(h_new - h) < _EVENT_TOL or hi - lo < _EVENT_TOL:
            return grid[k] + h_new
        h = h_new
    return grid[k] + h
