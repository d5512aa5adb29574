"""Analysis and plotting of chains with more than two segments, against references
written here in numpy (and tests/reference.py), plus the unchanged two-segment outputs.

The strike: a non-uniform three-segment chain (every length, mass, CM position and
inertia different) driven by time-varying joint torques on all three joints, so every
joint torque does work, every joint force transfers energy and no term can hide
behind a zero. States come from the package's integrator (their accuracy is tested in
tests/test_simulate.py); every quantity compared here is recomputed from those states
without the package's analysis or dynamics (q'' from a d'Alembert mass matrix).
Each test's docstring names the bug it is there to catch.
"""

import re

import casadi as ca
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from reference import chain_bias, chain_energy, chain_mass_matrix, chain_points  # noqa: E402

from ocp.analysis import (  # noqa: E402
    deceleration_causes,
    energy_budget,
    energy_flow,
    induced_accelerations,
    strike_metrics,
)
from ocp.figures import plotting  # noqa: E402
from ocp.model import Chain, Segment, de_leva_arm, paper_arm  # noqa: E402
from ocp.model.dynamics import dynamics_for  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402
from ocp.simulation.trajectory import Trajectory  # noqa: E402

G_VEC = lambda g: np.array([0.0, -g])  # noqa: E731 - gravity acts along -y


def chain3():
    return Chain.from_arrays([0.35, 0.3, 0.2], [2.0, 1.2, 0.5], [0.02, 0.01, 0.003],
                             coms=[0.15, 0.13, 0.08], g=9.81)


def _torque_ca(s):
    return [30.0 + 10.0 * ca.sin(8.0 * s), 2.0 + 8.0 * ca.cos(11.0 * s),
            3.0 * ca.sin(15.0 * s + 0.3)]


def torque_np(t):
    """The same joint torques (tau_1, tau_2, tau_3), N m, written in numpy."""
    return np.column_stack([30.0 + 10.0 * np.sin(8.0 * t), 2.0 + 8.0 * np.cos(11.0 * t),
                            3.0 * np.sin(15.0 * t + 0.3)])


def joint_to_generalised(tau):
    """Q_i = tau_i - tau_{i+1} (tau_{n+1} = 0), written out without ocp.model.conventions."""
    Q = np.array(tau, dtype=float)
    Q[..., :-1] -= tau[..., 1:]
    return Q


def params(ch):
    return ch.lengths, ch.coms, ch.masses, ch.inertias


@pytest.fixture(scope="module")
def strike3():
    t = np.linspace(0.0, 0.4, 4001)  # h = 1e-4 s, for the trapezoid bounds below
    return simulate(chain3(), t, _torque_ca, [np.pi / 4, 0.2, 0.0], events=(),
                    rtol=1e-11, atol=1e-11)


@pytest.fixture(scope="module")
def strike3_backward():
    """The same chain struck backwards (every torque negated): segments peak at q' < 0."""
    t = np.linspace(0.0, 0.4, 1001)
    return simulate(chain3(), t, lambda s: [-v for v in _torque_ca(s)], [np.pi / 4, 0.2, 0.0],
                    events=(), rtol=1e-11, atol=1e-11)


def independent_reference(tr, tau):
    """Independent q'' and induced-acceleration parts at every sample of ``tr``: M, c, G
    from d'Alembert inverse dynamics (tests/reference.py), joint torques ``tau`` (numpy)."""
    ch = tr.chain
    Q = joint_to_generalised(tau)
    parts = {"applied": [], "motion": [], "gravity": []}
    for q, qd, Qk in zip(tr.q, tr.qd, Q):
        M = chain_mass_matrix(q, *params(ch))
        c, G = chain_bias(q, qd, *params(ch), ch.g)
        parts["applied"].append(np.linalg.solve(M, Qk))
        parts["motion"].append(np.linalg.solve(M, -c))
        parts["gravity"].append(np.linalg.solve(M, -G))
    parts = {k: np.array(v) for k, v in parts.items()}
    qdd = parts["applied"] + parts["motion"] + parts["gravity"]
    pts = chain_points(tr.q, tr.qd, qdd, ch.lengths, ch.coms)
    return {"tau": tau, "qdd": qdd, "parts": parts, "pts": pts}


@pytest.fixture(scope="module")
def reference3(strike3):
    return independent_reference(strike3, torque_np(strike3.t))


def subchain_energy_by_hand(ch, pts, qd, j):
    """E_j = sum_{k >= j} 1/2 I_k q_k'^2 + 1/2 m_k |v_k|^2 + m_k g y_k (j 1-based), J."""
    m, inertia = ch.masses, ch.inertias
    ks = range(j - 1, ch.n)
    return sum(0.5 * inertia[k] * qd[:, k] ** 2
               + 0.5 * m[k] * np.sum(pts["cm_vel"][:, k] ** 2, axis=1)
               + m[k] * ch.g * pts["cm"][:, k, 1] for k in ks)


