"""Forward dynamics: integrate the chain with a CasADi (SUNDIALS) integrator.

The ODE is assembled from :func:`ocp.model.dynamics.symbolic_dynamics`; its state
is ``x = (q, q', W)`` where ``W`` is the work of the applied moments, so the
work-energy balance ``E(t) - E(0) = W(t)`` is available as a check of the
integration's accuracy. Events (for instance the first straight-arm instant
``alpha = beta``) are located by a safeguarded Newton iteration on the
integrator's end time, not read off the output grid.

Speed: an integrator is built once per model structure and output grid and reused
(parameter values and the input's coefficients enter as its ``p``); one CVODES run
covers all output times of an input segment; CVODES evaluates the right-hand side and
its Jacobian compiled to C when a compiler is available (:mod:`ocp.codegen`, same
expressions, same numbers); outputs are computed in batches and exchanged with CasADi
as numpy buffers.
"""

from __future__ import annotations

import dataclasses
import numbers
import signal
import threading
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.codegen import Evaluator, compilation_enabled, compile_functions
from ocp.model import Chain
from ocp.model.conventions import check_convention, joint_matrix, joint_names, to_joint
from ocp.model.dynamics import symbolic_dynamics
from ocp.simulate.inputs import Constant, Piecewise, TimeFunction, as_input
from ocp.simulate.trajectory import Trajectory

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


@dataclass(frozen=True)
class _Model:
    """What the ODE depends on besides parameter values (hashable: a cache key).

    ``actuators``: None (the inputs are torques in ``convention``) or an
    :class:`~ocp.actuators.ArmActuators` (the inputs are its controls, its activation
    states join the state). ``locked``: per joint, whether it is held at its current
    angle on this input segment (the motion is then projected on the free joints).
    """

    n: int
    convention: str = "joint"
    actuators: object = None
    locked: tuple = ()

    @property
    def ns(self) -> int:
        return 0 if self.actuators is None else self.actuators.n_states

    @property
    def nu(self) -> int:
        return self.n if self.actuators is None else self.actuators.n_controls

    @property
    def n_params(self) -> int:
        return 4 * self.n + 1 + (0 if self.actuators is None else self.actuators.n_params)

    @property
    def nx(self) -> int:
        return 2 * self.n + self.ns + 1  # (q, q', activations, work)

    def unlocked(self) -> "_Model":
        return _Model(self.n, self.convention, self.actuators, ())


def _tau_expression(inp, ab, t, nu):
    """Input expression: ``a + b t`` from parameters, or the TimeFunction's ``f(t)``."""
    if isinstance(inp, TimeFunction):
        return inp.expression(t, nu)
    return ab[:nu] + ab[nu:] * t


@lru_cache(maxsize=64)
def _symbols(model: _Model):
    return (ca.SX.sym("x", model.nx), ca.SX.sym("u", 2 * model.nu), ca.SX.sym("t"),
            ca.SX.sym("p", model.n_params))


def _rhs(model: _Model, x, inp_value, p):
    """``(x', tau_net)``: the state derivative and the net joint torques (N m; at a locked
    joint the torque that holds it), for input value ``inp_value``."""
    n, ns = model.n, model.ns
    sym = symbolic_dynamics(n)
    q, qd, xa = x[:n], x[n:2 * n], x[2 * n:2 * n + ns]
    pc = p[:4 * n + 1]
    J = ca.DM(joint_matrix(n))
    if model.actuators is None:
        A = joint_matrix(n) if model.convention == "joint" else np.eye(n)
        Q = ca.mtimes(ca.DM(A), inp_value)
        xa_dot = ca.SX(0, 1)
    else:
        act, pa = model.actuators, p[4 * n + 1:]
        Q = act.generalised_forces(xa, inp_value, q, qd, pa)
        xa_dot = act.state_derivative(xa, inp_value, pa)
    if any(model.locked):
        M = sym.mass_matrix(q, pc)
        c, G = sym.bias(q, qd, pc)
        D_inv = np.linalg.inv(np.eye(n) - np.eye(n, k=-1))  # q = D^-1 theta
        free = [j for j in range(n) if not model.locked[j]]
        A = ca.DM(D_inv[:, free])
        qdd = ca.mtimes(A, ca.solve(ca.mtimes([A.T, M, A]), ca.mtimes(A.T, Q - c - G)))
        tau_net = ca.solve(J, ca.mtimes(M, qdd) + c + G)  # Q = J tau
    else:
        qdd = sym.forward(q, qd, Q, pc)
        tau_net = ca.solve(J, Q)
    return ca.vertcat(qd, qdd, xa_dot, ca.dot(Q, qd)), tau_net


