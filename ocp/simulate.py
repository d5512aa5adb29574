"""Forward dynamics: integrate the chain with a CasADi (SUNDIALS) integrator.

The ODE is assembled from :func:`ocp.dynamics.symbolic_dynamics`; its state
is ``x = (q, q', W)`` where ``W`` is the work of the applied moments, so the
work-energy balance ``E(t) - E(0) = W(t)`` is available as a check of the
integration's accuracy. Events (for instance the first straight-arm instant
``alpha = beta``) are located by a safeguarded Newton iteration on the
integrator's end time, not read off the output grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from .actuation import check_convention, joint_matrix, to_joint
from .dynamics import symbolic_dynamics
from .inputs import Constant, Piecewise, TimeFunction, as_input
from .model import Chain
from .trajectory import Trajectory

__all__ = ["simulate", "SimulationResult", "EVENTS"]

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


def _tau_expression(inp, ab, t, n):
    """Torque expression: ``a + b t`` from parameters, or the TimeFunction's ``tau(t)``."""
    if isinstance(inp, TimeFunction):
        return inp.expression(t, n)
    return ab[:n] + ab[n:] * t


@lru_cache(maxsize=None)
def _symbols(n):
    return (ca.SX.sym("x", 2 * n + 1), ca.SX.sym("u", 2 * n), ca.SX.sym("t"),
            ca.SX.sym("p", 4 * n + 1))


def _xdot(n, convention, x, tau, p):
    sym = symbolic_dynamics(n)
    q, qd = x[:n], x[n:2 * n]
    A = joint_matrix(n) if convention == "joint" else np.eye(n)
    Q = ca.mtimes(ca.DM(A), tau)
    qdd = sym.forward(q, qd, Q, p)
    return ca.vertcat(qd, qdd, ca.dot(Q, qd))


def _segment_dae(inp, n, convention):
    """ODE in normalised time s in [0, 1] on one input segment, t = t0 + h s.

    Parameters of the DAE: ``(p_model, t0, h, a, b)``; the torque is ``a + b t``
    (or the TimeFunction's ``tau(t)``), smooth within the segment, so CVODES is
    restarted at every knot where the input may jump.
    """
    x, ab, s, p = _symbols(n)
    t0h = ca.SX.sym("t0h", 2)
    t = t0h[0] + t0h[1] * s
    f = t0h[1] * _xdot(n, convention, x, _tau_expression(inp, ab, t, n), p)
    return {"x": x, "t": s, "p": ca.vertcat(p, t0h, ab), "ode": f}


def _integrator_options(rtol, atol, method, max_num_steps):
    return {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps,
            "linear_multistep_method": method}


@lru_cache(maxsize=256)
def _affine_integrator(n, convention, s_grid, rtol, atol, method, max_num_steps):
    return ca.integrator("segment", "cvodes", _segment_dae(Constant(np.zeros(n)), n, convention),
                         0.0, list(s_grid), _integrator_options(rtol, atol, method, max_num_steps))


def _integrator(inp, n, convention, s_grid, rtol, atol, method, max_num_steps):
    """The (cached, for affine inputs) segment integrator with outputs at ``s_grid``."""
    if not isinstance(inp, TimeFunction):
        return _affine_integrator(n, convention, s_grid, rtol, atol, method, max_num_steps)
    return ca.integrator("segment", "cvodes", _segment_dae(inp, n, convention), 0.0,
                         list(s_grid), _integrator_options(rtol, atol, method, max_num_steps))


@lru_cache(maxsize=None)
def _event_function(n, convention, name, time_function=None):
    """Event value ``g`` and its time derivative, as a function of ``(x, u, t, p)``.

    ``time_function`` is the TimeFunction input, if any (its ``tau(t)`` then
    replaces the affine ``u``).
    """
    g_of, _ = EVENTS[name]
    x, u, t, p = _symbols(n)
    tau = (time_function.expression(t, n) if time_function is not None
           else u[:n] + u[n:] * t)
    xdot = _xdot(n, convention, x, tau, p)
    q, qd, qdd = x[:n], x[n:2 * n], xdot[n:2 * n]
    g = g_of(q, qd, qdd, p)
    gdot = ca.jtimes(g, x, xdot) + ca.jacobian(g, t)
    return ca.Function(f"event_{name}", [x, u, t, p], [g, gdot])


