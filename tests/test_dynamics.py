"""The CasADi-derived Lagrange dynamics against independent derivations and invariants."""

import numpy as np
import pytest
from reference import arm_closed_form, chain_inverse_dynamics

from ocp.model import Chain, paper_arm
from ocp.model.dynamics import Dynamics, symbolic_dynamics

RNG_SEED = 20261214


def random_chain(rng, n):
    L = rng.uniform(0.2, 1.5, n)
    return Chain.from_arrays(L, rng.uniform(0.2, 5.0, n), rng.uniform(0.0, 0.3, n),
                             coms=L * rng.uniform(0.0, 1.0, n), g=rng.uniform(0, 12))


def random_state(rng, n):
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-20, 20, n), rng.uniform(-200, 200, n)


def test_arm_matches_closed_form():
    """M, c, G equal the hand derivation of tests/reference.py.

    Tolerance 1e-11 relative to the term's scale: both sides are exact formulas, so
    only floating-point round-off (~1e-15 per operation) separates them.
    """
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(40):
        ch = random_chain(rng, 2)
        dyn = Dynamics(ch)
        q, qd, _ = random_state(rng, 2)
        M_ref, c_ref, G_ref = arm_closed_form(
            q, qd, ch.lengths[0], ch.coms[0], ch.coms[1], ch.masses[0], ch.masses[1],
            ch.inertias[0], ch.inertias[1], ch.g)
        c, G = dyn.bias(q, qd)
        np.testing.assert_allclose(dyn.mass_matrix(q), M_ref, rtol=1e-11, atol=1e-12)
        scale = 1 + np.abs(c_ref).max()
        np.testing.assert_allclose(c, c_ref, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(G, G_ref, rtol=0, atol=1e-11 * (1 + np.abs(G_ref).max()))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_inverse_dynamics_matches_dalembert(n):
    """Q = M q'' + c + G equals an independent d'Alembert/Kane derivation, for 2 to 4 segments.

    Tolerance 1e-10 relative to |Q|: exact formulas on both sides, round-off only.
    """
    rng = np.random.default_rng(RNG_SEED + n)
    for _ in range(20):
        ch = random_chain(rng, n)
        q, qd, qdd = random_state(rng, n)
        Q_ref = chain_inverse_dynamics(q, qd, qdd, ch.lengths, ch.coms, ch.masses,
                                       ch.inertias, ch.g)
        Q = Dynamics(ch).inverse(q, qd, qdd)
        np.testing.assert_allclose(Q, Q_ref, rtol=0, atol=1e-10 * (1 + np.abs(Q_ref).max()))


@pytest.mark.parametrize("n", [2, 3])
def test_mass_matrix_symmetric_positive_definite(n):
    """M is symmetric to round-off (1e-14 relative) with a positive smallest eigenvalue."""
    rng = np.random.default_rng(RNG_SEED + 10 * n)
    for _ in range(50):
        dyn = Dynamics(random_chain(rng, n))
        M = dyn.mass_matrix(rng.uniform(-np.pi, np.pi, n))
        assert np.abs(M - M.T).max() <= 1e-14 * np.abs(M).max()
        assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("n", [2, 3])
def test_inverse_of_forward_is_identity(n):
    """inverse(q, q', forward(q, q', Q)) == Q and the Lagrange residual of it vanishes.

    Tolerance 1e-9 relative to |Q|: one linear solve of a well-conditioned (cond < 1e3)
    n x n system loses at most a few digits.
    """
    rng = np.random.default_rng(RNG_SEED + 100 * n)
    for _ in range(30):
        dyn = Dynamics(random_chain(rng, n))
        q, qd, _ = random_state(rng, n)
        Q = rng.uniform(-100, 100, n)
        qdd = dyn.forward(q, qd, Q)
        scale = 1 + np.abs(Q).max() + np.abs(dyn.bias(q, qd)[0]).max()
        np.testing.assert_allclose(dyn.inverse(q, qd, qdd), Q, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(dyn.residual(q, qd, qdd, Q), 0, atol=1e-9 * scale)


def test_residual_is_an_independent_route():
    """The residual (chain rule on dL/dq') and inverse dynamics (M, c, G) differ when q'' is wrong.

    A residual that ignored q'' could not fail; perturbing q'' by d must change r by M d
    (exactly linear, so 1e-10 relative).
    """
    rng = np.random.default_rng(RNG_SEED)
    dyn = Dynamics(paper_arm())
    q, qd, qdd = random_state(rng, 2)
    Q = dyn.inverse(q, qd, qdd)
    d = np.array([0.3, -0.7])
    r = dyn.residual(q, qd, qdd + d, Q)
    np.testing.assert_allclose(r, dyn.mass_matrix(q) @ d, rtol=1e-10)


def test_functions_are_built_once():
    """The symbolic derivation is cached per segment count (built once, reused)."""
    assert symbolic_dynamics(2) is symbolic_dynamics(2)
    assert Dynamics(paper_arm()).sym is Dynamics(random_chain(np.random.default_rng(0), 2)).sym


def test_kinematics_paper_convention():
    """Distal CM follows eq. (2): x = -(L1 cos a + L2/2 cos b), y = L1 sin a + L2/2 sin b.

    Exact formulas: 1e-14 absolute (m).
    """
    dyn = Dynamics(paper_arm())
    q = np.array([[np.pi / 4, 0.0], [1.0, -0.5]])
    k = dyn.kinematics(q, np.zeros_like(q))
    x = -(np.cos(q[:, 0]) + 0.5 * np.cos(q[:, 1]))
    y = np.sin(q[:, 0]) + 0.5 * np.sin(q[:, 1])
    np.testing.assert_allclose(k["cm"][:, 1, 0], x, atol=1e-14)
    np.testing.assert_allclose(k["cm"][:, 1, 1], y, atol=1e-14)
    np.testing.assert_allclose(k["hand"][:, 0], -(np.cos(q[:, 0]) + np.cos(q[:, 1])), atol=1e-14)
