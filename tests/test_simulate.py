"""The forward-dynamics path: accuracy, invariants, events and inputs."""

import signal
import subprocess
import sys
import time

import casadi as ca
import numpy as np
import pytest
from reference import paper_rhs
from scipy.integrate import solve_ivp

from ocp.model import Chain, paper_arm
from ocp.model.conventions import to_generalised, to_joint
from ocp.model.dynamics import Dynamics
from ocp.simulation.forward import simulate
from ocp.simulation.inputs import Piecewise

Q0 = [np.pi / 4, 0.0]
T1 = np.linspace(0.0, 1.0, 1001)


@pytest.fixture(scope="module")
def paper_run():
    return simulate(paper_arm(), T1, [30.0, 0.0], Q0, convention="segment",
                    events=("straight", "joint_extremum"), rtol=1e-11, atol=1e-11)


@pytest.fixture(scope="module")
def scipy_run():
    def straight(t, y):
        return y[0] - y[1]

    return solve_ivp(paper_rhs(), (0, 1), [np.pi / 4, 0, 0, 0], method="DOP853", t_eval=T1,
                     rtol=1e-13, atol=1e-13, events=straight, dense_output=True)


def test_paper_case_matches_independent_integrator(paper_run, scipy_run):
    """Trajectory agrees with scipy's DOP853 on a hand-written RHS to 1e-6 rad over [0, 1] s.

    Both integrate at rtol <= 1e-11; the acceptance bound 1e-6 rad leaves the
    measured difference (~1e-8) two orders of margin for chaotic-ish growth.
    """
    y = scipy_run.y
    assert np.abs(paper_run.q - y[:2].T).max() < 1e-6
    assert np.abs(paper_run.qd - y[2:].T).max() < 1e-5 * np.abs(y[2:]).max()


def test_first_straight_instant(paper_run, scipy_run):
    """First alpha = beta instant agrees with scipy's event root to 1e-6 s and is a true root.

    At the located time, |alpha - beta| < 1e-9 rad: Newton stops at 1e-12 s and
    |alpha' - beta'| ~ 20 rad/s, so the root is met far below 1e-9.
    """
    t_star = paper_run.first("straight")
    assert abs(t_star - scipy_run.t_events[0][0]) < 1e-6
    a, b = paper_run.state_at(t_star)[:2]
    assert abs(a - b) < 1e-9
    assert 0.3 < t_star < 0.4  # read off the paper's Fig. 3a (intersection near 0.35 s)


def test_work_energy_balance(paper_run):
    """E(t) - E(0) equals the work of the applied moments.

    Tolerance 1e-7 relative to the largest work (~440 J) at rtol = 1e-11: the
    integration error accumulated over ~1e4 steps.
    """
    W = paper_run.work
    assert np.abs(paper_run.work_energy_residual).max() < 1e-7 * np.abs(W).max()
    # the work itself: 30 N m times the proximal rotation, computed independently
    np.testing.assert_allclose(W, 30.0 * (paper_run.q[:, 0] - Q0[0]), rtol=1e-9, atol=1e-9)


def test_energy_conserved_without_torque():
    """Zero torque: relative energy drift below 1e-8 over 2 s at rtol = atol = 1e-12."""
    t = np.linspace(0, 2, 401)
    r = simulate(paper_arm(), t, [0.0, 0.0], [0.3, -1.0], [2.0, -3.0], events=(),
                 rtol=1e-12, atol=1e-12)
    E = r.energy
    drift = np.abs(E - E[0]).max() / (np.abs(r.kinetic).max() + np.abs(r.potential).max())
    assert drift < 1e-8