def _xdot(model: _Model, x, inp_value, p):
    return _rhs(model, x, inp_value, p)[0]


@lru_cache(maxsize=64)
def _net_torque_function(model: _Model, time_function=None) -> ca.Function:
    """``(x, u_affine, t, p) -> tau_net`` (n,), N m."""
    x, ab, t, p = _symbols(model)
    val = (time_function.expression(t, model.nu) if time_function is not None
           else ab[:model.nu] + ab[model.nu:] * t)
    return ca.Function("net_torque", [x, ab, t, p], [_rhs(model, x, val, p)[1]])


def _segment_dae(inp, model: _Model):
    """ODE in normalised time s in [0, 1] on one input segment, t = t0 + h s.

    Parameters of the DAE: ``(p_model, t0, h, a, b)``; the input is ``a + b t``
    (or the TimeFunction's ``f(t)``), smooth within the segment, so CVODES is
    restarted at every knot where the input may jump (and where a joint is released).
    """
    x, ab, s, p = _symbols(model)
    t0h = ca.SX.sym("t0h", 2)
    t = t0h[0] + t0h[1] * s
    f = t0h[1] * _xdot(model, x, _tau_expression(inp, ab, t, model.nu), p)
    return {"x": x, "t": s, "p": ca.vertcat(p, t0h, ab), "ode": f}


def _integrator_options(rtol, atol, method, max_num_steps):
    return {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps,
            "linear_multistep_method": method}


@lru_cache(maxsize=64)
def _affine_dae(model: _Model):
    """The segment ODE of an affine input (its coefficients are parameters), built once."""
    return _segment_dae(Constant(np.zeros(model.nu)), model)


_ORACLES: dict = {}  # model -> compiled DAE (failures are not kept: they may be retried)


def _compiled_oracle(model: _Model):
    """The affine segment ODE as a compiled function, or None (compilation unavailable).

    CVODES evaluates the functions CasADi derives from the DAE (``daeF`` the right-hand
    side, ``jacF`` its Jacobian for the Newton iteration, ...). They are taken from an
    interpreted integrator, compiled into one library with the DAE itself, and the DAE is
    returned as a :func:`casadi.external`: an integrator built on it finds the compiled
    ``daeF``/``jacF`` in the library by name (``External.factory``), so it runs the same
    expression graphs as the interpreted one, compiled. The library depends on the
    model's structure only (parameter values go in as ``p``); it is cached on disk.
    """
    if model in _ORACLES:
        return _ORACLES[model]
    if not compilation_enabled():
        return None
    try:
        ref = ca.integrator("segment", "cvodes", _affine_dae(model), 0.0, [1.0], {})
        names = list(ref.get_function())
        funs = [ref.get_function(nm) for nm in names]
    except RuntimeError:
        return None
    if "dae" not in names:
        return None
    compiled = compile_functions(funs, stem=f"ocp_segment_n{model.n}")
    if compiled is None:
        return None
    _ORACLES[model] = compiled[names.index("dae")]
    return _ORACLES[model]


@lru_cache(maxsize=256)
def _affine_integrator(model, s_bytes, rtol, atol, method, max_num_steps, compiled=False):
    """Cached on the output grid's bytes (hashing and comparing a long tuple of floats
    at every call would cost more than a short integration)."""
    opts = _integrator_options(rtol, atol, method, max_num_steps)
    s_grid = np.frombuffer(s_bytes).tolist()
    oracle = _compiled_oracle(model) if compiled else None
    if oracle is not None:
        try:
            return Evaluator(ca.integrator("segment", "cvodes", oracle, 0.0, s_grid, opts), (0,)), True
        except RuntimeError:
            pass  # an option the compiled library cannot serve: fall back to the SX DAE
    return Evaluator(ca.integrator("segment", "cvodes", _affine_dae(model), 0.0, s_grid, opts), (0,)), False


