"""Package physics against references written by hand in numpy (tests/reference.py).

Each test recomputes the quantity from first principles -- Newton's law on the
forearm, the paper's T and U, the closed-form two-segment M, c, G, or a mass
matrix assembled from d'Alembert inverse dynamics -- and never from the
package's own outputs (the package's numbers are only ever on one side of a
comparison). States come from the package's integrator: they are inputs here,
and their accuracy is tested in tests/test_simulate.py against scipy.
"""

import casadi as ca
import numpy as np
import pytest
from reference import (
    arm_closed_form,
    arm_energy,
    chain_bias,
    chain_energy,
    chain_inverse_dynamics,
    chain_mass_matrix,
    chain_points,
)

from ocp.analysis import energy_flow, induced_accelerations
from ocp.model import Chain, paper_arm
from ocp.model.dynamics import Dynamics
from ocp.simulation.forward import simulate
from ocp.simulation.inputs import Piecewise
from ocp.simulation.trajectory import Trajectory

SEED = 7_2026
Q0 = [np.pi / 4, 0.0]


def arm_params(ch):
    """(L1, c1, c2, m1, m2, I1, I2, g) of a two-segment chain, for tests/reference.py."""
    L, c, m, i_ = ch.lengths, ch.coms, ch.masses, ch.inertias
    return L[0], c[0], c[1], m[0], m[1], i_[0], i_[1], ch.g


def joint_to_generalised(tau):
    """Q_i = tau_i - tau_{i+1} (tau_{n+1} = 0), written out without ocp.model.conventions."""
    tau = np.asarray(tau, dtype=float)
    Q = tau.copy()
    Q[..., :-1] -= tau[..., 1:]
    return Q


def arm_forward(q, qd, Q, ch):
    """q'' = M^-1 (Q - c - G) from the closed-form two-segment M, c, G, per sample."""
    out = np.empty_like(q)
    for k in range(len(q)):
        M, c, G = arm_closed_form(q[k], qd[k], *arm_params(ch))
        out[k] = np.linalg.solve(M, Q[k] - c - G)
    return out


def random_chain(rng, n):
    """Non-uniform chain: every length, mass, CM position and inertia different."""
    L = rng.uniform(0.2, 1.5, n)
    return Chain.from_arrays(L, rng.uniform(0.2, 5.0, n), rng.uniform(0.005, 0.3, n),
                             coms=L * rng.uniform(0.1, 0.9, n), g=rng.uniform(3.0, 12.0))


# --------------------------------------------------------------------------
# 1. energy flow: power of the elbow's joint force on the forearm
# --------------------------------------------------------------------------

def _elbow_torque(s):
    # joint torques (tau_s, tau_e), both non-zero and time-varying over [0, 0.4] s
    return [20.0 + 8.0 * ca.sin(9.0 * s), 4.0 + 6.0 * ca.cos(13.0 * s)]


@pytest.fixture(scope="module")
def driven_arm():
    """A strike with a time-varying elbow torque, joint convention, fine output grid."""
    t = np.linspace(0.0, 0.4, 4001)  # h = 1e-4 s, for the trapezoid checks below
    return simulate(paper_arm(), t, _elbow_torque, Q0, convention="joint", events=(),
                    rtol=1e-11, atol=1e-11)


