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
    "force_velocity_function", "activation_function", "fv_max_error", "force_velocity_exact",
    "fv_error_bound", "default_smoothing", "FV_TARGET_ERROR",
    "activation_rate_drive", "activation_rate_sharp", "drive_excitation", "excitation_drive",
]

#: Largest smoothing width of f_v, as a fraction of w_max: the corner at w_max is rounded by about
#: ``FV_SMOOTHING ln 2`` = 0.0069. It is the default only where it keeps the error within
#: :data:`FV_TARGET_ERROR` (a plateau well above 1); :func:`default_smoothing` gives the default of
#: every other curve.
FV_SMOOTHING = 0.01
#: Bound on ``max_w |f_v(w) - f_v_sharp(w)|`` (units of tau_iso) that the *default* smoothing
#: (:func:`default_smoothing`) keeps, whatever the curve's shape: 0.0025, so that the optimum's
#: objective moves by well under 0.1 % (measured in docs/actuators.md) against the 1 % verification
#: tolerance. A smoothing given explicitly has the error :func:`fv_max_error` (or the quick
#: :func:`fv_error_bound`) says, which for a plateau near 1 is up to ``(1 + G) smoothing ln 2``.
FV_TARGET_ERROR = 0.0025
#: Deprecated name of FV_TARGET_ERROR: the error of every generator built with the default smoothing
#: is within it. (It was the error of FV_SMOOTHING, which holds only for a plateau well above 1.)
FV_MAX_ERROR = FV_TARGET_ERROR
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


def force_velocity_exact(w, w_max, G, f_ecc, k=1.0):
    """The sharp curve :func:`force_velocity_sharp` as a CasADi expression (SX, MX, DM or float):
    what the exact-curve re-simulation of a verification integrates (not for an NLP: its
    derivatives jump at ``w = 0`` (the second) and at ``w = w_max`` (the first)).

    ``(1 - x_c) / (1 + G x_c) + A y / (A + y)`` with ``x_c = min(max(x, 0), 1)``,
    ``y = -k (1 + G) min(x, 0)``, ``A = f_ecc - 1``: each term is the sharp branch on its side and
    0 (or 1) on the other, with no division by zero anywhere.
    """
    x = w / w_max
    x_c = ca.fmin(ca.fmax(x, 0), 1)
    y = -k * (1 + G) * ca.fmin(x, 0)
    A = f_ecc - 1
    return (1 - x_c) / (1 + G * x_c) + A * y / (A + y + _TINY)


def torque_angle(theta, angle_opt, angle_width):
    """Gaussian torque-angle factor exp(-((theta - angle_opt) / angle_width)^2), 1 at angle_opt."""
    return ca.exp(-((theta - angle_opt) / angle_width) ** 2)


def activation_rate(u, a, tau_act, tau_deact, b=ACT_SMOOTHING):
    """First-order activation dynamics a' = (u - a) / tau(u, a), tau blended by tanh; 1/s."""
    d = u - a
    s = 0.5 * (1 + ca.tanh(d / b))
    return d * (s / tau_act + (1 - s) / tau_deact)


def activation_rate_drive(v, a, tau_act, tau_deact, a_min=0.0, a_max=1.0):
    """The drive form of first-order activation dynamics, 1/s (docs/activation_drive.md)::

        a' = v (a_max - a) / tau_act - (1 - v) (a - a_min) / tau_deact,   v in [0, 1]

    Affine in the drive ``v``: for fixed ``a`` it sweeps exactly the rates the sharp model
    (:func:`activation_rate_sharp`) reaches with excitations in [a_min, a_max], ``v = 1`` giving
    the rate of ``u = a_max`` and ``v = 0`` that of ``u = a_min``. CasADi expressions or floats.
    """
    return v * (a_max - a) / tau_act - (1 - v) * (a - a_min) / tau_deact


def activation_rate_drive_smoothed(v, a, tau_act, tau_deact, b=ACT_SMOOTHING, a_min=0.0, a_max=1.0):
    """The drive form of the smoothed activation dynamics, 1/s (docs/activation_drive.md)::

        a' = v R(a_max; a) + (1 - v) R(a_min; a),   v in [0, 1]

    with ``R(u; a)`` the smoothed rate :func:`activation_rate` (smoothing ``b``). For fixed
    ``a``, ``R`` increases strictly with ``u`` while ``tau_deact / tau_act < 11.03`` (the
    smallest slope is ``1/tau_deact - 0.0997 (1/tau_act - 1/tau_deact)``), so the drive sweeps
    exactly the rates :func:`activation_rate` reaches with excitations in [a_min, a_max]: the
    same model, with the switch moved out of the control. CasADi expressions or floats.
    """
    return (v * activation_rate(a_max, a, tau_act, tau_deact, b)
            + (1 - v) * activation_rate(a_min, a, tau_act, tau_deact, b))


def smoothed_excitation(a, a_dot, tau_act, tau_deact, b=ACT_SMOOTHING, a_min=0.0, a_max=1.0,
                        iterations=60):
    """The excitation ``u`` in [a_min, a_max] whose smoothed rate (:func:`activation_rate`) at
    activation ``a`` is ``a_dot`` (1/s): the inverse of the strictly increasing ``R(u; a)`` by
    bisection, numpy, vectorised (``iterations`` halvings: 2^-60 of the interval). Rates outside
    ``[R(a_min; a), R(a_max; a)]`` give the nearer bound."""
    a, a_dot = np.broadcast_arrays(np.asarray(a, float), np.asarray(a_dot, float))
    ta, td, bb = (np.broadcast_to(np.asarray(x, float), a.shape) for x in (tau_act, tau_deact, b))

    def rate(u):
        d = u - a
        sw = 0.5 * (1 + np.tanh(d / bb))
        return d * (sw / ta + (1 - sw) / td)

    lo, hi = np.full(a.shape, float(a_min)), np.full(a.shape, float(a_max))
    for _ in range(int(iterations)):
        mid = 0.5 * (lo + hi)
        up = rate(mid) < a_dot
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return 0.5 * (lo + hi)


