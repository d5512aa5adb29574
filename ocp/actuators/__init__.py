"""Joint actuators: ideal torque sources and Hill-type torque generators.

One concept, one module: what turns a control into the joint torques ``tau``
(N m) of :mod:`ocp.model.conventions` (``Q = joint_matrix(n) @ tau``). Every model is
a :class:`casadi.Function` whose strength parameters are an *input* (the
packed vector ``p`` of :meth:`ArmActuators.pack`), so the same Function
serves an NLP (SX/MX symbols) and a forward simulation (numbers), and a sweep
or a sensitivity changes strength without rebuilding anything.

Joint coordinates and signs
---------------------------
Joint ``j``'s coordinate is ``theta_j = q_j - q_(j-1)`` (``theta_1 = q_1``,
the shoulder), so the power of ``tau_j`` is ``tau_j theta_j'`` and
``Q = D^T tau`` with ``D^T = joint_matrix(n)``. Each muscle-driven joint has a
*positive* and a *negative* torque generator::

    tau_j = T_pos(a_pos, theta_j, +theta_j') - T_neg(a_neg, theta_j, -theta_j')

The third argument is the generator's shortening velocity ``w``: the positive
generator shortens when ``theta_j' > 0``, the negative one when
``theta_j' < 0``. For the arm (docs/conventions.md): a positive elbow torque
drives ``alpha - beta`` down, i.e. it **extends** the elbow, so the elbow's
positive generator is the extensor group; a positive shoulder torque turns the
upper arm towards increasing ``alpha``: with the subject facing +x (hanging is
``alpha = 3 pi/2``, forward horizontal ``pi``, overhead ``pi/2``) forward
flexion *decreases* alpha, so the forward-and-down swing of an overarm strike
from overhead is shoulder **extension** and the shoulder's positive generator is
the extensor group. At the wrist of the three-segment arm
(``theta_3 = q3 - q2``) a positive torque drives ``q2 - q3`` down, which with the
forearm supinated (:func:`ocp.model.human_rom`'s default: wrist flexion is
``q2 - q3 > 0``) is **extension**, so the wrist's positive generator is the
extensor group (the flexor group with the forearm pronated). These labels are the
:data:`POSITIVE_LABELS` used by :func:`default_arm_actuators`.

The torque generator
--------------------
``T = a * tau_iso * f_v(w) * f_theta(theta)`` with activation ``a`` in [0, 1],
``f_theta`` an optional Gaussian bell ``exp(-((theta - angle_opt)/angle_width)^2)``
(default 1) and ``f_v`` a Hill-type torque-velocity factor of ``x = w / w_max``.
The *sharp* curve (:func:`force_velocity_sharp`) is::

    f(x) = (1 - x) / (1 + G x)                         0 <= x <= 1  (Hill hyperbola)
    f(x) = 0                                           x > 1
    f(x) = f_ecc - A^2 / (A + s (-x)),  A = f_ecc - 1  x < 0        (eccentric hyperbola)

with curvature ``G``, eccentric plateau ``f_ecc >= 1`` and eccentric slope
``s = k (1 + G)`` at ``x = 0-`` (``k = ecc_slope_ratio``; ``k = 1`` makes the
sharp curve's slope continuous at zero). The NLP uses the *smooth* curve
(:func:`force_velocity`), C-infinity in ``w`` and in every parameter, built
with the smooth ramp ``r_e(z) = e ln(1 + exp(z / e))`` (``e = smoothing``):

    x_c = r_e(x) >= 0,  x_e = x - x_c <= 0      (smooth split of x at 0)
    g(x) = r_e(c(x_c)) + (ecc(x_e) - 1)         (c the Hill hyperbola, cut at 0 by r_e)
    f_v(x) = g(x) / g(0)

so ``f_v(0) = 1`` exactly (to rounding, 1e-15), ``f_v > 0`` everywhere
(``r_e > 0`` and ``ecc >= 1``), it decreases monotonically in ``x``, tends to 0
above ``w_max`` (exponentially: below 1e-8 at ``2 w_max``) and to
``f_ecc / g(0)`` for fast lengthening. With the default smoothing
:data:`FV_SMOOTHING` = 0.01 the largest difference from the sharp curve over the
whole velocity range is **at most** :data:`FV_MAX_ERROR` = 0.0070 (in units of
``tau_iso``; computed on a grid of spacing 2e-5 w_max for every default
generator and for G = 3, f_ecc = 1.4, k = 1, see :func:`fv_max_error`); it is
largest at ``w = w_max`` where the sharp curve has its corner, ``e ln 2``.

Activation dynamics
-------------------
With ``activation="dynamics"`` the control is the excitation ``u`` in [0, 1]
and the activation ``a`` is a state::

    a' = (u - a) * (b / tau_act + (1 - b) / tau_deact),  b = (1 + tanh((u - a) / act_smoothing)) / 2

(the first-order form with separate activation and deactivation time
constants, as in He et al. 1991 / Thelen 2003, here without their dependence on
the activation level; the switch blended by tanh as in De Groote et al. 2016).
Away from the blend (``|u - a| >> act_smoothing``) a step
response is the exponential with ``tau_act`` (rising) or ``tau_deact``
(falling). With ``activation="direct"`` the activation itself is the control
and there is no state.

Parameters
----------
:class:`ArmActuators` packs every parameter in one vector in the order of
:attr:`ArmActuators.param_names`: for a :class:`JointActuator` joint ``j`` and
each of its generators (positive first), ``j.<label>.tau_iso, w_max,
curvature, ecc_plateau, ecc_slope_ratio, smoothing`` then ``angle_opt,
angle_width`` (only with a torque-angle factor) then ``tau_act, tau_deact,
act_smoothing`` (only with activation dynamics); for an :class:`IdealTorque`
joint ``j.tau_max_pos, j.tau_max_neg``. :class:`ParamLayout` is the one place
that packs and unpacks it.

Default parameters are in the single table :data:`DEFAULT_PARAMETERS`; see
docs/actuators.md for the model, the stated errors and the sources.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import cached_property, lru_cache
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from ocp.model import check_real as _real
from ocp.model.conventions import joint_matrix

__all__ = [
    "FV_SMOOTHING", "FV_MAX_ERROR", "TAU_ACT", "TAU_DEACT", "ACT_SMOOTHING",
    "POSITIVE_LABELS", "DEFAULT_PARAMETERS", "ParameterRow",
    "force_velocity", "force_velocity_sharp", "torque_angle", "activation_rate",
    "force_velocity_function", "activation_function", "fv_max_error",
    "TorqueGenerator", "IdealTorque", "JointActuator", "ArmActuators", "ParamLayout",
    "default_generator", "default_joint_actuator", "default_arm_actuators",
    "joint_coordinates_function",
]

#: Default smoothing width of f_v, as a fraction of w_max (and in units of f_v at the w_max corner).
FV_SMOOTHING = 0.01
#: Stated bound on max_w |f_v(w) - f_v_sharp(w)| for FV_SMOOTHING (computed by fv_max_error).
FV_MAX_ERROR = 0.0070
#: Default activation / deactivation time constants, s (OpenSim's DeGrooteFregly2016Muscle defaults).
TAU_ACT = 0.015
TAU_DEACT = 0.060
#: Default width of the tanh blend between tau_act and tau_deact, in units of activation.
ACT_SMOOTHING = 0.05
#: Regularises the eccentric branch when f_ecc = 1 (0/0); relative effect 1e-12.
_TINY = 1e-12

#: Which anatomical direction the positive generator of each arm joint is (see module docstring);
#: the wrist's with the forearm supinated, as :func:`ocp.model.human_rom` by default.
POSITIVE_LABELS = {"shoulder": "extension", "elbow": "extension", "wrist": "extension"}
#: Forearm postures of the wrist's sign convention (:func:`ocp.model.human_rom`): pronated swaps it.
_FOREARMS = ("supinated", "pronated")
_LABELS = ("flexion", "extension")
_ACTIVATION_MODES = ("dynamics", "direct")


# ---------------------------------------------------------------------------
# the curves: casadi expressions (SX, MX or DM) and their sharp reference
# ---------------------------------------------------------------------------
def _softplus(z):
    """ln(1 + e^z), C-infinity, without overflow and with exact derivatives everywhere."""
    return ca.if_else(z > 0, z + ca.log1p(ca.exp(-z)), ca.log1p(ca.exp(z)))


def _ramp(z, eps):
    """Smooth max(z, 0): eps ln(1 + exp(z / eps)); exceeds max(z, 0) by at most eps ln 2 (at z = 0)."""
    return eps * _softplus(z / eps)


def _fv_unnormalised(x, G, f_ecc, k, eps):
    x_c = _ramp(x, eps)
    x_e = -_ramp(-x, eps)  # = x - x_c exactly in arithmetic, and <= 0 also in floating point
    conc = (1 - x_c) / (1 + G * x_c)
    A = f_ecc - 1
    y = -k * (1 + G) * x_e
    # ecc(x_e) - 1 >= 0, written without the cancelling "1 + ... - 1" so that g >= 0 also in floating point
    return _ramp(conc, eps) + A * y / (A + y + _TINY)


def force_velocity(w, w_max, G, f_ecc, k=1.0, eps=FV_SMOOTHING):
    """Smooth Hill torque-velocity factor f_v of the shortening velocity ``w`` (rad/s).

    Works on casadi SX/MX/DM and floats; every argument may be symbolic. ``f_v(0) = 1``
    exactly, ``f_v > 0``, monotonically decreasing; see the module docstring.
    """
    x = w / w_max
    return _fv_unnormalised(x, G, f_ecc, k, eps) / _fv_unnormalised(0.0 * x, G, f_ecc, k, eps)


def force_velocity_sharp(w, w_max, G, f_ecc, k=1.0):
    """The piecewise (sharp) Hill curve that :func:`force_velocity` smooths; numpy, vectorised."""
    x = np.asarray(w, float) / w_max
    A = f_ecc - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        conc = (1.0 - x) / (1.0 + G * x)
        y = -k * (1.0 + G) * x
        ecc = 1.0 + np.where(A > 0, A * y / (A + y), 0.0)
    return np.where(x < 0, ecc, np.where(x <= 1.0, conc, 0.0))


def torque_angle(theta, angle_opt, angle_width):
    """Gaussian torque-angle factor exp(-((theta - angle_opt) / angle_width)^2), 1 at angle_opt."""
    return ca.exp(-((theta - angle_opt) / angle_width) ** 2)


def activation_rate(u, a, tau_act, tau_deact, b=ACT_SMOOTHING):
    """First-order activation dynamics a' = (u - a) / tau(u, a), tau blended by tanh; 1/s."""
    d = u - a
    s = 0.5 * (1 + ca.tanh(d / b))
    return d * (s / tau_act + (1 - s) / tau_deact)


