"""What verification checks besides the objective and the states: the problem's constraints on
the re-simulated path, and the optimum re-simulated with the exact torque-velocity curve; and the
stated smoothing error against a dense numerical maximum.

Every tolerance is stated with its reason next to it.
"""

import dataclasses

import numpy as np
import pytest

from ocp import StrikeOCP, StrikeProblem, VerifyOptions, paper_arm
from ocp.actuators import exact_curve_actuators
from ocp.actuators.curves import (
    FV_TARGET_ERROR,
    default_smoothing,
    force_velocity_exact,
    force_velocity_function,
    force_velocity_sharp,
    fv_error_bound,
    fv_max_error,
)
from ocp.optimal.verification import CONSTRAINT_TOL, EXACT_CURVE_TOL
from ocp.tasks.alexander import alexander_problem

T_STAR = 0.356


@pytest.fixture(scope="module")
def rom_strike():
    """The paper's arm with an elbow range of motion: a verified optimum (N = 40)."""
    ocp = StrikeOCP(N=40)
    prob = StrikeProblem(paper_arm(), horizon=T_STAR, tau_max=(30, 15), rom=(0.0, 2.6))
    return ocp, ocp.solve(prob)


def _elbow(traj):
    return traj.q[:, 0] - traj.q[:, 1]  # the elbow's joint angle alpha - beta, rad


def test_a_verified_optimum_keeps_its_constraints(rom_strike):
    """The optimum's re-simulated path keeps its range of motion within CONSTRAINT_TOL, and the
    verification says which constraint came closest to being violated (by at most 0.005 rad:
    verified optima were seen to exceed their bounds by 0.4-1.2 mrad between mesh points)."""
    _, r = rom_strike
    v = r.verification
    assert r.status == "verified" and v.passed and v.mesh_passed
    assert 0.0 <= v.max_constraint_violation <= CONSTRAINT_TOL
    assert v.constraint_tolerance == CONSTRAINT_TOL
    assert "constraint" in v.message
    row = r.to_row()
    assert row["max_constraint_violation"] == v.max_constraint_violation
    assert "max_constraint_violation" in v.to_dict() and "exact_curve_rel_error" in v.to_dict()


def test_a_path_that_leaves_its_range_of_motion_is_caught(rom_strike):
    """Verify the optimum against the same problem with the elbow's range tightened 0.1 rad below
    the largest angle the path reaches: the violation is found on the dense re-simulation, named
    ("rom elbow"), measured (0.1 rad to 2e-3: the re-simulated path deviates from the collocation
    one by about 1e-3 rad, and the dense grid samples the maximum to (h/2)^2 |theta''| < 1e-4 rad)
    and fails verification."""
    ocp, r = rom_strike
    reach = float(_elbow(r.resim).max())
    tight = dataclasses.replace(r, problem=r.problem.replace(rom=(0.0, reach - 0.1)))
    v = ocp.verify(tight)
    assert v.constraint == "rom elbow" and v.constraint_unit == "rad"
    assert v.max_constraint_violation == pytest.approx(0.1, abs=2e-3)
    assert not v.passed and not v.mesh_passed
    # no refinement helps (the path really leaves the range): refine says so in the message
    out = ocp.refine(tight, VerifyOptions(max_N=40))
    assert out.status == "verification_failed" and "rom elbow" in out.message


def test_a_terminal_bound_left_at_the_end_is_caught(rom_strike):
    """Terminal bounds are checked at the re-simulation's final state: a bound on alpha 0.05 rad
    below the final alpha is violated by 0.05 rad (to 2e-3, the state deviation)."""
    ocp, r = rom_strike
    alpha_T = float(r.resim.q[-1, 0])
    tight = dataclasses.replace(r, problem=r.problem.replace(
        terminal_bounds={"alpha": (-np.inf, alpha_T - 0.05)}))
    v = ocp.verify(tight)
    assert v.constraint == "terminal alpha"
    assert v.max_constraint_violation == pytest.approx(0.05, abs=2e-3)
    assert not v.passed


def _alexander_optimum(smoothing):
    prob = alexander_problem(smoothing)
    ocp = StrikeOCP(N=30, actuators=prob.actuators)
    guess = np.full((prob.actuators.n_controls, 30), 0.0)
    guess[0], guess[2] = 1.0, 1.0  # both joints' positive generators fully active
    return ocp, ocp.solve(prob, guess=guess, verify=False)