def _integrator(inp, model, s_grid, rtol, atol, method, max_num_steps, compiled=False):
    """``(integrator, is_compiled)``: the segment integrator with outputs at ``s_grid``
    (an :class:`~ocp.codegen.Evaluator` of its ``xf``).

    Cached for affine inputs (and compiled when ``compiled`` and a compiler is
    available); built afresh, interpreted, for a TimeFunction (whose expression is
    arbitrary, so a compile would rarely be reused).
    """
    s_grid = np.asarray(s_grid, dtype=float)
    if not isinstance(inp, TimeFunction):
        return _affine_integrator(model, s_grid.tobytes(), rtol, atol, method, max_num_steps, compiled)
    return Evaluator(ca.integrator("segment", "cvodes", _segment_dae(inp, model), 0.0, s_grid.tolist(),
                                   _integrator_options(rtol, atol, method, max_num_steps)), (0,)), False


@lru_cache(maxsize=None)
def _event_function(model, name, time_function=None):
    """Event value ``g`` and its time derivative, as a function of ``(x, u, t, p)``.

    ``time_function`` is the TimeFunction input, if any (its ``f(t)`` then
    replaces the affine ``u``).
    """
    g_of, _ = EVENTS[name]
    x, u, t, p = _symbols(model)
    n = model.n
    val = (time_function.expression(t, model.nu) if time_function is not None
           else u[:model.nu] + u[model.nu:] * t)
    xdot = _xdot(model, x, val, p)
    q, qd, qdd = x[:n], x[n:2 * n], xdot[n:2 * n]
    g = g_of(q, qd, qdd, p[:4 * n + 1])
    gdot = ca.jtimes(g, x, xdot) + ca.jacobian(g, t)
    return ca.Function(f"event_{name}", [x, u, t, p], [g, gdot])


@lru_cache(maxsize=128)
def _mapped_net_torque(model, time_function, size):
    """The net joint torques of :func:`_net_torque_function` over ``size`` samples (p shared)."""
    fun = _net_torque_function(model, time_function)
    return Evaluator(fun.map(f"net_torque_map{size}", "serial", size, [3], []), (0,))


@lru_cache(maxsize=128)
def _mapped_event(model, name, time_function, size):
    """The event value ``g`` of :func:`_event_function` over ``size`` samples (p shared)."""
    fun = _event_function(model, name, time_function)
    return Evaluator(fun.map(f"event_{name}_map{size}", "serial", size, [3], []), (0,))


class _Interruptible:
    """Context in which a Ctrl-C (or SIGTERM) inside CasADi surfaces as its own exception.

    On SIGINT, CasADi's interrupt check (``PyErr_CheckSignals`` from inside the
    integrator) runs Python's handler, whose ``KeyboardInterrupt`` CasADi catches
    as a C++ ``KeyboardInterruptException``: CVODES's right-hand side then fails,
    the traceback is lost, and the call raises a plain ``RuntimeError``
    (``CVode returned "CV_RHSFUNC_FAIL"``, with "rhs failed: KeyboardInterrupt"
    printed to stderr; ``CV_LSETUP_FAIL`` when it happens in the Jacobian). A Python
    SIGTERM handler that raises (a study's clean shutdown) meets the same fate. In the
    main thread this context wraps the current Python-level SIGINT and SIGTERM handlers
    to record the exception they raise, and :meth:`reraise` (or leaving the context
    with a ``RuntimeError``) raises that exception instead. Ignored or default (C-level)
    handlers are left alone.
    """

    _SIGNALS = tuple(getattr(signal, nm) for nm in ("SIGINT", "SIGTERM") if hasattr(signal, nm))

    def __init__(self):
        self.caught: BaseException | None = None
        self._previous: dict = {}

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self  # signals are delivered to the main thread only
        for sig in self._SIGNALS:
            previous = signal.getsignal(sig)
            if callable(previous):
                signal.signal(sig, self._wrap(previous))
                self._previous[sig] = previous
        return self

    def _wrap(self, previous):
        def handler(signum, frame):
            try:
                previous(signum, frame)
            except BaseException as exc:
                self.caught = exc
                raise

        return handler

    def reraise(self):
        """Raise the recorded interrupt, if any (call from an ``except RuntimeError``)."""
        if self.caught is not None:
            raise self.caught.with_traceback(None) from None

    def __exit__(self, exc_type, exc, tb):
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous = {}
        if exc_type is not None and issubclass(exc_type, RuntimeError):
            self.reraise()
        return False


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


