"""One direction of one joint: the Hill-type torque generator ``T = a tau_iso f_v(w) f_theta(theta)``."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from ocp.actuators.curves import (
    ACT_SMOOTHING,
    TAU_ACT,
    TAU_DEACT,
    activation_rate,
    activation_rate_drive,
    activation_rate_drive_smoothed,
    default_smoothing,
    force_velocity,
    force_velocity_exact,
    torque_angle,
)
from ocp.actuators.validation import Rule, check_value
from ocp.model import check_real as _real

__all__ = ["TorqueGenerator", "GENERATOR_RULES"]

_ACTIVATION_MODES = ("dynamics", "direct", "drive", "drive_smoothed")
#: The control's local name of each activation mode: excitation, activation, drive.
_CONTROL_NAMES = {"dynamics": "u", "direct": "a", "drive": "v", "drive_smoothed": "v"}

#: field -> (test, requirement text, unit) for every generator parameter.
GENERATOR_RULES: dict[str, Rule] = {
    "tau_iso": (lambda v: v > 0, "> 0", "N m"),
    "w_max": (lambda v: v > 0, "> 0", "rad/s"),
    "curvature": (lambda v: v > 0, "> 0", "(dimensionless Hill G)"),
    "ecc_plateau": (lambda v: v >= 1, ">= 1 (a muscle is at least as strong lengthening as isometric)",
                    "(times tau_iso)"),
    "ecc_slope_ratio": (lambda v: v > 0, "> 0", "(dimensionless)"),
    "smoothing": (lambda v: 0 < v <= 0.2, "in (0, 0.2]", "(fraction of w_max)"),
    "angle_opt": (lambda v: True, "finite", "rad"),
    "angle_width": (lambda v: v > 0, "> 0", "rad"),
    "tau_act": (lambda v: v > 0, "> 0", "s"),
    "tau_deact": (lambda v: v > 0, "> 0", "s"),
    "act_smoothing": (lambda v: v > 0, "> 0", "(activation units)"),
}


def _check(field_name: str, value, owner: str) -> float:
    return check_value(field_name, value, owner, GENERATOR_RULES)


_FV_FIELDS = ("tau_iso", "w_max", "curvature", "ecc_plateau", "ecc_slope_ratio", "smoothing")
_ANGLE_FIELDS = ("angle_opt", "angle_width")
_ACT_FIELDS = ("tau_act", "tau_deact", "act_smoothing")
#: The activation parameters of the drive form (no switch, so no smoothing width).
_DRIVE_FIELDS = ("tau_act", "tau_deact")
#: ``activation="drive_smoothed"`` equals ``"dynamics"`` while the smoothed rate increases with the
#: excitation: ``tau_deact / tau_act`` below ``1 + 1/0.0997`` (docs/activation_drive.md).
DRIVE_SMOOTHED_MAX_RATIO = 11.03


@dataclass(frozen=True)
class TorqueGenerator:
    """One direction of one joint: ``T = a * tau_iso * f_v(w) * f_theta(theta)`` >= 0, N m.

    Parameters
    ----------
    name : str
        Label used in messages (e.g. ``"elbow extensors"``).
    tau_iso : float, N m
        Maximal isometric torque at the optimal angle, > 0.
    w_max : float, rad/s
        Maximal shortening velocity, > 0: f_v = 0 (to the smoothing) at and above it.
    curvature : float
        Hill curvature G > 0 of the concentric hyperbola (1 - x)/(1 + G x).
    ecc_plateau : float
        Eccentric plateau f_ecc >= 1: f_v for fast lengthening.
    ecc_slope_ratio : float
        Slope of the eccentric branch at w = 0- over the concentric slope 1 + G; 1 (default)
        makes the sharp curve's slope continuous at zero.
    smoothing : float or None
        Width of the smooth corners as a fraction of w_max, in (0, 0.2]. None (default): chosen
        from the curve's shape by :func:`~ocp.actuators.curves.default_smoothing`, the largest
        width up to 0.01 whose largest difference from the sharp curve is within
        :data:`~ocp.actuators.curves.FV_TARGET_ERROR` = 0.0025 tau_iso (0.0036 for the default
        generators' plateaus, about 0.0009 for a plateau of 1); the field then holds that number.
        An explicit width has the error :func:`~ocp.actuators.curves.fv_max_error` states.
    angle_opt, angle_width : float or None, rad
        Optimal joint angle theta_j and width of the Gaussian torque-angle factor; both None
        (default) for f_theta = 1.
    activation : {"dynamics", "direct", "drive", "drive_smoothed"}
        ``"dynamics"``: the control is the excitation u, activation a is a state with
        first-order dynamics (:func:`~ocp.actuators.curves.activation_rate`, the switch between
        the time constants blended by tanh); ``"direct"``: the control is the activation, no
        state; ``"drive"``: the control is the drive v in [0, 1], activation a is a state with
        ``a' = v (a_max - a)/tau_act - (1 - v)(a - a_min)/tau_deact``
        (:func:`~ocp.actuators.curves.activation_rate_drive`): the rates of the sharp
        (unsmoothed) first-order model, exactly, without a switch (docs/activation_drive.md);
        ``"drive_smoothed"``: the same for the smoothed model of ``"dynamics"``,
        ``a' = v R(a_max; a) + (1 - v) R(a_min; a)`` with ``R`` its rate
        (:func:`~ocp.actuators.curves.activation_rate_drive_smoothed`): the rates that
        ``"dynamics"`` reaches, exactly, with the switch out of the control.
    tau_act, tau_deact : float, s
        Activation and deactivation time constants, > 0 (used with ``"dynamics"``, ``"drive"``
        and ``"drive_smoothed"``).
    act_smoothing : float
        Width of the tanh blend between them, in units of activation, > 0 (``"dynamics"`` and
        ``"drive_smoothed"``).
    a_min, a_max : float
        Bounds of the excitation or activation control and of the activation state,
        0 <= a_min < a_max <= 1 (the drive control is in [0, 1] whatever they are).
    source : str
        Where the values come from (free text, carried into metadata).
    exact_curve : bool
        Build the torque with the exact (sharp) torque-velocity curve
        (:func:`~ocp.actuators.curves.force_velocity_exact`) instead of the smooth one (``smoothing``
        is then unused): for the exact-curve re-simulation of a verification
        (:func:`~ocp.actuators.exact.exact_curve_actuators`), not for an NLP (default False).
    """

    name: str
    tau_iso: float
    w_max: float
    curvature: float = 3.0
    ecc_plateau: float = 1.4
    ecc_slope_ratio: float = 1.0
    smoothing: float | None = None
    angle_opt: float | None = None
    angle_width: float | None = None
    activation: str = "dynamics"
    tau_act: float = TAU_ACT
    tau_deact: float = TAU_DEACT
    act_smoothing: float = ACT_SMOOTHING
    a_min: float = 0.0
    a_max: float = 1.0
    source: str = field(default="", compare=False, repr=False)
    exact_curve: bool = False

    def __post_init__(self) -> None:
        owner = f"TorqueGenerator {self.name!r}"
        if not isinstance(self.exact_curve, (bool, np.bool_)):
            raise ValueError(f"{owner}: exact_curve must be True or False, got {self.exact_curve!r}")
        object.__setattr__(self, "exact_curve", bool(self.exact_curve))
        if self.smoothing is None:  # from the (validated) shape of the curve
            shape = {f: _check(f, getattr(self, f), owner)
                     for f in ("curvature", "ecc_plateau", "ecc_slope_ratio")}
            object.__setattr__(self, "smoothing", default_smoothing(
                shape["curvature"], shape["ecc_plateau"], shape["ecc_slope_ratio"]))
        for f in _FV_FIELDS + _ACT_FIELDS:
            object.__setattr__(self, f, _check(f, getattr(self, f), owner))
        if (self.angle_opt is None) != (self.angle_width is None):
            raise ValueError(f"{owner}: angle_opt and angle_width must be given together "
                             f"(or both None for no torque-angle factor), got angle_opt={self.angle_opt!r}, "
                             f"angle_width={self.angle_width!r}")
        if self.angle_opt is not None:
            for f in _ANGLE_FIELDS:
                object.__setattr__(self, f, _check(f, getattr(self, f), owner))
        if self.activation not in _ACTIVATION_MODES:
            raise ValueError(f"{owner}: activation must be one of {_ACTIVATION_MODES}, got {self.activation!r}")
        if self.activation == "drive_smoothed" and self.tau_deact / self.tau_act >= DRIVE_SMOOTHED_MAX_RATIO:
            raise ValueError(f"{owner}: tau_deact / tau_act = {self.tau_deact / self.tau_act:.4g} >= "
                             f"{DRIVE_SMOOTHED_MAX_RATIO}: the smoothed rate is then not monotone in the "
                             "excitation and activation=\"drive_smoothed\" is not the same model as "
                             "\"dynamics\"; use activation=\"dynamics\" or lower tau_deact")
        lo = _real(self.a_min, f"{owner}: a_min")
        hi = _real(self.a_max, f"{owner}: a_max")
        if not 0.0 <= lo < hi <= 1.0:
            raise ValueError(f"{owner}: activation bounds must satisfy 0 <= a_min < a_max <= 1, "
                             f"got a_min={lo}, a_max={hi}")
        object.__setattr__(self, "a_min", lo)
        object.__setattr__(self, "a_max", hi)

    @property
    def has_state(self) -> bool:
        """True when the activation is a state (``activation="dynamics"`` or ``"drive"``)."""
        return self.activation in ("dynamics", "drive", "drive_smoothed")

    @property
    def control_name(self) -> str:
        """The control's local name: ``"u"`` (excitation), ``"a"`` (activation) or ``"v"`` (drive)."""
        return _CONTROL_NAMES[self.activation]

    @property
    def control_bounds(self) -> tuple[float, float]:
        """Bounds of the control: [a_min, a_max], or [0, 1] for the drive."""
        return (0.0, 1.0) if self.activation in ("drive", "drive_smoothed") else (self.a_min, self.a_max)

    def activation_rate(self, control, a, p: Mapping):
        """Expression of the activation rate a' (1/s) of a generator with a state, given its
        control (excitation or drive), its activation and ``p[field]``."""
        if self.activation == "drive":
            return activation_rate_drive(control, a, p["tau_act"], p["tau_deact"], self.a_min, self.a_max)
        if self.activation == "dynamics":
            return activation_rate(control, a, p["tau_act"], p["tau_deact"], p["act_smoothing"])
        if self.activation == "drive_smoothed":
            return activation_rate_drive_smoothed(control, a, p["tau_act"], p["tau_deact"],
                                                  p["act_smoothing"], self.a_min, self.a_max)
        raise ValueError(f"TorqueGenerator {self.name!r}: activation={self.activation!r} has no "
                         "activation state")

    @property
    def angle_dependent(self) -> bool:
        return self.angle_opt is not None

    @property
    def param_fields(self) -> tuple[str, ...]:
        """Names of this generator's entries in the parameter vector, in order."""
        return (_FV_FIELDS + (_ANGLE_FIELDS if self.angle_dependent else ())
                + {"dynamics": _ACT_FIELDS, "drive": _DRIVE_FIELDS,
                   "drive_smoothed": _ACT_FIELDS}.get(self.activation, ()))

    def param_values(self) -> tuple[float, ...]:
        return tuple(float(getattr(self, f)) for f in self.param_fields)

    def velocity_factor(self, w, p: Mapping):
        """Expression of the torque-velocity factor f_v (dimensionless, 1 at ``w = 0``) of the
        shortening velocity ``w`` (rad/s), from ``p[field]``: the smooth curve, or the exact one
        with ``exact_curve``."""
        if self.exact_curve:
            return force_velocity_exact(w, p["w_max"], p["curvature"], p["ecc_plateau"],
                                        p["ecc_slope_ratio"])
        return force_velocity(w, p["w_max"], p["curvature"], p["ecc_plateau"],
                              p["ecc_slope_ratio"], p["smoothing"])

    def torque(self, a, theta, w, p: Mapping, f_v=None):
        """Expression of T >= 0 (N m) given activation, joint angle (rad), shortening velocity
        (rad/s) and ``p[field]``; ``f_v``: the torque-velocity factor to use instead of
        :meth:`velocity_factor` of ``w`` (a lifted NLP's algebraic variable), default None."""
        if f_v is None:
            f_v = self.velocity_factor(w, p)
        T = a * p["tau_iso"] * f_v
        if self.angle_dependent:
            T = T * torque_angle(theta, p["angle_opt"], p["angle_width"])
        return T

    def replace(self, **changes) -> "TorqueGenerator":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)