@dataclass
class SimulationResult(Trajectory):
    """A forward simulation: the :class:`~ocp.trajectory.Trajectory` plus events.

    Attributes
    ----------
    events : dict of str -> ndarray, s
        Times of each requested event, located to ``1e-12`` s in the
        integrator's own solution.
    settings : dict
        Integrator, tolerances, input kind and convention used.
    """

    events: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def first(self, event: str) -> float:
        """First time of ``event``, s; NaN when it did not occur."""
        times = self.events.get(event)
        if times is None:
            raise KeyError(f"event {event!r} was not requested; requested: {sorted(self.events)}")
        return float(times[0]) if len(times) else float("nan")

    _dense: dict = field(default_factory=dict, repr=False)

    def state_at(self, time: float) -> np.ndarray:
        """State ``(q, q')`` at ``time`` (s), integrated from the nearest grid point
        before it with the run's own integrator and tolerances, shape (2 n,)."""
        d = self._dense
        grid = d["grid"]
        time = float(time)
        if not grid[0] <= time <= grid[-1]:
            raise ValueError(f"time {time} s is outside the simulated span [{grid[0]}, {grid[-1]}]")
        k = min(int(np.searchsorted(grid, time, side="right")) - 1, grid.size - 2)
        F = _integrator(d["inp"], self.chain.n, d["convention"], (1.0,), *d["tol"])
        x = F(x0=d["X"][:, k], p=np.concatenate([d["p"], [grid[k], time - grid[k]],
                                                 d["AB"][:, d["seg_of"][k]]]))["xf"]
        return np.asarray(x).ravel()[:2 * self.chain.n]