def test_power_transfer_is_the_joint_force_power(driven_arm):
    """P_transfer equals F . v_elbow with F = m2 (a_cm2 - g_vec) from Newton's law on the forearm.

    Reference: elbow velocity and forearm CM acceleration by hand (chain_points), q''
    from the closed-form M, c, G (not the package's forward dynamics). Both sides are
    exact formulas at the same states, so only round-off separates them: tolerance
    1e-9 of the peak transfer power (measured ~1e-13).
    """
    tr, ch = driven_arm, driven_arm.chain
    tau = np.column_stack([20.0 + 8.0 * np.sin(9.0 * tr.t), 4.0 + 6.0 * np.cos(13.0 * tr.t)])
    np.testing.assert_allclose(tr.tau, tau, rtol=0, atol=1e-12)  # the input really is this
    Q = joint_to_generalised(tau)
    qdd = arm_forward(tr.q, tr.qd, Q, ch)
    pts = chain_points(tr.q, tr.qd, qdd, ch.lengths, ch.coms)
    v_elbow = pts["joint_vel"][:, 1]
    F = ch.masses[1] * (pts["cm_acc"][:, 1] - np.array([0.0, -ch.g]))
    p_ref = np.sum(F * v_elbow, axis=1)
    ef = energy_flow(tr)
    scale = np.abs(p_ref).max()
    assert scale > 10.0  # a transfer worth testing (tens of W), and elbow power non-zero:
    assert np.abs(tau[:, 1] * tr.qd[:, 1]).max() > 1.0
    np.testing.assert_allclose(ef["power_transfer_to_forearm"], p_ref, rtol=0, atol=1e-9 * scale)
    # the actuator powers: joint torque times the joint's relative angular velocity
    np.testing.assert_allclose(ef["power_shoulder"], tau[:, 0] * tr.qd[:, 0], rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(ef["power_elbow"], tau[:, 1] * (tr.qd[:, 1] - tr.qd[:, 0]),
                               rtol=0, atol=1e-12 * scale)
    # forearm energy by hand: 1/2 I2 b'^2 + 1/2 m2 |v2|^2 + m2 g y2
    m2, I2 = ch.masses[1], ch.inertias[1]
    E2 = (0.5 * I2 * tr.qd[:, 1] ** 2 + 0.5 * m2 * np.sum(pts["cm_vel"][:, 1] ** 2, axis=1)
          + m2 * ch.g * pts["cm"][:, 1, 1])
    np.testing.assert_allclose(ef["forearm_energy"], E2, rtol=0, atol=1e-12 * np.abs(E2).max())


def test_forearm_energy_gain_is_transfer_plus_elbow_work(driven_arm):
    """E2(t) - E2(0) = int (P_transfer + tau_e beta') dt, E2 written by hand.

    The integral is a trapezoid on h = 1e-4 s, error <= t_end h^2 / 12 max|P''|; P'' is
    estimated from the samples and the bound taken twice over (plus the integrator's
    1e-9 relative state error), so the tolerance follows from the grid, not a run.
    A wrong elbow power (tau_e (beta' - alpha')) or a sign flip changes the integral by
    J, orders above that bound.
    """
    tr, ch = driven_arm, driven_arm.chain
    tau_e = 4.0 + 6.0 * np.cos(13.0 * tr.t)
    ef = energy_flow(tr)
    P = ef["power_transfer_to_forearm"].to_numpy() + tau_e * tr.qd[:, 1]
    W = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(tr.t))])
    pts = chain_points(tr.q, tr.qd, np.zeros_like(tr.q), ch.lengths, ch.coms)
    m2, I2 = ch.masses[1], ch.inertias[1]
    E2 = (0.5 * I2 * tr.qd[:, 1] ** 2 + 0.5 * m2 * np.sum(pts["cm_vel"][:, 1] ** 2, axis=1)
          + m2 * ch.g * pts["cm"][:, 1, 1])
    h = tr.t[1] - tr.t[0]
    p2 = np.abs(np.gradient(np.gradient(P, h), h)).max()
    bound = 2 * tr.t[-1] * h**2 / 12 * p2 + 1e-9 * np.abs(E2).max()
    gain = E2 - E2[0]
    assert np.abs(gain).max() > 1.0  # the forearm gains joules
    assert np.abs(gain - W).max() < bound, (np.abs(gain - W).max(), bound)


# --------------------------------------------------------------------------
# 2. the work column against energies written by hand
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def two_torque_run():
    """Both joint torques non-zero (and linear in time): Q . q' != tau . q'."""
    t = np.linspace(0.0, 0.5, 2001)  # h = 2.5e-4 s
    tau = Piecewise(np.array([0.0, 0.2, 0.5]), [[25.0, 8.0], [15.0, 10.0], [-5.0, 6.0]],
                    "linear")
    return simulate(paper_arm(), t, tau, Q0, convention="joint", events=(),
                    rtol=1e-11, atol=1e-11)