def torque_power_on_subchain(tau, qd, j):
    """tau_j q_j' + sum_{k > j} tau_k (q_k' - q_{k-1}') (j 1-based), W."""
    n = tau.shape[1]
    p = tau[:, j - 1] * qd[:, j - 1]
    for k in range(j, n):
        p = p + tau[:, k] * (qd[:, k] - qd[:, k - 1])
    return p


# --------------------------------------------------------------------------
# energy flow, three segments
# --------------------------------------------------------------------------

def test_energy_flow_columns_three_segments(strike3):
    """Per-joint names for n = 3 and no two-segment names (those belong to the arm)."""
    ef = energy_flow(strike3)
    cols = ["t"] + [f"power_joint{j}" for j in (1, 2, 3)]
    for j in (1, 2, 3):
        cols += [f"subchain{j}_energy", f"subchain{j}_energy_rate", f"subchain{j}_torque_power",
                 f"power_transfer_joint{j}"]
    assert list(ef.columns) == cols
    assert len(ef) == strike3.t.size


def test_subchain_energy_and_joint_powers_by_hand(strike3, reference3):
    """(a) E_j of segments j..n from positions and velocities by hand (chain_points), and
    the joint powers tau_j (q_j' - q_{j-1}') from the numpy torques.

    Exact formulas on both sides at the same states: tolerance 1e-12 of the energy
    (power) scale, round-off only. Catches a sub-chain summed over the proximal
    segments (k <= j) instead of the distal ones, a missing rotational term or a CM
    taken at mid-segment (the CMs here are not), and a joint power tau_j q_j' (absolute
    instead of the joint's relative rate).
    """
    tr, ch = strike3, strike3.chain
    tau = reference3["tau"]
    np.testing.assert_allclose(tr.tau, tau, rtol=0, atol=1e-12)  # the input really is this
    ef = energy_flow(tr)
    pts = chain_points(tr.q, tr.qd, np.zeros_like(tr.q), ch.lengths, ch.coms)
    T, U = chain_energy(tr.q, tr.qd, *params(ch), ch.g)
    E_scale = np.abs(T + U).max()
    for j in (1, 2, 3):
        E = subchain_energy_by_hand(ch, pts, tr.qd, j)
        np.testing.assert_allclose(ef[f"subchain{j}_energy"], E, rtol=0, atol=1e-12 * E_scale,
                                   err_msg=f"subchain {j}")
    # the distal sub-chains are different numbers (a mix-up of j would show)
    assert np.abs(ef["subchain2_energy"] - ef["subchain3_energy"]).max() > 1.0
    np.testing.assert_allclose(ef["subchain1_energy"], T + U, rtol=0, atol=1e-12 * E_scale)
    rel_rate = tr.qd - np.column_stack([np.zeros(tr.t.size), tr.qd[:, :-1]])
    P_scale = np.abs(tau * tr.qd).max()
    for j in (1, 2, 3):
        ref = tau[:, j - 1] * rel_rate[:, j - 1]
        assert np.abs(ref).max() > 10.0  # every joint torque does work
        np.testing.assert_allclose(ef[f"power_joint{j}"], ref, rtol=0, atol=1e-12 * P_scale)
        np.testing.assert_allclose(ef[f"subchain{j}_torque_power"],
                                   torque_power_on_subchain(tau, tr.qd, j), rtol=0,
                                   atol=1e-12 * P_scale)


def test_subchain_work_energy_balance(strike3, reference3):
    """(b) E_j(t) - E_j(0) = int (P_transfer_j + tau_j q_j' + sum_{k>j} tau_k (q_k' -
    q_{k-1}')) dt for every sub-chain, E_j by hand and the torque power from the numpy
    torques.

    The integral is a cumulative trapezoid on h = 1e-4 s, error <= t_end h^2 / 12
    max|P''|; P'' is estimated from the samples and the bound taken twice over, plus
    1e-9 of the energy for the integrator's state error: the tolerance follows from the
    grid. Catches a transfer power that subtracts the wrong torque power (tau_j
    theta_j', or without the internal joints k > j: off by int tau_k theta_k', joules)
    and a wrong energy rate (a CM acceleration missing the proximal joints' share),
    whose integral is not the energy gained. (A finite-difference rate integrates back
    almost exactly -- the trapezoid of central differences telescopes -- so that bug is
    left to the pointwise check of test_transfer_is_the_joint_force_power.)
    """
    tr, ch = strike3, strike3.chain
    tau = reference3["tau"]
    ef = energy_flow(tr)
    pts = chain_points(tr.q, tr.qd, np.zeros_like(tr.q), ch.lengths, ch.coms)
    h = tr.t[1] - tr.t[0]
    budget = energy_budget(tr)
    for j in (1, 2, 3):
        E = subchain_energy_by_hand(ch, pts, tr.qd, j)
        P = ef[f"power_transfer_joint{j}"].to_numpy() + torque_power_on_subchain(tau, tr.qd, j)
        W = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(tr.t))])
        p2 = np.abs(np.gradient(np.gradient(P, h), h)).max()
        bound = 2 * tr.t[-1] * h**2 / 12 * p2 + 1e-9 * np.abs(E).max()
        gain = E - E[0]
        assert np.abs(gain).max() > 10.0  # every sub-chain gains tens of joules
        err = np.abs(gain - W).max()
        assert err < bound, (j, err, bound)
        # the budget's integrals are the same balance at the end
        assert budget[f"subchain{j}_energy_gain_J"] == pytest.approx(gain[-1], abs=1e-9 * np.abs(E).max())
        assert (budget[f"transfer_joint{j}_J"] + budget[f"subchain{j}_torque_work_J"]
                == pytest.approx(gain[-1], abs=bound))
        own = np.trapezoid(tau[:, j - 1] * tr.qd[:, j - 1], tr.t)
        assert budget[f"joint{j}_work_on_subchain_J"] == pytest.approx(own, rel=1e-10)
    # the whole chain: the joint torques' work is the energy gained (the shoulder is fixed)
    total = sum(budget[f"work_joint{j}_J"] for j in (1, 2, 3))
    assert total == pytest.approx(budget["subchain1_energy_gain_J"], rel=1e-6)


