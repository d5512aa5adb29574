"""The pitch NLP's bounds between the nodes and its control smoothing: the linear rows and their bounds."""

import numpy as np
import pytest

from ocp.errors import FieldError
from ocp.optimal.collocation import scheme
from ocp.spatial.pitch import SpatialPitch, _jump_matrix
from ocp.spatial.pitch_nlp import bernstein_rows, interior_points, lagrange_basis
from ocp.spatial.pitch_problem import PitchProblem, default_chain

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("d", [2, 3, 4])
def test_lagrange_basis_is_exact_for_polynomials_of_the_degree(d):
    """Through the Radau nodes, the basis reproduces every polynomial of degree <= d at any
    point (to 1e-12: rounding) and is the identity at the nodes: a swapped node index or a
    factor (x - x_r) kept for s = r fails by O(1)."""
    nodes = scheme("radau", d).tau
    x = np.linspace(0.0, 1.0, 13)
    L = lagrange_basis(nodes, x)
    for k in range(d + 1):
        np.testing.assert_allclose(L @ nodes ** k, x ** k, atol=1e-12)
    np.testing.assert_allclose(lagrange_basis(nodes, nodes), np.eye(d + 1), atol=1e-12)
    mid = interior_points(nodes)
    assert len(mid) == d and np.all((mid > nodes[:-1]) & (mid < nodes[1:]))


def test_interior_rows_give_the_state_polynomials_at_the_midpoints_and_their_bounds():
    """Node states sampled from a cubic in time per state (each state its own cubic): the
    interior rows applied to the scaled variables, times the state scales, equal the cubic at
    every interval's midpoints (to 1e-9 rad: rounding; Radau degree 3 interpolates a cubic
    exactly). A wrong interval offset (k instead of k d nodes), a state index shifted or a
    missing scale fails by far more. Their bounds are the ranges of motion and the rate
    guard over the state scales, after zeros for the collocation equations, and are
    infinite with ``interior=False``."""
    prob = PitchProblem()
    N, d = 3, 3
    nlp = SpatialPitch(prob.chain, N=N, degree=d, interior="midpoints")
    nq = nlp.nq
    assert nlp.n_interior == N * d * 2 * nq
    T = 0.2
    t = nlp.node_times(T)
    rng = np.random.default_rng(0)
    c = rng.normal(size=(4, 2 * nq))
    X = sum(c[k] * t[:, None] ** k for k in range(4))
    w = np.concatenate([[T], rng.normal(size=nlp.nu * N), X.ravel()])
    s = nlp.scales(prob)
    S = nlp._variable_scale(s)
    got = (np.asarray(nlp._interior_rows @ (w / S)).ravel().reshape(N * d, 2 * nq)) * s["x"]
    h = T / N
    tm = np.array([h * (k + m) for k in range(N) for m in interior_points(scheme("radau", d).tau)])
    np.testing.assert_allclose(got, sum(c[k] * tm[:, None] ** k for k in range(4)), atol=1e-9)
    lbg, ubg = nlp.constraint_bounds(prob)
    assert len(lbg) == nlp.n_g + nlp.n_interior
    assert np.all(lbg[:nlp.n_g] == 0) and np.all(ubg[:nlp.n_g] == 0)
    lo = lbg[nlp.n_g:].reshape(N * d, 2 * nq) * s["x"]
    hi = ubg[nlp.n_g:].reshape(N * d, 2 * nq) * s["x"]
    np.testing.assert_allclose(lo[:, :nq], np.tile(prob.rom[:, 0], (N * d, 1)), rtol=1e-14)
    np.testing.assert_allclose(hi[:, nq:], prob.rate_limit, rtol=1e-14)
    lbg0, ubg0 = nlp.constraint_bounds(prob, interior=False)
    assert np.all(np.isinf(lbg0[nlp.n_g:])) and np.all(lbg0[nlp.n_g:] < 0) and np.all(ubg0[nlp.n_g:] > 0)


def test_jump_matrix_differences_consecutive_controls_and_smoothing_is_checked():
    """The smoothing's jumps are ``u_k - u_(k-1)`` per control (not a difference across
    controls of one interval, not reversed in sign), and a negative or non-finite weight is
    refused naming the field."""
    N, nu, n_w = 5, 3, 1 + 3 * 5 + 7
    rng = np.random.default_rng(1)
    w = rng.normal(size=n_w)
    U = w[1:1 + nu * N].reshape(N, nu)
    np.testing.assert_allclose(np.asarray(_jump_matrix(N, nu, n_w) @ w).ravel(), np.diff(U, axis=0).ravel(),
                               atol=1e-15)
    for bad in (-1e-3, float("nan")):
        with pytest.raises(FieldError, match="smoothing") as exc:
            SpatialPitch(default_chain(), N=2, smoothing=bad)
        assert exc.value.field == "smoothing"
    with pytest.raises(FieldError, match="interior must be None, 'midpoints' or 'bernstein'") as exc:
        SpatialPitch(default_chain(), N=2, interior=True)
    assert exc.value.field == "interior"


@pytest.mark.parametrize("d", [2, 3, 4])
def test_bernstein_rows_recover_the_coefficients_and_replace_the_inner_node_bounds(d):
    """From the node values of ``sum_i c_i B_i,d(t)`` (random ``c``), the rows give back the
    inner coefficients ``c_1..c_(d-1)`` (1e-10: the conditioning of the node-to-coefficient
    map); a polynomial whose coefficients lie in [0, 1] stays in [0, 1] on a fine grid (the
    property the bounds rely on). With ``interior="bernstein"`` the NLP's inner nodes are
    unbounded (their bounds implied) while the interval ends keep the ranges: a bound left
    on an inner node (redundant rows) or removed from an end node fails here."""
    from math import comb

    nodes = scheme("radau", d).tau
    rng = np.random.default_rng(d)
    c = rng.uniform(0.0, 1.0, d + 1)

    def poly(t):
        return sum(c[i] * comb(d, i) * t ** i * (1 - t) ** (d - i) for i in range(d + 1))

    np.testing.assert_allclose(bernstein_rows(nodes) @ poly(nodes), c[1:d], atol=1e-10)
    fine = poly(np.linspace(0.0, 1.0, 401))
    assert fine.min() >= c.min() - 1e-12 and fine.max() <= c.max() + 1e-12
    if d == 4:
        prob = PitchProblem()
        nlp = SpatialPitch(prob.chain, N=2, degree=d, interior="bernstein")
        assert nlp.n_interior == 2 * (d - 1) * 2 * nlp.nq
        lbx, _ = nlp.bounds(prob)
        lo = lbx[1 + nlp.nu * 2:].reshape(2 * d + 1, 2 * nlp.nq)
        inner = np.arange(2 * d + 1) % d != 0
        assert np.all(np.isinf(lo[inner])) and np.all(np.isfinite(lo[~inner]))
        np.testing.assert_allclose(lo[d, :nlp.nq], prob.rom[:, 0])
