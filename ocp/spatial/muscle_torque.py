"""Muscle-like joint torques for the spatial pitch: two Hill-type generators per rotation.

:class:`MuscleTorque` is a :class:`~ocp.spatial.torque.TorqueModel` (the pitch NLP's build-time
torque hook) whose controls are the ``2 nq`` activations ``a`` in [0, 1] (positive generators
first, then the negative ones) and whose torque is that of
:func:`ocp.spatial.generators.muscle_torque`::

    T_i^+ = a_i^+ tau_iso_i^+ f_v(+q'_i) f_theta(q_i),   T_i^- = a_i^- tau_iso_i^- f_v(-q'_i) f_theta(q_i)
    tau_i = T_i^+ - T_i^-                                                       (N m)

with the smooth Hill torque-velocity factor ``f_v`` (:func:`ocp.actuators.curves.force_velocity`)
and the Gaussian torque-angle factor ``f_theta`` (1 where the strength table has none). By
default (``activation=None``) the activations are the controls (constant on each interval);
there are no activation dynamics states.

With ``activation="drive_smoothed"`` the activations are *states* (``2 nq`` per node,
:meth:`~ocp.spatial.torque.TorqueModel.n_states`) with the drive form of the planar arm's
smoothed first-order activation dynamics (docs/activation_drive.md,
:func:`ocp.actuators.curves.activation_rate_drive_smoothed`)::

    a' = v R(1; a) + (1 - v) R(0; a),   R(e; a) = (e - a) (s / tau_act + (1 - s) / tau_deact),
    s = (1 + tanh((e - a) / b)) / 2                                              (1/s)

and the controls are the drives ``v`` in [0, 1] (constant on each interval); the activations
start at 0 and stay in [0, 1] (``R(1; 1) = R(0; 0) = 0``).

Every strength number is an NLP parameter (:meth:`MuscleTorque.params`), so one built NLP
serves every strength table: per generator (``2 nq`` of them, ordered as the activations) the
peak isometric torque ``tau_iso`` (N m), the maximal shortening velocity ``w_max`` (rad/s), the
Hill curvature ``G``, the eccentric plateau ``f_ecc``, the smoothing width ``eps`` (fraction of
``w_max``), the torque-angle optimum (rad) and the *inverse* torque-angle width (1/rad; 0 where
there is no torque-angle factor, which makes ``f_theta = 1`` exactly): ``14 nq`` numbers,
field-major (all ``tau_iso`` first). With activation dynamics :data:`ACT_FIELDS` follow: the
activation and deactivation time constants (s) and the tanh blend width ``b`` (activation
units, the table's ``act_smoothing`` repeated): ``20 nq`` numbers.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.actuators.curves import activation_rate_drive_smoothed, excitation_drive_smoothed, force_velocity
from ocp.errors import FieldError
from ocp.spatial.generators import RotationGenerators, default_generators
from ocp.spatial.torque import TorqueModel

__all__ = ["MuscleTorque", "PARAM_FIELDS", "ACT_FIELDS", "ACTIVATIONS"]

#: The parameter fields, in their order in :meth:`MuscleTorque.params` (each ``2 nq`` long).
PARAM_FIELDS = ("tau_iso", "w_max", "curvature", "ecc_plateau", "smoothing", "angle_opt", "angle_inv_width")
#: The activation dynamics' parameter fields, after :data:`PARAM_FIELDS` (each ``2 nq`` long).
ACT_FIELDS = ("tau_act", "tau_deact", "act_smoothing")
#: The activation forms: None (activations are the controls) or the smoothed drive form.
ACTIVATIONS = (None, "drive_smoothed")


def _generator_torques(a, q, qd, params, nq: int):
    """The ``2 nq`` generator torques ``T >= 0`` (N m) with symbolic parameters (layout above)."""
    n2 = 2 * nq
    tau_iso, w_max, G, f_ecc, eps, opt, inv_w = (params[k * n2:(k + 1) * n2] for k in range(len(PARAM_FIELDS)))
    out = []
    for j, sign in enumerate((1.0, -1.0)):
        for i in range(nq):
            g = j * nq + i
            fv = force_velocity(sign * qd[i], w_max[g], G[g], f_ecc[g], 1.0, eps[g])
            fa = ca.exp(-((q[i] - opt[g]) * inv_w[g]) ** 2)
            out.append(a[g] * tau_iso[g] * fv * fa)
    return ca.vertcat(*out)


@lru_cache(maxsize=8)
def _capacity(nq: int) -> ca.Function:
    """``(q, qd, params) -> T`` at full activation (2 nq,), N m: the generators' capacity."""
    q, qd, par = ca.SX.sym("q", nq), ca.SX.sym("qd", nq), ca.SX.sym("params", len(PARAM_FIELDS) * 2 * nq)
    T = _generator_torques(ca.DM.ones(2 * nq), q, qd, par, nq)
    return ca.Function("muscle_capacity", [q, qd, par], [T])


