"""The joint-torque hook of the spatial pitch: ``tau = tau(u, q, q', params)``, chosen at build time.

The pitch NLP (:mod:`ocp.spatial.pitch_nlp`) never reads its controls as torques
directly: at every collocation root it evaluates the build-time :class:`TorqueModel`'s
``tau(u, q, q', params)`` (N m, one per rotation) and puts that into the inverse-dynamics
equation ``ID(q, q', q'') - tau = 0``. A torque model supplies

* the symbolic torque ``tau(u, q, q', params)`` (a CasADi function of SX symbols),
* the bounds and the scale of its controls for a problem (solve-time numbers),
* its parameters for a problem (the NLP's parameters, so one built NLP serves every
  strength table of its kind).

:class:`IdealTorque` is the torque-driven case: ``tau = u``, ``|u_i| <= tau_max_i``,
controls in units of ``tau_max``, no parameters. Muscle-like generators (torque-velocity,
activation) fit the same hook: their controls are activations in [0, 1] or [-1, 1] and
their ``tau`` depends on ``q'`` through ``params`` (peak torques, speeds).

Actuator states. A model may declare ``n_states(nq) > 0`` states ``a`` of its own (e.g.
activations with first-order dynamics): the NLP then appends them to every node's state
``(q, q', a)`` and collocates ``a' = state_rate(u, a, params)`` beside the mechanics, with
the torque ``actuator_torque(u, a, q, q', params)``; the re-simulation integrates them too.
A stateless model (the default, ``n_states = 0``) builds exactly the NLP it built before.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["TorqueModel", "IdealTorque"]


class TorqueModel:
    """The protocol of a torque model (subclass and override every method).

    Attributes
    ----------
    key : str
        Identifies the model's symbolic form (the compiled-function cache key): two models
        with equal keys must build the same expression.
    """

    key = "abstract"

    def n_controls(self, nq: int) -> int:
        """Controls per interval for ``nq`` rotations."""
        raise NotImplementedError

    def n_params(self, nq: int) -> int:
        """Length of :meth:`params`."""
        raise NotImplementedError

    def torque(self, u, q, qd, params):
        """The joint torques, N m (nq,), as CasADi expressions of the controls ``u``, the
        angles ``q`` (rad), the rates ``qd`` (rad/s) and the model's ``params``."""
        raise NotImplementedError

    def params(self, prob) -> np.ndarray:
        """The model's parameters for the problem ``prob`` (a ``PitchProblem``)."""
        raise NotImplementedError

    def control_bounds(self, prob) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the controls (n_controls,) for ``prob``."""
        raise NotImplementedError

    def control_scale(self, prob) -> np.ndarray:
        """A typical magnitude of each control (> 0), the NLP's variable scale."""
        raise NotImplementedError

    def controls_for(self, prob, tau, q, qd) -> np.ndarray:
        """Controls that give (about) the torques ``tau`` (N m) at ``(q, qd)``: a guess."""
        raise NotImplementedError

    # -- actuator states (none unless a model declares them) ---------------------------
    def n_states(self, nq: int) -> int:
        """Actuator states per node for ``nq`` rotations (default 0: none)."""
        return 0

    def actuator_torque(self, u, a, q, qd, params):
        """The joint torques, N m (nq,), with the actuator states ``a`` (n_states,); default
        (stateless): :meth:`torque` of the controls."""
        return self.torque(u, q, qd, params)

    def state_rate(self, u, a, params):
        """``a'`` (n_states,), the actuator states' rates (units of ``a`` per s); default none."""
        return ca.SX(0, 1)

    def state_bounds(self, prob) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` of the actuator states (n_states,) for ``prob``."""
        return np.zeros(0), np.zeros(0)

    def state_start(self, prob) -> np.ndarray:
        """The actuator states at the start (n_states,)."""
        return np.zeros(0)

    def state_rate_scale(self, prob) -> np.ndarray:
        """A typical magnitude of each ``a'`` (> 0, per s): the scale of its residual rows."""
        return np.zeros(0)

    def state_controls_for(self, prob, target, a) -> np.ndarray:
        """Controls that drive the actuator states ``a`` towards the stateless controls
        ``target`` (a guess; e.g. the drive of the excitation ``target``)."""
        raise NotImplementedError

    def state_function(self, nq: int) -> ca.Function:
        """``(u, a, q, qd, params) -> (tau, a')`` as one CasADi function (SX)."""
        u, q, qd = ca.SX.sym("u", self.n_controls(nq)), ca.SX.sym("q", nq), ca.SX.sym("qd", nq)
        a, par = ca.SX.sym("a", self.n_states(nq)), ca.SX.sym("params", self.n_params(nq))
        return ca.Function(f"torque_states_{self.key}", [u, a, q, qd, par],
                           [self.actuator_torque(u, a, q, qd, par), self.state_rate(u, a, par)],
                           ["u", "a", "q", "qd", "params"], ["tau", "a_dot"])

    def function(self, nq: int) -> ca.Function:
        """``(u, q, qd, params) -> tau`` as one CasADi function (SX)."""
        u, q, qd = ca.SX.sym("u", self.n_controls(nq)), ca.SX.sym("q", nq), ca.SX.sym("qd", nq)
        par = ca.SX.sym("params", self.n_params(nq))
        return ca.Function(f"torque_{self.key}", [u, q, qd, par], [self.torque(u, q, qd, par)],
                           ["u", "q", "qd", "params"], ["tau"])


class IdealTorque(TorqueModel):
    """Ideal torque generators: ``tau = u`` (N m) with ``|u_i| <= tau_max_i``."""

    key = "ideal"

    def n_controls(self, nq: int) -> int:
        return nq

    def n_params(self, nq: int) -> int:
        return 0

    def torque(self, u, q, qd, params):
        return u

    def params(self, prob) -> np.ndarray:
        return np.zeros(0)

    def control_bounds(self, prob) -> tuple[np.ndarray, np.ndarray]:
        tau = np.asarray(prob.tau_max, float)
        return -tau, tau.copy()

    def control_scale(self, prob) -> np.ndarray:
        tau = np.asarray(prob.tau_max, float)
        return np.where(tau > 0, tau, 1.0)

    def controls_for(self, prob, tau, q, qd) -> np.ndarray:
        lo, hi = self.control_bounds(prob)
        return np.clip(tau, lo, hi)