def excitation_drive_smoothed(u, a, tau_act, tau_deact, b=ACT_SMOOTHING, a_min=0.0, a_max=1.0):
    """The drive ``v`` in [0, 1] whose rate (:func:`activation_rate_drive_smoothed`) equals the
    smoothed model's at excitation ``u`` in [a_min, a_max] and activation ``a``; numpy."""
    a = np.asarray(a, float)

    def rate(x):
        d = x - a
        sw = 0.5 * (1 + np.tanh(d / b))
        return d * (sw / tau_act + (1 - sw) / tau_deact)

    lo, hi = rate(np.full(a.shape, float(a_min))), rate(np.full(a.shape, float(a_max)))
    return (rate(np.asarray(u, float)) - lo) / (hi - lo)


def activation_rate_sharp(u, a, tau_act, tau_deact):
    """The sharp (unsmoothed) first-order model ``a' = (u - a)/tau_act`` if ``u >= a`` else
    ``(u - a)/tau_deact``, 1/s; numpy, vectorised (the model :func:`activation_rate` smooths)."""
    d = np.asarray(u, float) - np.asarray(a, float)
    return np.where(d >= 0, d / tau_act, d / tau_deact)


def drive_excitation(a, a_dot, tau_act, tau_deact):
    """The excitation ``u`` (activation units) whose sharp-model rate at activation ``a`` is
    ``a_dot`` (1/s): ``a + tau_act a'`` where ``a' >= 0``, else ``a + tau_deact a'``; numpy,
    vectorised. With ``a_dot`` a drive form's rate it is in [a_min, a_max]."""
    a, a_dot = np.asarray(a, float), np.asarray(a_dot, float)
    return a + np.where(a_dot >= 0, tau_act, tau_deact) * a_dot


def excitation_drive(u, a, tau_act, tau_deact, a_min=0.0, a_max=1.0):
    """The drive ``v`` in [0, 1] whose rate (:func:`activation_rate_drive`) equals the sharp
    model's at excitation ``u`` in [a_min, a_max] and activation ``a``; numpy, vectorised (the
    inverse of :func:`drive_excitation` through the rate)."""
    a = np.asarray(a, float)
    up, down = (a_max - a) / tau_act, (a - a_min) / tau_deact  # never both 0: a_min < a_max
    return (activation_rate_sharp(u, a, tau_act, tau_deact) + down) / (up + down)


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
    """Largest |f_v - f_v_sharp| over normalised velocities ``x`` (default -50..50 w_max, spacing
    2e-5 near the corners; about a second).

    It is ``eps ln 2`` (at the corner ``w = w_max``) for a plateau well above 1, and grows to
    ``(1 + G) eps ln 2`` over the whole eccentric range (the normalisation ``1 / g(0)``, no longer
    balanced by the eccentric branch) as the plateau falls to 1: 0.0069 for G = 3 and f_ecc = 1.4,
    0.028 for f_ecc = 1 at eps = 0.01.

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



def _quick_grid():
    """About 2500 normalised velocities that hold the maximum of |f_v - f_v_sharp|: dense
    geometric spacing at the corners 0 and 1, to -50 w_max and 2 w_max."""
    g = np.logspace(-6, 0, 600)
    return np.unique(np.concatenate([-np.logspace(-6, np.log10(50.0), 900), [0.0, 1.0], g, 1 - g,
                                     1 + g]))


_QUICK_X = _quick_grid()


@lru_cache(maxsize=1024)
def fv_error_bound(G, f_ecc, k=1.0, eps=FV_SMOOTHING) -> float:
    """:func:`fv_max_error` (units of tau_iso) on a quick grid of about 2500 velocities
    (milliseconds), within 0.1 % of the dense value (tests/test_fv_error.py)."""
    return fv_max_error(float(G), float(f_ecc), float(k), float(eps), _QUICK_X)[0]


@lru_cache(maxsize=1024)
def default_smoothing(G, f_ecc, k=1.0, target=FV_TARGET_ERROR) -> float:
    """The default smoothing of a curve: the largest ``eps <= FV_SMOOTHING`` (3 significant
    digits, rounded down) with ``fv_error_bound(G, f_ecc, k, eps) <= target``.

    The error grows with ``eps`` (in proportion at the corner, faster on a plateau near 1):
    found by bisection, then checked. For the default generators (plateaus 1.1-1.4, G = 2-6.7) it is
    0.0036 or 0.0035; for a plateau of 1 and G = 3 about 0.0009.
    """
    G, f_ecc, k, target = float(G), float(f_ecc), float(k), float(target)
    if fv_error_bound(G, f_ecc, k, FV_SMOOTHING) <= target:
        return FV_SMOOTHING
    lo, hi = 1e-6, FV_SMOOTHING  # the error grows with eps: bisect for the largest within target
    for _ in range(30):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if fv_error_bound(G, f_ecc, k, mid) <= target else (lo, mid)
    eps = _round_down(lo)
    while fv_error_bound(G, f_ecc, k, eps) > target:
        eps = _round_down(0.99 * eps)
    return eps


def _round_down(v: float) -> float:
    """``v`` rounded down to 3 significant digits."""
    scale = 10.0 ** (np.floor(np.log10(v)) - 2)
    return float(f"{np.floor(v / scale) * scale:.3g}")