def test_transfer_is_the_joint_force_power(strike3, reference3):
    """(c) P_transfer_j = F_j . v_j with F_j = sum_{k >= j} m_k (a_cm,k - g_vec) from
    Newton's law on the sub-chain j..n, a_cm,k and the joint velocity v_j by hand
    (chain_points) with q'' from the d'Alembert M, c, G (not the package's dynamics).

    Exact formulas on both sides at the same states: tolerance 1e-9 of the peak
    transfer power (the existing two-segment check measures ~1e-13). The fixed shoulder
    transfers nothing (v_1 = 0). Catches everything (b) does, pointwise; an energy rate
    by finite differences instead of the exact q'' (off by O(h^2) inside and O(h) at
    the ends, far above 1e-9); and a transfer through joint j that leaves out the
    distal segments' inertia (only segment j's).
    """
    tr, ch = strike3, strike3.chain
    pts = reference3["pts"]
    ef = energy_flow(tr)
    m = ch.masses
    scale = max(np.abs(ef[f"power_transfer_joint{j}"]).max() for j in (2, 3))
    assert scale > 100.0  # hundreds of watts pass through the joints
    for j in (1, 2, 3):
        F = sum(m[k] * (pts["cm_acc"][:, k] - G_VEC(ch.g)) for k in range(j - 1, ch.n))
        ref = np.sum(F * pts["joint_vel"][:, j - 1], axis=1)
        np.testing.assert_allclose(ef[f"power_transfer_joint{j}"], ref, rtol=0,
                                   atol=1e-9 * scale, err_msg=f"joint {j}")
    assert np.abs(ef["power_transfer_joint1"]).max() < 1e-9 * scale
    # and the transfer through joint 3 is not the one through joint 2
    assert np.abs(ef["power_transfer_joint2"] - ef["power_transfer_joint3"]).max() > 10.0


# --------------------------------------------------------------------------
# induced accelerations, three and four segments
# --------------------------------------------------------------------------

def _check_induced(traj, parts_ref, tol=1e-9):
    df = induced_accelerations(traj)
    total = sum(parts_ref.values())
    names = traj.chain.coordinate_names
    assert list(df.columns) == ["t"] + [f"{nm}_ddot_{p}" for nm in names
                                        for p in ("total", "applied", "motion", "gravity")]
    for i, nm in enumerate(names):
        scale = 1 + np.abs(total[:, i]).max()
        for p, val in parts_ref.items():
            assert np.abs(val[:, i]).max() > 1e-3  # each part present, so a swap shows
            np.testing.assert_allclose(df[f"{nm}_ddot_{p}"], val[:, i], rtol=0,
                                       atol=tol * scale, err_msg=f"{nm} {p}")
        np.testing.assert_allclose(df[f"{nm}_ddot_total"], total[:, i], rtol=0,
                                   atol=tol * scale, err_msg=f"{nm} total")
        s = sum(df[f"{nm}_ddot_{p}"] for p in ("applied", "motion", "gravity"))
        np.testing.assert_allclose(s, df[f"{nm}_ddot_total"], rtol=0, atol=1e-9 * scale)


def test_induced_accelerations_three_segment_strike(strike3, reference3):
    """(d) On the simulated three-segment strike the parts equal M^-1 Q, -M^-1 c, -M^-1 G
    with the d'Alembert M, c, G, sum to the total, and are named q1..q3.

    Tolerance 1e-9 of each coordinate's largest acceleration: the same well-conditioned
    3 x 3 solves on both sides, round-off only. Catches hard-coded alpha/beta columns,
    a part solved with M^T or a wrong sign, and torques applied as segment moments
    (Q = tau instead of tau_i - tau_{i+1}).
    """
    _check_induced(strike3, reference3["parts"])


