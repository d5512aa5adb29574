"""Counterfactual strategies (issue 18): the shoulder optimised with the elbow relaxed, locked or
free, against the fully optimised strike and the shoulder fully on; physical admissibility."""

import types

import numpy as np
import pytest

from ocp.optimal.search import multistart
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.strategies import is_physical, physical_word
from ocp.strategies.counterfactual import (
    LOCK_BAND,
    RELAXED_A_MAX,
    distal_problem,
    proximal_on,
    shoulder_optimised,
)
from ocp.strategies.release import joint_angles
from ocp.tasks import human

#: The speeds compared are re-simulated speeds, each verified to 1 % (VerifyOptions' tolerance);
#: IPOPT's own tolerance (1e-8 relative) is far below. One comparison of two optima: 1 %;
#: two optima of the same mechanics found separately: 2 %.
VERIFY = 0.01
N = 12


@pytest.fixture(scope="module")
def case():
    return human.make_case("male", 2, "ball")


# -- cheap: the problems themselves ----------------------------------------------------------
def test_relaxed_bounds_the_distal_excitations_only(case):
    p = case.problems["muscle"]
    r = distal_problem(p, "relaxed")
    # the excitation's upper bound a_max of each generator (the control's bound in the
    # excitation form; in the drive form of the human arms, the rate's end R(a_max; a))
    a_max = [[g.a_max for g in (j.positive, j.negative)] for j in r.actuators.joints]
    a_max0 = [[g.a_max for g in (j.positive, j.negative)] for j in p.actuators.joints]
    assert a_max[0] == a_max0[0] == [1.0, 1.0]            # the shoulder keeps its full range
    assert np.all(np.array(a_max[1:]) == RELAXED_A_MAX)   # catches: relaxing the wrong joint
    assert r.rom == p.rom and r.x0 == p.x0


def test_free_has_no_distal_controls_and_locked_narrows_the_range(case):
    p = case.problems["muscle"]
    f = distal_problem(p, "free")
    assert len(f.actuators.control_names) == len(p.actuators.joints[0].controls())
    lk = distal_problem(p, "locked")
    lo, hi = lk.joint_bounds("path")
    th0 = joint_angles(np.asarray(p.x0)[:2])[0]
    assert lo[1] == pytest.approx(th0[1] - LOCK_BAND) and hi[1] == pytest.approx(th0[1] + LOCK_BAND)
    assert (lo[0], hi[0]) == tuple(p.joint_bounds("path")[i][0] for i in (0, 1))  # shoulder unchanged


def test_bad_mode_names_the_field(case):
    with pytest.raises(ValueError, match="mode must be one of"):
        distal_problem(case.problems["muscle"], "stiff")
    with pytest.raises(ValueError, match="mode must be one of"):
        proximal_on(case.problems["muscle"], "stiff")


def test_locked_forward_baseline_holds_the_elbow(case):
    b = proximal_on(distal_problem(case.problems["muscle"], "locked"), "locked")
    ja = joint_angles(b["sim"].q)
    assert np.ptp(ja[:, 1]) < 1e-9            # a lock, not a relaxed elbow
    assert np.ptp(ja[:, 0]) > 0.1              # while the shoulder moves
    r = proximal_on(case.problems["muscle"], "relaxed")
    assert r["speed"] != pytest.approx(b["speed"], rel=0.05)  # the two baselines differ


# -- the ordering (acceptance) -------------------------------------------------------------------
@pytest.fixture(scope="module", params=["muscle", "ideal"])
def optima(case, request):
    kind = request.param
    kw = dict(N=N, n_starts=1, n_screen=6, max_N=4 * N, seed=7)
    cf = {m: shoulder_optimised(case, kind, m, **kw) for m in ("relaxed", "free", "locked")}
    p = case.problems[kind]
    ocp = StrikeOCP(n_segments=2, N=N, actuators=p.actuators)
    # the relaxed optimum is feasible for the full problem (a nested problem, the same layout):
    # one more start, so the nesting (full >= relaxed) is what is tested, not the luck of the starts
    full = multistart(ocp, p, n_starts=2, seed=7, n_screen=6, n_verify=1, warm=[cf["relaxed"].result],
                      verify=VerifyOptions(max_N=4 * N))
    on = {m: proximal_on(distal_problem(p, m), m)["speed"] for m in cf}
    return full, cf, on