@lru_cache(maxsize=1)
def force_velocity_function() -> ca.Function:
    """``f_v(w, w_max, G, f_ecc, k, eps) -> f`` as one casadi.Function (scalar inputs)."""
    w, wm, G, fe, k, e = (ca.SX.sym(s) for s in ("w", "w_max", "G", "f_ecc", "k", "eps"))
    return ca.Function("f_v", [w, wm, G, fe, k, e], [force_velocity(w, wm, G, fe, k, e)],
                       ["w", "w_max", "G", "f_ecc", "k", "eps"], ["f"])


@lru_cache(maxsize=1)
def activation_function() -> ca.Function:
    """``a_dot(u, a, tau_act, tau_deact, b) -> a'`` as one casadi.Function (scalar inputs)."""
    u, a, ta, td, b = (ca.SX.sym(s) for s in ("u", "a", "tau_act", "tau_deact", "b"))
    return ca.Function("activation_rate", [u, a, ta, td, b], [activation_rate(u, a, ta, td, b)],
                       ["u", "a", "tau_act", "tau_deact", "b"], ["a_dot"])


def _fv_grid(lo=-50.0, hi=50.0, fine=(-0.5, 1.5), h=2e-5):
    """Normalised velocities x = w / w_max: spacing h on ``fine``, 1e-3 elsewhere."""
    return np.unique(np.concatenate([np.arange(lo, hi, 1e-3), np.arange(fine[0], fine[1], h), [0.0, 1.0]]))


def fv_max_error(G, f_ecc, k=1.0, eps=FV_SMOOTHING, x=None):
    """Largest |f_v - f_v_sharp| over normalised velocities ``x`` (default -50..50 w_max).

    Returns
    -------
    (float, float)
        The maximal difference (units of tau_iso) and the normalised velocity w / w_max at which
        it occurs.
    """
    x = _fv_grid() if x is None else np.asarray(x, float)
    f = force_velocity_function().map(x.size)
    smooth = np.asarray(f(x[None, :], 1.0, G, f_ecc, k, eps)).ravel()
    err = np.abs(smooth - force_velocity_sharp(x, 1.0, G, f_ecc, k))
    i = int(np.argmax(err))
    return float(err[i]), float(x[i])


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------
#: field -> (test, requirement text, unit) for every actuator parameter.
_RULES = {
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
    "tau_max_pos": (lambda v: v >= 0, ">= 0", "N m"),
    "tau_max_neg": (lambda v: v >= 0, ">= 0", "N m"),
}


