"""The actuator curves: Hill torque-velocity (smooth and sharp), torque-angle, activation dynamics.

CasADi expressions (SX, MX or DM; floats too) of the model in the package docstring of
:mod:`ocp.actuators` and docs/actuators.md, their cached :class:`casadi.Function` forms and the
stated smoothing error (:func:`fv_max_error`).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = [
    "FV_SMOOTHING", "FV_MAX_ERROR", "TAU_ACT", "TAU_DEACT", "ACT_SMOOTHING",
    "force_velocity", "force_velocity_sharp", "torque_angle", "activation_rate",
    "force_velocity_function", "activation_function", "fv_max_error",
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

