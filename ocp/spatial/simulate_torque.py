"""Forward simulation of a spatial chain under a state-dependent torque model (CVODES).

:func:`ocp.spatial.simulate.simulate_spatial` integrates joint torques that are constant on
each interval. A torque model of the pitch's hook (:class:`~ocp.spatial.torque.TorqueModel`,
e.g. :class:`~ocp.spatial.muscle_torque.MuscleTorque`) gives ``tau(u, q, q', params)``: here
the *controls* ``u`` are constant on each interval and the torque is evaluated inside the
ODE at the current state,

    q'' = M(q)^-1 (tau(u_k, q, q', params) - c(q, q') - G(q)),   t in [breaks[k], breaks[k+1]),

which is the system the pitch NLP collocates (its residuals evaluate ``tau`` at every
collocation root). A model with actuator states ``a`` (e.g. activations,
:meth:`~ocp.spatial.torque.TorqueModel.n_states`) has them integrated too,
``a' = state_rate(u_k, a, params)`` and ``tau = actuator_torque(u_k, a, q, q', params)``
(:func:`simulate_torque_states` returns them). One CVODES integrator per (structure,
torque model, grid, tolerance), in normalised time with the interval's duration a parameter, as in
:mod:`ocp.spatial.simulate` (the same method and options).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.errors import FieldError
from ocp.model.spatial import SpatialChain
from ocp.model.spatial_dynamics import spatial_symbolic
from ocp.spatial.simulate import (
    CVODES_OPTIONS,
    DEFAULT_TOL,
    SpatialTrajectory,
    check_breaks,
    check_grid_options,
    check_start,
    step_intervals,
)
from ocp.spatial.torque import TorqueModel

__all__ = ["simulate_torque_model", "simulate_torque_states"]

_MODELS: dict = {}


@lru_cache(maxsize=16)
def _integrator(structure: tuple, key: str, per_interval: int, tol: float) -> ca.Function:
    """CVODES over one interval in normalised time: ``p = (u, h, chain params, torque params)``."""
    torque = _MODELS[key]
    sym = spatial_symbolic(structure)
    nq = sym.nq
    nu, ntp, n_par = torque.n_controls(nq), torque.n_params(nq), sym.forward.size1_in(3)
    na = torque.n_states(nq)
    X = ca.SX if sym.forward.is_a("SXFunction") else ca.MX
    x = X.sym("x", 2 * nq + na)
    p = X.sym("p", nu + 1 + n_par + ntp)
    u, h, par, tp = p[:nu], p[nu], p[nu + 1:nu + 1 + n_par], p[nu + 1 + n_par:]
    q, qd = x[:nq], x[nq:2 * nq]
    if na:
        tau, a_dot = torque.state_function(nq)(u, x[2 * nq:], q, qd, tp)
        ode = h * ca.vertcat(qd, sym.forward(q, qd, tau, par), a_dot)
    else:
        tau = torque.function(nq)(u, q, qd, tp)
        ode = h * ca.vertcat(qd, sym.forward(q, qd, tau, par))
    grid = np.linspace(0.0, 1.0, per_interval + 1)[1:]
    return ca.integrator(f"spatial_interval_{key}", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, grid,
                         {"reltol": tol, "abstol": tol, **CVODES_OPTIONS})


def simulate_torque_model(chain: SpatialChain, breaks, u, q0, torque: TorqueModel, params, qd0=None, *,
                          per_interval: int = 10, tol: float = DEFAULT_TOL, a0=None) -> SpatialTrajectory:
    """Simulate ``chain`` from ``(q0, qd0)`` under piecewise-constant controls of ``torque``.

    Parameters
    ----------
    chain : SpatialChain
    breaks : array_like (K + 1,), s
        Strictly increasing times; the controls are constant on ``[breaks[k], breaks[k+1])``.
    u : array_like (K, nu)
        The torque model's controls per interval (``nu = torque.n_controls(nq)``; for
        :class:`~ocp.spatial.muscle_torque.MuscleTorque` activations in [0, 1]).
    q0 : array_like (nq,), rad
    torque : TorqueModel
        ``tau(u, q, q', params)``, N m, evaluated inside the ODE.
    params : array_like (torque.n_params(nq),)
        The model's parameters (e.g. ``torque.params(problem)``).
    qd0 : array_like (nq,), rad/s, optional
        Default at rest.
    per_interval : int
        Output points per interval (>= 1).
    tol : float
        CVODES reltol = abstol (> 0).
    a0 : array_like (torque.n_states(nq),), optional
        The actuator states at the start (e.g. activations, in their units); default 0 (for a
        stateless model: None or empty).

    Returns
    -------
    SpatialTrajectory
        Its ``tau`` (N m) is the model's torque at each output state (at a break: with the
        next interval's controls; at the final time: the last interval's).

    Raises
    ------
    FieldError
        A field of the wrong shape or not finite, naming it; ``torque`` not a TorqueModel.
    RuntimeError
        If CVODES fails.
    """
    return simulate_torque_states(chain, breaks, u, q0, torque, params, qd0, per_interval=per_interval, tol=tol,
                                  a0=a0)[0]


def simulate_torque_states(chain: SpatialChain, breaks, u, q0, torque: TorqueModel, params, qd0=None, *,
                           per_interval: int = 10, tol: float = DEFAULT_TOL, a0=None):
    """:func:`simulate_torque_model` and the actuator states: returns ``(trajectory, A)`` with
    ``A`` (n_points, na) the states at the trajectory's times (na = 0 columns when none)."""
    if not isinstance(chain, SpatialChain):
        raise FieldError("chain", f"chain must be a SpatialChain, got {type(chain).__name__}")
    if not isinstance(torque, TorqueModel):
        raise FieldError("torque", f"torque must be a TorqueModel, got {type(torque).__name__}")
    nq = chain.nq
    nu, ntp = torque.n_controls(nq), torque.n_params(nq)
    tb = check_breaks(breaks)
    K = tb.size - 1
    U = np.asarray(u, dtype=float)
    if U.shape != (K, nu) or not np.all(np.isfinite(U)):
        raise FieldError("u", f"u must be finite, shape ({K}, {nu}) (one row of controls per interval of "
                         f"breaks), got shape {U.shape}")
    tp = np.asarray(params, dtype=float).ravel()
    if tp.shape != (ntp,) or not np.all(np.isfinite(tp)):
        raise FieldError("params", f"params must be {ntp} finite numbers (the torque model's parameters), "
                         f"got shape {tp.shape}")
    na = torque.n_states(nq)
    x_mech = check_start(chain, q0, qd0)
    a_start = np.asarray(np.zeros(na) if a0 is None else a0, dtype=float).reshape(-1)
    if a_start.shape != (na,) or not np.all(np.isfinite(a_start)):
        raise FieldError("a0", f"a0 must be {na} finite numbers (the torque model's actuator states), "
                         f"got shape {a_start.shape}")
    check_grid_options(per_interval, tol)
    _MODELS.setdefault(torque.key, torque)
    F = _integrator(tuple(chain.structure), torque.key, int(per_interval), float(tol))
    t, X, Uo = step_intervals(F, np.concatenate([x_mech, a_start]), U, tb, per_interval,
                              np.concatenate([chain.param_vector(), tp]))
    q, qd, A = X[:, :nq], X[:, nq:2 * nq], X[:, 2 * nq:]
    if na:
        tau = np.asarray(torque.state_function(nq).map(X.shape[0])(Uo.T, A.T, q.T, qd.T, tp)[0]).T
    else:
        tau = np.asarray(torque.function(nq).map(X.shape[0])(Uo.T, q.T, qd.T, tp)).T
    return SpatialTrajectory(t, q, qd, tau, chain), A