def test_simulated_work_equals_energy_change(two_torque_run):
    """Simulate's exact work W(t) (an ODE state) equals E(t) - E(0), E from the paper's T, U.

    Tolerance 1e-7 of the energy scale: the integrator runs at rtol = atol = 1e-11
    over ~1e4 steps, so W and the states carry ~1e-9 relative error; measured ~1e-10.
    Integrating tau . q' instead of Q . q' is off by int tau_e alpha' dt (J).
    """
    tr = two_torque_run
    T, U = arm_energy(tr.q, tr.qd, *arm_params(tr.chain))
    np.testing.assert_allclose(tr.kinetic, T, rtol=0, atol=1e-12 * np.abs(T).max())
    np.testing.assert_allclose(tr.potential, U, rtol=0, atol=1e-12 * (1 + np.abs(U).max()))
    E = T + U
    scale = np.abs(E - E[0]).max()
    assert scale > 10.0 and np.abs(tr.tau[:, 1] * tr.qd[:, 0]).max() > 10.0
    assert np.abs(E - E[0] - tr.work).max() < 1e-7 * scale


def test_trapezoidal_work_from_states(two_torque_run):
    """Trajectory.from_states(work=None) integrates Q . q' by trapezoid: error O(h^2).

    Reference E(t) - E(0) from the paper's T, U by hand. The bound is the trapezoid's
    t_end h^2 / 12 max|P''| (P'' estimated from the samples, taken twice over) plus
    the integrator's error; halving the grid must divide the error by ~4 (order 2 +- 0.3).
    """
    tr = two_torque_run
    ch = tr.chain
    errs = []
    for step in (2, 1):
        sl = slice(None, None, step)
        t = tr.t[sl]
        rec = Trajectory.from_states(ch, t, tr.q[sl], tr.qd[sl], tr.tau[sl], work=None)
        T, U = arm_energy(rec.q, rec.qd, *arm_params(ch))
        E = T + U
        P = np.sum(joint_to_generalised(rec.tau) * rec.qd, axis=1)
        h = t[1] - t[0]
        p2 = np.abs(np.gradient(np.gradient(P, h), h)).max()
        bound = 2 * t[-1] * h**2 / 12 * p2 + 1e-8 * np.abs(E - E[0]).max()
        err = np.abs(E - E[0] - rec.work).max()
        assert err < bound, (h, err, bound)
        errs.append(err)
    order = np.log2(errs[0] / errs[1])
    assert 1.7 < order < 2.3, (errs, order)


# --------------------------------------------------------------------------
# 3. induced accelerations against an independent M^-1
# --------------------------------------------------------------------------

def _random_record(rng, ch, n_t=25):
    n = ch.n
    q = rng.uniform(-np.pi, np.pi, (n_t, n))
    qd = rng.uniform(-15, 15, (n_t, n))
    tau = rng.uniform(-60, 60, (n_t, n))
    return Trajectory.from_states(ch, np.arange(n_t) * 0.01, q, qd, tau)


def _check_parts(traj, Ms, cs, Gs):
    """Compare the decomposition with solves of the reference M, c, G (per sample).

    Tolerance 1e-9 of each coordinate's largest acceleration: the same linear solves
    of well-conditioned n x n systems on both sides, round-off only.
    """
    df = induced_accelerations(traj)
    Q = joint_to_generalised(traj.tau)
    ref = {"applied": np.array([np.linalg.solve(M, Qk) for M, Qk in zip(Ms, Q)]),
           "motion": np.array([np.linalg.solve(M, -c) for M, c in zip(Ms, cs)]),
           "gravity": np.array([np.linalg.solve(M, -G) for M, G in zip(Ms, Gs)])}
    total = ref["applied"] + ref["motion"] + ref["gravity"]
    for i, name in enumerate(traj.chain.coordinate_names):
        scale = 1 + np.abs(total[:, i]).max()
        for part, val in ref.items():
            assert np.abs(val[:, i]).max() > 1e-3  # each part present, so a swap shows
            np.testing.assert_allclose(df[f"{name}_ddot_{part}"], val[:, i], rtol=0,
                                       atol=1e-9 * scale, err_msg=f"{name} {part}")
        np.testing.assert_allclose(df[f"{name}_ddot_total"], total[:, i], rtol=0,
                                   atol=1e-9 * scale, err_msg=f"{name} total")
        s = sum(df[f"{name}_ddot_{p}"] for p in ("applied", "motion", "gravity"))
        np.testing.assert_allclose(s, df[f"{name}_ddot_total"], rtol=0, atol=1e-9 * scale)