def test_exact_curve_check_catches_a_large_smoothing():
    """Alexander's model (eccentric plateau 1) with smoothing 0.2: the smooth curve lifts the
    torque by about (1 + G) 0.2 ln 2 over the whole lengthening range, and the objective
    re-simulated with the exact curve differs by far more than EXACT_CURVE_TOL (asserted > 1 %).
    Verification fails although the discretisation checks pass, and the message says to lower
    the smoothing."""
    ocp, r = _alexander_optimum(0.2)
    assert r.converged
    v = ocp.verify(r)
    assert v.mesh_passed and not v.passed
    assert v.exact_curve_rel_error > 0.01
    out = ocp.refine(r, VerifyOptions(max_N=30))
    assert out.status == "verification_failed" and "smoothing" in out.message
    assert out.verification.exact_curve_rel_error == pytest.approx(v.exact_curve_rel_error)


def test_exact_curve_check_passes_the_default_smoothing():
    """The same model with its default smoothing (chosen from the plateau: 0.000901): the exact
    curve moves the objective by less than 0.1 % (measured 0.05 %), within EXACT_CURVE_TOL."""
    ocp, r = _alexander_optimum(None)
    assert r.converged
    v = ocp.verify(r)
    assert v.exact_curve_rel_error < 1e-3 < EXACT_CURVE_TOL
    assert np.isfinite(v.speed_exact_curve)


def test_exact_curve_actuators_run_the_sharp_curve():
    """exact_curve_actuators' generators evaluate force_velocity_sharp (to 1e-12, the regularising
    1e-12 of the eccentric branch), with the same controls and parameter vector."""
    prob = alexander_problem(0.2)
    ex = exact_curve_actuators(prob.actuators)
    assert ex.same_structure(prob.actuators) and ex != prob.actuators
    assert all(g.exact_curve for j in ex.joints for _, _, g in j.generators)
    g = ex.joints[0].positive
    w = np.linspace(-3 * g.w_max, 2 * g.w_max, 501)
    exact = np.array([float(force_velocity_exact(wi, g.w_max, g.curvature, g.ecc_plateau,
                                                 g.ecc_slope_ratio)) for wi in w])
    sharp = force_velocity_sharp(w, g.w_max, g.curvature, g.ecc_plateau, g.ecc_slope_ratio)
    assert np.max(np.abs(exact - sharp)) <= 1e-12
    for fe in (1.4, 1.8):
        exact = np.array([float(force_velocity_exact(wi, 1.0, 3.0, fe)) for wi in w / g.w_max])
        sharp = force_velocity_sharp(w / g.w_max, 1.0, 3.0, fe)
        assert np.max(np.abs(exact - sharp)) <= 1e-12


def test_verify_options_name_bad_tolerances():
    for field in ("constraint_tol", "exact_curve_tol"):
        with pytest.raises(ValueError, match=field):
            VerifyOptions(**{field: 0.0})


def _dense_max(G, fe, eps):
    """max |f_v - f_v_sharp| on a grid independent of fv_max_error's: spacing 1e-6 within 0.02 of
    the corners 0 and 1, 1e-4 on [-2, 2], and far lengthening up to -1e4 w_max geometrically."""
    x = np.unique(np.concatenate([np.arange(-0.02, 0.02, 1e-6), np.arange(0.98, 1.02, 1e-6),
                                  np.arange(-2, 2, 1e-4), -np.geomspace(2, 1e4, 2000)]))
    f = np.asarray(force_velocity_function().map(x.size)(x[None, :], 1.0, G, fe, 1.0, eps)).ravel()
    return float(np.max(np.abs(f - force_velocity_sharp(x, 1.0, G, fe))))


@pytest.mark.parametrize("fe", [1.0, 1.4, 1.8])
@pytest.mark.parametrize("G", [3.0, 6.67])
def test_fv_max_error_matches_a_dense_maximum(G, fe):
    """fv_max_error, fv_error_bound (its quick grid) and the dense maximum agree within 0.5 % (the
    grids sample a maximum that is flat at the corner (x = 1 exactly in both) or on the plateau,
    which -50 w_max does not reach fully: measured differences below 0.3 %). With the smoothing
    0.01 the plateau of 1 has the whole-range error (1 + G) 0.01 ln 2 (to 5 %: the higher-order
    terms of the normalisation); plateaus 1.4 and 1.8 the corner's 0.01 ln 2 (to 2 %, G = 3). The
    default smoothing keeps every one within FV_TARGET_ERROR."""
    dense = _dense_max(G, fe, 0.01)
    assert fv_max_error(G, fe, 1.0, 0.01)[0] == pytest.approx(dense, rel=5e-3)
    assert fv_error_bound(G, fe, 1.0, 0.01) == pytest.approx(dense, rel=5e-3)
    if fe == 1.0:
        assert dense == pytest.approx((1 + G) * 0.01 * np.log(2), rel=0.05)
    elif G == 3.0:
        assert dense == pytest.approx(0.01 * np.log(2), rel=0.02)
    eps = default_smoothing(G, fe)
    assert _dense_max(G, fe, eps) <= FV_TARGET_ERROR * 1.005
