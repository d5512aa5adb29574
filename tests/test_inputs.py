"""Torque inputs of the forward simulation: sampled arrays, numpy callables, validation."""

import math
import warnings

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ocp.model import paper_arm
from ocp.simulation.forward import simulate
from ocp.simulation.inputs import Constant, Piecewise, TimeFunction, as_input

Q0 = [np.pi / 4, 0.0]
RTOL = 1e-10
T = np.linspace(0.0, 0.5, 101)


# -- 1. sampled torque arrays, shape (len(t), n) -------------------------------------
def test_sampled_constant_array_equals_constant_input():
    """U of shape (len(t), n) holding one value reproduces the constant input.

    The sampled input restarts CVODES at each of the len(t) - 1 knots, each restart
    contributing an error of order rtol (1 + |q|); the bound len(t) * rtol * (1 + max|q|)
    (6e-8 rad here, rtol = 1e-10) holds the measured difference (1.7e-8 rad).
    """
    U = np.tile([30.0, 0.0], (T.size, 1))
    sampled = simulate(paper_arm(), T, U, Q0, events=("straight",), rtol=RTOL, atol=RTOL)
    const = simulate(paper_arm(), T, [30.0, 0.0], Q0, events=("straight",), rtol=RTOL, atol=RTOL)
    bound = T.size * RTOL * (1 + np.abs(const.q).max())
    np.testing.assert_allclose(sampled.q, const.q, rtol=0, atol=bound)
    np.testing.assert_allclose(sampled.tau, U, rtol=0, atol=1e-12)
    assert abs(sampled.first("straight") - const.first("straight")) < 1e-8
    assert sampled.settings["input"] == "Piecewise"


def test_sampled_ramp_is_piecewise_linear_at_output_times():
    """A sampled array means linear interpolation between the output times, exactly."""
    U = np.column_stack([10.0 + 40.0 * T, 5.0 - 12.0 * T ** 2])
    sampled = simulate(paper_arm(), T, U, Q0, events=())
    pw = simulate(paper_arm(), T, Piecewise(T, U, "linear"), Q0, events=())
    np.testing.assert_array_equal(sampled.q, pw.q)
    np.testing.assert_array_equal(sampled.qd, pw.qd)
    np.testing.assert_allclose(sampled.tau, U, rtol=0, atol=1e-12)
    inp = as_input(U, 2, t=T)
    assert isinstance(inp, Piecewise) and inp.kind == "linear"
    np.testing.assert_array_equal(inp.t, T)


@pytest.mark.parametrize("shape", [(3,), (100, 2), (101, 3), (2, 101), (101, 2, 1), (1, 2)])
def test_torque_array_of_other_shape_is_refused(shape):
    with pytest.raises(ValueError) as err:
        simulate(paper_arm(), T, np.ones(shape), Q0, events=())
    msg = str(err.value)
    assert msg.startswith("torque: ")
    assert f"got an array of shape {shape}" in msg
    assert "(2,) for a constant torque" in msg
    assert "(101, 2) for samples at the output times t" in msg
    assert "Piecewise" in msg


def test_sampled_torque_must_be_finite():
    U = np.tile([30.0, 0.0], (T.size, 1))
    U[7, 1] = np.nan
    with pytest.raises(ValueError, match=r"torque: samples must be finite \(non-finite at t = 0\.035 s\)"):
        simulate(paper_arm(), T, U, Q0, events=())