def test_induced_accelerations_four_named_segments():
    """(d) Four segments with custom coordinate names: columns follow
    chain.coordinate_names and the parts match the d'Alembert M, c, G (1e-9, as above).
    Catches column names generated as q1..qn regardless of the chain's names."""
    rng = np.random.default_rng(2026)
    L = np.array([0.5, 0.4, 0.3, 0.15])
    segs = tuple(Segment(L[i], m, 0.45 * L[i] + 0.02 * i, inertia, name=f"s{i}")
                 for i, (m, inertia) in enumerate(zip([3.0, 2.0, 1.0, 0.4],
                                                      [0.05, 0.03, 0.01, 0.002])))
    ch = Chain(segs, g=9.81, coordinate_names=("trunk", "upper", "fore", "hand"))
    n_t = 30
    q = rng.uniform(-np.pi, np.pi, (n_t, 4))
    qd = rng.uniform(-12, 12, (n_t, 4))
    tau = rng.uniform(-50, 50, (n_t, 4))
    tr = Trajectory.from_states(ch, np.arange(n_t) * 0.01, q, qd, tau)
    Q = joint_to_generalised(tau)
    parts = {"applied": [], "motion": [], "gravity": []}
    for qk, qdk, Qk in zip(q, qd, Q):
        M = chain_mass_matrix(qk, *params(ch))
        c, G = chain_bias(qk, qdk, *params(ch), ch.g)
        parts["applied"].append(np.linalg.solve(M, Qk))
        parts["motion"].append(np.linalg.solve(M, -c))
        parts["gravity"].append(np.linalg.solve(M, -G))
    _check_induced(tr, {k: np.array(v) for k, v in parts.items()})


# --------------------------------------------------------------------------
# strike timing and decelerations, three segments
# --------------------------------------------------------------------------

def test_strike_metrics_three_segments(strike3, reference3):
    """Peaks of each segment's |q_i'|, the proximal-to-distal flag over all segments, the
    reversal, sign share, minimum and first positive instant of each joint torque, the
    relative angle of each joint, and the applied torques' active deceleration of each
    non-distal segment, all recomputed here from the states and the numpy torques.

    Exact comparisons (the same samples): catches torque features read from the
    shoulder (or any single joint) for every joint, relative angles q_j - q_{j-1} with
    the sign flipped, and a per-segment active deceleration computed for segment 1
    only. (Here every peak is positive and the peaks run distal-first, so signed peaks
    and a two-segment flag are left to test_proximal_to_distal_over_all_segments.)
    """
    tr, t = strike3, strike3.t
    m = strike_metrics(tr)
    names = tr.chain.coordinate_names
    assert names == ("q1", "q2", "q3")
    kpk = [int(np.argmax(np.abs(tr.qd[:, i]))) for i in range(3)]
    for i, nm in enumerate(names):
        assert m[f"t_peak_{nm}_dot"] == t[kpk[i]]
        assert m[f"peak_{nm}_dot"] == tr.qd[kpk[i], i]
    tp = [t[k] for k in kpk]
    assert m["proximal_to_distal"] == (tp[0] < tp[1] < tp[2])
    tau = reference3["tau"]
    for j, tn in enumerate(("tau_1", "tau_2", "tau_3")):
        y = tau[:, j]
        down = [k for k in range(1, t.size) if y[k - 1] > 0 and y[k] < 0]
        ref = t[down[0]] if down else np.nan
        np.testing.assert_equal(m[f"t_{tn}_reversal"], ref)
        assert m[f"{tn}_min"] == pytest.approx(y.min(), abs=1e-12)
        # share of time with tau < 0: the trapezoid-free sum of np.gradient(t) weights
        assert m[f"{tn}_negative_fraction"] == pytest.approx(np.mean(y < 0), abs=2e-3)
        pos = np.flatnonzero(y > 1e-6)
        assert m[f"t_{tn}_first_positive"] == t[pos[0]]
    assert np.isfinite(m["t_tau_2_reversal"]) and np.isfinite(m["t_tau_3_reversal"])
    for j in (2, 3):
        r = np.degrees(tr.q[:, j - 2] - tr.q[:, j - 1])
        assert m[f"rel_angle_joint{j}_min_deg"] == pytest.approx(r.min(), abs=1e-9)
        assert m[f"rel_angle_joint{j}_max_deg"] == pytest.approx(r.max(), abs=1e-9)
        assert m[f"joint{j}_angle_end_deg"] == pytest.approx(180 - r[-1], abs=1e-9)
    assert m["rel_angle_joint2_min_deg"] != pytest.approx(m["rel_angle_joint3_min_deg"])
    assert m["joint_angle_end_deg"] == m["joint3_angle_end_deg"]  # the distal joint
    applied = reference3["parts"]["applied"]
    qdd = reference3["qdd"]
    for i in (0, 1):
        sgn = np.sign(tr.qd[kpk[i], i])
        act = (t > t[kpk[i]]) & (sgn * applied[:, i] < 0) & (sgn * qdd[:, i] < 0)
        assert m[f"active_deceleration_{names[i]}"] == bool(act.any())
        if act.any():
            assert m[f"t_active_deceleration_{names[i]}"] == t[np.flatnonzero(act)[0]]
    assert m["active_deceleration"] == m["active_deceleration_q1"]
    assert m["active_deceleration_q2"]  # the elbow-like joint actively brakes segment 2
    assert "active_deceleration_q3" not in m and "t_shoulder_reversal" not in m


