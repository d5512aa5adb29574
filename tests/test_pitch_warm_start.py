"""The pitch's warm start of the dual variables: ``SpatialPitch.solve(multipliers=...)``."""

from types import SimpleNamespace

import numpy as np
import pytest

from ocp.errors import FieldError
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_guess import dual_start
from ocp.spatial.pitch_problem import PitchProblem

pytestmark = pytest.mark.unit


def test_dual_start_pads_the_extra_rows_zeroes_the_unbounded_and_refuses_mismatches():
    """The source's row multipliers come first and the rows it lacks (e.g. the interior rows
    of ``interior="bernstein"``) start at 0; a variable bound this NLP does not have (an inner
    node under Bernstein bounds) starts at 0 while every bounded one keeps its multiplier. Rows
    appended in front instead of behind, the bounded/unbounded test inverted, or a source of
    another mesh accepted fail here; a bad source is refused naming the field."""
    rng = np.random.default_rng(0)
    src = SimpleNamespace(lam_g=rng.normal(size=5), lam_x=rng.normal(size=4))
    lbx = np.array([0.0, -np.inf, -np.inf, -1.0])
    ubx = np.array([1.0, np.inf, 2.0, np.inf])
    out = dual_start(src, 5, 8, lbx, ubx)
    np.testing.assert_array_equal(out["lam_g0"], np.concatenate([src.lam_g, np.zeros(3)]))
    np.testing.assert_array_equal(out["lam_x0"], [src.lam_x[0], 0.0, src.lam_x[2], src.lam_x[3]])
    for bad, words in ((SimpleNamespace(lam_g=None, lam_x=src.lam_x), "with lam_g and lam_x"),
                       (SimpleNamespace(lam_g=src.lam_g[:4], lam_x=src.lam_x), "lam_g 5 to 8"),
                       (SimpleNamespace(lam_g=src.lam_g, lam_x=src.lam_x[:3]), "lam_x must have 4")):
        with pytest.raises(FieldError, match=words) as exc:
            dual_start(bad, 5, 8, lbx, ubx)
        assert exc.value.field == "multipliers"


def test_a_solve_restarted_from_its_own_optimum_and_multipliers_stops_at_once():
    """A small pitch (N = 4) solved, then solved again from its optimum with its multipliers
    (``warm_start_init_point``, a tiny barrier parameter): IPOPT is at the optimum from the
    start and stops after 1 iteration, at the same release velocity (1e-6 relative: the
    tolerance's change of the objective). Measured: without the multipliers the same restart
    takes 4 iterations, with the row multipliers negated, reversed or zero 2, with the bound
    multipliers negated 37; so multipliers dropped, passed in another order or with the wrong
    sign fail here. The result carries one multiplier per row and per variable."""
    prob = PitchProblem()
    opts = {"tol": 1e-8}
    warm = {**opts, "warm_start_init_point": "yes", "mu_init": 1e-9, "warm_start_bound_push": 1e-9,
            "warm_start_mult_bound_push": 1e-9, "bound_push": 1e-9, "bound_frac": 1e-9}
    first = SpatialPitch(prob.chain, N=4, ipopt=opts).solve(prob, verify=False)
    assert first.success, first.status
    nlp = SpatialPitch(prob.chain, N=4, ipopt=warm)
    assert first.lam_g.shape == (nlp.n_g,) and first.lam_x.shape == (nlp.n_w,)
    again = nlp.solve(prob, guess=first.w, verify=False, multipliers=first)
    cold = nlp.solve(prob, guess=first.w, verify=False)
    assert again.success and again.iterations <= 1, (again.status, again.iterations)
    assert cold.iterations > again.iterations
    assert abs(again.release_velocity - first.release_velocity) <= 1e-6 * abs(first.release_velocity)