def test_induced_accelerations_two_segments_closed_form():
    """Two segments: parts equal M^-1 Q, -M^-1 c, -M^-1 G from arm_closed_form."""
    rng = np.random.default_rng(SEED)
    for _ in range(3):
        ch = random_chain(rng, 2)
        tr = _random_record(rng, ch)
        Ms, cs, Gs = zip(*(arm_closed_form(q, qd, *arm_params(ch)) for q, qd in zip(tr.q, tr.qd)))
        _check_parts(tr, Ms, cs, Gs)


@pytest.mark.parametrize("n", [3, 4])
def test_induced_accelerations_longer_chains_dalembert(n):
    """Three and four segments: M assembled from d'Alembert inverse dynamics (unit q'',
    zero velocity, g = 0), c and G likewise; no Lagrangian, no CasADi."""
    rng = np.random.default_rng(SEED + n)
    ch = random_chain(rng, n)
    tr = _random_record(rng, ch)
    args = (ch.lengths, ch.coms, ch.masses, ch.inertias)
    Ms = [chain_mass_matrix(q, *args) for q in tr.q]
    cs, Gs = zip(*(chain_bias(q, qd, *args, ch.g) for q, qd in zip(tr.q, tr.qd)))
    _check_parts(tr, Ms, cs, Gs)


def test_induced_accelerations_on_a_simulated_strike(two_torque_run):
    """Same check on a simulated strike with both joint torques non-zero."""
    tr = two_torque_run
    sub = Trajectory.from_states(tr.chain, tr.t[::50], tr.q[::50], tr.qd[::50], tr.tau[::50])
    Ms, cs, Gs = zip(*(arm_closed_form(q, qd, *arm_params(tr.chain))
                       for q, qd in zip(sub.q, sub.qd)))
    _check_parts(sub, Ms, cs, Gs)


# --------------------------------------------------------------------------
# 4. mass matrix, kinematics and energies (what tests/test_dynamics.py leaves open)
# --------------------------------------------------------------------------

@pytest.mark.parametrize("n", [3, 4])
def test_mass_matrix_longer_chains_against_dalembert(n):
    """M of 3 and 4 non-uniform segments equals the d'Alembert-assembled M (batch and
    single calls), is positive definite, and c, G split as in d'Alembert.

    test_dynamics.py checks M directly only for two segments and the sum M q'' + c + G
    for longer chains; here each term on its own. Tolerance 1e-11 of the largest
    entry: exact formulas on both sides, round-off only.
    """
    rng = np.random.default_rng(SEED + 10 * n)
    for _ in range(3):
        ch = random_chain(rng, n)
        dyn = Dynamics(ch)
        args = (ch.lengths, ch.coms, ch.masses, ch.inertias)
        q = rng.uniform(-np.pi, np.pi, (6, n))
        qd = rng.uniform(-10, 10, (6, n))
        M_ref = np.array([chain_mass_matrix(qi, *args) for qi in q])
        M = dyn.mass_matrix(q)
        np.testing.assert_allclose(M, M_ref, rtol=0, atol=1e-11 * np.abs(M_ref).max())
        np.testing.assert_allclose(dyn.mass_matrix(q[0]), M_ref[0], rtol=0,
                                   atol=1e-11 * np.abs(M_ref).max())
        assert all(np.linalg.eigvalsh(Mi).min() > 0 for Mi in M)
        c, G = dyn.bias(q, qd)
        c_ref, G_ref = (np.array(x) for x in zip(*(chain_bias(qi, qdi, *args, ch.g)
                                                     for qi, qdi in zip(q, qd))))
        np.testing.assert_allclose(c, c_ref, rtol=0, atol=1e-11 * np.abs(c_ref).max())
        np.testing.assert_allclose(G, G_ref, rtol=0, atol=1e-11 * np.abs(G_ref).max())