class MuscleTorque(TorqueModel):
    """Hill-type torque generators (torque-velocity, torque-angle) driven by activations.

    Parameters
    ----------
    generators : RotationGenerators, optional
        The generators' numbers (:class:`~ocp.spatial.generators.RotationGenerators`; its
        activation time constants are not used). Default (None): for each problem,
        :func:`~ocp.spatial.generators.default_generators` of the problem's coordinates (the
        sourced table of docs/spatial_strengths.md) with the peak torques taken from the
        problem's ``tau_bounds`` (positive generator ``upper``, negative ``-lower``), so
        :meth:`PitchProblem.replace <ocp.spatial.pitch_problem.PitchProblem.replace>` of the
        bounds changes the strengths too.
    activation : {None, "drive_smoothed"}
        None (default): the activations are the controls. ``"drive_smoothed"``: activation
        dynamics (module docstring), the ``2 nq`` activations node states and the controls their
        drives ``v`` in [0, 1]; time constants and blend width from the generators
        (``tau_act``, ``tau_deact``, ``act_smoothing``: the strength table's).

    Raises
    ------
    FieldError
        ``generators`` not a RotationGenerators (field ``generators``); ``activation`` not one
        of :data:`ACTIVATIONS` (field ``activation``).
    """

    def __init__(self, generators: RotationGenerators | None = None, activation: str | None = None):
        if generators is not None and not isinstance(generators, RotationGenerators):
            raise FieldError("generators", f"generators must be RotationGenerators or None, got "
                             f"{type(generators).__name__}")
        if activation not in ACTIVATIONS:
            raise FieldError("activation", f"activation must be one of {list(ACTIVATIONS)}, got {activation!r}")
        self.generators, self.activation = generators, activation
        self.key = "muscle" if activation is None else f"muscle_{activation}"

    def n_controls(self, nq: int) -> int:
        return 2 * nq

    def n_params(self, nq: int) -> int:
        fields = len(PARAM_FIELDS) + (len(ACT_FIELDS) if self.activation else 0)
        return fields * 2 * nq

    def n_states(self, nq: int) -> int:
        return 2 * nq if self.activation else 0

    def actuator_torque(self, u, a, q, qd, params):
        """The torque of the activations: the states ``a`` with activation dynamics, else the
        controls ``u``."""
        return self.torque(a if self.activation else u, q, qd, params)

    def state_rate(self, u, a, params):
        """``a'`` (1/s, (2 nq,)) of the drives ``u`` and activations ``a`` (drive form of the
        smoothed dynamics, module docstring); none without activation dynamics."""
        if not self.activation:
            return ca.SX(0, 1)
        n2, k = a.numel(), len(PARAM_FIELDS)
        ta, td, b = (params[(k + i) * n2:(k + i + 1) * n2] for i in range(len(ACT_FIELDS)))
        return ca.vertcat(*[activation_rate_drive_smoothed(u[g], a[g], ta[g], td[g], b[g]) for g in range(n2)])

    def state_bounds(self, prob) -> tuple[np.ndarray, np.ndarray]:
        n = self.n_states(prob.chain.nq)
        return np.zeros(n), np.ones(n)

    def state_start(self, prob) -> np.ndarray:
        """Activations at the start: 0 (the muscles silent)."""
        return np.zeros(self.n_states(prob.chain.nq))

    def state_controls_for(self, prob, target, a) -> np.ndarray:
        """The drives (2 nq,) in [0, 1] whose rate at the activations ``a`` is the smoothed
        model's at the excitations ``target`` in [0, 1]
        (:func:`ocp.actuators.curves.excitation_drive_smoothed`): a guess."""
        g = self.generators_for(prob)
        e = np.clip(np.asarray(target, float).ravel(), 0.0, 1.0)
        a = np.asarray(a, float).ravel()
        v = excitation_drive_smoothed(e, a, g.tau_act.T.ravel(), g.tau_deact.T.ravel(), g.act_smoothing)
        return np.clip(v, 0.0, 1.0)

    def state_rate_scale(self, prob) -> np.ndarray:
        """``1 / tau_act`` per generator (1/s): the fastest activation rate, from rest."""
        if not self.activation:
            return np.zeros(0)
        return 1.0 / self.generators_for(prob).tau_act.T.ravel()

    def torque(self, u, q, qd, params):
        """``tau = T^+ - T^-`` (N m, (nq,)) of the activations ``u`` (2 nq), ``q`` (rad),
        ``qd`` (rad/s) and the parameters (:data:`PARAM_FIELDS`, ``14 nq``)."""
        nq = q.numel()
        T = _generator_torques(u, q, qd, params, nq)
        return T[:nq] - T[nq:]

    def generators_for(self, prob) -> RotationGenerators:
        """The generators of the problem ``prob`` (see the class docstring)."""
        names = tuple(prob.chain.coordinate_names)
        if self.generators is not None:
            if self.generators.nq != len(names):
                raise FieldError("generators", f"generators: {self.generators.nq} rotations, the problem's "
                                 f"chain has {len(names)} ({list(names)})")
            return self.generators
        g = default_generators(names)
        bounds = np.asarray(prob.tau_bounds, float)
        tau_iso = np.column_stack([bounds[:, 1], -bounds[:, 0]])
        if np.any(tau_iso <= 0):
            bad = sorted({names[i] for i in np.nonzero(tau_iso <= 0)[0]})
            raise FieldError("tau_bounds", f"tau_bounds: a muscle-driven pitch needs lower < 0 < upper "
                             f"(each generator a strength > 0 N m), not so for {bad}")
        return RotationGenerators(names, tau_iso, g.w_max, g.curvature, g.ecc_plateau, g.tau_act, g.tau_deact,
                                  smoothing=g.smoothing, angle_opt=g.angle_opt, angle_width=g.angle_width,
                                  act_smoothing=g.act_smoothing)

    def params(self, prob) -> np.ndarray:
        """The ``14 nq`` parameters of ``prob`` (layout :data:`PARAM_FIELDS`, each field the
        positive generators then the negative ones; with activation dynamics ``20 nq``, then
        :data:`ACT_FIELDS`)."""
        g = self.generators_for(prob)
        p = self.params_of(g)
        if not self.activation:
            return p
        b = np.full(2 * g.nq, g.act_smoothing)
        return np.concatenate([p, g.tau_act.T.ravel(), g.tau_deact.T.ravel(), b])

    @staticmethod
    def params_of(g: RotationGenerators) -> np.ndarray:
        """The parameter vector of the generators ``g`` (``14 nq``)."""
        none = np.isnan(g.angle_opt)
        opt = np.where(none, 0.0, g.angle_opt)
        inv = np.where(none, 0.0, 1.0 / np.where(none, 1.0, g.angle_width))
        cols = (g.tau_iso, g.w_max, g.curvature, g.ecc_plateau, g.smoothing, opt, inv)
        # (nq, 2) -> positive generators then negative ones
        return np.concatenate([c.T.ravel() for c in cols])

    def control_bounds(self, prob) -> tuple[np.ndarray, np.ndarray]:
        n = 2 * prob.chain.nq
        return np.zeros(n), np.ones(n)

    def control_scale(self, prob) -> np.ndarray:
        return np.ones(2 * prob.chain.nq)

    def capacity(self, prob, q, qd) -> np.ndarray:
        """The generators' torques at full activation (2 nq,), N m, at ``q`` (rad), ``qd`` (rad/s)."""
        nq = prob.chain.nq
        p = self.params_of(self.generators_for(prob))
        return np.asarray(_capacity(nq)(np.asarray(q, float), np.asarray(qd, float), p)).ravel()

    def controls_for(self, prob, tau, q, qd) -> np.ndarray:
        """Activations that give the torques ``tau`` (N m) at ``(q, qd)``: the generator of the
        torque's sign at ``tau / capacity``, the other at 0, clipped to [0, 1] (so a torque
        beyond the capacity at that speed becomes full activation)."""
        nq = prob.chain.nq
        tau = np.asarray(tau, float).ravel()
        if tau.shape != (nq,):
            raise FieldError("tau", f"tau must have {nq} entries (N m), got shape {tau.shape}")
        cap = self.capacity(prob, q, qd)
        a = np.zeros(2 * nq)
        pos = tau >= 0
        a[:nq] = np.where(pos, tau / cap[:nq], 0.0)
        a[nq:] = np.where(pos, 0.0, -tau / cap[nq:])
        return np.clip(a, 0.0, 1.0)