def test_three_segment_energy_and_residual():
    """A three-segment chain conserves energy and satisfies Lagrange's equation along its path.

    The residual is evaluated with q'' from central differences of the integrated q'
    (not from the forward dynamics), so it checks the integration, not an identity.
    Central differences have error h^2/6 q''''; halving h must divide the residual by
    about 4 (measured order within 2 +- 0.3).
    """
    ch = Chain.from_arrays([0.3, 0.3, 0.2], [2.0, 1.2, 0.5], [0.02, 0.01, 0.003], g=9.81)
    dyn = Dynamics(ch)
    errs = []
    for h in (2e-3, 1e-3):
        t = np.arange(0, 0.5 + h / 2, h)
        r = simulate(ch, t, [5.0, 2.0, 0.5], [0.5, 0.0, -0.3], events=(), rtol=1e-12,
                     atol=1e-12)
        qdd_fd = (r.qd[2:] - r.qd[:-2]) / (2 * h)
        res = dyn.residual(r.q[1:-1], r.qd[1:-1], qdd_fd, r.Q[1:-1])
        errs.append(np.abs(res).max())
        assert np.abs(r.work_energy_residual).max() < 1e-8 * (1 + np.abs(r.work).max())
    order = np.log2(errs[0] / errs[1])
    assert 1.7 < order < 2.3, (errs, order)


def test_conventions_agree_when_elbow_free():
    """Joint torques (30, 0) and segment moments (30, 0) are the same strike (to 1e-12)."""
    t = np.linspace(0, 0.4, 41)
    a = simulate(paper_arm(), t, [30.0, 0.0], Q0, convention="joint", events=())
    b = simulate(paper_arm(), t, [30.0, 0.0], Q0, convention="segment", events=())
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    tau = np.array([[12.0, -4.0], [3.0, 5.0]])
    np.testing.assert_allclose(to_joint(to_generalised(tau, "joint"), "segment"), tau)
    np.testing.assert_allclose(to_generalised([30.0, 5.0], "joint"), [25.0, 5.0])


def test_elbow_torque_mapping_in_simulation():
    """Joint torques (tau_s, tau_e) simulate as segment moments (tau_s - tau_e, tau_e)."""
    t = np.linspace(0, 0.3, 31)
    a = simulate(paper_arm(), t, [20.0, 8.0], Q0, convention="joint", events=())
    b = simulate(paper_arm(), t, [12.0, 8.0], Q0, convention="segment", events=())
    np.testing.assert_allclose(a.q, b.q, atol=1e-11)
    np.testing.assert_allclose(b.tau[0], [20.0, 8.0])


def test_input_kinds_agree():
    """Sampled and time-function inputs reproduce a reference built another way.

    Piecewise constant: equals two constant-torque runs chained at the switch.
    Piecewise linear: equals the same profile as a CasADi time function (continuous, so
    CVODES resolves it). Tolerance 1e-8 rad: a few integrator tolerances (rtol 1e-10).
    """
    ch = paper_arm()
    knots = np.array([0.0, 0.123, 0.5])
    pw = simulate(ch, [0.0, 0.123, 0.5], Piecewise(knots, [[30, 0], [-30, 0]]), Q0, events=())
    first = simulate(ch, [0.0, 0.123], [30, 0], Q0, events=())
    second = simulate(ch, [0.123, 0.5], [-30, 0], first.q[-1], first.qd[-1], events=())
    np.testing.assert_allclose(pw.q[-1], second.q[-1], atol=1e-8)
    np.testing.assert_allclose(pw.tau[:, 0], [30, -30, -30])
    t = np.linspace(0, 0.5, 51)
    lin = simulate(ch, t, Piecewise(knots, [[0, 0], [10, 5], [30, 0]], "linear"), Q0,
                   events=())
    f = lambda s: [ca.if_else(s < 0.123, s / 0.123 * 10, 10 + (s - 0.123) / 0.377 * 20),  # noqa: E731
                   ca.if_else(s < 0.123, s / 0.123 * 5, 5 - (s - 0.123) / 0.377 * 5)]
    fn = simulate(ch, t, f, Q0, events=())
    np.testing.assert_allclose(lin.q, fn.q, atol=1e-8)
    np.testing.assert_allclose(lin.tau[-1], [30, 0], atol=1e-12)


