"""A dynamically feasible first guess of the pitch: a proximal-to-distal motion tracked under CVODES.

The planned motion takes every rotation from the start posture to the problem's
``release_guess`` posture along ``s^3`` (at rest at its start, its fastest at
release) in its own window ``s`` of normalised time: rotation ``i`` of
``nq`` starts at ``LEAD * i / (nq - 1)`` of the release time and ends at it, so the
pelvis starts first and the wrist last (a proximal-to-distal sequence). On each control
interval the torques are the computed-torque law at the interval's start state,

    tau = ID(q, q', q''_plan + KP (q_plan - q) + KD (q'_plan - q'))

clipped to ``[-tau_max, tau_max]`` and held constant over the interval (as the NLP's
controls are); CVODES integrates the chain under them (tolerance 1e-8) and gives the
node states at the Radau points. So the guess satisfies the dynamics with the NLP's
own torque bounds up to the integration and collocation error; only its states may
leave the ranges of motion (they are clipped into the bounds by the solve).

:func:`dual_start` starts a solve's multipliers from another solve's (a warm start of the
dual variables, e.g. the second stage of ``ocp.tasks.pitching_study.solve_pitch`` from the
first's).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.errors import FieldError
from ocp.spatial.rnea import rnea

__all__ = ["planned_guess", "tracked_guess", "state_guess", "guess_from_stateless", "dual_start", "LEAD", "KP",
           "KD"]

#: Fraction of the release time by which the first rotation's motion leads the last's.
LEAD = 0.5
#: Tracking gains of the computed-torque law, 1/s^2 and 1/s (a critically damped
#: 10 Hz error dynamics: KP = (2 pi 10)^2, KD = 2 (2 pi 10)).
KP, KD = (2 * np.pi * 10.0) ** 2, 2 * (2 * np.pi * 10.0)


def _plan(start, end, t, T, nq):
    """Planned angles, rates and accelerations at times ``t`` (each (len(t), nq))."""
    t0 = LEAD * T * np.arange(nq) / max(nq - 1, 1)
    dur = T - t0
    s = np.clip((np.asarray(t)[:, None] - t0) / dur, 0.0, 1.0)
    inside = (s > 0) & (s < 1)
    step = s ** 3
    ds = 3 * s ** 2 / dur * (s > 0)
    dds = 6 * s / dur ** 2 * inside
    delta = end - start
    return start + step * delta, ds * delta, dds * delta


@lru_cache(maxsize=8)
def _forward(structure: tuple) -> ca.Function:
    """``q'' = M^-1 (tau - ID(q, q', 0))`` with ``M = dID/dq''`` from the Newton-Euler
    recursion (a few thousand nodes, where the energy-derived forward dynamics has ~10^5)."""
    inverse = rnea(structure)
    nq, n_par = inverse.size1_in(0), inverse.size1_in(3)
    q, qd, p = ca.SX.sym("q", nq), ca.SX.sym("qd", nq), ca.SX.sym("p", n_par)
    a = ca.SX.sym("a", nq)
    M = ca.Function("M", [q, p], [ca.jacobian(inverse(q, qd, a, p), a)])
    bias = ca.Function("bias", [q, qd, p], [inverse(q, qd, ca.SX.zeros(nq), p)])
    qm, qdm, taum, pm = ca.MX.sym("q", nq), ca.MX.sym("qd", nq), ca.MX.sym("tau", nq), ca.MX.sym("p", n_par)
    return ca.Function("rnea_forward", [qm, qdm, taum, pm],
                       [ca.solve(M(qm, pm), taum - bias(qm, qdm, pm), "symbolicqr")])


@lru_cache(maxsize=8)
def _integrator(structure: tuple, grid: tuple) -> ca.Function:
    """CVODES over one interval in normalised time, outputs at ``grid``; p = (tau, h, chain)."""
    inverse = rnea(structure)
    nq, n_par = inverse.size1_in(0), inverse.size1_in(3)
    x, u = ca.MX.sym("x", 2 * nq), ca.MX.sym("u", nq + 1 + n_par)
    ode = u[nq] * ca.vertcat(x[nq:], _forward(structure)(x[:nq], x[nq:], u[:nq], u[nq + 1:]))
    return ca.integrator("pitch_guess", "cvodes", {"x": x, "p": u, "ode": ode}, 0.0, list(grid),
                         {"reltol": 1e-8, "abstol": 1e-8, "max_num_steps": 100000})


def planned_guess(prob, N: int, tau_nodes, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Torques and node states of the planned proximal-to-distal motion (no tracking).

    The node states are the plan's (so the kinematic collocation equations hold to the
    collocation error); the torques of interval ``k`` are the inverse dynamics of the plan
    at the interval's midpoint, clipped to ``[-tau_max, tau_max]``.

    Parameters and returns as :func:`tracked_guess`.
    """
    chain = prob.chain
    nq, p = chain.nq, chain.param_vector()
    h = T / N
    t_nodes = np.concatenate([[0.0], [h * (k + t) for k in range(N) for t in np.asarray(tau_nodes)[1:]]])
    q, qd, _ = _plan(prob.start, prob.release_guess, t_nodes, T, nq)
    qm, qdm, qddm = _plan(prob.start, prob.release_guess, h * (np.arange(N) + 0.5), T, nq)
    tau = np.asarray(rnea(chain.structure).map(N)(qm.T, qdm.T, qddm.T, p)).T
    return np.clip(tau, -prob.tau_max, prob.tau_max), np.hstack([q, qd])


def tracked_guess(prob, N: int, tau_nodes, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Torques and node states of the tracked proximal-to-distal motion.

    Parameters
    ----------
    prob : PitchProblem
    N : int
        Control intervals.
    tau_nodes : array_like (d + 1,)
        The Radau nodes in [0, 1] (``tau_0 = 0``, ``tau_d = 1``).
    T : float, s
        The release time of the guess.

    Returns
    -------
    tau : ndarray (N, nq), N m
    X : ndarray (N d + 1, 2 nq)
        Node states ``(q, q')`` at the collocation nodes.
    """
    chain = prob.chain
    nq, p = chain.nq, chain.param_vector()
    inverse = rnea(chain.structure)
    F = _integrator(chain.structure, tuple(float(v) for v in tau_nodes[1:]))
    h = T / N
    x = np.concatenate([prob.start, np.zeros(nq)])
    taus, nodes = [], [x]
    for k in range(N):
        q_p, qd_p, qdd_p = (a[0] for a in _plan(prob.start, prob.release_guess, [k * h], T, nq))
        acc = qdd_p + KP * (q_p - x[:nq]) + KD * (qd_p - x[nq:])
        tau = np.clip(np.asarray(inverse(x[:nq], x[nq:], acc, p)).ravel(), -prob.tau_max, prob.tau_max)
        out = np.asarray(F(x0=x, p=np.concatenate([tau, [h], p]))["xf"]).T
        taus.append(tau)
        nodes.extend(out)
        x = out[-1]
    return np.array(taus), np.array(nodes)


def state_guess(torque, prob, targets, t_nodes, degree: int,
                substeps: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Controls and actuator states of a guess for a torque model with actuator states.

    On interval ``k`` the controls are ``torque.state_controls_for(prob, targets[k], a_k)``
    (for activation dynamics the drive that gives the rate of the excitation ``targets[k]``
    at the interval's start activation ``a_k``), held constant; the states start at
    ``torque.state_start(prob)`` and are integrated under them by classical Runge-Kutta
    (``substeps`` steps between consecutive nodes: the activation time constants, >= 10 ms,
    are many steps of the ~0.3 ms step at ``N = 40``), so the guess satisfies the actuator
    dynamics up to the collocation error.

    Parameters
    ----------
    torque : TorqueModel
        With ``n_states > 0``.
    prob : PitchProblem
    targets : array_like (N, nu)
        The stateless controls the states are driven towards (e.g. activations).
    t_nodes : array_like (N d + 1,), s
        The node times.
    degree : int
        Radau degree ``d``.
    substeps : int
        Runge-Kutta steps between consecutive nodes (>= 1).

    Returns
    -------
    U : ndarray (N, nu)
        The controls per interval.
    A : ndarray (N d + 1, na)
        The actuator states at the nodes.
    """
    nq = prob.chain.nq
    nu, na = torque.n_controls(nq), torque.n_states(nq)
    u, a = ca.SX.sym("u", nu), ca.SX.sym("a", na)
    par = ca.SX.sym("p", torque.n_params(nq))
    rate = ca.Function("state_rate", [u, a, par], [torque.state_rate(u, a, par)])
    params = torque.params(prob)
    targets, t_nodes = np.asarray(targets, float), np.asarray(t_nodes, float)
    x = np.asarray(torque.state_start(prob), float)
    U, A = [], [x]
    for k in range(targets.shape[0]):
        v = np.asarray(torque.state_controls_for(prob, targets[k], x), float)
        U.append(v)
        for r in range(degree):
            i = k * degree + r
            dt = (t_nodes[i + 1] - t_nodes[i]) / substeps
            for _ in range(substeps):
                def f(y, v=v):
                    return np.asarray(rate(v, y, params)).ravel()
                k1 = f(x)
                k2 = f(x + 0.5 * dt * k1)
                k3 = f(x + 0.5 * dt * k2)
                k4 = f(x + dt * k3)
                x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            A.append(x)
    return np.array(U), np.array(A)


def guess_from_stateless(pitch, prob, result) -> np.ndarray:
    """A guess for ``pitch`` (a :class:`~ocp.spatial.pitch.SpatialPitch` whose torque model has
    actuator states) from an optimum ``result`` of the same mesh without them (e.g.
    activations as controls): its release time and node states ``(q, q')``, its controls as the
    states' targets (:func:`state_guess`: for activation dynamics the activations, driven towards
    them from 0). Measured on the default pitch at N = 40 (docs/spatial_pitch.md): a better local
    optimum than the default guess's.

    Parameters
    ----------
    pitch : SpatialPitch
    prob : PitchProblem
    result : PitchResult
        With ``T`` (s), ``u`` (N, nu) and ``X`` (N d + 1, 2 nq) of ``pitch``'s mesh.

    Returns
    -------
    ndarray (pitch.n_w,)
        The NLP's variables, unscaled.

    Raises
    ------
    FieldError
        ``result`` of another mesh or control count (field ``result``).
    """
    K = pitch.N * pitch.degree + 1
    U, X = np.asarray(result.u, float), np.asarray(result.X, float)
    if U.shape != (pitch.N, pitch.nu) or X.shape != (K, 2 * pitch.nq):
        raise FieldError("result", f"result: controls {U.shape} and states {X.shape} do not match the pitch's "
                         f"mesh ({pitch.N}, {pitch.nu}) and ({K}, {2 * pitch.nq})")
    T = float(result.T)
    V, A = state_guess(pitch.torque, prob, U, pitch.node_times(T), pitch.degree)
    return np.concatenate([[T], V.ravel(), np.hstack([X, A]).ravel()])


def dual_start(source, n_g: int, n_rows: int, lbx, ubx) -> dict:
    """IPOPT's start of the dual variables (``lam_g0``, ``lam_x0``) from ``source``'s multipliers
    (``source.lam_g``, ``source.lam_x``: a pitch NLP of the same chain, mesh and scales, e.g.
    with the bounds at the nodes only).

    Parameters
    ----------
    source : PitchResult
    n_g : int
        The collocation rows (``source`` has them first, and at most ``n_rows`` rows in all).
    n_rows : int
        This NLP's rows: those beyond ``source``'s start at 0.
    lbx, ubx : ndarray
        This NLP's variable bounds: the multipliers of the unbounded variables start at 0.
    """
    lam_g, lam_x = getattr(source, "lam_g", None), getattr(source, "lam_x", None)
    if lam_g is None or lam_x is None:
        raise FieldError("multipliers", "multipliers must be a PitchResult with lam_g and lam_x "
                         "(the result of SpatialPitch.solve)")
    lam_g, lam_x = np.asarray(lam_g, float).ravel(), np.asarray(lam_x, float).ravel()
    if lam_x.shape != np.shape(lbx) or not (n_g <= lam_g.size <= n_rows):
        raise FieldError("multipliers", f"multipliers: lam_x must have {np.size(lbx)} entries and lam_g "
                         f"{n_g} to {n_rows} (the same chain, mesh and degree), got {lam_x.size} and "
                         f"{lam_g.size}")
    bounded = np.isfinite(lbx) | np.isfinite(ubx)
    return {"lam_g0": np.concatenate([lam_g, np.zeros(n_rows - lam_g.size)]),
            "lam_x0": np.where(bounded, lam_x, 0.0)}