def _check(field_name: str, value, owner: str) -> float:
    what = f"{owner}: {field_name}"
    v = _real(value, what)
    test, req, unit = _RULES[field_name]
    if not test(v):
        raise ValueError(f"{what} must be {req} {unit}, got {v}")
    return v


# ---------------------------------------------------------------------------
# the actuator family
# ---------------------------------------------------------------------------
_FV_FIELDS = ("tau_iso", "w_max", "curvature", "ecc_plateau", "ecc_slope_ratio", "smoothing")
_ANGLE_FIELDS = ("angle_opt", "angle_width")
_ACT_FIELDS = ("tau_act", "tau_deact", "act_smoothing")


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
    smoothing : float
        Width of the smooth corners as a fraction of w_max, in (0, 0.2]; the default
        :data:`FV_SMOOTHING` has the stated error :data:`FV_MAX_ERROR`.
    angle_opt, angle_width : float or None, rad
        Optimal joint angle theta_j and width of the Gaussian torque-angle factor; both None
        (default) for f_theta = 1.
    activation : {"dynamics", "direct"}
        ``"dynamics"``: the control is the excitation u, activation a is a state with
        first-order dynamics; ``"direct"``: the control is the activation, no state.
    tau_act, tau_deact : float, s
        Activation and deactivation time constants, > 0 (used with ``"dynamics"``).
    act_smoothing : float
        Width of the tanh blend between them, in units of activation, > 0.
    a_min, a_max : float
        Bounds of the control (excitation or activation) and of the activation state,
        0 <= a_min < a_max <= 1.
    source : str
        Where the values come from (free text, carried into metadata).
    """

    name: str
    tau_iso: float
    w_max: float
    curvature: float = 3.0
    ecc_plateau: float = 1.4
    ecc_slope_ratio: float = 1.0
    smoothing: float = FV_SMOOTHING
    angle_opt: float | None = None
    angle_width: float | None = None
    activation: str = "dynamics"
    tau_act: float = TAU_ACT
    tau_deact: float = TAU_DEACT
    act_smoothing: float = ACT_SMOOTHING
    a_min: float = 0.0
    a_max: float = 1.0
    source: str = field(default="", compare=False, repr=False)

    def __post_init__(self) -> None:
        owner = f"TorqueGenerator {self.name!r}"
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
        lo = _real(self.a_min, f"{owner}: a_min")
        hi = _real(self.a_max, f"{owner}: a_max")
        if not 0.0 <= lo < hi <= 1.0:
            raise ValueError(f"{owner}: activation bounds must satisfy 0 <= a_min < a_max <= 1, "
                             f"got a_min={lo}, a_max={hi}")
        object.__setattr__(self, "a_min", lo)
        object.__setattr__(self, "a_max", hi)

    @property
    def has_state(self) -> bool:
        """True when the activation is a state (``activation="dynamics"``)."""
        return self.activation == "dynamics"

    @property
    def angle_dependent(self) -> bool:
        return self.angle_opt is not None

    @property
    def param_fields(self) -> tuple[str, ...]:
        """Names of this generator's entries in the parameter vector, in order."""
        return (_FV_FIELDS + (_ANGLE_FIELDS if self.angle_dependent else ())
                + (_ACT_FIELDS if self.has_state else ()))

    def param_values(self) -> tuple[float, ...]:
        return tuple(float(getattr(self, f)) for f in self.param_fields)

    def torque(self, a, theta, w, p: Mapping):
        """Expression of T >= 0 given activation, joint angle, shortening velocity and ``p[field]``."""
        T = a * p["tau_iso"] * force_velocity(w, p["w_max"], p["curvature"], p["ecc_plateau"],
                                              p["ecc_slope_ratio"], p["smoothing"])
        if self.angle_dependent:
            T = T * torque_angle(theta, p["angle_opt"], p["angle_width"])
        return T

    def replace(self, **changes) -> "TorqueGenerator":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class IdealTorque:
    """Today's box-bounded torque source: control = tau in [-tau_max_neg, +tau_max_pos] N m, no states.

    ``tau_max_neg`` defaults to ``tau_max_pos`` (a symmetric box, as ``StrikeProblem.tau_max``);
    0 for both is a free joint.
    """

    name: str
    tau_max_pos: float
    tau_max_neg: float | None = None

    def __post_init__(self) -> None:
        owner = f"IdealTorque {self.name!r}"
        object.__setattr__(self, "tau_max_pos", _check("tau_max_pos", self.tau_max_pos, owner))
        neg = self.tau_max_pos if self.tau_max_neg is None else self.tau_max_neg
        object.__setattr__(self, "tau_max_neg", _check("tau_max_neg", neg, owner))

    param_fields = ("tau_max_pos", "tau_max_neg")

    def param_values(self) -> tuple[float, ...]:
        return (self.tau_max_pos, self.tau_max_neg)


@dataclass(frozen=True)
class JointActuator:
    """A joint driven by two torque generators: ``tau = T_pos(+theta') - T_neg(-theta')``.

    Parameters
    ----------
    name : str
        Joint name, e.g. ``"elbow"``.
    positive, negative : TorqueGenerator
        The generator pulling towards increasing theta_j and the one pulling towards decreasing.
    positive_label : {"extension", "flexion"}
        The anatomical direction of the positive generator; the negative one is the other.
        For this arm: ``"extension"`` at the elbow and at the shoulder
        (:data:`POSITIVE_LABELS`).
    """

    name: str
    positive: TorqueGenerator
    negative: TorqueGenerator
    positive_label: str = "extension"

    def __post_init__(self) -> None:
        owner = f"JointActuator {self.name!r}"
        for side in ("positive", "negative"):
            g = getattr(self, side)
            if not isinstance(g, TorqueGenerator):
                raise TypeError(f"{owner}: {side} must be a TorqueGenerator, got {type(g).__name__}")
        if self.positive_label not in _LABELS:
            raise ValueError(f"{owner}: positive_label must be one of {_LABELS}, got {self.positive_label!r}")

    @property
    def negative_label(self) -> str:
        return _LABELS[1 - _LABELS.index(self.positive_label)]

    @property
    def generators(self) -> tuple[tuple[int, str, TorqueGenerator], ...]:
        """``(sign, label, generator)`` for the positive then the negative generator."""
        return ((1, self.positive_label, self.positive), (-1, self.negative_label, self.negative))