# -- 2. numpy-style callables --------------------------------------------------------
def _rhs_time_varying(tau_of_t):
    """Hand-written paper-arm RHS with joint torques tau(t), y = (a, b, a', b').

    Joint torques (tau_s, tau_e) act as segment moments (tau_s - tau_e, tau_e).
    """
    L1, c1, c2, m1, m2, I1, I2, g = 1.0, 0.5, 0.5, 0.5, 0.5, 0.02, 0.02, 9.81
    h = m2 * L1 * c2
    M11, M22 = I1 + m1 * c1 ** 2 + m2 * L1 ** 2, I2 + m2 * c2 ** 2
    ga, gb = (m1 * c1 + m2 * L1) * g, m2 * c2 * g

    def f(t, y):
        a, b, ad, bd = y
        tau_s, tau_e = tau_of_t(t)
        Q1, Q2 = tau_s - tau_e, tau_e
        s, co = np.sin(a - b), np.cos(a - b)
        M12 = h * co
        r1 = Q1 - h * s * bd * bd - ga * np.cos(a)
        r2 = Q2 + h * s * ad * ad - gb * np.cos(b)
        det = M11 * M22 - M12 * M12
        return [ad, bd, (M22 * r1 - M12 * r2) / det, (M11 * r2 - M12 * r1) / det]

    return f


NUMPY_CALLABLES = {
    "list": (lambda t: [30 * np.cos(t), 0.0], lambda t: (30 * math.cos(t), 0.0)),
    "array": (lambda t: np.array([30.0 * np.sin(t), 0 * t]), lambda t: (30 * math.sin(t), 0.0)),
    "elbow": (lambda t: np.hstack([20 + np.tanh(5 * t), 4 * np.sin(3 * t) ** 2]),
              lambda t: (20 + math.tanh(5 * t), 4 * math.sin(3 * t) ** 2)),
    "where": (lambda t: [np.where(t < 0.2, 30.0, 30.0 - 50.0 * (t - 0.2)), np.exp(-t)],
              lambda t: (30.0 if t < 0.2 else 30.0 - 50.0 * (t - 0.2), math.exp(-t))),
}


