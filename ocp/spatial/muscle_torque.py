"""Muscle-like joint torques for the spatial pitch: two Hill-type generators per rotation.

:class:`MuscleTorque` is a :class:`~ocp.spatial.torque.TorqueModel` (the pitch NLP's build-time
torque hook) whose controls are the ``2 nq`` activations ``a`` in [0, 1] (positive generators
first, then the negative ones) and whose torque is that of
:func:`ocp.spatial.generators.muscle_torque`::

    T_i^+ = a_i^+ tau_iso_i^+ f_v(+q'_i) f_theta(q_i),   T_i^- = a_i^- tau_iso_i^- f_v(-q'_i) f_theta(q_i)
    tau_i = T_i^+ - T_i^-                                                       (N m)

with the smooth Hill torque-velocity factor ``f_v`` (:func:`ocp.actuators.curves.force_velocity`)
and the Gaussian torque-angle factor ``f_theta`` (1 where the strength table has none). First
stage: activations are the controls (constant on each interval); there are no activation
dynamics states.

Every strength number is an NLP parameter (:meth:`MuscleTorque.params`), so one built NLP
serves every strength table: per generator (``2 nq`` of them, ordered as the activations) the
peak isometric torque ``tau_iso`` (N m), the maximal shortening velocity ``w_max`` (rad/s), the
Hill curvature ``G``, the eccentric plateau ``f_ecc``, the smoothing width ``eps`` (fraction of
``w_max``), the torque-angle optimum (rad) and the *inverse* torque-angle width (1/rad; 0 where
there is no torque-angle factor, which makes ``f_theta = 1`` exactly): ``14 nq`` numbers,
field-major (all ``tau_iso`` first).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.actuators.curves import force_velocity
from ocp.errors import FieldError
from ocp.spatial.generators import RotationGenerators, default_generators
from ocp.spatial.torque import TorqueModel

__all__ = ["MuscleTorque", "PARAM_FIELDS"]

#: The parameter fields, in their order in :meth:`MuscleTorque.params` (each ``2 nq`` long).
PARAM_FIELDS = ("tau_iso", "w_max", "curvature", "ecc_plateau", "smoothing", "angle_opt", "angle_inv_width")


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

    Raises
    ------
    FieldError
        ``generators`` not a RotationGenerators (field ``generators``).
    """

    key = "muscle"

    def __init__(self, generators: RotationGenerators | None = None):
        if generators is not None and not isinstance(generators, RotationGenerators):
            raise FieldError("generators", f"generators must be RotationGenerators or None, got "
                             f"{type(generators).__name__}")
        self.generators = generators

    def n_controls(self, nq: int) -> int:
        return 2 * nq

    def n_params(self, nq: int) -> int:
        return len(PARAM_FIELDS) * 2 * nq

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
        positive generators then the negative ones)."""
        return self.params_of(self.generators_for(prob))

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
        return np.asarray(_capacity(nq)(np.asarray(q, float), np.asarray(qd, float), self.params(prob))).ravel()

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