class ParamLayout:
    """Named scalar entries of the flat actuator parameter vector: the one place that packs it.

    Parameters
    ----------
    names : sequence of str
    defaults : sequence of float
    rules : sequence of str
        The validation rule (a key of the field table) of each entry.
    """

    def __init__(self, names: Sequence[str], defaults: Sequence[float], rules: Sequence[str]):
        self.names = tuple(names)
        self.index = {nm: i for i, nm in enumerate(self.names)}
        if len(self.index) != len(self.names):
            raise ValueError(f"parameter names must be unique, got {self.names}")
        self.defaults = np.asarray(defaults, float)
        self.rules = tuple(rules)
        self.size = len(self.names)

    def _idx(self, name: str) -> int:
        try:
            return self.index[name]
        except KeyError:
            raise KeyError(f"unknown actuator parameter {name!r}; known: {list(self.names)}") from None

    def get(self, p, name: str):
        """Entry ``name`` of ``p`` (numpy or casadi)."""
        return p[self._idx(name)]

    def pack(self, values: Mapping[str, float] | None = None, base=None) -> np.ndarray:
        """Parameter vector: ``base`` (default: the defaults) with ``values`` replaced, validated."""
        p = self.defaults.copy() if base is None else np.array(base, float).reshape(-1)
        if p.size != self.size:
            raise ValueError(f"base: expected {self.size} parameters, got {p.size}")
        for name, v in (values or {}).items():
            i = self._idx(name)
            p[i] = _check(self.rules[i], v, f"parameter {name!r}")
        return p

    def unpack(self, p) -> dict[str, float]:
        """``{name: value}`` of a numeric parameter vector."""
        p = np.asarray(p, float).reshape(-1)
        if p.size != self.size:
            raise ValueError(f"p: expected {self.size} parameters, got {p.size}")
        return {nm: float(v) for nm, v in zip(self.names, p)}


def _joint_D(n: int) -> np.ndarray:
    """theta = D q with theta_1 = q_1, theta_j = q_j - q_(j-1); D^T = joint_matrix(n)."""
    return joint_matrix(n).T


@lru_cache(maxsize=8)
def joint_coordinates_function(n: int) -> ca.Function:
    """``(q, qd) -> (theta, theta_dot)``: joint angles from absolute segment angles, rad and rad/s."""
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    D = ca.DM(_joint_D(n))
    return ca.Function("joint_coordinates", [q, qd], [D @ q, D @ qd], ["q", "qd"], ["theta", "theta_dot"])