def test_two_segment_mass_matrix_batch_and_spd():
    """Batch M(q) of random non-uniform arms equals the closed form sample by sample, and
    is positive definite with det = M11 M22 - (m2 L1 c2 cos(a-b))^2 > 0 (1e-11 relative)."""
    rng = np.random.default_rng(SEED + 2)
    for _ in range(5):
        ch = random_chain(rng, 2)
        q = rng.uniform(-np.pi, np.pi, (8, 2))
        M = Dynamics(ch).mass_matrix(q)
        M_ref = np.array([arm_closed_form(qi, np.zeros(2), *arm_params(ch))[0] for qi in q])
        np.testing.assert_allclose(M, M_ref, rtol=0, atol=1e-11 * np.abs(M_ref).max())
        assert np.all(np.linalg.det(M) > 0) and np.all(M[:, 0, 0] > 0)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_kinematics_against_hand_formulas(n):
    """Joints, CMs, their velocities, the hand and its velocity, for a batch of 7 states
    (n_t != n so a transposed layout cannot pass) against chain_points.

    Tolerance 1e-12 m (m/s) times the scale: exact trigonometric sums, round-off only.
    """
    rng = np.random.default_rng(SEED + 100 * n)
    ch = random_chain(rng, n)
    q = rng.uniform(-np.pi, np.pi, (7, n))
    qd = rng.uniform(-10, 10, (7, n))
    k = Dynamics(ch).kinematics(q, qd)
    ref = chain_points(q, qd, np.zeros_like(q), ch.lengths, ch.coms)
    vs = 1 + np.abs(ref["joint_vel"]).max()
    for key, rkey, s in (("joints", "joints", 1.0), ("cm", "cm", 1.0), ("cm_vel", "cm_vel", vs)):
        np.testing.assert_allclose(k[key], ref[rkey], rtol=0, atol=1e-12 * s, err_msg=key)
    np.testing.assert_allclose(k["hand"], ref["joints"][:, -1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(k["hand_vel"], ref["joint_vel"][:, -1], rtol=0, atol=1e-12 * vs)


@pytest.mark.parametrize("n", [2, 3])
def test_energy_function_against_hand(n):
    """Dynamics.energy (single and batch) equals T and U written by hand (1e-12 relative)."""
    rng = np.random.default_rng(SEED + 1000 * n)
    ch = random_chain(rng, n)
    dyn = Dynamics(ch)
    q = rng.uniform(-np.pi, np.pi, (5, n))
    qd = rng.uniform(-10, 10, (5, n))
    T_ref, U_ref = chain_energy(q, qd, ch.lengths, ch.coms, ch.masses, ch.inertias, ch.g)
    if n == 2:  # the paper's explicit formulas agree with the generic hand sum
        T2, U2 = arm_energy(q, qd, *arm_params(ch))
        np.testing.assert_allclose(T2, T_ref, rtol=1e-12)
        np.testing.assert_allclose(U2, U_ref, rtol=0, atol=1e-12 * np.abs(U_ref).max())
    T, U = dyn.energy(q, qd)
    np.testing.assert_allclose(T, T_ref, rtol=1e-12)
    np.testing.assert_allclose(U, U_ref, rtol=0, atol=1e-12 * np.abs(U_ref).max())
    T0, U0 = dyn.energy(q[0], qd[0])
    assert T0 == pytest.approx(T_ref[0], rel=1e-12) and U0 == pytest.approx(U_ref[0], rel=1e-12)


def test_inverse_dynamics_reference_self_check():
    """The d'Alembert reference reduces to the closed form for two segments (guards the
    reference itself: 1e-11 relative)."""
    rng = np.random.default_rng(SEED + 5)
    ch = random_chain(rng, 2)
    q, qd, qdd = rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2), rng.uniform(-50, 50, 2)
    M, c, G = arm_closed_form(q, qd, *arm_params(ch))
    Q = chain_inverse_dynamics(q, qd, qdd, ch.lengths, ch.coms, ch.masses, ch.inertias, ch.g)
    np.testing.assert_allclose(Q, M @ qdd + c + G, rtol=1e-11)
    np.testing.assert_allclose(chain_mass_matrix(q, ch.lengths, ch.coms, ch.masses, ch.inertias),
                               M, rtol=1e-11)
