"""A passive joint element: a linear torsional spring and damper, no controls, no states.

    tau = -k (theta - theta_0) - c theta_dot

with ``k`` (``stiffness``, N m/rad) and ``c`` (``damping``, N m s/rad) both >= 0 and the rest
angle ``theta_0`` (``rest_angle``, rad) in the joint coordinate ``theta_j = q_j - q_(j-1)`` of
:mod:`ocp.model.conventions`. Its power is ``tau theta' = -d/dt [k (theta - theta_0)^2 / 2] -
c theta'^2``: the spring stores energy, the damper only dissipates it. ``k = c = 0`` is a free
joint. It models a "relaxed" joint (no muscle activity: the tissues' passive elasticity and
viscosity only); the values are the caller's (no default table).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar, Mapping

from ocp.actuators.protocol import ActuatorBase, JointExpressions, Parameter, Variable
from ocp.actuators.validation import Rule

__all__ = ["PassiveJoint", "PASSIVE_RULES"]

#: field -> (test, requirement text, unit) of the passive element's parameters.
PASSIVE_RULES: dict[str, Rule] = {
    "stiffness": (lambda v: v >= 0, ">= 0", "N m/rad"),
    "damping": (lambda v: v >= 0, ">= 0", "N m s/rad"),
    "rest_angle": (lambda v: True, "finite", "rad"),
}


@dataclass(frozen=True)
class PassiveJoint(ActuatorBase):
    """A joint with a linear spring and damper: ``tau = -k (theta - theta_0) - c theta'``, N m.

    Parameters
    ----------
    name : str
        Joint name, e.g. ``"elbow"``.
    stiffness : float, N m/rad
        ``k >= 0``.
    damping : float, N m s/rad
        ``c >= 0`` (default 0: a lossless spring).
    rest_angle : float, rad
        ``theta_0``, the joint angle at which the spring exerts no torque (default 0: the
        segments aligned).
    source : str
        Where the values come from (free text, carried into metadata).

    Raises
    ------
    ValueError
        At construction, naming the field: ``PassiveJoint 'elbow': stiffness must be >= 0 N m/rad,
        got -1.0``; ``... damping must be finite, got nan``.
    """

    name: str
    stiffness: float
    damping: float = 0.0
    rest_angle: float = 0.0
    source: str = field(default="", compare=False, repr=False)

    type_name: ClassVar[str] = "PassiveJoint"
    PARAM_RULES: ClassVar[Mapping[str, Rule]] = PASSIVE_RULES
    allows_zero_strength: ClassVar[bool] = True
    param_fields: ClassVar[tuple[str, ...]] = ("stiffness", "damping", "rest_angle")

    def __post_init__(self) -> None:
        for f in self.param_fields:
            object.__setattr__(self, f, self._checked(f, getattr(self, f)))

    def torque(self, theta, theta_dot, p: Mapping | None = None):
        """``-k (theta - theta_0) - c theta'`` (N m) for ``p`` (field -> value; default this
        element's values); numbers or CasADi expressions."""
        p = {f: getattr(self, f) for f in self.param_fields} if p is None else p
        return -p["stiffness"] * (theta - p["rest_angle"]) - p["damping"] * theta_dot

    # -- the Actuator protocol ---------------------------------------------
    def controls(self) -> tuple[Variable, ...]:
        return ()

    def parameters(self) -> tuple[Parameter, ...]:
        return tuple(Parameter(f, float(getattr(self, f)), f) for f in self.param_fields)

    def expressions(self, theta, theta_dot, x, u, p) -> JointExpressions:
        return JointExpressions(self.torque(theta, theta_dot, p), (), (), ())

    def with_values(self, values: Mapping[str, float]) -> "PassiveJoint":
        return replace(self, **{f: values[f] for f in self.param_fields})

    def strength_parameters(self, direction: str | None = None) -> tuple[str, ...]:
        """Stiffness and damping (a passive element has no direction: ``direction`` is not used)."""
        return ("stiffness", "damping")

    def describe(self) -> str:
        return (f"{self.name}: passive k {self.stiffness:g} N m/rad, c {self.damping:g} N m s/rad, "
                f"theta_0 {self.rest_angle:g} rad")

    def to_dict(self) -> dict:
        return {"joint": self.name, "type": self.type_name, "stiffness_Nm_rad": self.stiffness,
                "damping_Nms_rad": self.damping, "rest_angle_rad": self.rest_angle, "source": self.source}

    @classmethod
    def from_dict(cls, d: Mapping) -> "PassiveJoint":
        return cls(d["joint"], d["stiffness_Nm_rad"], d["damping_Nms_rad"], d["rest_angle_rad"],
                   source=d.get("source", ""))