@pytest.mark.parametrize("name", list(NUMPY_CALLABLES))
def test_numpy_callable_is_exact_and_silent(name):
    """A numpy callable stays a CasADi expression in the ODE and emits no warning.

    Reference: scipy DOP853 on a hand-written RHS at rtol = atol = 1e-12, evaluating
    the same torque law with ``math``. Both evaluate the input exactly inside their
    steps, so the difference is CVODES's error at rtol = 1e-10: measured 3e-10 to 2e-8
    rad (the ``where`` case has a kink at 0.2 s); bound 1e-7 rad. (A *jump* inside a
    callable is stepped over, not resolved: use a Piecewise input for jumps.)
    """
    f_ca, f_ref = NUMPY_CALLABLES[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = simulate(paper_arm(), T, f_ca, Q0, events=("straight",), rtol=RTOL, atol=RTOL)
    ref = solve_ivp(_rhs_time_varying(f_ref), (T[0], T[-1]), [*Q0, 0.0, 0.0], method="DOP853",
                    t_eval=T, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.q, ref.y[:2].T, rtol=0, atol=1e-7)
    np.testing.assert_allclose(r.tau, [f_ref(s) for s in T], rtol=0, atol=1e-12)
    assert r.settings["input"] == "TimeFunction"


def test_numpy_callable_leaves_casadi_numpy_mode_alone():
    mode = ca.GlobalOptions.getNumpyMode()
    TimeFunction(lambda t: [np.sin(t), np.cos(t)]).expression(ca.SX.sym("t"), 2)
    assert ca.GlobalOptions.getNumpyMode() == mode


@pytest.mark.parametrize("f", [lambda t: [30 * math.sin(t), 0.0],
                               lambda t: [30 * math.exp(-t) + t, 0.0],
                               lambda t: np.array([np.sin(t), 0.0], dtype=float)])
def test_callable_converting_the_symbol_to_float_is_refused(f):
    """math.sin(SX) silently gives NaN; the input must say what to do instead."""
    with pytest.raises(TypeError, match=r"torque: the function converted the CasADi symbol t to a "
                                        r"float.*use numpy ufuncs \(np\.sin, \.\.\.\) or casadi "
                                        r"functions"):
        simulate(paper_arm(), T, f, Q0, events=())


def test_callable_branching_on_t_is_refused():
    with pytest.raises(TypeError, match=r"torque: the function cannot be called with a CasADi "
                                        r"symbol t .*use numpy ufuncs \(np\.sin, \.\.\.\) or casadi "
                                        r"functions \(casadi\.sin, \.\.\.\); for branching use "
                                        r"casadi\.if_else\(t < t1, a, b\) or a Piecewise input"):
        simulate(paper_arm(), T, lambda t: [30.0 if t < 0.1 else 0.0, 0.0], Q0, events=())


def test_callable_with_wrong_count_or_non_finite_values_is_refused():
    with pytest.raises(ValueError, match=r"torque: the function must return 2 values \(one per joint\), got 3"):
        simulate(paper_arm(), T, lambda t: [t, t, t], Q0, events=())
    with pytest.raises(ValueError, match=r"torque: the function is not finite at t = 0(\.0)? s"):
        simulate(paper_arm(), T, lambda t: [1 / t, 0.0], Q0, events=())


# -- 4. other inputs -----------------------------------------------------------------
@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Piecewise([0.0, np.nan, 0.5], [[30, 0], [0, 0]]),
         r"t: knot times must be finite, got \[0\.0, nan, 0\.5\]"),
        (lambda: Piecewise([0.0, 0.2, np.inf], [[30, 0], [0, 0]]),
         r"t: knot times must be finite, got \[0\.0, 0\.2, inf\]"),
        (lambda: Piecewise([[0.0, 0.2], [0.3, 0.5]], [[30, 0], [0, 0], [1, 1]]),
         r"t: knot times must be a 1-D array of >= 2 values, got shape \(2, 2\)"),
        (lambda: Piecewise([0.0, 0.3, 0.2], [[30, 0], [0, 0]]),
         r"t: knot times must be strictly increasing, got t\[1\] = 0\.3 >= t\[2\] = 0\.2"),
        (lambda: Piecewise([0.0, 0.2, 0.5], np.zeros((2, 2, 1))),
         r"values: expected a 2-D array \(rows at the knots, one column per joint\), got shape \(2, 2, 1\)"),
        (lambda: Piecewise([0.0, 0.2, 0.5], [[30, 0], [np.nan, 0]]), r"values: torques must be finite"),
        (lambda: Piecewise([0.0, 0.2, 0.5], [[30, 0]] * 2, "cubic"), r"kind must be 'constant' or 'linear'"),
        (lambda: Constant([np.nan, 0.0]), r"value: torques must be finite, got \[nan, 0\.0\]"),
        (lambda: Constant([[1.0, 2.0], [3.0, 4.0]]),
         r"value: expected a 1-D array \(one torque per joint\), got shape \(2, 2\)"),
        (lambda: TimeFunction(3.0), r"f: expected a callable of t, got float"),
    ],
)
def test_input_objects_validate_their_fields(make, message):
    with pytest.raises((ValueError, TypeError), match=message):
        make()


def test_input_objects_must_match_the_chain():
    with pytest.raises(ValueError, match=r"torque: expected 2 values \(one per joint\), got 3"):
        simulate(paper_arm(), T, Constant([30.0, 0.0, 1.0]), Q0, events=())
    with pytest.raises(ValueError, match=r"torque: expected 2 columns \(one per joint\), got 3"):
        simulate(paper_arm(), T, Piecewise([0.0, 0.5], [[30, 0, 1]]), Q0, events=())
    with pytest.raises(TypeError, match=r"torque: expected an array_like of numbers, a Constant, "
                                        r"Piecewise, TimeFunction or callable, got 'abc'"):
        simulate(paper_arm(), T, "abc", Q0, events=())
    with pytest.raises(TypeError, match=r"torque: expected an array_like of numbers.*got None"):
        simulate(paper_arm(), T, None, Q0, events=())
    # a list Constant works like an array
    a = simulate(paper_arm(), T, Constant([30.0, 0.0]), Q0, events=())
    b = simulate(paper_arm(), T, [30.0, 0.0], Q0, events=())
    np.testing.assert_array_equal(a.q, b.q)
