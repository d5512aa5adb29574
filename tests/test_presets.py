"""Point masses, the de Leva human presets and the human ranges of motion.

Every reference here is written independently of the package: the equations of
motion of a ball in the hand by hand, the de Leva numbers typed from the
published table (as cross-checked in BMClab/BMC, gurchiek/nms-dyn and
pyomeca/biobuddy), the lumping and the kinematics from their formulas.

Tolerances: where package and reference evaluate the same closed-form
expressions in double precision, only the order of the operations differs, so
agreement is to rounding (~1e-16 per operation); ``RTOL = 1e-10`` leaves a wide
margin for the few dozen operations and the cancellations of the parallel-axis
sums while still catching any wrong term (a missing mass or a wrong lever arm
changes results at the 1e-2 level or more).
"""

import json
import math

import casadi as ca
import numpy as np
import pytest

from ocp.model import Chain, PointMass, Segment, de_leva_arm, human_rom, paper_arm
from ocp.model.dynamics import Dynamics, point_kinematics, point_selector

#: Same closed-form expressions, different operation order: see the module docstring.
RTOL = 1e-10
#: Absolute floor for entries that are zero or nearly so (units of the quantity
#: compared: kg m^2, N m, rad/s^2, m, m/s); the values compared are O(0.01-100), so
#: 1e-12 is far below any physical difference and above rounding of O(1) numbers.
ATOL = 1e-12

# de Leva (1996) Table 4, typed from the table (male, female): length mm, mass %,
# CM % from the proximal end, radius of gyration about the transverse
# (medio-lateral) axis in % of length; reference subjects (kg, m).
DE_LEVA = {
    "male": {"ref": (73.0, 1.741),
             "upper_arm": (281.7, 2.71, 57.72, 26.9),
             "forearm": (268.9, 1.62, 45.74, 26.5),
             "hand": (86.2, 0.61, 79.00, 51.3)},
    "female": {"ref": (61.9, 1.735),
               "upper_arm": (275.1, 2.55, 57.54, 26.0),
               "forearm": (264.3, 1.38, 45.59, 25.7),
               "hand": (78.0, 0.56, 74.74, 45.4)},
}
#: The "sagittal" (antero-posterior axis) radii, % of length, that the preset must NOT use.
DE_LEVA_SAG = {"male": (28.5, 27.6, 62.8), "female": (27.8, 26.1, 53.1)}


def e(q):
    return np.array([-np.cos(q), np.sin(q)])


def de(q):
    """d e / d q."""
    return np.array([np.sin(q), np.cos(q)])


def seeded_states(n, count, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-8, 8, (count, n)),
            rng.uniform(-30, 30, (count, n)))


# --------------------------------------------------------------------------
# Point masses: dynamics against hand-derived equations
# --------------------------------------------------------------------------

def ball_arm_equations(q, qd, L1, c1, c2, L2, m1, m2, I1, I2, mb, g):
    """M, c, G of the two-segment arm with a ball of mass mb at the hand, by hand.

    The ball is a particle at r_b = L1 e(a) + L2 e(b); its kinetic energy
    mb/2 |L1 e'(a) a' + L2 e'(b) b'|^2 adds mb L1^2, mb L1 L2 cos(a-b), mb L2^2 to
    M, its Coriolis terms mb L1 L2 sin(a-b) (b'^2, -a'^2), its weight
    mb g (L1 cos a, L2 cos b). Added to the paper's arm (docs/model.md):
    """
    a, b = q
    ad, bd = qd
    h = m2 * L1 * c2 + mb * L1 * L2
    s, co = np.sin(a - b), np.cos(a - b)
    M = np.array([[I1 + m1 * c1**2 + (m2 + mb) * L1**2, h * co],
                  [h * co, I2 + m2 * c2**2 + mb * L2**2]])
    c = np.array([h * s * bd**2, -h * s * ad**2])
    G = g * np.array([(m1 * c1 + (m2 + mb) * L1) * np.cos(a), (m2 * c2 + mb * L2) * np.cos(b)])
    return M, c, G