@dataclass(repr=False)
class SimulationResult(Trajectory):
    """A forward simulation: the :class:`~ocp.simulate.trajectory.Trajectory` plus events.

    Attributes
    ----------
    events : dict of str -> ndarray, s
        Times of each requested event, located to ``1e-12`` s in the
        integrator's own solution, and ``release_<joint>`` for each joint released
        from a lock during the run.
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

    def __repr__(self) -> str:
        ev = ", ".join(f"{k}: {len(v)}" + (f" (first {v[0]:.6g} s)" if len(v) else "")
                       for k, v in self.events.items())
        return (f"SimulationResult(n_t={self.t.size}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, "
                f"segments={self.chain.n}, convention={self.convention!r}"
                + (f", events={{{ev}}}" if ev else "") + ")")

    def state_at(self, time: float) -> np.ndarray:
        """State ``(q, q')`` at ``time`` (s), integrated from the nearest grid point
        before it with the run's own integrator and tolerances, shape (2 n,)."""
        d = self._dense
        grid = d["grid"]
        time = float(time)
        if not grid[0] <= time <= grid[-1]:
            raise ValueError(f"time {time} s is outside the simulated span [{grid[0]}, {grid[-1]}]")
        k = min(int(np.searchsorted(grid, time, side="right")) - 1, grid.size - 2)
        j = d["seg_of"][k]
        with _Interruptible():
            F, _ = _integrator(d["inp"], d["models"][j], (1.0,), *d["tol"], d["compiled"])
            x = F({F.index_in("x0"): d["X"][:, k],
                   F.index_in("p"): np.concatenate([d["p"], [grid[k], time - grid[k]], d["AB"][:, j]])})[0]
        return x.ravel()[:2 * self.chain.n]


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
    actuators=None,
    a0=None,
    locked=None,
    compiled=None,
) -> SimulationResult:
    """Integrate the chain's forward dynamics with CVODES.

    Parameters
    ----------
    chain : Chain
    t : array_like, shape (n_t,), s
        Output times, 1-D, finite and strictly increasing; integration starts at
        ``t[0]``.
    torque : array_like, Constant, Piecewise, TimeFunction or callable
        Torques in ``convention``, N m:

        * shape (n,): constant;
        * shape (n_t, n): samples at the output times ``t``, linearly
          interpolated between them (the same as
          ``Piecewise(t, torque, "linear")``; CVODES restarts at every sample);
        * :class:`~ocp.simulate.inputs.Piecewise`: samples at other knots, zero-order
          hold or linear (knots added to the integration grid so jumps are exact);
        * a callable ``f(t)`` (or :class:`~ocp.simulate.inputs.TimeFunction`): called once
          with a CasADi symbol and built into the ODE exactly; it may use
          arithmetic, numpy ufuncs (``np.sin``, ``np.where``, ...) or CasADi
          functions, and return n values (list, tuple, array or SX vector).
          Branch with ``casadi.if_else`` or ``np.where``, not ``if t < ...``.

        Any other array shape raises a ValueError.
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
        CVODES relative and absolute tolerances, finite and > 0.
    method : {"adams", "bdf"}
        CVODES linear multistep method (Adams suits this non-stiff problem).
    max_num_steps : int
        CVODES step limit between output times, >= 1.
    actuators : ocp.actuators.ArmActuators, optional
        Muscle-like (or ideal) actuators of every joint. ``torque`` then holds their
        *controls* (``actuators.control_names``: activations or excitations in [0, 1],
        ideal torques in N m) in any of the forms above, and the joint torques come
        from the same ``casadi.Function`` the optimiser uses.
    a0 : array_like, shape (actuators.n_states,), optional
        Initial activations of the actuators with activation dynamics (default their
        lower bounds).
    locked : mapping joint name -> float, optional, s
        Joints held at their initial angle until the given release time, then free
        (the "delay" strategy of throwing models): for instance ``{"elbow": 0.12}``.
        While a joint is locked the motion is projected on the free joints; the
        trajectory's torque of that joint is then the net torque that holds it.
        Locked joints must start at rest relative to their proximal segment.
    compiled : bool, optional
        Whether CVODES may evaluate the right-hand side and its Jacobian as C code
        compiled once per model structure (:mod:`ocp.codegen`; cached on disk). Default
        (None): when a C compiler is found and ``OCP_COMPILE`` is not ``0``. ``False``
        always uses CasADi's interpreter. The compiled functions are generated from the
        same expressions, so the results agree to rounding; ``settings["compiled"]``
        says which was used. Inputs given as functions of time are not compiled.

    Returns
    -------
    SimulationResult
        Trajectory on ``t`` with joint torques, energies, exact work, events.

    Raises
    ------
    ValueError, TypeError
        At once, before integrating, for a malformed argument; the message
        names it (``t``, ``torque``, ``q0``, ...).
    RuntimeError
        If CVODES fails (tolerances too tight, step limit reached, ...).
    KeyboardInterrupt
        On Ctrl-C (SIGINT) during the integration.
    """
    if not isinstance(chain, Chain):
        raise TypeError(f"chain: expected an ocp.model.Chain, got {type(chain).__name__}")
    n = chain.n
    check_convention(convention)
    t = _output_times(t)
    q0 = _vector("q0", q0, n)
    qd0 = np.zeros(n) if qd0 is None else _vector("qd0", qd0, n)
    if method not in ("adams", "bdf"):
        raise ValueError(f"method: must be 'adams' or 'bdf', got {method!r}")
    rtol, atol = _tolerance("rtol", rtol), _tolerance("atol", atol)
    max_num_steps = _step_limit(max_num_steps)
    events = _event_names(events)
    if compiled is not None and not isinstance(compiled, (bool, np.bool_)):
        raise TypeError(f"compiled: expected True, False or None, got {compiled!r}")
    compiled = compilation_enabled() if compiled is None else bool(compiled)
    if actuators is not None:
        from ocp.actuators import ArmActuators

        if not isinstance(actuators, ArmActuators):
            raise TypeError(f"actuators: expected an ocp.actuators.ArmActuators, got "
                            f"{type(actuators).__name__}")
        actuators.check_chain(chain)
        if convention != "joint":
            raise ValueError("convention: actuators produce joint torques; use convention='joint'")
        a0 = actuators.initial_state(a0)
    elif a0 is not None:
        raise ValueError("a0: initial activations need actuators=...")
    nu = n if actuators is None else actuators.n_controls
    inp = as_input(torque, nu, t=t)
    tau_in = _torque_samples(inp, t)
    if not np.all(np.isfinite(tau_in)):
        k = int(np.flatnonzero(~np.all(np.isfinite(tau_in), axis=1))[0])
        raise ValueError(f"torque: the function is not finite at t = {t[k]} s "
                         f"(values {tau_in[k].tolist()})")
    release = _locks(locked, n, qd0, t)
    model = _Model(n, convention, actuators, ())
    with _Interruptible() as interrupt:
        return _integrate(chain, t, inp, tau_in, q0, qd0, model, events,
                          (rtol, atol, method, max_num_steps), interrupt,
                          np.zeros(0) if a0 is None else a0, release, compiled)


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


