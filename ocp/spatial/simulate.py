"""Forward simulation of a spatial chain under piecewise-constant joint torques (CVODES).

The state is ``x = (q, q')`` (the joint rotations of :mod:`ocp.model.spatial`, rad, and
their rates, rad/s); the ODE is ``q'' = M^-1 (tau - c - G)`` from
:func:`ocp.model.spatial_dynamics.spatial_symbolic`. The torques ``tau`` (N m, about the
rotation axes) are constant on each interval of a time grid ``breaks``; the integration
restarts at every break (the right-hand side is discontinuous there). One CVODES
integrator per structure, in normalised time ``s`` in [0, 1] with the interval's duration
a parameter, serves every interval and every chain of that structure.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.errors import FieldError
from ocp.model.spatial import SpatialChain
from ocp.model.spatial_dynamics import spatial_symbolic

__all__ = ["SpatialTrajectory", "simulate_spatial", "DEFAULT_TOL"]

#: CVODES relative and absolute tolerance (BDF, Newton): tight, the reference of the
#: collocation checks.
DEFAULT_TOL = 1e-10


@dataclass(frozen=True)
class SpatialTrajectory:
    """A simulated motion of a spatial chain.

    Attributes
    ----------
    t : ndarray (K,), s
        Output times (every break, plus ``per_interval - 1`` points inside each interval).
    q, qd : ndarray (K, nq), rad and rad/s
    tau : ndarray (K, nq), N m
        The torque acting at each output time (at a break: the next interval's; at the
        final time: the last interval's).
    chain : SpatialChain
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    chain: SpatialChain

    def energy(self) -> tuple[np.ndarray, np.ndarray]:
        """Kinetic and potential energy at every output time, J, each (K,)."""
        sym = spatial_symbolic(self.chain.structure)
        T, U = sym.energy.map(len(self.t))(self.q.T, self.qd.T, self.chain.param_vector())
        return np.asarray(T).ravel(), np.asarray(U).ravel()

    def point_velocity(self, name: str = "ball") -> np.ndarray:
        """Ground-frame velocity (K, 3), m/s, of the chain's point mass ``name``."""
        pm = self.chain.point(name)
        sym = spatial_symbolic(self.chain.structure)
        sel = np.zeros(self.chain.n)
        sel[pm.segment] = 1.0
        f = sym.point_kinematics.map(len(self.t))
        _, vel = f(self.q.T, self.qd.T, self.chain.param_vector(), sel, np.asarray(pm.position))
        return np.asarray(vel).T


#: CVODES's method: Adams with functional iteration (a rigid chain under bounded torques is not
#: stiff; no Jacobian is formed). On the 9-rotation pitch it is 7 times faster than BDF with
#: Newton at the same tolerance, and the two agree to 7e-7 rad (measured 2026-12-20).
CVODES_OPTIONS = {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional",
                  "max_num_steps": 200000}


@lru_cache(maxsize=16)
def _integrator(structure: tuple, per_interval: int, tol: float) -> ca.Function:
    """CVODES over one interval in normalised time: ``p = (tau, h, chain params)``; the
    right-hand side in SX (inlined) when the forward dynamics is an SX function."""
    sym = spatial_symbolic(structure)
    nq = sym.nq
    n_par = sym.forward.size1_in(3)
    X = ca.SX if sym.forward.is_a("SXFunction") else ca.MX
    x = X.sym("x", 2 * nq)
    u = X.sym("u", nq + 1 + n_par)
    tau, h, par = u[:nq], u[nq], u[nq + 1:]
    ode = h * ca.vertcat(x[nq:], sym.forward(x[:nq], x[nq:], tau, par))
    grid = np.linspace(0.0, 1.0, per_interval + 1)[1:]
    return ca.integrator("spatial_interval", "cvodes", {"x": x, "p": u, "ode": ode}, 0.0, grid,
                         {"reltol": tol, "abstol": tol, **CVODES_OPTIONS})


def simulate_spatial(chain: SpatialChain, breaks, tau, q0, qd0=None, *, per_interval: int = 10,
                     tol: float = DEFAULT_TOL) -> SpatialTrajectory:
    """Simulate ``chain`` from ``(q0, qd0)`` under piecewise-constant joint torques.

    Parameters
    ----------
    chain : SpatialChain
    breaks : array_like (K + 1,), s
        Strictly increasing times; the torques are constant on ``[breaks[k], breaks[k+1])``.
        Two numbers ``(0, T)`` with one torque row give constant torques.
    tau : array_like (K, nq) or (nq,), N m
        Joint torques about the rotation axes, one row per interval (one row: constant).
    q0 : array_like (nq,), rad
    qd0 : array_like (nq,), rad/s, optional
        Default at rest.
    per_interval : int
        Output points per interval (>= 1).
    tol : float
        CVODES reltol = abstol (> 0).

    Returns
    -------
    SpatialTrajectory

    Raises
    ------
    FieldError
        ``breaks`` not strictly increasing or too short, ``tau``/``q0``/``qd0`` of the wrong
        shape or not finite, ``per_interval`` < 1, ``tol`` not > 0.
    RuntimeError
        If CVODES fails.
    """
    if not isinstance(chain, SpatialChain):
        raise TypeError(f"chain must be a SpatialChain, got {type(chain).__name__}")
    nq = chain.nq
    tb = check_breaks(breaks)
    K = tb.size - 1
    u = np.asarray(tau, dtype=float)
    if u.shape == (nq,):
        u = np.tile(u, (K, 1))
    if u.shape != (K, nq) or not np.all(np.isfinite(u)):
        raise FieldError("tau", f"tau must be finite, shape ({K}, {nq}) (one row per interval of "
                         f"breaks) or ({nq},), got shape {np.shape(tau)}")
    x0 = check_start(chain, q0, qd0)
    check_grid_options(per_interval, tol)
    F = _integrator(chain.structure, int(per_interval), float(tol))
    t, X, us = step_intervals(F, x0, u, tb, per_interval, chain.param_vector())
    return SpatialTrajectory(t, X[:, :nq], X[:, nq:], us, chain)


# -- shared by the torque-model simulation (ocp.spatial.simulate_torque) -------------------
def check_breaks(breaks) -> np.ndarray:
    """``breaks`` as a float array, or a FieldError naming it: >= 2 finite, strictly
    increasing times (s)."""
    tb = np.asarray(breaks, dtype=float).ravel()
    if tb.size < 2 or not np.all(np.isfinite(tb)) or np.any(np.diff(tb) <= 0):
        raise FieldError("breaks", f"breaks must be >= 2 finite, strictly increasing times (s), got {tb}")
    return tb


def check_start(chain: SpatialChain, q0, qd0) -> np.ndarray:
    """The start state ``(q0, qd0)`` (qd0 None: at rest), or a FieldError naming the field."""
    nq, x0 = chain.nq, []
    for name, v in (("q0", q0), ("qd0", np.zeros(nq) if qd0 is None else qd0)):
        a = np.asarray(v, dtype=float)
        if a.shape != (nq,) or not np.all(np.isfinite(a)):
            raise FieldError(name, f"{name} must be {nq} finite numbers (one per coordinate "
                             f"{list(chain.coordinate_names)}), got shape {a.shape}")
        x0.append(a)
    return np.concatenate(x0)


def check_grid_options(per_interval, tol) -> None:
    """A FieldError naming ``per_interval`` (an integer >= 1) or ``tol`` (> 0) when wrong."""
    if isinstance(per_interval, bool) or not isinstance(per_interval, (int, np.integer)) or per_interval < 1:
        raise FieldError("per_interval", f"per_interval must be an integer >= 1, got {per_interval!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise FieldError("tol", f"tol must be > 0, got {tol!r}")


def step_intervals(F: ca.Function, x0, U, tb, per_interval: int, p_tail):
    """Integrate interval by interval with ``F`` (an integrator in normalised time, ``p = (U[k],
    h, p_tail)``), restarting at every break; a Ctrl-C or SIGTERM during CVODES raises as itself
    (:func:`ocp.simulation.interrupt.casadi_call`).

    Returns
    -------
    t : (n,) s, X : (n, nx) states, Us : (n, nu) the controls at each output time (at a break
    the next interval's; at the end the last interval's).
    """
    from ocp.simulation.interrupt import casadi_call

    K = tb.size - 1
    x = np.asarray(x0, float)
    ts, xs, us = [tb[:1]], [x[None, :]], [U[:1]]
    s = np.linspace(0.0, 1.0, per_interval + 1)[1:]
    for k in range(K):
        h = tb[k + 1] - tb[k]
        try:
            out = np.asarray(casadi_call(F, x0=x, p=np.concatenate([U[k], [h], p_tail]))["xf"]).T
        except RuntimeError as exc:
            raise RuntimeError(f"CVODES failed on interval {k} [{tb[k]}, {tb[k + 1]}] s: {exc}") from exc
        ts.append(tb[k] + h * s)
        xs.append(out)
        nxt = np.tile(U[min(k + 1, K - 1)], (per_interval, 1))
        nxt[:-1] = U[k]
        us.append(nxt)
        x = out[-1]
    return np.concatenate(ts), np.vstack(xs), np.vstack(us)
