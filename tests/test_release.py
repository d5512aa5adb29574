"""The release state: velocity columns, ``release_state`` and the ``release_angle`` constraint.

The velocities are checked against the closed form of the chain's kinematics written here:
a point on segment k at distance d from its proximal joint sits at
``r = sum_{i<k} L_i e(q_i) + d e(q_k)``, ``e(q) = (-cos q, sin q)``, so its velocity is
``v = sum_{i<k} L_i q_i' (sin q_i, cos q_i) + d q_k' (sin q_k, cos q_k)``.
"""

import numpy as np
import pytest

from ocp import StrikeOCP, StrikeProblem, paper_arm
from ocp.analysis import release_state
from ocp.errors import FieldError
from ocp.model import Chain, PointMass
from ocp.simulation.forward import simulate
from ocp.simulation.trajectory import CONTRACT_COLUMNS
from ocp.studyfile import StudyFileError, loads_study


def _ball_arm():
    base = paper_arm()
    return Chain(base.segments, g=base.g,
                 point_masses=(PointMass(1, 0.8 * float(base.lengths[1]), 0.145, "ball"),))


def _velocity(q, qd, lengths, k, d):
    """The closed form above, (n_t, 2) m/s."""
    v = np.zeros((q.shape[0], 2))
    for i in range(k + 1):
        r = lengths[i] if i < k else d
        v += r * qd[:, [i]] * np.c_[np.sin(q[:, i]), np.cos(q[:, i])]
    return v


@pytest.fixture(scope="module")
def ball_run():
    return simulate(_ball_arm(), np.linspace(0.0, 0.3, 301), [30.0, 10.0], [np.pi / 4, 0.0],
                    events=())


def test_velocity_columns_are_appended_and_match_the_kinematics(ball_run):
    """Tolerance 1e-9 m/s: the same kinematics through CasADi and through numpy (rounding
    only); a wrong segment, distance or sign is off by O(1) m/s."""
    tr, df = ball_run, ball_run.to_dataframe()
    cols = list(df.columns)
    assert cols[:len(CONTRACT_COLUMNS)] == CONTRACT_COLUMNS      # the contract's order kept
    assert cols[len(CONTRACT_COLUMNS)] == "ball_speed"
    assert cols[-6:] == ["cm_vx", "cm_vy", "hand_vx", "hand_vy", "ball_vx", "ball_vy"]
    L = tr.chain.lengths
    c_lumped = float(tr.chain.param_vector()[2 * 2 + 1])         # distal CM with the ball
    ball = tr.chain.point_masses[0]
    for key, k, d in (("cm", 1, c_lumped), ("hand", 1, L[1]), ("ball", ball.segment, ball.distance)):
        want = _velocity(tr.q, tr.qd, L, k, d)
        np.testing.assert_allclose(df[[f"{key}_vx", f"{key}_vy"]].to_numpy(), want, atol=1e-9)
    # and the speeds the contract already had are their norms
    np.testing.assert_allclose(np.hypot(df["hand_vx"], df["hand_vy"]), df["hand_speed"], atol=1e-9)
    np.testing.assert_allclose(np.hypot(df["cm_vx"], df["cm_vy"]), df["cm_speed"], atol=1e-9)
    np.testing.assert_allclose(np.hypot(df["ball_vx"], df["ball_vy"]), df["ball_speed"], atol=1e-9)


def test_release_state_of_a_trajectory(ball_run):
    """The last row's velocity columns; angle atan2(vy, vx) in degrees; height the y of the
    closed-form position (1e-9: rounding)."""
    df = ball_run.to_dataframe().iloc[-1]
    rs = release_state(ball_run, point="ball")
    assert (rs.vx, rs.vy) == pytest.approx((df["ball_vx"], df["ball_vy"]), abs=1e-9)
    assert rs.speed == pytest.approx(df["ball_speed"], abs=1e-9)
    assert rs.angle_deg == pytest.approx(np.degrees(np.arctan2(df["ball_vy"], df["ball_vx"])), abs=1e-9)
    q = ball_run.q[-1]
    d = ball_run.chain.point_masses[0].distance
    y = ball_run.chain.lengths[0] * np.sin(q[0]) + d * np.sin(q[1])
    assert rs.height == pytest.approx(y, abs=1e-9) and rs.t == pytest.approx(0.3)
    assert release_state(ball_run).point == "cm"        # no problem: the distal CM
    with pytest.raises(ValueError, match="'bat' is not 'cm', 'hand' or a point mass"):
        release_state(ball_run, point="bat")


def _throw(**kw):
    return StrikeProblem(_ball_arm(), horizon=(0.2, 0.5), tau_max=(30.0, 15.0),
                         objective="point_speed", point="ball", rom=(0.0, 2.6), **kw)