def _bump_record(peak_times, signs=(1, 1, 1)):
    """A synthetic 3-segment record whose |q_i'| peaks at the given times (s)."""
    t = np.linspace(0.0, 0.4, 401)
    qd = np.column_stack([s * 20 * np.exp(-((t - tp) / 0.03) ** 2)
                          for tp, s in zip(peak_times, signs)])
    q = np.cumsum(qd, axis=0) * (t[1] - t[0])
    return Trajectory.from_states(chain3(), t, q, qd, np.zeros_like(q))


@pytest.mark.parametrize("peaks,signs,expected", [
    ((0.10, 0.15, 0.20), (1, 1, 1), True),
    ((0.10, 0.20, 0.15), (1, 1, 1), False),   # first two in order, the third too early
    ((0.15, 0.10, 0.20), (1, 1, 1), False),
    ((0.10, 0.15, 0.20), (1, -1, 1), True),   # a segment peaking backwards still counts
])
def test_proximal_to_distal_over_all_segments(peaks, signs, expected):
    """The flag is the order of the peaks of |q_i'| over all three segments. Catches a
    flag that compares only the first two segments (case 2) or peaks of the signed q_i'
    (case 4: the signed maximum of segment 2 would be at its ends, t = 0)."""
    m = strike_metrics(_bump_record(peaks, signs))
    assert m["proximal_to_distal"] is expected
    for i, tp in enumerate(peaks):
        assert m[f"t_peak_q{i + 1}_dot"] == pytest.approx(tp, abs=1e-12)


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_deceleration_causes_each_non_distal_segment(direction, strike3, reference3,
                                                     strike3_backward):
    """For each non-distal segment: the deceleration span after its |q_i'| peak, the mean
    of each induced part over it (parts from the d'Alembert M, c, G) and the verdict,
    recomputed here; the top level is the proximal segment's. Forward, and backward
    (torques negated, so the segments peak with q' < 0 and decelerate with q'' > 0).

    Tolerance 1e-9 of the part's scale (the same samples, round-off in the parts).
    Catches a per-segment result computed for segment 1 each time, or for the distal
    segment, and (backward) the deceleration taken as q'' < 0 instead of q'' opposing q'.
    """
    if direction == "forward":
        tr, ref = strike3, reference3
    else:
        tr = strike3_backward
        ref = independent_reference(tr, -torque_np(tr.t))
        assert np.all(tr.qd[np.argmax(np.abs(tr.qd[:, :2]), axis=0), [0, 1]] < 0)
    t = tr.t
    d = deceleration_causes(tr)
    assert set(d["segments"]) == {"q1", "q2"}
    top = {k: v for k, v in d.items() if k != "segments"}
    assert top == d["segments"]["q1"]
    parts, qdd = ref["parts"], ref["qdd"]
    for i, nm in enumerate(("q1", "q2")):
        k = int(np.argmax(np.abs(tr.qd[:, i])))
        sgn = np.sign(tr.qd[k, i])
        mask = (t > t[k]) & (sgn * qdd[:, i] < 0)
        assert mask.sum() > 10
        r = d["segments"][nm]
        assert r["span"] == [t[mask][0], t[mask][-1]]
        mean = {p: parts[p][mask, i].mean() for p in parts}
        mean["total"] = qdd[mask, i].mean()
        for p, v in mean.items():
            assert r["mean"][p] == pytest.approx(v, abs=1e-9 * (1 + np.abs(qdd[:, i]).max()))
        a, mo = sgn * mean["applied"], sgn * mean["motion"]
        verdict = "passive" if a >= 0 > mo else "active" if a < 0 <= mo else "mixed"
        assert r["verdict"] == verdict
    assert d["segments"]["q1"]["span"] != d["segments"]["q2"]["span"]


# --------------------------------------------------------------------------
# (e) two segments: today's outputs, exactly
# --------------------------------------------------------------------------
# Verbatim copies of energy_flow, strike_metrics, deceleration_causes and
# energy_budget as they were before the n-segment generalisation.