@pytest.mark.e2e
def test_counterfactual_ordering(optima):
    full, cf, on = optima
    v_full = float(full.verification.speed_resim)
    for m in ("relaxed", "locked"):
        assert cf[m].status == "verified", (m, cf[m].message)
        # fully optimised >= shoulder optimised, distal relaxed or locked (1 %: verification)
        assert v_full >= (1 - VERIFY) * cf[m].speed, (m, v_full, cf[m].speed)
        # shoulder optimised >= shoulder fully on from the start (its warm start; 1 %)
        assert cf[m].speed >= (1 - VERIFY) * on[m], (m, cf[m].speed, on[m])


@pytest.mark.e2e
def test_relaxed_equals_free_and_locked_stays_locked(optima, case):
    _, cf, _ = optima
    # no passive elasticity in the generators: zero excitation is no torque (2 %: two optima)
    assert cf["free"].speed == pytest.approx(cf["relaxed"].speed, rel=2 * VERIFY)
    ja = joint_angles(cf["locked"].traj.q)
    th0 = joint_angles(np.asarray(case.problems[cf["locked"].kind].x0)[:2])[0]
    # the re-simulated strike (open loop, piecewise-constant holding torque) keeps the elbow within
    # twice the band (0.57 deg): far tighter than the verification's 1 % state tolerance, and a
    # relaxed or free elbow moves by about a radian
    assert np.abs(ja[:, 1] - th0[1]).max() <= 2 * LOCK_BAND
    assert np.ptp(joint_angles(cf["free"].traj.q)[:, 1]) > 20 * LOCK_BAND


# -- physical admissibility ----------------------------------------------------------------------
def test_is_physical_flags_a_range_exit(case):
    p = case.problems["muscle"]
    lo, hi = p.joint_bounds("path")
    width = np.min(np.where(np.isfinite(hi - lo), hi - lo, np.inf))
    q1 = np.full(5, np.pi)                              # shoulder at the horizontal: inside
    inside = np.column_stack([q1, q1 - 1.0])            # elbow flexed 1 rad: inside 0-150 deg
    assert is_physical(types.SimpleNamespace(t=np.arange(5.0), q=inside), p, 5.0)
    out = inside.copy()
    out[3, 1] = q1[3] - (hi[1] + 0.02 * width)          # 2 % of the narrowest range beyond
    assert not is_physical(types.SimpleNamespace(t=np.arange(5.0), q=out), p, 5.0)
    near = inside.copy()
    near[3, 1] = q1[3] - (hi[1] + 0.005 * width)        # within the 1 % tolerance
    assert is_physical(types.SimpleNamespace(t=np.arange(5.0), q=near), p, 5.0)
    assert not is_physical(types.SimpleNamespace(t=np.arange(5.0), q=inside), p, float("nan"))
    assert physical_word(False) == "NON-PHYSICAL"


def test_strategies_rows_carry_physical(case):
    from ocp.analysis import energy_split, strike_timing
    from ocp.strategies import forward_outcome

    o = forward_outcome(case, "muscle", "free_whip", 0.0, search_points=201, n_out=201)
    act = case.problems["muscle"].actuators

    def row(outcome):
        return human.outcome_row(outcome, energy_split(outcome.traj, act)[1], strike_timing(outcome.traj, act))

    assert row(o)["physical"] is True          # released by the rule: within every range
    o.speed = float("nan")                     # no admissible release: not a physical strike
    assert row(o)["physical"] is False