@pytest.mark.parametrize("base", [paper_arm(), de_leva_arm(segments=2)],
                         ids=["paper_arm", "de_leva_male"])
def test_ball_in_hand_matches_hand_derived_mass_matrix_and_rhs(base):
    mb = 0.145  # a baseball, kg
    L1, L2 = base.lengths
    ch = Chain(base.segments, g=base.g, point_masses=(PointMass(1, L2, mb, "ball"),))
    dyn = Dynamics(ch)
    (m1, m2), (c1, c2), (I1, I2) = base.masses, base.coms, base.inertias
    q, qd, Q = seeded_states(2, 25, seed=11)
    for qi, qdi, Qi in zip(q, qd, Q):
        M, c, G = ball_arm_equations(qi, qdi, L1, c1, c2, L2, m1, m2, I1, I2, mb, ch.g)
        np.testing.assert_allclose(dyn.mass_matrix(qi), M, rtol=RTOL, atol=ATOL)
        cc, GG = dyn.bias(qi, qdi)
        np.testing.assert_allclose(cc, c, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(GG, G, rtol=RTOL, atol=ATOL)
        # right-hand side q'' = M^-1 (Q - c - G)
        np.testing.assert_allclose(dyn.forward(qi, qdi, Qi), np.linalg.solve(M, Qi - c - G),
                                   rtol=RTOL, atol=1e-9)  # solve() amplifies rounding by cond(M)
    # the ball changed the dynamics: without it the mass matrix differs at the 1e-2 level
    assert not np.allclose(Dynamics(base).mass_matrix(q[0]), dyn.mass_matrix(q[0]), rtol=1e-3)


def particle_inverse_dynamics(q, qd, qdd, lengths, bodies, inertias, g):
    """Q of a planar chain from d'Alembert's principle, every mass a separate body.

    ``bodies``: (segment k, distance d, mass m) of each particle or segment CM; a
    point at d on segment k has r = sum_{i<k} L_i e_i + d e_k, Jacobian column i
    l_i e'_i and acceleration sum_i l_i (e'_i q''_i - e_i q'_i^2), l_i = L_i (i<k)
    or d (i = k). Q_i = I_i q''_i + sum_bodies m (a - g_vec) . dr/dq_i.
    """
    n = len(q)
    Q = np.asarray(inertias) * qdd
    gvec = np.array([0.0, -g])
    for k, d, m in bodies:
        lev = [lengths[i] for i in range(k)] + [d]
        acc = sum(lev[i] * (de(q[i]) * qdd[i] - e(q[i]) * qd[i] ** 2) for i in range(k + 1))
        for i in range(k + 1):
            Q[i] += m * (acc - gvec) @ (lev[i] * de(q[i]))
    assert len(Q) == n
    return Q


def test_point_masses_on_a_three_segment_chain_against_separate_bodies():
    segs = (Segment(0.3, 2.0, 0.17, 0.012, name="a"), Segment(0.27, 1.2, 0.12, 0.006, name="b"),
            Segment(0.09, 0.45, 0.07, 0.0009, name="c"))
    pms = (PointMass(0, 0.1, 0.3, "cuff"), PointMass(1, 0.27, 0.2, "watch"),
           PointMass(2, 0.05, 0.145, "ball"), PointMass(2, 0.09, 0.05, "ring"))
    ch = Chain(segs, point_masses=pms)
    dyn = Dynamics(ch)
    bodies = [(k, s.com, s.mass) for k, s in enumerate(segs)] + [
        (p.segment, p.distance, p.mass) for p in pms]
    q, qd, qdd = seeded_states(3, 20, seed=5)
    Q = dyn.inverse(q, qd, qdd)
    for i in range(len(q)):
        ref = particle_inverse_dynamics(q[i], qd[i], qdd[i], ch.lengths, bodies,
                                        [s.inertia for s in segs], ch.g)
        np.testing.assert_allclose(Q[i], ref, rtol=RTOL, atol=1e-9)  # Q up to ~100 N m


def test_lumped_parameters_and_segments_kept_as_given():
    arm = paper_arm()
    ch = Chain(arm.segments, point_masses=(PointMass(1, 1.0, 0.5, "ball"),))
    # forearm 0.5 kg at 0.5 m (I 0.02) + ball 0.5 kg at 1.0 m: CM at 0.75 m,
    # I = 0.02 + 0.5 * 0.25^2 + 0.5 * 0.25^2 = 0.0825 kg m^2
    np.testing.assert_allclose(ch.lumped_masses, [0.5, 1.0], rtol=RTOL)
    np.testing.assert_allclose(ch.lumped_coms, [0.5, 0.75], rtol=RTOL)
    np.testing.assert_allclose(ch.lumped_inertias, [0.02, 0.0825], rtol=RTOL)
    np.testing.assert_allclose(ch.param_vector(), [1, 1, 0.5, 1.0, 0.5, 0.75, 0.02, 0.0825, 9.81],
                               rtol=RTOL)
    # the segments (and the per-segment views) are the segments' own values
    assert ch.segments == arm.segments
    np.testing.assert_array_equal(ch.masses, arm.masses)
    assert ch.total_mass == pytest.approx(1.5, rel=RTOL)
    # no point masses: param_vector exactly as before (bit for bit)
    np.testing.assert_array_equal(arm.param_vector(), np.concatenate(
        [arm.lengths, arm.masses, arm.coms, arm.inertias, [arm.g]]))
    assert ch.point("ball") == PointMass(1, 1.0, 0.5, "ball")


def test_point_masses_round_trip_through_dict_and_json():
    ch = Chain(de_leva_arm(segments=3).segments,
               point_masses=(PointMass(2, 0.0862, 0.145, "ball"), PointMass(0, 0.1, 0.2, "band")))
    d = json.loads(json.dumps(ch.to_dict()))
    assert d["point_masses"][0] == {"name": "ball", "segment": 2, "distance_m": 0.0862,
                                    "mass_kg": 0.145}
    back = Chain.from_dict(d)
    assert back == ch
    np.testing.assert_array_equal(back.param_vector(), ch.param_vector())
    # chains without point masses keep their old dict (no new key) and still load
    plain = paper_arm().to_dict()
    assert "point_masses" not in plain and Chain.from_dict(plain) == paper_arm()


# --------------------------------------------------------------------------
# Point kinematics
# --------------------------------------------------------------------------

def test_point_kinematics_against_hand_formulas():
    ch = paper_arm()
    dyn = Dynamics(ch)
    L1 = ch.lengths[0]
    q, qd, _ = seeded_states(2, 30, seed=3)
    d = 0.8  # a ball 0.8 m down the forearm
    pos, vel = dyn.point(q, qd, 1, d)
    ref_pos = np.array([L1 * e(a) + d * e(b) for a, b in q])
    ref_vel = np.array([L1 * de(a) * ad + d * de(b) * bd for (a, b), (ad, bd) in zip(q, qd)])
    np.testing.assert_allclose(pos, ref_pos, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(vel, ref_vel, rtol=RTOL, atol=ATOL)
    # a single state gives shape (2,); on segment 0 only the upper arm counts
    p0, v0 = dyn.point(q[0], qd[0], 0, 0.3)
    np.testing.assert_allclose(p0, 0.3 * e(q[0, 0]), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(v0, 0.3 * de(q[0, 0]) * qd[0, 0], rtol=RTOL, atol=ATOL)
    # at d = L on the last segment it is the hand of the kinematics
    kin = dyn.kinematics(q, qd)
    pos_h, vel_h = dyn.point(q, qd, 1, ch.lengths[1])
    np.testing.assert_allclose(pos_h, kin["hand"], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(vel_h, kin["hand_vel"], rtol=RTOL, atol=ATOL)


def test_point_kinematics_is_usable_symbolically_in_an_nlp():
    """The same casadi.Function takes MX symbols (states and parameters) and a numeric
    selector, and its derivatives are the hand Jacobian."""
    ch = Chain(de_leva_arm(segments=3).segments, point_masses=(PointMass(1, 0.2, 0.3, "w"),))
    n, L = 3, ch.lengths
    q, qd, p = ca.MX.sym("q", n), ca.MX.sym("qd", n), ca.MX.sym("p", 4 * n + 1)
    pos, vel = point_kinematics(n)(q, qd, p, point_selector(n, 1), 0.2)
    f = ca.Function("f", [q, qd, p], [pos, vel, ca.jacobian(pos, q)])
    qs, qds, _ = seeded_states(3, 5, seed=9)
    for qi, qdi in zip(qs, qds):
        P, V, J = (np.asarray(v) for v in f(qi, qdi, ch.param_vector()))
        Jref = np.stack([L[0] * de(qi[0]), 0.2 * de(qi[1]), np.zeros(2)], axis=1)
        np.testing.assert_allclose(P.ravel(), L[0] * e(qi[0]) + 0.2 * e(qi[1]), rtol=RTOL,
                                   atol=ATOL)
        np.testing.assert_allclose(J, Jref, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(V.ravel(), Jref @ qdi, rtol=RTOL, atol=ATOL)
        pm, vm = Dynamics(ch).point_mass(qi, qdi, "w")
        np.testing.assert_allclose(pm, P.ravel(), rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(vm, V.ravel(), rtol=RTOL, atol=ATOL)


# --------------------------------------------------------------------------
# de Leva presets
# --------------------------------------------------------------------------

def table_segment(sex, name, body_mass=None, height=None):
    """(L, m, c, I) of one de Leva segment computed from the typed table."""
    ref_mass, ref_height = DE_LEVA[sex]["ref"]
    bm = ref_mass if body_mass is None else body_mass
    h = ref_height if height is None else height
    length_mm, mass_pct, com_pct, r_pct = DE_LEVA[sex][name]
    L = length_mm / 1000 * h / ref_height
    m = mass_pct / 100 * bm
    return L, m, com_pct / 100 * L, m * (r_pct / 100 * L) ** 2


@pytest.mark.parametrize("sex", ["male", "female"])
def test_three_segment_preset_is_the_table(sex):
    ch = de_leva_arm(sex, segments=3)
    assert [s.name for s in ch.segments] == ["upper_arm", "forearm", "hand"]
    for seg, name in zip(ch.segments, ("upper_arm", "forearm", "hand")):
        np.testing.assert_allclose([seg.length, seg.mass, seg.com, seg.inertia],
                                   table_segment(sex, name), rtol=RTOL)
    # the radius of gyration is the transverse (medio-lateral axis) one, not the sagittal:
    # the sagittal radii are 1.6-22 % larger, so I would be >= 3 % larger (female forearm)
    for seg, r_sag in zip(ch.segments, DE_LEVA_SAG[sex]):
        assert seg.inertia < 0.98 * seg.mass * (r_sag / 100 * seg.length) ** 2


@pytest.mark.parametrize("sex", ["male", "female"])
def test_two_segment_preset_lumps_forearm_and_hand(sex):
    Lf, mf, cf, If = table_segment(sex, "forearm")
    Lh, mh, ch_, Ih = table_segment(sex, "hand")
    dh = Lf + ch_                              # hand CM from the elbow, hand along the forearm
    m = mf + mh
    c = (mf * cf + mh * dh) / m
    inertia = If + mf * (cf - c) ** 2 + Ih + mh * (dh - c) ** 2
    arm = de_leva_arm(sex, segments=2)
    fh = arm.segments[1]
    assert fh.name == "forearm_hand" and arm.coordinate_names == ("alpha", "beta")
    np.testing.assert_allclose([fh.length, fh.mass, fh.com, fh.inertia], [Lf + Lh, m, c, inertia],
                               rtol=RTOL)
    # the same body seen from the elbow: I + m c^2 is the sum of the parts' moments there
    assert fh.inertia + fh.mass * fh.com**2 == pytest.approx(
        If + mf * cf**2 + Ih + mh * dh**2, rel=RTOL)
    np.testing.assert_allclose(arm.segments[0].length, table_segment(sex, "upper_arm")[0],
                               rtol=RTOL)


@pytest.mark.parametrize("sex", ["male", "female"])
def test_two_segment_preset_is_the_three_segment_arm_with_a_straight_wrist(sex):
    """Energies of the 3-segment arm with q3 = q2, q3' = q2' equal the 2-segment arm's."""
    d2, d3 = Dynamics(de_leva_arm(sex, segments=2)), Dynamics(de_leva_arm(sex, segments=3))
    q, qd, _ = seeded_states(2, 10, seed=21)
    T2, U2 = d2.energy(q, qd)
    T3, U3 = d3.energy(np.c_[q, q[:, 1]], np.c_[qd, qd[:, 1]])
    np.testing.assert_allclose(T3, T2, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(U3, U2, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("segments", [2, 3])
@pytest.mark.parametrize("sex", ["male", "female"])
def test_presets_scale_with_height_and_mass(sex, segments):
    ref_mass, ref_height = DE_LEVA[sex]["ref"]
    base = de_leva_arm(sex, segments=segments)
    tall = de_leva_arm(sex, body_mass=ref_mass, height=2 * ref_height, segments=segments)
    heavy = de_leva_arm(sex, body_mass=2 * ref_mass, segments=segments)
    # doubling the height at fixed mass: lengths and CMs x2, masses x1, inertias x4
    np.testing.assert_allclose(tall.lengths, 2 * base.lengths, rtol=RTOL)
    np.testing.assert_allclose(tall.coms, 2 * base.coms, rtol=RTOL)
    np.testing.assert_allclose(tall.masses, base.masses, rtol=RTOL)
    np.testing.assert_allclose(tall.inertias, 4 * base.inertias, rtol=RTOL)
    # doubling the mass at fixed height: masses and inertias x2, lengths x1
    np.testing.assert_allclose(heavy.masses, 2 * base.masses, rtol=RTOL)
    np.testing.assert_allclose(heavy.inertias, 2 * base.inertias, rtol=RTOL)
    np.testing.assert_allclose(heavy.lengths, base.lengths, rtol=RTOL)
    # any height: lengths are the table's times height / reference stature
    h = 1.62
    other = de_leva_arm(sex, height=h, segments=3)
    np.testing.assert_allclose(
        other.lengths, [DE_LEVA[sex][k][0] / 1000 * h / ref_height
                        for k in ("upper_arm", "forearm", "hand")], rtol=RTOL)


@pytest.mark.parametrize("sex, pct", [("male", 2.71 + 1.62 + 0.61), ("female", 2.55 + 1.38 + 0.56)])
def test_total_mass_is_the_sum_of_the_percentages(sex, pct):
    for bm in (50.0, 73.0, 95.5):
        for segments in (2, 3):
            ch = de_leva_arm(sex, body_mass=bm, segments=segments)
            assert ch.total_mass == pytest.approx(pct / 100 * bm, rel=RTOL)


def test_legacy_positional_body_mass_still_works():
    assert de_leva_arm(73.0) == de_leva_arm("male", 73.0) == de_leva_arm()
    assert de_leva_arm(60.0, g=0.0).g == 0.0
    assert de_leva_arm(80.0).masses[0] == pytest.approx(0.0271 * 80, rel=RTOL)
    assert de_leva_arm("Female") == de_leva_arm("female", 61.9, 1.735)


def test_hand_row_agrees_with_the_fingertip_hand_row_of_the_same_table():
    """de Leva's hand to MET3 and hand to DAC3 (fingertip) describe the same body from
    the same origin (the wrist): CM distance and radii in mm must agree.

    Tolerance: the table rounds CM to 0.01 % and radii to 0.1 % of length, lengths to
    0.1 mm; the worst case of those roundings on both rows is 0.05 % x 187.9 mm +
    0.05 % x 86.2 mm + 0.1 mm = 0.24 mm, 0.25 mm is used.
    """
    # DAC3 rows (length mm, CM %, sagittal r %, transverse r %), male and female
    dac3 = {"male": (187.9, 36.24, 28.8, 23.5), "female": (170.1, 34.27, 24.4, 20.8)}
    for sex, (L2, cm2, sag2, trans2) in dac3.items():
        ch = de_leva_arm(sex, segments=3)
        hand = ch.segments[2]
        assert 1000 * hand.com == pytest.approx(cm2 / 100 * L2, abs=0.25)
        r = 1000 * math.sqrt(hand.inertia / hand.mass)
        assert r == pytest.approx(trans2 / 100 * L2, abs=0.25)
        assert DE_LEVA_SAG[sex][2] / 100 * 1000 * hand.length == pytest.approx(sag2 / 100 * L2,
                                                                              abs=0.25)


# --------------------------------------------------------------------------
# Ranges of motion
# --------------------------------------------------------------------------

def test_human_rom_values_and_signs():
    two, three = human_rom(2), human_rom(3)
    assert two[0] is None and three[0] is None and len(two) == 2 and len(three) == 3
    np.testing.assert_allclose(two[1], np.radians([0.0, 150.0]), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(three[1], two[1], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(three[2], np.radians([-70.0, 80.0]), rtol=RTOL)
    np.testing.assert_allclose(human_rom(3, forearm="pronated")[2], np.radians([-80.0, 70.0]),
                               rtol=RTOL)
    assert two[1][0] == 0.0 and math.copysign(1.0, two[1][0]) == 1.0  # no -0.0


@pytest.mark.parametrize("joint", [1, 2])
def test_positive_joint_angle_turns_the_distal_segment_counterclockwise(joint):
    """The convention of human_rom: joint angle q_{j-1} - q_j > 0 means the distal
    segment is turned counterclockwise from the proximal one (z of their cross product
    > 0): the elbow's flexion of the paper's start, and the wrist's palmar flexion
    (supinated forearm) the same way."""
    rng = np.random.default_rng(joint)
    for _ in range(20):
        q_prox = rng.uniform(-np.pi, np.pi)
        for angle in (0.3, 1.2, -0.4):
            q_dist = q_prox - angle
            u, v = e(q_prox), e(q_dist)
            assert np.sign(u[0] * v[1] - u[1] * v[0]) == np.sign(angle)
    # the paper's start (alpha - beta = pi/4) is inside the elbow's flexion range
    lo, hi = human_rom(3)[joint]
    assert lo <= math.pi / 4 <= hi and lo <= 0.0 <= hi


# --------------------------------------------------------------------------
# Bad inputs
# --------------------------------------------------------------------------

ARM = paper_arm()


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda: de_leva_arm(body_mass=0.0), ValueError, r"body_mass must be > 0 kg, got 0\.0"),
        (lambda: de_leva_arm("female", -60.0), ValueError, r"body_mass must be > 0 kg, got -60"),
        (lambda: de_leva_arm(body_mass=math.inf), ValueError, r"body_mass must be finite"),
        (lambda: de_leva_arm(height=0.0), ValueError, r"height must be > 0 m, got 0\.0"),
        (lambda: de_leva_arm(height=-1.7), ValueError, r"height must be > 0 m, got -1\.7"),
        (lambda: de_leva_arm(height=math.nan), ValueError, r"height must be finite"),
        (lambda: de_leva_arm(height="tall"), ValueError, r"height must be a real number"),
        (lambda: de_leva_arm(height=174.1), ValueError,
         r"height must be the stature in metres, got 174\.1 \(centimetres\?\)"),
        (lambda: de_leva_arm("alien"), ValueError, r"sex must be 'male' or 'female', got 'alien'"),
        (lambda: de_leva_arm(sex="m"), ValueError, r"sex must be 'male' or 'female', got 'm'"),
        (lambda: de_leva_arm(73.0, 70.0), ValueError, r"body_mass given twice"),
        (lambda: de_leva_arm(segments=4), ValueError,
         r"segments must be 2 \(upper arm; forearm and hand as one segment\) or 3 "
         r"\(upper arm, forearm, hand\), got 4"),
        (lambda: de_leva_arm(segments=1), ValueError, r"segments must be 2 .* or 3 .*got 1"),
        (lambda: de_leva_arm(segments=2.5), ValueError, r"segments must be 2 .*got 2\.5"),
        (lambda: de_leva_arm(segments=True), ValueError, r"segments must be 2 .*got True"),
        (lambda: human_rom(4), ValueError, r"segments must be 2 .*got 4"),
        (lambda: human_rom(3, forearm="sideways"), ValueError,
         r"forearm must be 'supinated' or 'pronated', got 'sideways'"),
        # point masses: each message names the point mass and the field
        (lambda: PointMass(1, 0.5, 0.0, "ball"), ValueError,
         r"point mass 'ball': mass must be > 0 kg, got 0\.0"),
        (lambda: PointMass(1, 0.5, -1.0, "ball"), ValueError,
         r"point mass 'ball': mass must be > 0 kg, got -1\.0"),
        (lambda: PointMass(1, -0.1, 0.2, "ball"), ValueError,
         r"point mass 'ball': distance must lie on its segment, 0 <= distance <= length"),
        (lambda: PointMass(1, math.nan, 0.2, "ball"), ValueError,
         r"point mass 'ball': distance must be finite"),
        (lambda: PointMass(-1, 0.5, 0.2, "ball"), ValueError,
         r"point mass 'ball': segment must be a segment index >= 0"),
        (lambda: PointMass(1.5, 0.5, 0.2, "ball"), ValueError,
         r"point mass 'ball': segment must be a segment index \(int"),
        (lambda: PointMass(True, 0.5, 0.2, "ball"), ValueError,
         r"point mass 'ball': segment must be a segment index \(int"),
        (lambda: PointMass(1, 0.5, 0.2, ""), ValueError, r"point mass name must be a non-empty"),
        (lambda: Chain(ARM.segments, point_masses=(PointMass(1, 1.5, 0.2, "ball"),)), ValueError,
         r"point mass 'ball': distance = 1\.5 m lies off its segment 1 \(forearm_hand, length "
         r"1\.0 m\)"),
        (lambda: Chain(ARM.segments, point_masses=(PointMass(2, 0.5, 0.2, "ball"),)), ValueError,
         r"point mass 'ball': segment = 2 is out of range; the chain has 2 segments, "
         r"indices 0\.\.1"),
        (lambda: Chain(ARM.segments, point_masses=(PointMass(1, 1.0, 0.2, "ball"),
                                                   PointMass(0, 0.5, 0.1, "ball"))),
         ValueError, r"point_masses: name 'ball' is used by more than one point mass"),
        (lambda: Chain(ARM.segments, point_masses=((1, 1.0, 0.2),)), TypeError,
         r"point_masses: expected PointMass instances"),
        (lambda: ARM.point("ball"), ValueError,
         r"point: 'ball' is not a point mass of the chain; point masses: none"),
        (lambda: Dynamics(ARM).point([0, 0], [0, 0], 1, 1.5), ValueError,
         r"distance = 1\.5 m must lie on segment 1 \(forearm_hand\), 0 <= distance <= 1\.0 m"),
        (lambda: Dynamics(ARM).point([0, 0], [0, 0], 2, 0.5), ValueError,
         r"segment = 2 is out of range: the chain has 2 segments"),
        (lambda: point_selector(3, 1.0), ValueError, r"segment must be a segment index \(int"),
    ],
)
def test_bad_inputs_are_named(make, error, message):
    with pytest.raises(error, match=message):
        make()


# -- singular mass matrices ----------------------------------------------------

UPPER = Segment(0.3, 2.0, 0.17, 0.012, name="upper")
PROXIMAL_POINT = Segment(0.3, 0.5, 0.0, 0.0, name="tip")  # all its mass on its proximal joint


def test_last_segment_needs_inertia_or_mass_off_its_joint():
    with pytest.raises(ValueError, match=r"segment 1 \(tip\): I \+ m c\^2 = 0 kg m\^2 after "
                                         r"lumping .*the last segment needs I \+ m c\^2 > 0"):
        Chain((UPPER, PROXIMAL_POINT))
    # a point mass at the same joint does not help (still I + m c^2 = 0 after lumping) ...
    with pytest.raises(ValueError, match=r"the last segment needs I \+ m c\^2 > 0"):
        Chain((UPPER, PROXIMAL_POINT), point_masses=(PointMass(1, 0.0, 0.1, "ball"),))
    # ... one away from it does: the check is made on the lumped values
    ch = Chain((UPPER, PROXIMAL_POINT), point_masses=(PointMass(1, 0.3, 0.1, "ball"),))
    q, _, _ = seeded_states(2, 10, seed=2)
    assert all(np.linalg.eigvalsh(Dynamics(ch).mass_matrix(qi)).min() > 0 for qi in q)


def test_two_particles_that_can_cancel_are_refused():
    """A point-mass upper arm at the shoulder with a point-mass forearm at the hand is one
    particle with two degrees of freedom: M = m2 J^T J with J = [L1 e'(a), L2 e'(b)],
    singular when a = b (straight arm). The hand-derived M shows it; Chain refuses it."""
    L1, L2, m2 = 0.3, 0.35, 1.6
    a = b = 0.7
    J = np.stack([L1 * de(a), L2 * de(b)], axis=1)
    assert abs(np.linalg.det(m2 * J.T @ J)) < 1e-15   # singular, by hand
    with pytest.raises(ValueError, match=r"segment 0 \(shoulder_point\) has I \+ m c\^2 = 0 after "
                                         r"lumping .*singular when segments 0\.\.1 are aligned"):
        Chain((Segment(L1, 0.5, 0.0, 0.0, name="shoulder_point"),
               Segment(L2, m2, L2, 0.0, name="hand_point")))
    # an inertia on the forearm removes the singularity: accepted, and M is positive definite
    ch = Chain((Segment(L1, 0.5, 0.0, 0.0, name="shoulder_point"),
                Segment(L2, m2, L2, 0.01, name="forearm")))
    assert np.linalg.eigvalsh(Dynamics(ch).mass_matrix([a, b])).min() > 0


def test_energy_flow_counts_a_ball_in_the_hand():
    """With a ball fixed at the hand, the forearm's energy in energy_flow includes the ball:
    its gain equals the integral of the transfer through the elbow plus the elbow torque's
    work (trapezoid error on a 1 ms grid, 1e-4 of the gain), and the arm's total energy is
    the upper arm's plus it (1e-9 J: the same formulas). Using the segments' own masses
    with the lumped CM velocity, the balance and the sum both fail."""
    from ocp.analysis import energy_flow
    from ocp.model import Chain, PointMass, de_leva_arm
    from ocp.simulation.forward import simulate

    base = de_leva_arm()
    arm = Chain(base.segments, g=base.g,
                point_masses=(PointMass(1, base.lengths[1], 0.145, "ball"),))
    t = np.linspace(0, 0.2, 201)
    sim = simulate(arm, t, [30.0, 10.0], [1.0, 0.5], events=())
    ef = energy_flow(sim)
    E2 = ef["forearm_energy"].to_numpy()
    gain = E2[-1] - E2[0]
    integral = (np.trapezoid(ef["power_transfer_to_forearm"], t)
                + np.trapezoid(sim.tau[:, 1] * sim.qd[:, 1], t))
    assert integral == pytest.approx(gain, rel=1e-4)
    # upper arm alone, by hand: its own mass and inertia, CM on its axis
    s1 = base.segments[0]
    a, ad = sim.q[:, 0], sim.qd[:, 0]
    E1 = 0.5 * (s1.inertia + s1.mass * s1.com**2) * ad**2 + s1.mass * base.g * s1.com * np.sin(a)
    np.testing.assert_allclose(E1 + E2, sim.kinetic + sim.potential, atol=1e-9)