def _legacy_energy_flow(traj):
    ch = traj.chain
    dyn = dynamics_for(ch)
    a_d, b_d = traj.qd[:, 0], traj.qd[:, 1]
    b_dd = traj.qdd[:, 1]
    kin = dyn.kinematics(traj.q, traj.qd)
    v2 = kin["cm_vel"][:, 1]
    L1, c2 = ch.lengths[0], ch.coms[1]
    a, b = traj.q[:, 0], traj.q[:, 1]
    def acc_unit(q, qd, qdd):  # noqa: E306
        return np.stack([np.sin(q) * qdd + np.cos(q) * qd**2,
                         np.cos(q) * qdd - np.sin(q) * qd**2], axis=1)
    acc2 = L1 * acc_unit(a, a_d, traj.qdd[:, 0]) + c2 * acc_unit(b, b_d, b_dd)
    m2, I2 = ch.masses[1], ch.inertias[1]
    y2 = kin["cm"][:, 1, 1]
    E2 = 0.5 * I2 * b_d**2 + 0.5 * m2 * np.sum(v2**2, axis=1) + m2 * ch.g * y2
    dE2 = I2 * b_d * b_dd + m2 * np.sum(v2 * acc2, axis=1) + m2 * ch.g * v2[:, 1]
    return pd.DataFrame({
        "t": traj.t,
        "power_shoulder": traj.tau[:, 0] * a_d,
        "power_elbow": traj.tau[:, 1] * (b_d - a_d),
        "forearm_energy": E2,
        "forearm_energy_rate": dE2,
        "power_transfer_to_forearm": dE2 - traj.tau[:, 1] * b_d,
    })


def _legacy_strike_metrics(traj):
    t = traj.t
    ka, kb = int(np.argmax(np.abs(traj.qd[:, 0]))), int(np.argmax(np.abs(traj.qd[:, 1])))
    tau_s = traj.tau[:, 0]
    rev = np.flatnonzero((tau_s[:-1] > 0) & (tau_s[1:] < 0))
    dt = np.gradient(t)
    ia = induced_accelerations(traj)
    applied = ia["alpha_ddot_applied"].to_numpy()
    after = t > t[ka]
    sgn = np.sign(traj.qd[ka, 0]) or 1.0
    active = after & (sgn * applied < 0) & (sgn * traj.qdd[:, 0] < 0)
    pos_e = np.flatnonzero(traj.tau[:, 1] > 1e-6)
    rel = np.degrees(traj.relative_angle)
    return {
        "t_peak_alpha_dot": float(t[ka]), "peak_alpha_dot": float(traj.qd[ka, 0]),
        "t_peak_beta_dot": float(t[kb]), "peak_beta_dot": float(traj.qd[kb, 1]),
        "proximal_to_distal": bool(t[ka] < t[kb]),
        "direction": "forward" if traj.q[-1, 0] > traj.q[0, 0] else "backward",
        "t_shoulder_reversal": float(t[rev[0] + 1]) if rev.size else float("nan"),
        "shoulder_negative_fraction": float(np.sum(dt[tau_s < 0]) / (t[-1] - t[0])),
        "tau_s_min": float(tau_s.min()),
        "t_elbow_first_positive": float(t[pos_e[0]]) if pos_e.size else float("nan"),
        "rel_angle_min_deg": float(rel.min()), "rel_angle_max_deg": float(rel.max()),
        "joint_angle_end_deg": float(traj.joint_angle_deg[-1]),
        "active_deceleration": bool(active.any()),
        "t_active_deceleration": float(t[np.flatnonzero(active)[0]]) if active.any() else float("nan"),
    }


def _legacy_deceleration_causes(traj):
    ia = induced_accelerations(traj)
    t = traj.t
    ka = int(np.argmax(np.abs(traj.qd[:, 0])))
    sgn = np.sign(traj.qd[ka, 0]) or 1.0
    mask = (t > t[ka]) & (sgn * traj.qdd[:, 0] < 0)
    if not mask.any():
        return {"span": [float("nan"), float("nan")], "mean": {}, "at_strongest": {},
                "verdict": "no deceleration"}
    k = int(np.flatnonzero(mask)[np.argmin(sgn * traj.qdd[mask, 0])])
    parts = ("applied", "motion", "gravity", "total")
    mean = {p: float(ia[f"alpha_ddot_{p}"][mask].mean()) for p in parts}
    applied, motion = sgn * mean["applied"], sgn * mean["motion"]
    verdict = ("passive" if applied >= 0 > motion else
               "active" if applied < 0 <= motion else "mixed")
    return {
        "span": [float(t[mask][0]), float(t[mask][-1])],
        "mean": mean,
        "t_strongest": float(t[k]),
        "at_strongest": {p: float(ia[f"alpha_ddot_{p}"].iloc[k]) for p in parts},
        "verdict": verdict,
    }