class ArmActuators:
    """The actuators of all joints of a chain, proximal first: IdealTorque or JointActuator each.

    Parameters
    ----------
    joints : sequence of IdealTorque or JointActuator
        One per joint (``n`` = the chain's number of segments); names unique.

    Attributes (casadi.Function, built once, parameters as the input ``p``)
    ----------------------------------------------------------------------
    torque : ``(x, u, theta, theta_dot, p) -> tau``, shapes (n_states,), (n_controls,), (n,), (n,),
        (n_params,) -> (n,), N m. ``theta`` are the joint coordinates (:meth:`joint_coordinates`).
    state_derivative : ``(x, u, p) -> x_dot``, (n_states,) 1/s (empty when there are no states).
    generalised_forces : ``(x, u, q, qd, p) -> Q = joint_matrix(n) tau``, from absolute angles.
    generator_torques : ``(x, u, theta, theta_dot, p) -> T``, (n_generators,) each >= 0, N m.
    activations : ``(x, u) -> a``, (n_generators,) the activation of each generator.
    """

    def __init__(self, joints: Sequence[IdealTorque | JointActuator]):
        joints = tuple(joints)
        if not joints:
            raise ValueError("joints: need at least one actuator")
        for j in joints:
            if not isinstance(j, (IdealTorque, JointActuator)):
                raise TypeError(f"joints: expected IdealTorque or JointActuator, got {type(j).__name__}")
        names = [j.name for j in joints]
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        if dup:
            raise ValueError(f"joints: names must be unique, repeated: {dup}")
        self.joints = joints
        controls, states, gens = [], [], []
        pnames, pvals, prules = [], [], []
        for j in joints:
            if isinstance(j, IdealTorque):
                controls.append((f"{j.name}.tau", -j.tau_max_neg, j.tau_max_pos))
                for f, v in zip(j.param_fields, j.param_values()):
                    pnames.append(f"{j.name}.{f}")
                    pvals.append(v)
                    prules.append(f)
                continue
            for _, label, g in j.generators:
                key = f"{j.name}.{label}"
                gens.append(key)
                controls.append((f"{key}.{'u' if g.has_state else 'a'}", g.a_min, g.a_max))
                if g.has_state:
                    states.append((f"{key}.a", g.a_min, g.a_max))
                for f, v in zip(g.param_fields, g.param_values()):
                    pnames.append(f"{key}.{f}")
                    pvals.append(v)
                    prules.append(f)
        self._controls, self._states = controls, states
        self.generator_names = tuple(gens)
        self.layout = ParamLayout(pnames, pvals, prules)

    # -- constructors ------------------------------------------------------
    @classmethod
    def ideal(cls, tau_max: Sequence[float], names: Sequence[str] | None = None) -> "ArmActuators":
        """Symmetric box-bounded joint torques |tau_j| <= tau_max[j]: today's StrikeProblem.tau_max."""
        tau_max = list(tau_max)
        names = list(names) if names is not None else _joint_names(len(tau_max))
        if len(names) != len(tau_max):
            raise ValueError(f"names: expected {len(tau_max)} names, one per tau_max, got {len(names)}")
        return cls([IdealTorque(nm, t) for nm, t in zip(names, tau_max)])

    # -- sizes and names ---------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def n_controls(self) -> int:
        return len(self._controls)

    @property
    def n_states(self) -> int:
        return len(self._states)

    @property
    def n_params(self) -> int:
        return self.layout.size

    @property
    def control_names(self) -> tuple[str, ...]:
        return tuple(c[0] for c in self._controls)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(s[0] for s in self._states)

    @property
    def param_names(self) -> tuple[str, ...]:
        return self.layout.names

    def joint(self, name: str) -> IdealTorque | JointActuator:
        """The actuator of joint ``name``."""
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"unknown joint {name!r}; joints: {list(self.names)}")

    def check_chain(self, chain) -> None:
        """Raise unless there is one actuator per segment of ``chain`` (an ocp.model.Chain)."""
        if chain.n != self.n:
            raise ValueError(f"actuators: {self.n} joints {list(self.names)} for a chain of {chain.n} segments")

    # -- parameters --------------------------------------------------------
    def default_params(self) -> np.ndarray:
        """The parameter vector of the values given at construction, shape (n_params,)."""
        return self.layout.defaults.copy()

    def pack(self, values: Mapping[str, float] | None = None, base=None) -> np.ndarray:
        """Parameter vector with some entries changed by name (validated); see :class:`ParamLayout`."""
        return self.layout.pack(values, base)

    def unpack(self, p) -> dict[str, float]:
        return self.layout.unpack(p)

    # -- bounds and initial values -----------------------------------------
    def control_bounds(self, p=None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the controls, shape (n_controls,) each.

        Ideal torques take their limits from ``p`` (default: the construction values), in N m;
        excitations / activations their [a_min, a_max].
        """
        lb = np.array([c[1] for c in self._controls], float)
        ub = np.array([c[2] for c in self._controls], float)
        if p is not None:
            vals = self.unpack(p)
            k = 0
            for j in self.joints:
                if isinstance(j, IdealTorque):
                    lb[k], ub[k] = -vals[f"{j.name}.tau_max_neg"], vals[f"{j.name}.tau_max_pos"]
                    k += 1
                else:
                    k += 2
        return lb, ub

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the activation states, [a_min, a_max] each, shape (n_states,)."""
        return (np.array([s[1] for s in self._states], float), np.array([s[2] for s in self._states], float))

    def initial_state(self, activation: float | Sequence[float] | None = None) -> np.ndarray:
        """Activation states: ``activation`` (scalar or per state), default each a_min; shape (n_states,)."""
        lb, ub = self.state_bounds()
        if activation is None:
            return lb.copy()
        a = np.broadcast_to(np.asarray(activation, float), lb.shape).copy()
        bad = (a < lb) | (a > ub)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"activation: {self.state_names[i]} = {a[i]} outside its bounds "
                             f"[{lb[i]}, {ub[i]}]")
        return a

    def joint_coordinates(self, q, qd):
        """Joint angles and velocities ``theta = D q``, ``theta' = D q'`` (numpy, shape like q)."""
        D = _joint_D(self.n)
        return np.asarray(q, float) @ D.T, np.asarray(qd, float) @ D.T

    # -- the casadi functions ----------------------------------------------
    @cached_property
    def _functions(self) -> dict[str, ca.Function]:
        n, nx, nu, npar = self.n, self.n_states, self.n_controls, self.n_params
        x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        th, thd = ca.SX.sym("theta", n), ca.SX.sym("theta_dot", n)
        p = ca.SX.sym("p", npar)
        tau, xdot, T_all, a_all = [], [], [], []
        ku = kx = 0
        for jj, j in enumerate(self.joints):
            if isinstance(j, IdealTorque):
                tau.append(u[ku])
                ku += 1
                continue
            tau_j = 0
            for sign, label, g in j.generators:
                pj = {f: self.layout.get(p, f"{j.name}.{label}.{f}") for f in g.param_fields}
                ctrl = u[ku]
                ku += 1
                if g.has_state:
                    a = x[kx]
                    kx += 1
                    xdot.append(activation_rate(ctrl, a, pj["tau_act"], pj["tau_deact"], pj["act_smoothing"]))
                else:
                    a = ctrl
                T = g.torque(a, th[jj], sign * thd[jj], pj)
                T_all.append(T)
                a_all.append(a)
                tau_j = tau_j + sign * T
            tau.append(tau_j)
        tau = ca.vertcat(*tau)
        xdot = ca.vertcat(*xdot) if xdot else ca.SX(0, 1)
        T_all = ca.vertcat(*T_all) if T_all else ca.SX(0, 1)
        a_all = ca.vertcat(*a_all) if a_all else ca.SX(0, 1)
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        D = ca.DM(_joint_D(n))
        torque = ca.Function("actuator_torque", [x, u, th, thd, p], [tau],
                             ["x", "u", "theta", "theta_dot", "p"], ["tau"])
        Q = ca.DM(joint_matrix(n)) @ torque(x, u, D @ q, D @ qd, p)
        return {
            "torque": torque,
            "state_derivative": ca.Function("actuator_state_derivative", [x, u, p], [xdot],
                                            ["x", "u", "p"], ["x_dot"]),
            "generalised_forces": ca.Function("actuator_generalised_forces", [x, u, q, qd, p], [Q],
                                              ["x", "u", "q", "qd", "p"], ["Q"]),
            "generator_torques": ca.Function("generator_torques", [x, u, th, thd, p], [T_all],
                                             ["x", "u", "theta", "theta_dot", "p"], ["T"]),
            "activations": ca.Function("activations", [x, u], [a_all], ["x", "u"], ["a"]),
        }

    @property
    def torque(self) -> ca.Function:
        return self._functions["torque"]

    @property
    def state_derivative(self) -> ca.Function:
        return self._functions["state_derivative"]

    @property
    def generalised_forces(self) -> ca.Function:
        return self._functions["generalised_forces"]

    @property
    def generator_torques(self) -> ca.Function:
        return self._functions["generator_torques"]

    @property
    def activations(self) -> ca.Function:
        return self._functions["activations"]

    def evaluate(self, x, u, theta, theta_dot, p=None) -> dict[str, np.ndarray]:
        """Numbers for a batch: rows are samples, shapes (n_t, n_states), (n_t, n_controls), (n_t, n).

        Returns ``tau`` (n_t, n) N m, ``x_dot`` (n_t, n_states), ``T`` (n_t, n_generators) N m and
        ``a`` (n_t, n_generators).
        """
        p = self.default_params() if p is None else np.asarray(p, float).reshape(-1)
        th = np.atleast_2d(np.asarray(theta, float))
        n_t = th.shape[0]

        def cols(v, width):
            v = np.asarray(v, float).reshape(-1, width) if width else np.zeros((n_t, 0))
            return np.broadcast_to(v, (n_t, width)).T

        args = (cols(x, self.n_states), cols(u, self.n_controls), th.T, cols(theta_dot, self.n),
                np.repeat(p[:, None], n_t, axis=1))
        f = self._functions
        return {
            "tau": np.asarray(f["torque"].map(n_t)(*args)).T.reshape(n_t, self.n),
            "x_dot": np.asarray(f["state_derivative"].map(n_t)(args[0], args[1], args[4])).T
            .reshape(n_t, self.n_states),
            "T": np.asarray(f["generator_torques"].map(n_t)(*args)).T.reshape(n_t, len(self.generator_names)),
            "a": np.asarray(f["activations"].map(n_t)(args[0], args[1])).T
            .reshape(n_t, len(self.generator_names)),
        }

    def to_dict(self) -> dict:
        """Plain-data description (for JSON metadata beside results)."""
        out = []
        for j in self.joints:
            if isinstance(j, IdealTorque):
                out.append({"joint": j.name, "type": "IdealTorque", "tau_max_pos_Nm": j.tau_max_pos,
                            "tau_max_neg_Nm": j.tau_max_neg})
                continue
            gens = {}
            for sign, label, g in j.generators:
                gens[label] = {"sign": sign, "name": g.name, "activation": g.activation,
                               "a_bounds": [g.a_min, g.a_max], "source": g.source,
                               **{f: float(getattr(g, f)) for f in _FV_FIELDS + _ACT_FIELDS},
                               **{f: getattr(g, f) for f in _ANGLE_FIELDS}}
            out.append({"joint": j.name, "type": "JointActuator", "positive_label": j.positive_label,
                        "generators": gens})
        return {"joints": out, "param_names": list(self.param_names), "controls": list(self.control_names),
                "states": list(self.state_names)}

    def with_params(self, values: Mapping[str, float]) -> "ArmActuators":
        """A copy with some parameter values changed by name (validated), for instance a
        stronger elbow: ``act.with_params({"elbow.extension.tau_iso": 105.0})``. Names are
        :attr:`param_names` (``<joint>.<direction>.<field>``, or ``<joint>.tau_max_pos`` for
        an ideal torque); the structure (controls, states) stays the same."""
        vals = self.unpack(self.pack(values))
        joints = []
        for j in self.joints:
            if isinstance(j, IdealTorque):
                joints.append(replace(j, tau_max_pos=vals[f"{j.name}.tau_max_pos"],
                                      tau_max_neg=vals[f"{j.name}.tau_max_neg"]))
                continue
            gens = {}
            for _, label, g in j.generators:
                gens[label] = g.replace(**{f: vals[f"{j.name}.{label}.{f}"] for f in g.param_fields})
            joints.append(replace(j, positive=gens[j.positive_label], negative=gens[j.negative_label]))
        return ArmActuators(joints)

    def scaled(self, joint: str, factor: float, direction: str | None = None) -> "ArmActuators":
        """A copy with the isometric strength of ``joint`` (one ``direction``, "flexion" or
        "extension", or both) multiplied by ``factor`` (>= 0 ... a factor of 0 is refused by
        the generators' validation: use an IdealTorque of 0 N m for a free joint)."""
        j = self.joint(joint)
        if isinstance(j, IdealTorque):
            return self.with_params({f"{joint}.tau_max_pos": j.tau_max_pos * factor,
                                     f"{joint}.tau_max_neg": j.tau_max_neg * factor})
        labels = [lab for _, lab, _ in j.generators if direction in (None, lab)]
        if not labels:
            raise ValueError(f"direction must be 'flexion', 'extension' or None, got {direction!r}")
        return self.with_params({f"{joint}.{lab}.tau_iso": getattr(j, "positive" if lab == j.positive_label
                                                                   else "negative").tau_iso * factor
                                 for lab in labels})

    @classmethod
    def from_dict(cls, d: dict) -> "ArmActuators":
        """Inverse of :meth:`to_dict`."""
        joints = []
        for j in d["joints"]:
            if j["type"] == "IdealTorque":
                joints.append(IdealTorque(j["joint"], j["tau_max_pos_Nm"], j["tau_max_neg_Nm"]))
                continue
            pos_label = j["positive_label"]
            neg_label = _LABELS[1 - _LABELS.index(pos_label)]

            def gen(g):
                fields_ = {f: g[f] for f in _FV_FIELDS + _ACT_FIELDS + _ANGLE_FIELDS if f in g}
                return TorqueGenerator(name=g["name"], activation=g["activation"],
                                       a_min=g["a_bounds"][0], a_max=g["a_bounds"][1],
                                       source=g.get("source", ""), **fields_)
            joints.append(JointActuator(j["joint"], gen(j["generators"][pos_label]),
                                        gen(j["generators"][neg_label]), pos_label))
        return cls(joints)

    # -- identity: equal structure and values, hashable, picklable without its Functions --
    def __eq__(self, other) -> bool:
        return isinstance(other, ArmActuators) and self.joints == other.joints

    def __hash__(self) -> int:
        return hash(self.joints)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_functions", None)  # casadi Functions are rebuilt where needed
        return state

    def same_structure(self, other: "ArmActuators") -> bool:
        """Same controls, states and parameter names (values may differ): one built NLP
        serves both."""
        return (self.control_names == other.control_names and self.state_names == other.state_names
                and self.param_names == other.param_names)

    def __repr__(self) -> str:
        def kind(j):
            if isinstance(j, IdealTorque):
                return f"{j.name}: ideal +{j.tau_max_pos:g}/-{j.tau_max_neg:g} N m"
            return (f"{j.name}: {j.positive_label} {j.positive.tau_iso:g} / {j.negative_label} "
                    f"{j.negative.tau_iso:g} N m")
        kinds = ", ".join(kind(j) for j in self.joints)
        return (f"ArmActuators({kinds}; {self.n_controls} controls, {self.n_states} states, "
                f"{self.n_params} params)")


