"""The per-joint actuator protocol: what every actuator type of one joint tells :class:`ArmActuators`.

:class:`~ocp.actuators.ArmActuators` assembles the joints of a chain through this protocol only
(no dispatch on concrete types): it asks each joint's actuator for

* its **controls** and its **states** (:class:`Variable`: a local name, bounds, and optionally the
  parameter a bound is read from, e.g. an ideal torque's ``-tau_max_neg <= tau <= tau_max_pos``);
* its **parameters** (:class:`Parameter`: local name, value, validation rule; the rules with
  their units are the type's ``PARAM_RULES``), which become entries ``<joint>.<name>`` of the
  flat parameter vector ``p`` of :class:`~ocp.actuators.ParamLayout`;
* its **torque** as a CasADi expression (:meth:`Actuator.expressions`) of the joint angle
  ``theta`` (rad), the joint angular velocity ``theta_dot`` (rad/s), its states, its controls and
  its parameters, together with its state derivatives and, for muscle-like types, the torques
  ``T >= 0`` and activations ``a`` of its generators;
* how to copy itself with other parameter values (:meth:`Actuator.with_values`), which of its
  parameters a joint ``strength`` factor scales (:meth:`Actuator.strength_parameters`), and
  plain-data metadata (``to_dict`` / ``from_dict``, keyed by ``type`` = its registry name).

A new type is one module implementing this protocol (usually by subclassing
:class:`ActuatorBase` as a frozen dataclass) plus one line in :mod:`ocp.actuators.registry`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, NamedTuple, Protocol, Sequence, runtime_checkable

import casadi as ca

from ocp.actuators.validation import Rule, check_value

__all__ = ["Variable", "Parameter", "JointExpressions", "Actuator", "ActuatorBase"]


@dataclass(frozen=True)
class Variable:
    """A control or a state of one joint's actuator.

    Parameters
    ----------
    name : str
        Local name (``"tau"``, ``"extension.u"``); :class:`ArmActuators` prefixes ``<joint>.``.
    lower, upper : float
        Bounds at the construction values (units of the variable: N m, or activation).
    lower_param, upper_param : (float, str) or None
        ``(scale, parameter)`` when the bound is ``scale * p[parameter]`` (a local parameter
        name): then :meth:`ArmActuators.control_bounds` reads it from ``p`` and a sensitivity
        of the bound is one of that parameter. None (default): a fixed bound.
    """

    name: str
    lower: float
    upper: float
    lower_param: tuple[float, str] | None = None
    upper_param: tuple[float, str] | None = None


@dataclass(frozen=True)
class Parameter:
    """One entry of an actuator's parameter vector: local name, value (SI) and the key of its
    validation rule in the type's ``PARAM_RULES`` (which also gives its unit)."""

    name: str
    value: float
    rule: str


class JointExpressions(NamedTuple):
    """What one joint's actuator contributes to :class:`ArmActuators`' Functions (CasADi SX).

    ``tau``: the joint torque, N m; ``x_dot``: one derivative per state (in :meth:`Actuator.states`
    order); ``T``, ``a``: per generator (:meth:`Actuator.generator_labels`), its torque >= 0
    (N m) and its activation; empty for types without generators."""

    tau: Any
    x_dot: Sequence
    T: Sequence
    a: Sequence


@runtime_checkable
class Actuator(Protocol):
    """The contract of one joint's actuator (see the module docstring)."""

    #: Joint name, e.g. ``"elbow"``.
    name: str
    #: field -> (test, requirement, unit) for every parameter field of this type.
    PARAM_RULES: ClassVar[Mapping[str, Rule]]
    #: Whether ``strength = 0`` (every :meth:`strength_parameters` entry 0) is a valid actuator.
    allows_zero_strength: ClassVar[bool]

    def controls(self) -> tuple[Variable, ...]:
        """The controls, in order."""

    def states(self) -> tuple[Variable, ...]:
        """The states (activations), in order; empty for stateless types."""

    def parameters(self) -> tuple[Parameter, ...]:
        """The parameters, in their order in the flat vector."""

    def generator_labels(self) -> tuple[str, ...]:
        """Local names of the generators whose torques ``T`` and activations ``a`` are reported."""

    def expressions(self, theta, theta_dot, x: Sequence, u: Sequence,
                    p: Mapping[str, Any]) -> JointExpressions:
        """The joint torque (N m) and the rest of :class:`JointExpressions` as CasADi expressions
        of ``theta`` (rad), ``theta_dot`` (rad/s), the states ``x`` and controls ``u`` (sequences
        of scalars in :meth:`states` / :meth:`controls` order) and ``p`` (local parameter name ->
        scalar)."""

    def with_values(self, values: Mapping[str, float]) -> "Actuator":
        """A copy with every parameter (local name -> value) replaced, validated again."""

    def strength_parameters(self, direction: str | None = None) -> tuple[str, ...]:
        """Local names of the parameters that a joint strength factor multiplies (``direction``:
        "flexion", "extension" or None for all, where the type distinguishes directions)."""

    def describe(self) -> str:
        """One-line summary for :meth:`ArmActuators.__repr__`."""

    def to_dict(self) -> dict:
        """Plain data with ``"joint"`` and ``"type"`` (the registry name) keys."""

    @classmethod
    def from_dict(cls, d: Mapping) -> "Actuator":
        """Inverse of :meth:`to_dict`."""


class ActuatorBase:
    """Helpers shared by the actuator types (mixin of frozen dataclasses with a ``name`` field).

    Subclasses set ``type_name`` (their registry name), ``PARAM_RULES`` and
    ``allows_zero_strength``, and implement the methods of :class:`Actuator`.
    """

    type_name: ClassVar[str] = ""
    PARAM_RULES: ClassVar[Mapping[str, Rule]] = {}
    allows_zero_strength: ClassVar[bool] = False

    @property
    def owner(self) -> str:
        """How validation messages name this actuator, e.g. ``"PassiveJoint 'elbow'"``."""
        return f"{type(self).__name__} {self.name!r}"

    def _checked(self, field_name: str, value) -> float:
        """``value`` validated by this type's rule for ``field_name`` (ValueError naming both)."""
        return check_value(field_name, value, self.owner, self.PARAM_RULES)

    def states(self) -> tuple[Variable, ...]:
        return ()

    def generator_labels(self) -> tuple[str, ...]:
        return ()

    def parameter_names(self) -> tuple[str, ...]:
        """Local parameter names, in vector order."""
        return tuple(p.name for p in self.parameters())

    def parameter_units(self) -> dict[str, str]:
        """Local parameter name -> unit text (from ``PARAM_RULES``)."""
        return {p.name: self.PARAM_RULES[p.rule][2] for p in self.parameters()}

    def torque_function(self) -> ca.Function:
        """``(theta, theta_dot, x, u, p) -> tau`` of this joint alone as a :class:`casadi.Function`:
        shapes (1,), (1,), (n_states,), (n_controls,), (n_params,) -> (1,), N m; ``p`` in
        :meth:`parameters` order."""
        th, thd = ca.SX.sym("theta"), ca.SX.sym("theta_dot")
        x, u = ca.SX.sym("x", len(self.states())), ca.SX.sym("u", len(self.controls()))
        names = self.parameter_names()
        p = ca.SX.sym("p", len(names))
        e = self.expressions(th, thd, [x[i] for i in range(x.numel())], [u[i] for i in range(u.numel())],
                             {nm: p[i] for i, nm in enumerate(names)})
        return ca.Function(f"{type(self).__name__}_torque", [th, thd, x, u, p], [e.tau],
                           ["theta", "theta_dot", "x", "u", "p"], ["tau"])