def test_dataframe_columns(paper_run):
    from ocp.simulation.trajectory import CONTRACT_COLUMNS

    df = paper_run.to_dataframe()
    # the contract's columns in order, then the velocity components (appended, m/s)
    assert list(df.columns) == CONTRACT_COLUMNS + ["cm_vx", "cm_vy", "hand_vx", "hand_vy"]
    assert len(df) == 1001
    assert df["joint_angle_deg"].iloc[0] == pytest.approx(180 - 45)


def test_simulate_rejects_bad_input():
    ch = paper_arm()
    with pytest.raises(ValueError, match="strictly increasing"):
        simulate(ch, [0, 0.5, 0.5], [30, 0], Q0)
    with pytest.raises(ValueError, match="torque: expected 2 values"):
        simulate(ch, T1, [30, 0, 1], Q0)
    with pytest.raises(ValueError, match="q0: expected 2"):
        simulate(ch, T1, [30, 0], [0.1])
    with pytest.raises(ValueError, match="convention must be one of"):
        simulate(ch, T1, [30, 0], Q0, convention="joints")
    with pytest.raises(ValueError, match="unknown event 'straigth'"):
        simulate(ch, T1, [30, 0], Q0, events=("straigth",))
    with pytest.raises(TypeError):
        simulate(ch, T1, [30, 0], Q0, rtoll=1e-6)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(t=[[0.0, 0.2], [0.3, 0.5]]), ValueError,
         r"t: output times must be a 1-D array, got shape \(2, 2\)"),
        (dict(t=[0.0, np.nan, 1.0]), ValueError, r"t: output times must be finite"),
        (dict(t=["a", "b"]), TypeError, r"t: expected an array_like of numbers"),
        (dict(q0=[[0.7], [0.0], [0.1]]), ValueError,
         r"q0: expected 2 values \(shape \(2,\)\), got shape \(3, 1\)"),
        (dict(q0=[0.1]), ValueError, r"q0: expected 2 values \(shape \(2,\)\), got shape \(1,\)"),
        (dict(q0=[0.1, np.nan]), ValueError, r"q0: values must be finite, got \[0\.1, nan\]"),
        (dict(qd0=[0.0, np.inf]), ValueError, r"qd0: values must be finite, got \[0\.0, inf\]"),
        (dict(q0="ab"), TypeError, r"q0: expected an array_like of numbers, got 'ab'"),
        (dict(rtol=np.inf), ValueError, r"rtol: must be a finite number > 0, got inf"),
        (dict(atol=np.nan), ValueError, r"atol: must be a finite number > 0, got nan"),
        (dict(rtol=None), TypeError, r"rtol: must be a finite number > 0, got None"),
        (dict(atol=-1e-9), ValueError, r"atol: must be a finite number > 0, got -1e-09"),
        (dict(max_num_steps=0), ValueError, r"max_num_steps: must be an integer >= 1, got 0"),
        (dict(max_num_steps=-1), ValueError, r"max_num_steps: must be an integer >= 1, got -1"),
        (dict(max_num_steps=1.5), ValueError, r"max_num_steps: must be an integer >= 1, got 1\.5"),
        (dict(events="straight"), TypeError,
         r"events: expected a sequence of event names such as \('straight',\), got the string 'straight'"),
        (dict(method="rk45"), ValueError, r"method: must be 'adams' or 'bdf', got 'rk45'"),
        (dict(chain="arm"), TypeError, r"chain: expected an ocp\.model\.Chain, got str"),
    ],
)
def test_simulate_names_the_bad_field(kwargs, error, message):
    """Each malformed argument is refused at once, before any integration, by name."""
    args = dict(chain=paper_arm(), t=np.linspace(0, 0.2, 21), torque=[30.0, 0.0], q0=Q0, events=())
    args.update(kwargs)
    with pytest.raises(error, match=message):
        simulate(**args)