def _joint_names(n: int) -> list[str]:
    """Joint names proximal first: shoulder, elbow (n = 2), shoulder, elbow, wrist (n = 3), else joint1..n."""
    if n in (2, 3):
        return ["shoulder", "elbow", "wrist"][:n]
    return [f"joint{i + 1}" for i in range(n)]


# ---------------------------------------------------------------------------
# default parameters: ONE table, each row with its source
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class ParameterRow:
    """One default value: who, which joint and direction, which quantity, its value in SI, how it was
    obtained (``basis``: measured / fitted / derived / typical / assumed) and its source."""

    sex: str
    joint: str
    direction: str
    quantity: str
    value: float
    unit: str
    basis: str
    source: str


_GYMNAST = ("'Gymnast' data set of the Millard2016TorqueMuscle model, table GymnastWholeBody in RBDL "
            "addons/muscle/Millard2016TorqueMuscle.cc (github.com/rbdl/rbdl), documented in "
            "Millard2016TorqueMuscle.h (Millard, Kleesattel, Harant & Mombaur, 'A reduced muscle model "
            "and planar musculoskeletal model fit for the synthesis of whole body movements'): one elite "
            "male gymnast (21 y, 69.6 kg, 1.732 m); shoulder "
            "flexion/extension from Jackson (2010, PhD thesis, Loughborough University), elbow from "
            "Kentel, King & Mitchell (2011, J Appl Biomech 27:345-354) scaled to Jackson's subject; "
            "C2 Bezier fits to those studies' subject-specific maximal-torque functions")
_SHOULDER_POP = ("'Dynamic shoulder flexion strength for use in occupational risk analysis and clinical "
                 "assessment' (26 men, 25 women, KIN-COM dynamometer; abstract: mean male static flexion "
                 "torque 89.9 N m at 0 deg, women on average half of men), abstract at "
                 "discovery.researcher.life/article/dynamic-shoulder-flexion-strength-for-use-in-"
                 "occupational-risk-analysis-and-clinical-assessment/b47a5faff0d03305b1b2502dd9eae97c "
                 "(authors and year not established here)")
_SHOULDER_RATIO = ("'Isokinetic testing of shoulder strength: normal values', Arch Phys Med Rehabil "
                   "1985;66(6):384-6, PMID 4004537 (31 volunteers: extension stronger than flexion by "
                   "5:4 at both speeds), abstract at ncbi.nlm.nih.gov/pubmed/4004537")
