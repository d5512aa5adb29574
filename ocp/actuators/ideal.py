"""The ideal torque source: the control is the joint torque, box-bounded, no states."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar, Mapping

from ocp.actuators.protocol import ActuatorBase, JointExpressions, Parameter, Variable
from ocp.actuators.validation import Rule

__all__ = ["IdealTorque", "IDEAL_RULES"]

#: field -> (test, requirement text, unit) of the ideal torque's two limits.
IDEAL_RULES: dict[str, Rule] = {
    "tau_max_pos": (lambda v: v >= 0, ">= 0", "N m"),
    "tau_max_neg": (lambda v: v >= 0, ">= 0", "N m"),
}


@dataclass(frozen=True)
class IdealTorque(ActuatorBase):
    """Today's box-bounded torque source: control = tau in [-tau_max_neg, +tau_max_pos] N m, no states.

    ``tau_max_neg`` defaults to ``tau_max_pos`` (a symmetric box, as ``StrikeProblem.tau_max``);
    0 for both is a free joint. Its parameters ``tau_max_pos``, ``tau_max_neg`` (N m) enter no
    equation: they are the bounds of its one control ``tau``.
    """

    name: str
    tau_max_pos: float
    tau_max_neg: float | None = None

    type_name: ClassVar[str] = "IdealTorque"
    PARAM_RULES: ClassVar[Mapping[str, Rule]] = IDEAL_RULES
    allows_zero_strength: ClassVar[bool] = True
    param_fields: ClassVar[tuple[str, ...]] = ("tau_max_pos", "tau_max_neg")

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau_max_pos", self._checked("tau_max_pos", self.tau_max_pos))
        neg = self.tau_max_pos if self.tau_max_neg is None else self.tau_max_neg
        object.__setattr__(self, "tau_max_neg", self._checked("tau_max_neg", neg))

    def param_values(self) -> tuple[float, ...]:
        return (self.tau_max_pos, self.tau_max_neg)

    # -- the Actuator protocol ---------------------------------------------
    def controls(self) -> tuple[Variable, ...]:
        return (Variable("tau", -self.tau_max_neg, self.tau_max_pos,
                         lower_param=(-1.0, "tau_max_neg"), upper_param=(1.0, "tau_max_pos")),)

    def parameters(self) -> tuple[Parameter, ...]:
        return tuple(Parameter(f, v, f) for f, v in zip(self.param_fields, self.param_values()))

    def expressions(self, theta, theta_dot, x, u, p) -> JointExpressions:
        """tau = u (N m): the control is the torque."""
        return JointExpressions(u[0], (), (), ())

    def with_values(self, values: Mapping[str, float]) -> "IdealTorque":
        return replace(self, tau_max_pos=values["tau_max_pos"], tau_max_neg=values["tau_max_neg"])

    def strength_parameters(self, direction: str | None = None) -> tuple[str, ...]:
        """Both limits (a box has no anatomical direction: ``direction`` is not used)."""
        return self.param_fields

    def describe(self) -> str:
        return f"{self.name}: ideal +{self.tau_max_pos:g}/-{self.tau_max_neg:g} N m"

    def to_dict(self) -> dict:
        return {"joint": self.name, "type": self.type_name, "tau_max_pos_Nm": self.tau_max_pos,
                "tau_max_neg_Nm": self.tau_max_neg}

    @classmethod
    def from_dict(cls, d: Mapping) -> "IdealTorque":
        return cls(d["joint"], d["tau_max_pos_Nm"], d["tau_max_neg_Nm"])