def test_a_release_angle_constraint_makes_the_ball_leave_at_that_angle():
    """Without it, maximising the velocity along 20 deg leaves at another angle (3.0 deg
    measured); with ``release_angle = 20 deg`` the collocation solution leaves at 20 deg
    within 1e-6 deg (IPOPT's constraint tolerance 1e-8 m/s on a ~20 m/s velocity; 1e-11 deg
    measured) and the CVODES re-simulation within 0.01 deg (4e-4 deg measured, its state
    deviation 2.6e-4)."""
    a = np.radians(20.0)
    ocp = StrikeOCP(N=30)
    free = ocp.solve(_throw(direction=(np.cos(a), np.sin(a))))
    assert free.success, free.message
    assert abs(release_state(free).angle_deg - 20.0) > 5.0       # direction is not an angle
    prob = _throw(direction=(np.cos(a), np.sin(a)), release_angle=a)
    r = ocp.solve(prob)
    assert r.success, r.message
    assert release_state(r.trajectory, prob).angle_deg == pytest.approx(20.0, abs=1e-6)
    assert release_state(r).angle_deg == pytest.approx(20.0, abs=1e-2)   # r.resim
    # a range: the ball leaves within it (same tolerances)
    lo, hi = np.radians(10.0), np.radians(30.0)
    r2 = ocp.solve(_throw(release_angle=(lo, hi)))
    assert r2.success, r2.message
    assert 10.0 - 1e-2 <= release_state(r2).angle_deg <= 30.0 + 1e-2


@pytest.mark.parametrize("value, start", [
    ((1.0, 0.5), "release_angle: lower bound 1.0 rad exceeds upper bound 0.5 rad"),
    ((0.0, 20.0), "release_angle: bounds (0.0, 20.0) are beyond pi rad"),
    ((-1.6, 1.6), "release_angle: the range (-1.6, 1.6) rad spans pi or more"),
    ((0.1, 0.2, 0.3), "release_angle: expected 2 values"),
    ("up", "release_angle must be a real number"),
    (float("nan"), "release_angle"),
])
def test_bad_release_angles_name_the_field(value, start):
    with pytest.raises(FieldError) as info:
        _throw(release_angle=value)
    assert info.value.field == "release_angle"
    assert str(info.value).startswith(start)


def test_release_angle_is_canonical_and_round_trips():
    p = _throw(release_angle=0.3)
    assert p.release_angle == (0.3, 0.3) and "release_angle=(0.3, 0.3)" in repr(p)
    assert StrikeProblem.from_dict(p.to_dict()) == p
    assert p.to_dict()["release_angle_rad"] == [0.3, 0.3]
    lay = p.layout
    lo, hi = p.nlp_inputs()["terminal_lb"], p.nlp_inputs()["terminal_ub"]
    # an exact angle: one equality row and the not-opposite row; a range: three rows >= 0
    np.testing.assert_array_equal(lo[lay.term_release], [0.0, -np.inf, 0.0])
    np.testing.assert_array_equal(hi[lay.term_release], [0.0, np.inf, np.inf])
    rows = p.constraint_rows()[1]
    assert lay.term_release.start in rows and lay.term_release.start + 1 not in rows
    assert lay.term_release.start not in _throw().constraint_rows()[1]


_FILE = """
[study]
name = "t"
kind = "optimal"
[model]
preset = "paper"
[actuators]
tau_max_Nm = [30.0, 15.0]
[task]
horizon_s = 0.3
"""


def test_study_file_release_angle_keys():
    p = loads_study(_FILE + "release_angle_deg = [10.0, 30.0]\n", file="s.toml").problem()
    assert p.release_angle == pytest.approx((np.radians(10.0), np.radians(30.0)), abs=1e-15)
    p = loads_study(_FILE + "release_angle_rad = 0.25\n", file="s.toml").problem()
    assert p.release_angle == (0.25, 0.25)
    with pytest.raises(StudyFileError) as exc:
        loads_study(_FILE + "release_angle_deg = [30.0, 10.0]\n", file="s.toml")
    assert "[task] release_angle_deg: expected lo <= hi" in str(exc.value)
    with pytest.raises(StudyFileError) as exc:
        loads_study(_FILE + "release_angle_deg = [-100.0, 100.0]\n", file="s.toml").problem()
    assert "release_angle_deg: the range" in str(exc.value) and "spans pi" in str(exc.value)
    with pytest.raises(StudyFileError) as exc:
        loads_study(_FILE + "release_angle_deg = 10.0\nrelease_angle_rad = 0.2\n", file="s.toml")
    assert "give only one of release_angle_deg or release_angle_rad" in str(exc.value)
