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
``f_ecc / g(0)`` for fast lengthening. Its largest difference from the sharp curve
(:func:`fv_max_error`, units of ``tau_iso``) is ``e ln 2`` at the corner ``w = w_max`` for a
plateau well above 1, and up to ``(1 + G) e ln 2`` over the whole eccentric range as the
plateau falls to 1 (0.028 for G = 3, f_ecc = 1, e = 0.01). The default smoothing
(``TorqueGenerator(smoothing=None)``, :func:`~ocp.actuators.curves.default_smoothing`) is
chosen per curve, at most :data:`FV_SMOOTHING` = 0.01, so that this difference is within
:data:`FV_TARGET_ERROR` = 0.0025 (:data:`FV_MAX_ERROR` is the same bound); a verification
re-simulates every optimum with the sharp curve too (docs/verification.md).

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
and there is no state. With ``activation="drive"`` the control is a drive ``v`` in [0, 1]
and the activation a state with::

    a' = v (a_max - a) / tau_act - (1 - v) (a - a_min) / tau_deact

affine in ``v``, no switch: for each ``a`` exactly the rates of the sharp model (no blend)
with ``u`` in [a_min, a_max]; :func:`equivalent_excitation` recovers that ``u``
(docs/activation_drive.md). :meth:`ArmActuators.with_activation` switches a whole arm.

Parameters
----------
:class:`ArmActuators` packs every parameter in one vector in the order of
:attr:`ArmActuators.param_names`: for a :class:`JointActuator` joint ``j`` and
each of its generators (positive first), ``j.<label>.tau_iso, w_max,
curvature, ecc_plateau, ecc_slope_ratio, smoothing`` then ``angle_opt,
angle_width`` (only with a torque-angle factor) then ``tau_act, tau_deact,
act_smoothing`` (only with activation dynamics; ``tau_act, tau_deact`` with the drive);
for an :class:`IdealTorque` joint ``j.tau_max_pos, j.tau_max_neg``; for a :class:`PassiveJoint` ``j.stiffness,
j.damping, j.rest_angle``. :class:`ParamLayout` is the one place that packs and unpacks it.

Default parameters are in the table :data:`DEFAULT_PARAMETERS` (``strength_table("population")``;
the previous default is ``strength_table("gymnast_original")``); see docs/actuators.md for the
model, the stated errors and the sources.

The package, one concept per module
-----------------------------------
:mod:`~ocp.actuators.curves` (torque-velocity, torque-angle, activation, the smoothing error),
:mod:`~ocp.actuators.generator` (:class:`TorqueGenerator`),
:mod:`~ocp.actuators.activation_modes` (a whole arm's activation mode, the drive's excitation),
:mod:`~ocp.actuators.protocol` (the per-joint :class:`~ocp.actuators.protocol.Actuator` protocol),
one module per actuator type
(:mod:`~ocp.actuators.ideal`, :mod:`~ocp.actuators.joint`, :mod:`~ocp.actuators.passive`),
:mod:`~ocp.actuators.registry`
(:data:`ACTUATOR_TYPES`), :mod:`~ocp.actuators.layout` (:class:`ParamLayout`),
:mod:`~ocp.actuators.arm` (:class:`ArmActuators`), :mod:`~ocp.actuators.tables` (the default
constructors), :mod:`~ocp.actuators.strength_tables` (the named tables), :mod:`~ocp.actuators.sources`
(their sources), :mod:`~ocp.actuators.torque_angle_data` (the torque-angle relations and their angle
conversion), :mod:`~ocp.actuators.table_docs` (the docs' tables), :mod:`~ocp.actuators.validation`.
This module only re-exports.
"""

from ocp.actuators.activation_modes import equivalent_excitation, trajectory_excitation, with_activation
from ocp.actuators.arm import ArmActuators, joint_coordinates_function
from ocp.actuators.curves import (
    ACT_SMOOTHING,
    FV_MAX_ERROR,
    FV_SMOOTHING,
    FV_TARGET_ERROR,
    TAU_ACT,
    TAU_DEACT,
    activation_function,
    activation_rate,
    activation_rate_drive,
    activation_rate_drive_smoothed,
    activation_rate_sharp,
    default_smoothing,
    drive_excitation,
    excitation_drive,
    excitation_drive_smoothed,
    force_velocity,
    force_velocity_exact,
    force_velocity_function,
    force_velocity_sharp,
    fv_error_bound,
    fv_max_error,
    smoothed_excitation,
    torque_angle,
)
from ocp.actuators.exact import exact_curve_actuators
from ocp.actuators.generator import TorqueGenerator
from ocp.actuators.ideal import IdealTorque
from ocp.actuators.joint import JointActuator
from ocp.actuators.layout import ParamLayout
from ocp.actuators.passive import PassiveJoint
from ocp.actuators.protocol import Actuator, ActuatorBase, JointExpressions, Parameter, Variable
from ocp.actuators.registry import (
    ACTUATOR_TYPES,
    PARAMETER_RULES,
    actuator_type,
    build_actuator,
    register_actuator_type,
)
from ocp.actuators.registry import PARAMETER_RULES as _RULES  # noqa: F401  (the old private name)
from ocp.actuators.strength_tables import STRENGTH_TABLES, strength_table
from ocp.actuators.tables import (
    DEFAULT_PARAMETERS,
    POSITIVE_LABELS,
    ParameterRow,
    default_arm_actuators,
    default_generator,
    default_joint_actuator,
)
from ocp.actuators.validation import Rule, check_value

__all__ = [
    "FV_SMOOTHING", "FV_MAX_ERROR", "FV_TARGET_ERROR", "TAU_ACT", "TAU_DEACT", "ACT_SMOOTHING",
    "POSITIVE_LABELS", "DEFAULT_PARAMETERS", "ParameterRow", "STRENGTH_TABLES", "strength_table",
    "force_velocity", "force_velocity_sharp", "torque_angle", "activation_rate",
    "activation_rate_drive", "activation_rate_sharp", "drive_excitation", "excitation_drive",
    "activation_rate_drive_smoothed", "smoothed_excitation", "excitation_drive_smoothed",
    "with_activation", "equivalent_excitation", "trajectory_excitation",
    "force_velocity_function", "activation_function", "fv_max_error",
    "fv_error_bound", "default_smoothing", "force_velocity_exact", "exact_curve_actuators",
    "TorqueGenerator", "IdealTorque", "JointActuator", "PassiveJoint", "ArmActuators", "ParamLayout",
    "default_generator", "default_joint_actuator", "default_arm_actuators",
    "joint_coordinates_function",
    "Actuator", "ActuatorBase", "Variable", "Parameter", "JointExpressions",
    "ACTUATOR_TYPES", "PARAMETER_RULES", "register_actuator_type", "actuator_type", "build_actuator",
    "Rule", "check_value",
]