def _integrate(chain, t, inp, tau_in, q0, qd0, model, events, tol, interrupt, a0, release,
               compiled=False):
    """The body of :func:`simulate`, on validated arguments."""
    n, nu = model.n, model.nu
    rtol, atol, method, max_num_steps = tol
    knots = np.union1d(inp.knots(), release)
    knots = knots[(knots > t[0]) & (knots < t[-1])]
    bounds = np.concatenate([[t[0]], knots, [t[-1]]])
    grid = np.union1d(t, knots) if knots.size else t
    out_idx = np.searchsorted(grid, t)
    if isinstance(inp, TimeFunction):
        AB = np.zeros((2 * nu, bounds.size - 1))
    else:
        AB = np.vstack(inp.affine(0.5 * (bounds[1:] + bounds[:-1])))
    p = chain.param_vector()
    if model.actuators is not None:
        p = np.concatenate([p, model.actuators.default_params()])
    # the model of each input segment: which joints are still locked there
    models = [dataclasses.replace(model, locked=tuple(bool(r > b0) for r in release))
              if np.any(release > b0) else model for b0 in bounds[:-1]]

    used = set()  # whether each integrator run was compiled

    def run(j, x_start, t_start, h, ab, s_grid):
        F, is_compiled = _integrator(inp, models[j], s_grid, *tol, compiled)
        used.add(is_compiled)
        try:
            return F({F.index_in("x0"): x_start, F.index_in("p"): np.concatenate([p, [t_start, h], ab])})[0]
        except RuntimeError as exc:
            interrupt.reraise()  # Ctrl-C inside CVODES: KeyboardInterrupt, not a CVODES failure
            raise RuntimeError(f"CVODES failed to integrate from t = {t_start} s ({exc}); "
                               "try a looser rtol/atol or a larger max_num_steps") from exc

    # one CVODES run per input segment (restarted at every knot), outputs on the grid
    X = np.empty((model.nx, grid.size))
    X[:, 0] = np.concatenate([q0, qd0, a0, [0.0]])
    seg_of = np.zeros(grid.size - 1, dtype=int)  # input segment of each grid interval
    for j in range(bounds.size - 1):
        i0, i1 = np.searchsorted(grid, bounds[j]), np.searchsorted(grid, bounds[j + 1])
        h = bounds[j + 1] - bounds[j]
        s_grid = np.round((grid[i0 + 1:i1 + 1] - bounds[j]) / h, 13)
        X[:, i0 + 1:i1 + 1] = run(j, X[:, i0], bounds[j], h, AB[:, j], s_grid)
        seg_of[i0:i1] = j

    def step_to(k, h):
        """State after integrating grid interval k for h seconds."""
        j = seg_of[k]
        return run(j, X[:, k], grid[k], h, AB[:, j], (1.0,))[:, -1]

    # -- events ---------------------------------------------------------
    found = {}
    m = grid.size - 1
    tf = inp if isinstance(inp, TimeFunction) else None
    distinct = list(dict.fromkeys(models))  # the segments' models, each once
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

    for nm, r in zip(joint_names(n), release):  # release of a locked joint: an event too
        if t[0] < r <= t[-1]:
            found[f"release_{nm}"] = np.array([float(r)])
    extra = {}
    if model.actuators is None and not any(m_.locked for m_ in models):
        tau_out = to_joint(tau_in, model.convention)
    else:
        # net joint torques at the output times, on the segment that starts there
        seg_out = np.minimum(np.searchsorted(bounds, t, side="right") - 1, bounds.size - 2)
        tau_out = np.empty((t.size, n))
        seg_model = np.array([distinct.index(mod) for mod in models])[seg_out]
        for i, mod in enumerate(distinct):
            idx = np.flatnonzero(seg_model == i)
            if idx.size:
                f = _mapped_net_torque(mod, tf, idx.size)
                tau_out[idx] = f({0: X[:, out_idx[idx]].T, 1: AB[:, seg_out[idx]].T, 2: t[idx], 3: p})[0].T
        if model.actuators is not None:
            act = model.actuators
            extra = {nm: tau_in[:, i] for i, nm in enumerate(act.control_names)}
            extra.update({nm: X[2 * n + i, out_idx] for i, nm in enumerate(act.state_names)})
    traj = Trajectory.from_states(chain, t, X[:n, out_idx].T, X[n:2 * n, out_idx].T,
                                  tau_out, work=X[-1, out_idx], convention=model.convention,
                                  extra=extra, compiled=None if compiled else False)
    res = SimulationResult(**traj.__dict__, events=found, settings={
        "integrator": "cvodes", "method": method, "rtol": rtol, "atol": atol,
        "max_num_steps": max_num_steps, "input": type(inp).__name__,
        "convention": model.convention,
        "event_tolerance_s": _EVENT_TOL,
        "actuators": None if model.actuators is None else model.actuators.to_dict(),
        "locked_until_s": {nm: float(r) for nm, r in zip(joint_names(n), release) if r > t[0]},
        "compiled": used == {True},
    })

    res._dense = dict(grid=grid, X=X, AB=AB, seg_of=seg_of, p=p, inp=inp, models=models, tol=tol,
                      compiled=compiled)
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