def _legacy_energy_budget(traj):
    ef = _legacy_energy_flow(traj)
    t = ef["t"].to_numpy()
    integ = lambda y: float(np.trapezoid(np.asarray(y), t))  # noqa: E731
    fe = ef["forearm_energy"].to_numpy()
    gain = float(fe[-1] - fe[0])
    transfer = integ(ef["power_transfer_to_forearm"])
    return {"work_shoulder_J": integ(ef["power_shoulder"]), "work_elbow_J": integ(ef["power_elbow"]),
            "transfer_to_forearm_J": transfer,
            "elbow_work_on_forearm_J": integ(traj.tau[:, 1] * traj.qd[:, 1]),
            "forearm_energy_gain_J": gain,
            "transfer_share": transfer / gain if gain else float("nan")}


def _identical(a, b):
    """Same keys in the same order, same types, bitwise-equal floats (NaN == NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and all(_identical(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_identical, a, b))
    if isinstance(a, float):
        return isinstance(b, float) and (a == b or (np.isnan(a) and np.isnan(b)))
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module", params=["free", "driven", "de_leva_both_torques"])
def arm_run(request):
    if request.param == "free":  # the paper's free strike (no elbow torque, no reversal)
        return simulate(paper_arm(), np.linspace(0, 0.356, 357), [30.0, 0.0],
                        [np.pi / 4, 0.0], events=())
    if request.param == "driven":
        return simulate(paper_arm(), np.linspace(0, 0.4, 801),
                        lambda s: [20 + 8 * ca.sin(9 * s), 4 + 6 * ca.cos(13 * s)],
                        [np.pi / 4, 0.0], events=())
    # a non-uniform arm whose shoulder torque reverses and whose elbow torque changes sign
    return simulate(de_leva_arm(), np.linspace(0, 0.3, 301),
                    lambda s: [60 - 300 * s, 10 * ca.sin(20 * s)], [np.pi / 3, 0.2], events=())


def test_two_segment_outputs_unchanged(arm_run):
    """(e) For n = 2 energy_flow, energy_budget, strike_metrics and deceleration_causes
    return exactly what they returned before (copies of the old code above): the same
    columns and keys in the same order, bitwise-equal values, the CSV text identical.

    No tolerance: the study outputs (energy/*.csv, summary.json) must not change by a
    bit. Catches a renamed, reordered or added column or key for the arm (the studies
    and their tests read them), and any reformulation that moves a value (a transfer
    computed with tau_e (beta' - alpha'), a generic sum that rounds differently).
    """
    tr = arm_run
    new, old = energy_flow(tr), _legacy_energy_flow(tr)
    assert list(new.columns) == list(old.columns)
    pd.testing.assert_frame_equal(new, old, check_exact=True)
    assert new.to_csv(index=False) == old.to_csv(index=False)
    assert _identical(energy_budget(tr), _legacy_energy_budget(tr))
    assert _identical(strike_metrics(tr), _legacy_strike_metrics(tr))
    assert _identical(deceleration_causes(tr), _legacy_deceleration_causes(tr))


def test_two_segment_per_joint_view(arm_run):
    """per_joint=True for the arm: the same numbers under the per-joint names, and the
    fixed shoulder transfers nothing (1e-9 of the peak power: round-off of dE/dt - sum
    tau theta'). Catches per-joint names mapped to the wrong arm quantity."""
    tr = arm_run
    arm, pj = energy_flow(tr), energy_flow(tr, per_joint=True)
    for a, p in (("power_shoulder", "power_joint1"), ("power_elbow", "power_joint2"),
                 ("forearm_energy", "subchain2_energy"),
                 ("forearm_energy_rate", "subchain2_energy_rate"),
                 ("power_transfer_to_forearm", "power_transfer_joint2")):
        np.testing.assert_array_equal(pj[p], arm[a])
    scale = np.abs(arm[["power_shoulder", "power_transfer_to_forearm"]].to_numpy()).max()
    assert np.abs(pj["power_transfer_joint1"]).max() < 1e-9 * scale
    b, bj = energy_budget(tr), energy_budget(tr, per_joint=True)
    assert bj["transfer_joint2_J"] == b["transfer_to_forearm_J"]
    assert bj["subchain2_energy_gain_J"] == b["forearm_energy_gain_J"]
    assert bj["joint2_work_on_subchain_J"] == b["elbow_work_on_forearm_J"]
    assert bj["work_joint1_J"] == b["work_shoulder_J"]


# --------------------------------------------------------------------------
# (f) plotting, three segments
# --------------------------------------------------------------------------

UNIT = re.compile(r"\((s|m|m/s|rad|rad/s|rad/s\^2|deg|N m)\)")


def _assert_units(fig):
    """Every axis that draws data labels its y axis with a unit in parentheses, and its x
    axis too -- or, for panels sharing x (sharex=True), one of the panels it shares with
    (the bottom row) does."""
    drawn = [ax for ax in fig.axes if ax.lines and ax.get_label() != "<colorbar>"]
    assert drawn
    for ax in drawn:
        xlabels = [a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax)]
        assert any(UNIT.search(x) for x in xlabels), (ax.get_title(), xlabels)
        assert UNIT.search(ax.get_ylabel()), (ax.get_title(), ax.get_ylabel())


@pytest.fixture(scope="module")
def trajs3(strike3):
    slow = simulate(chain3(), np.linspace(0.0, 0.4, 201), [20.0, 5.0, 1.0],
                    [np.pi / 4, 0.2, 0.0], events=())
    sub = Trajectory.from_states(strike3.chain, strike3.t[::20], strike3.q[::20],
                                 strike3.qd[::20], strike3.tau[::20])
    return {"driven": sub, "constant": slow}


def test_plots_three_segments(trajs3):
    """(f) Every figure runs headless for n = 3, draws each segment, joint and torque, and
    labels its axes with units. Catches panels or labels hard-coded for alpha/beta
    (tau_s/tau_e), a stick figure that draws only the first two segments, and a figure
    that silently leaves the third segment out."""
    tr = trajs3["driven"]
    try:
        fig = plotting.stick_figure(tr, 0.3, straight=(0.2, None))
        _assert_units(fig)
        ax = fig.axes[0]
        frames = [ln for ln in ax.lines if len(ln.get_xdata()) == tr.chain.n + 1]
        assert len(frames) >= 25  # 25 frames + the highlight, each shoulder..hand (4 points)
        np.testing.assert_allclose(frames[-1].get_xydata(), tr.kin["joints"][
            int(np.argmin(np.abs(tr.t - 0.2)))])

        fig = plotting.paper_fig3(tr, [0.2])
        _assert_units(fig)
        assert {ln.get_label() for ln in fig.axes[0].lines} >= {"q1", "q2", "q3"}
        joint_lines = [ln.get_label() for ln in fig.axes[3].lines if "joint" in ln.get_label()]
        assert len(joint_lines) == 2  # joints 2 and 3

        fig = plotting.joint_angle_long(tr, pd.DataFrame({"t": [0.1, 0.2],
                                                          "joint_angle_deg": [170.0, 185.0]}),
                                        "joint angle")
        _assert_units(fig)

        fig = plotting.overlay_histories(trajs3, "driven", "overlay")
        _assert_units(fig)
        assert len(fig.axes) == 9
        ylabels = [ax.get_ylabel() for ax in fig.axes]
        assert ylabels[:6] == ["q1 (rad)", "q2 (rad)", "q3 (rad)",
                               "q1' (rad/s)", "q2' (rad/s)", "q3' (rad/s)"]
        # joints by name, flexion in the ranges of motion's convention (0 = straight)
        assert ylabels[6:] == ["elbow flexion, 0 = straight (deg)",
                               "wrist flexion, 0 = straight (deg)", "speed (m/s)"]
        for ax in fig.axes:
            assert len(ax.lines) >= len(trajs3)
        # the wrist panel draws the wrist's flexion, not the elbow-of-the-arm's formula twice
        np.testing.assert_allclose(fig.axes[7].lines[0].get_ydata(),
                                   np.degrees(tr.q[:, 1] - tr.q[:, 2]))
        np.testing.assert_allclose(fig.axes[6].lines[0].get_ydata(),
                                   np.degrees(tr.q[:, 0] - tr.q[:, 1]))

        fig = plotting.torque_histories(trajs3, "driven", "torques")
        _assert_units(fig)
        assert len(fig.axes) == 3
        for j, ax in enumerate(fig.axes):
            assert f"tau_{j + 1}" in ax.get_ylabel() and "(N m)" in ax.get_ylabel()
            np.testing.assert_array_equal(ax.lines[0].get_ydata(), tr.tau[:, j])

        fig = plotting.stick_figures_side_by_side(trajs3)
        _assert_units(fig)
        for ax in fig.axes[:2]:
            assert all(len(ln.get_xdata()) in (tr.chain.n + 1, len(tr.t), 1) for ln in ax.lines)
            assert any(len(ln.get_xdata()) == tr.chain.n + 1 for ln in ax.lines)

        frames = {k: induced_accelerations(v) for k, v in trajs3.items()}
        fig = plotting.interaction_figure(frames, "interaction")
        _assert_units(fig)
        titles = [ax.get_title() for ax in fig.axes]
        assert titles == [f"{k}: q{i}'' contributions" for k in frames for i in (1, 2, 3)]
    finally:
        plt.close("all")


def test_plots_refuse_mixed_segment_counts(trajs3):
    """Overlaying a 2- and a 3-segment strike raises, naming the segment counts, rather
    than drawing segment 3 for one and not the other."""
    arm = simulate(paper_arm(), np.linspace(0, 0.2, 51), [30.0, 0.0], [np.pi / 4, 0.0], events=())
    with pytest.raises(ValueError, match="same number of segments"):
        plotting.overlay_histories({"arm": arm, **trajs3}, "arm", "x")
    with pytest.raises(ValueError, match="same number of segments"):
        plotting.torque_histories({"arm": arm, **trajs3}, "arm", "x")
    plt.close("all")