def test_column_vector_initial_state_is_accepted():
    """Vector-like shapes (n, 1) and (1, n) are the same initial state as (n,)."""
    t = np.linspace(0, 0.2, 21)
    a = simulate(paper_arm(), t, [30.0, 0.0], Q0, events=())
    b = simulate(paper_arm(), t, [30.0, 0.0], np.reshape(Q0, (2, 1)), np.zeros((1, 2)), events=())
    np.testing.assert_array_equal(a.q, b.q)


_SIGINT_CHILD = r"""
import signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # even if the parent ignores SIGINT
from ocp.model import paper_arm
from ocp.simulation.forward import simulate
kw = dict(events=(), rtol=1e-12, atol=1e-12, max_num_steps=10**9)
# warm-up: builds and caches the integrator, so the signal arrives inside CVODES
simulate(paper_arm(), [0.0, 0.01], [0.0, 0.0], [0.3, -1.0], [2.0, -3.0], **kw)
print("ready", flush=True)
try:
    # ~2 s of CPU per 1000 s simulated: this run cannot end before the signal
    simulate(paper_arm(), [0.0, 1e6], [0.0, 0.0], [0.3, -1.0], [2.0, -3.0], **kw)
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
    sys.exit(130)
print("finished", flush=True)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_raises_keyboard_interrupt():
    """SIGINT during CVODES is a KeyboardInterrupt, not a 'CVODES failed' RuntimeError."""
    proc = subprocess.Popen([sys.executable, "-c", _SIGINT_CHILD], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert "try a looser" not in err
    assert "RuntimeError" not in err, err
    assert out.strip() == "KeyboardInterrupt", (out, err)
    assert proc.returncode == 130, err


_SIGTERM_CHILD = r"""
import signal, sys
class Terminated(BaseException):
    pass
def on_term(signum, frame):  # a study's clean shutdown: raise, unwind, exit 143
    raise Terminated()
signal.signal(signal.SIGTERM, on_term)
from ocp.model import paper_arm
from ocp.simulation.forward import simulate
kw = dict(events=(), rtol=1e-12, atol=1e-12, max_num_steps=10**9)
simulate(paper_arm(), [0.0, 0.01], [0.0, 0.0], [0.3, -1.0], [2.0, -3.0], **kw)
print("ready", flush=True)
try:
    simulate(paper_arm(), [0.0, 1e6], [0.0, 0.0], [0.3, -1.0], [2.0, -3.0], **kw)
except Terminated:
    print("Terminated", flush=True)
    sys.exit(143)
print("finished", flush=True)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGTERM") or sys.platform == "win32", reason="POSIX signals")
def test_sigterm_handler_exception_surfaces_from_cvodes():
    """A Python SIGTERM handler's exception raised inside CVODES reaches the caller as
    itself, not as a 'CVODES failed' RuntimeError (CV_RHSFUNC_FAIL / CV_LSETUP_FAIL)."""
    proc = subprocess.Popen([sys.executable, "-c", _SIGTERM_CHILD], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert "try a looser" not in err and "RuntimeError" not in err, err
    assert out.strip() == "Terminated", (out, err)
    assert proc.returncode == 143, err


def test_point_mass_speed_column():
    """A point mass's speed column: at the distal end it is the hand's speed (the package's
    kinematics function), and a point on the upper arm moves at distance x |alpha'| (1e-12:
    the same kinematics, two derivations). A wrong segment index or a missing proximal-joint
    term fails one of them."""
    from ocp.model import Chain, PointMass

    base = paper_arm()
    L = base.lengths
    pms = (PointMass(segment=1, distance=L[1], mass=0.1, name="ball"),
           PointMass(segment=0, distance=0.3, mass=0.05, name="band"))
    arm = Chain(base.segments, g=base.g, point_masses=pms)
    tr = simulate(arm, np.linspace(0.0, 0.3, 61), [30.0, 0.0], [np.pi / 4, 0.0])
    df = tr.to_dataframe()
    np.testing.assert_allclose(df["ball_speed"], df["hand_speed"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(df["band_speed"], 0.3 * np.abs(df["alpha_dot"]), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="'racket' is not a point mass"):
        tr.point_speed("racket")