_ELBOW_WOMEN = ("'Muscle strength and contractile kinetics of isometric elbow flexion in girls and women', "
                "Pediatr Exerc Sci 2009;21(3):354-64, doi:10.1123/pes.21.3.354, PMID 19827458 (15 young "
                "women: isometric peak torque 40.5 +/- 8.3 N m)")
_ELBOW_RATIO = ("Lategan L & Kruger PE (2003). Normative isokinetic peak torque values for elbow flexion "
                "and extension in young South African men. Afr J Phys Health Educ Recreat Dance, special "
                "edition, 165-172 (199 men, Cybex 340: flexion/extension ratio 119 %), "
                "ajol.info/index.php/ajpherd/article/view/24648")
_OPENSIM_ACT = ("OpenSim DeGrooteFregly2016Muscle / MeyerFregly2016Muscle property defaults "
                "(activation_time_constant 0.015 s, deactivation_time_constant 0.060 s; opensim-core, "
                "OpenSim/Actuators/), the model of De Groote, Kinney, Rao & Fregly (2016), Ann Biomed Eng, "
                "doi:10.1007/s10439-016-1591-9; typical values, not measured for the arm")


_GYMNAST_WRIST = ("'Gymnast' data set of the Millard2016TorqueMuscle model, table GymnastWholeBody in RBDL "
                  "addons/muscle/Millard2016TorqueMuscle.cc (github.com/rbdl/rbdl), rows joint 5 (wrist), "
                  "direction 0 (extension) and 1 (flexion); documented in Millard2016TorqueMuscle.h: the "
                  "same elite male gymnast (21 y, 69.6 kg, 1.732 m) as the shoulder rows, 'Wrist "
                  "ext/flexion directly from Jackson' (Jackson 2010, PhD thesis, Loughborough "
                  "University); C2 Bezier fits to that subject's maximal-torque functions")
_WRIST_POP = ("Delp SL, Grierson AE & Buchanan TS (1996), 'Maximum isometric moments generated by the wrist "
              "muscles in flexion-extension and radial-ulnar deviation', J Biomech 29(10):1371-1375: 10 "
              "healthy adult males, shoulder abducted 90 deg, elbow flexed 90 deg, forearm constrained; "
              "peak isometric flexion moment 12.2 +/- 3.7 N m (range 5.2-18.7), extension 7.1 +/- 2.1 N m "
              "(3.4-9.4). Abstract read at discovery.researcher.life/topic/radial-ulnar-deviation/7714312 "
              "(the page does not name the paper: title, authors and journal as commonly cited, "
              "not confirmed there)")
_WRIST_SEX_RATIO = ("Napper AD, Sayal MK, Holmes MWR & Cudlip AC (2023), 'Sex differences in wrist strength: "
                    "a systematic review', PeerJ 11:e16557, doi:10.7717/peerj.16557, PMID 38107569 (25 "
                    "studies: females produce about 60-65 % of male flexion/extension strength), abstract "
                    "at ouci.dntb.gov.ua/en/works/4EweEOK9")
_WRIST_SMOOTHING = ("this package: ocp.actuators.fv_max_error for the wrist's G = 6.66 / 6.67 (f_ecc 1.14 / "
                    "1.169): max |f_v - f_v_sharp| = 0.0058 / 0.0049 with smoothing 0.006 (within "
                    "FV_MAX_ERROR = 0.0070), 0.0141 / 0.0123 with the default 0.01 (the normalisation "
                    "1/g(0) grows with G); 0.006 x 36.4 rad/s = 0.22 rad/s, about the elbow's "
                    "0.01 x 18.1 rad/s")
#: The wrist's smoothing (fraction of w_max): keeps the stated error FV_MAX_ERROR for its sharp Hill curve.
_WRIST_SMOOTH = 0.006
#: Women's wrist flexion/extension strength relative to men's: the middle of Napper et al.'s 60-65 %.
_WRIST_FEMALE_RATIO = 0.625


def _G_from_half(f_half: float) -> float:
    """Hill curvature with f(w_max / 2) = f_half: 0.5 / (1 + G / 2) = f_half -> G = 1 / f_half - 2."""
    return 1.0 / f_half - 2.0


def _rows():
    rows = []
    # male: the Gymnast data set (tau_iso, w_max, tv at -w_max, tv at w_max/2 -> G)
    gym = {("shoulder", "extension"): (127.401, 16.249, 1.1, 0.250134, _GYMNAST),
           ("shoulder", "flexion"): (91.1388, 19.0764, 1.23011, 0.249656, _GYMNAST),
           ("elbow", "extension"): (69.8728, 18.45, 1.31709, 0.189676, _GYMNAST),
           ("elbow", "flexion"): (101.384, 18.1, 1.37223, 0.189909, _GYMNAST),
           ("wrist", "extension"): (15.5653, 36.5472, 1.16875, 0.115356, _GYMNAST_WRIST),
           ("wrist", "flexion"): (39.2252, 36.3901, 1.14, 0.115456, _GYMNAST_WRIST)}
    for (joint, d), (tau, wmax, fecc, fhalf, src) in gym.items():
        rows += [
            ParameterRow("male", joint, d, "tau_iso", tau, "N m", "fitted (elite athlete)", src),
            ParameterRow("male", joint, d, "w_max", wmax, "rad/s", "fitted (elite athlete)", src),
            ParameterRow("male", joint, d, "curvature", round(_G_from_half(fhalf), 4), "-",
                         f"derived: G = 1/f - 2 from the tabulated f(w_max/2) = {fhalf}", src),
            ParameterRow("male", joint, d, "ecc_plateau", fecc, "-",
                         "fitted: the tabulated f_v at -w_max, used as the plateau", src),
        ]
        if joint == "wrist":
            rows.append(ParameterRow("male", joint, d, "smoothing", _WRIST_SMOOTH, "-",
                                     "chosen: keeps the smoothing error within FV_MAX_ERROR",
                                     _WRIST_SMOOTHING))
    # female: population data where published, the rest derived or assumed (said per row)
    sf = 0.5 * 89.9
    fem_tau = {
        ("shoulder", "flexion"): (round(sf, 1), "derived: 1/2 x the male mean 89.9 N m of the same study",
                                  _SHOULDER_POP),
        ("shoulder", "extension"): (round(1.25 * sf, 1), "derived: female flexion x 5/4 (sex-pooled ratio)",
                                    f"{_SHOULDER_POP}; {_SHOULDER_RATIO}"),
        ("elbow", "flexion"): (40.5, "measured (isometric, 15 young women)", _ELBOW_WOMEN),
        ("elbow", "extension"): (round(40.5 / 1.19, 1),
                                 "derived: female flexion / 1.19 (ratio measured in men)",
                                 f"{_ELBOW_WOMEN}; {_ELBOW_RATIO}"),
    }
    wrist_src = f"{_WRIST_POP}; {_WRIST_SEX_RATIO}"
    for d, male_mean in (("flexion", 12.2), ("extension", 7.1)):
        fem_tau["wrist", d] = (round(_WRIST_FEMALE_RATIO * male_mean, 1),
                               f"derived: 0.625 x the male population mean {male_mean} N m (isometric, "
                               "10 men; women/men ratio of a systematic review)", wrist_src)
    for (joint, d), (tau, basis, src) in fem_tau.items():
        rows.append(ParameterRow("female", joint, d, "tau_iso", tau, "N m", basis, src))
        for r in [r for r in rows if r.sex == "male" and r.joint == joint and r.direction == d
                  and r.quantity != "tau_iso"]:
            if r.quantity == "smoothing":  # chosen for the curve's shape, which is the male one
                rows.append(replace(r, sex="female"))
            else:
                rows.append(replace(r, sex="female", basis="assumed: the male value (no female data found)"))
    for sex in ("male", "female"):
        for joint in _DEFAULT_JOINTS:
            for d in _LABELS:
                rows += [ParameterRow(sex, joint, d, "tau_act", TAU_ACT, "s", "typical", _OPENSIM_ACT),
                         ParameterRow(sex, joint, d, "tau_deact", TAU_DEACT, "s", "typical", _OPENSIM_ACT)]
    return tuple(rows)