def simulate(
    chain: Chain,
    t,
    torque,
    q0,
    qd0=None,
    *,
    convention: str = "joint",
    events=("straight",),
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "adams",
    max_num_steps: int = 100000,
) -> SimulationResult:
    """Integrate the chain's forward dynamics with CVODES.

    Parameters
    ----------
    chain : Chain
    t : array_like, shape (n_t,), s
        Output times, strictly increasing; integration starts at ``t[0]``.
    torque : array_like (n,), Constant, Piecewise, TimeFunction or callable
        Torques in ``convention``, N m: constant, sampled (zero-order hold or
        linear, knots added to the integration grid so jumps are exact), or a
        function of time built from CasADi operations.
    q0 : array_like, shape (n,), rad
        Initial absolute segment angles.
    qd0 : array_like, shape (n,), rad/s, optional
        Initial angular velocities; default at rest.
    convention : {"joint", "segment"}
        ``"joint"``: joint torques (shoulder, elbow). ``"segment"``: the paper's
        moments on each segment (generalised forces).
    events : sequence of str
        Names from :data:`EVENTS` to locate; default the straight-arm instant.
    rtol, atol : float
        CVODES relative and absolute tolerances.
    method : {"adams", "bdf"}
        CVODES linear multistep method (Adams suits this non-stiff problem).
    max_num_steps : int
        CVODES step limit between output times.

    Returns
    -------
    SimulationResult
        Trajectory on ``t`` with joint torques, energies, exact work, events.
    """
    n = chain.n
    check_convention(convention)
    t = np.asarray(t, dtype=float).reshape(-1)
    if t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
        raise ValueError("t: output times must be finite and strictly increasing (>= 2 values)")
    q0 = np.asarray(q0, dtype=float).reshape(-1)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float).reshape(-1)
    for name, v in (("q0", q0), ("qd0", qd0)):
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{name}: expected {n} finite values, got {v}")
    if method not in ("adams", "bdf"):
        raise ValueError(f"method must be 'adams' or 'bdf', got {method!r}")
    if not (rtol > 0 and atol > 0):
        raise ValueError(f"rtol and atol must be > 0, got rtol={rtol}, atol={atol}")
    for ev in events:
        if ev not in EVENTS:
            raise ValueError(f"events: unknown event {ev!r}; known: {sorted(EVENTS)}")
    inp = as_input(torque, n)

    knots = inp.knots()
    knots = knots[(knots > t[0]) & (knots < t[-1])]
    bounds = np.concatenate([[t[0]], knots, [t[-1]]])
    grid = np.union1d(t, knots)
    out_idx = np.searchsorted(grid, t)
    if isinstance(inp, TimeFunction):
        AB = np.zeros((2 * n, bounds.size - 1))
    else:
        AB = np.vstack(inp.affine(0.5 * (bounds[1:] + bounds[:-1])))
    p = chain.param_vector()
    tol = (rtol, atol, method, max_num_steps)

    def run(x_start, t_start, h, ab, s_grid):
        F = _integrator(inp, n, convention, s_grid, *tol)
        try:
            return np.asarray(F(x0=x_start, p=np.concatenate([p, [t_start, h], ab]))["xf"])
        except RuntimeError as exc:
            raise RuntimeError(f"CVODES failed to integrate from t = {t_start} s ({exc}); "
                               "try a looser rtol/atol or a larger max_num_steps") from exc

    # one CVODES run per input segment (restarted at every knot), outputs on the grid
    X = np.empty((2 * n + 1, grid.size))
    X[:, 0] = np.concatenate([q0, qd0, [0.0]])
    seg_of = np.zeros(grid.size - 1, dtype=int)  # input segment of each grid interval
    for j in range(bounds.size - 1):
        i0, i1 = np.searchsorted(grid, bounds[j]), np.searchsorted(grid, bounds[j + 1])
        h = bounds[j + 1] - bounds[j]
        s_grid = tuple(np.round((grid[i0 + 1:i1 + 1] - bounds[j]) / h, 13))
        X[:, i0 + 1:i1 + 1] = run(X[:, i0], bounds[j], h, AB[:, j], s_grid)
        seg_of[i0:i1] = j

    def step_to(k, h):
        """State after integrating grid interval k for h seconds."""
        return run(X[:, k], grid[k], h, AB[:, seg_of[k]], (1.0,))[:, -1]

    # -- events ---------------------------------------------------------
    found = {}
    m = grid.size - 1
    U = AB[:, seg_of]
    P = np.repeat(p[:, None], m, 1)
    for ev in events:
        fun = _event_function(n, convention, ev, inp if isinstance(inp, TimeFunction) else None)
        direction = EVENTS[ev][1]
        mapped = fun.map(m)
        gl = np.asarray(mapped(X[:, :-1], U, grid[None, :-1], P)[0]).ravel()
        gr = np.asarray(mapped(X[:, 1:], U, grid[None, 1:], P)[0]).ravel()
        cross = (gl * gr < 0) | ((gr == 0) & (gl != 0))
        if direction > 0:
            cross &= gr > gl
        elif direction < 0:
            cross &= gr < gl
        found[ev] = np.array([_refine(fun, step_to, grid, U[:, k], p, k, gl[k], gr[k])
                              for k in np.flatnonzero(cross)])

    tau_in = _torque_samples(inp, t)
    traj = Trajectory.from_states(chain, t, X[:n, out_idx].T, X[n:2 * n, out_idx].T,
                                  to_joint(tau_in, convention), work=X[2 * n, out_idx],
                                  convention=convention)
    res = SimulationResult(**traj.__dict__, events=found, settings={
        "integrator": "cvodes", "method": method, "rtol": rtol, "atol": atol,
        "max_num_steps": max_num_steps, "input": type(inp).__name__, "convention": convention,
        "event_tolerance_s": _EVENT_TOL,
    })

    res._dense = dict(grid=grid, X=X, AB=AB, seg_of=seg_of, p=p, inp=inp, convention=convention,
                      tol=tol)
    return res


def _torque_samples(inp, t):
    """Torque values at the output times (the value after a jump at a knot)."""
    if isinstance(inp, Piecewise):
        a, b = inp.affine(t)
        return (a + b * t[None, :]).T
    return inp(t)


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