_SEXES = ("male", "female")
#: Joints with default parameters, proximal first: the two-segment arm's, then the wrist.
_DEFAULT_JOINTS = ("shoulder", "elbow", "wrist")

#: The one table of default actuator parameters (SI): male from the Gymnast data set, female from
#: population studies where published; every row has its basis and its source.
DEFAULT_PARAMETERS: tuple[ParameterRow, ...] = _rows()


def _lookup(sex: str, joint: str, direction: str) -> dict[str, ParameterRow]:
    if sex not in _SEXES:
        raise ValueError(f"sex must be one of {_SEXES}, got {sex!r}")
    if joint not in _DEFAULT_JOINTS:
        raise ValueError(f"unknown joint {joint!r}: default parameters exist for {_DEFAULT_JOINTS}")
    if direction not in _LABELS:
        raise ValueError(f"unknown direction {direction!r}: must be one of {_LABELS}")
    key = (sex, joint, direction)
    return {r.quantity: r for r in DEFAULT_PARAMETERS if (r.sex, r.joint, r.direction) == key}


def _positive_label(joint: str, forearm: str) -> str:
    """The positive generator's direction at ``joint``: :data:`POSITIVE_LABELS`, the wrist's swapped
    with the forearm pronated (the sign convention of :func:`ocp.model.human_rom`)."""
    if forearm not in _FOREARMS:
        raise ValueError(f"forearm must be one of {_FOREARMS}, got {forearm!r}")
    pos = POSITIVE_LABELS[joint]
    if joint == "wrist" and forearm == "pronated":
        pos = _LABELS[1 - _LABELS.index(pos)]
    return pos


def default_generator(joint: str, direction: str, sex: str = "male", **overrides) -> TorqueGenerator:
    """The default TorqueGenerator of ``joint`` ("shoulder"/"elbow"/"wrist") in ``direction``
    ("flexion"/"extension") from :data:`DEFAULT_PARAMETERS`; ``overrides`` replace fields."""
    rows = _lookup(sex, joint, direction)
    kw = {q: r.value for q, r in rows.items()}
    sources = list(dict.fromkeys(r.source for r in rows.values()))
    kw.update(name=f"{sex} {joint} {direction}", source=" | ".join(sources))
    kw.update(overrides)
    return TorqueGenerator(**kw)


def default_joint_actuator(joint: str, sex: str = "male", forearm: str = "supinated",
                           **overrides) -> JointActuator:
    """The default JointActuator of an arm joint, positive generator per :data:`POSITIVE_LABELS`.

    ``forearm`` ("supinated", default, or "pronated") only matters at the wrist: it decides
    whether a positive wrist torque (towards increasing ``theta_3 = q3 - q2``) is extension
    (supinated) or flexion (pronated), as in :func:`ocp.model.human_rom`.
    """
    if joint not in POSITIVE_LABELS:
        raise ValueError(f"unknown joint {joint!r}: default actuators exist for {tuple(POSITIVE_LABELS)}")
    pos = _positive_label(joint, forearm)
    neg = _LABELS[1 - _LABELS.index(pos)]
    return JointActuator(joint, default_generator(joint, pos, sex, **overrides),
                         default_generator(joint, neg, sex, **overrides), positive_label=pos)


def _segments(segments) -> int:
    if isinstance(segments, bool) or segments not in (2, 3):
        raise ValueError("segments must be 2 (shoulder and elbow) or 3 (shoulder, elbow and wrist), "
                         f"got {segments!r}")
    return int(segments)


def default_arm_actuators(sex: str = "male", ideal: Mapping[str, float] | None = None,
                          segments: int = 2, forearm: str = "supinated", **overrides) -> ArmActuators:
    """The arm's actuators with default parameters: shoulder and elbow, and the wrist for 3 segments.

    Parameters
    ----------
    sex : {"male", "female"}
    ideal : mapping joint -> tau_max (N m), optional
        Joints to drive with a symmetric :class:`IdealTorque` instead (e.g. ``{"shoulder": 30.0}``).
    segments : {2, 3}
        As :func:`ocp.model.de_leva_arm`: 2 (default) for shoulder and elbow, 3 adds the wrist.
    forearm : {"supinated", "pronated"}
        The wrist's sign convention (see :func:`default_joint_actuator`); as
        :func:`ocp.model.human_rom`, supinated by default.
    **overrides
        TorqueGenerator fields for every generator, e.g. ``activation="direct"``.
    """
    joints = _DEFAULT_JOINTS[:_segments(segments)]
    valid = sorted({f.name for f in fields(TorqueGenerator)} - {"name", "source"})
    bad = sorted(set(overrides) - set(valid))
    if bad:
        raise ValueError(f"unknown TorqueGenerator field(s) {bad}; valid: {valid}")
    if forearm not in _FOREARMS:
        raise ValueError(f"forearm must be one of {_FOREARMS}, got {forearm!r}")
    ideal = dict(ideal or {})
    unknown = sorted(set(ideal) - set(joints))
    if unknown:
        raise ValueError(f"ideal: unknown joint(s) {unknown}; joints: {list(joints)}")
    return ArmActuators([IdealTorque(j, ideal[j]) if j in ideal
                         else default_joint_actuator(j, sex, forearm, **overrides) for j in joints])
