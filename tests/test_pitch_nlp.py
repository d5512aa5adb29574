"""The pitch NLP's assembled derivatives: compiled = interpreted, and both = CasADi's own AD.

On the two-joint spatial arm of ``tests/test_spatial_sim.py`` (5 rotations; small, so
its C code compiles in seconds) with the ideal torque model.
"""

import casadi as ca
import numpy as np
import pytest

from ocp.codegen import compilation_enabled
from ocp.optimal.collocation import scheme
from ocp.spatial.collocation import interval_residual
from ocp.spatial.pitch_nlp import interval_functions
from ocp.spatial.torque import IdealTorque
from tests.test_spatial_sim import _arm

pytestmark = pytest.mark.unit


def _inputs(chain, d, rng, nq):
    nz = 2 * nq * (d + 1) + nq + 1
    z = rng.normal(size=nz)
    z[-1] = 0.8 + 0.2 * rng.random()  # T~ > 0
    N = 7.0
    sx, su, sT = rng.uniform(0.5, 5.0, 2 * nq), rng.uniform(1.0, 50.0, nq), np.array([0.3])
    sr = rng.uniform(0.5, 50.0, 2 * nq)
    pT = np.concatenate([chain.param_vector(), [N], sx, su, sT, sr])
    return z, pT, (sx, su, sT, sr, N)


def test_scaled_interval_residual_is_the_unscaled_one_divided_by_the_row_scales():
    """r~(z~) = r(S z~) / s_r row by row, against :func:`interval_residual` (the unscaled
    implicit collocation equations): a scale applied to the wrong rows (angles for rates,
    a torque scale on a kinematic row) or T~ not multiplied by s_T fails by O(1)."""
    chain, d = _arm(), 3
    nq = chain.nq
    rng = np.random.default_rng(0)
    fn = interval_functions(chain.structure, d, IdealTorque(), compiled=False)
    z, pT, (sx, su, sT, sr, N) = _inputs(chain, d, rng, nq)
    X = z[:2 * nq * (d + 1)].reshape(d + 1, 2 * nq).T * sx[:, None]
    u = z[2 * nq * (d + 1):-1] * su
    ref = np.asarray(interval_residual(chain.structure, d)(X, u, z[-1] * sT[0] / N, chain.param_vector()))
    got = np.asarray(fn["G"](z, pT)).reshape(d, 2 * nq).T
    assert np.allclose(got * sr[:, None], ref, rtol=1e-12, atol=1e-9)


def test_interval_jacobian_and_hessian_equal_casadi_ad():
    """The per-interval Jacobian nonzeros and the kept (upper, in the NLP's order) Hessian
    nonzeros equal CasADi's derivatives of the residual function evaluated densely: a
    Jacobian triplet scattered to the wrong column or a Hessian triangle dropped fails."""
    chain, d = _arm(), 2
    nq = chain.nq
    rng = np.random.default_rng(1)
    fn = interval_functions(chain.structure, d, IdealTorque(), compiled=False)
    z, pT, _ = _inputs(chain, d, rng, nq)
    lam = rng.normal(size=fn["nr"])
    zs = ca.MX.sym("z", fn["nz"])
    r = fn["G"](zs, pT)
    Jd = np.asarray(ca.Function("j", [zs], [ca.jacobian(r, zs)])(z))
    Hd = np.asarray(ca.Function("h", [zs], [ca.hessian(ca.dot(ca.DM(lam), r), zs)[0]])(z))
    _, Jnz = fn["Jf"](z, pT)
    J = np.zeros_like(Jd)
    J[fn["jr"], fn["jc"]] = np.asarray(Jnz).ravel()
    assert np.allclose(J, Jd, rtol=1e-10, atol=1e-9)
    H = np.zeros_like(Hd)
    H[fn["hr"], fn["hc"]] = np.asarray(fn["Hf"](z, pT, lam)).ravel()
    H = H + H.T - np.diag(np.diag(H))
    assert np.allclose(H, Hd, rtol=1e-9, atol=1e-8 * np.abs(Hd).max())


@pytest.mark.skipif(not compilation_enabled(), reason="no C compiler (or OCP_COMPILE=0)")
def test_compiled_interval_functions_equal_the_interpreted_ones():
    """The C code is generated from the same expression graphs and compiled without
    floating-point contraction (:mod:`ocp.codegen`), so residuals, Jacobian and Hessian
    agree to 1e-12 relative (a few ulps of libm's sin/cos differing between CasADi's
    interpreter and the C library at most): a stale library (another structure's code
    loaded from the cache) or inputs passed in the wrong order fail by O(1)."""
    chain, d = _arm(), 3
    nq = chain.nq
    rng = np.random.default_rng(2)
    a = interval_functions(chain.structure, d, IdealTorque(), compiled=False)
    b = interval_functions(chain.structure, d, IdealTorque(), compiled=True)
    assert b["compiled"] and not a["compiled"]
    z, pT, _ = _inputs(chain, d, rng, nq)
    lam = rng.normal(size=a["nr"])
    pairs = [(a["G"](z, pT), b["G"](z, pT)), (a["Jf"](z, pT)[1], b["Jf"](z, pT)[1]),
             (a["Hf"](z, pT, lam), b["Hf"](z, pT, lam))]
    for x, y in pairs:
        x, y = np.asarray(x).ravel(), np.asarray(y).ravel()
        assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(x)))



def test_planned_guess_is_at_rest_at_the_start_and_kinematically_consistent():
    """The default guess's plan is cubic in time within every rotation's window, so on an
    interval that holds no window start the degree-3 Radau polynomial reproduces it and the
    kinematic collocation rows vanish (to 1e-9 rad/s: rounding on rates of 10-50 rad/s);
    it starts at rest at the start posture, and the rotations start moving in chain order
    (proximal to distal). Wrong node times (uniform instead of Radau points), rates
    off by the window's duration, or the windows in reverse order fail."""
    from ocp.spatial.pitch_guess import LEAD, planned_guess
    from ocp.spatial.pitch_problem import PitchProblem

    prob = PitchProblem()
    N, d, T = 40, 3, 0.2
    tau, X = planned_guess(prob, N, scheme("radau", d).tau, T)
    nq = prob.chain.nq
    assert tau.shape == (N, nq) and X.shape == (N * d + 1, 2 * nq)
    assert np.all(np.abs(tau) <= prob.tau_max)
    assert np.allclose(X[0], np.concatenate([prob.start, np.zeros(nq)]))
    F = interval_residual(prob.chain.structure, d)
    starts = LEAD * T * np.arange(nq) / (nq - 1)
    h, p = T / N, prob.chain.param_vector()
    checked = 0
    for k in range(N):
        if np.any((starts > k * h) & (starts < (k + 1) * h)):
            continue
        r = np.asarray(F(X[k * d:k * d + d + 1].T, tau[k], h, p))
        assert np.max(np.abs(r[:nq])) < 1e-9
        checked += 1
    assert checked >= N - nq
    moving = [i for i in range(nq) if prob.release_guess[i] != prob.start[i]]
    first_move = [int(np.argmax(np.abs(X[:, i] - X[0, i]) > 0)) for i in moving]
    assert first_move == sorted(first_move) and first_move[0] < first_move[-1]


class _Normalised(IdealTorque):
    """tau = params * u with |u| <= 1: the torque hook with parameters (for the test)."""

    key = "test_normalised"

    def n_params(self, nq):
        return nq

    def torque(self, u, q, qd, params):
        return params * u


def test_torque_hook_reaches_the_dynamic_rows_with_its_parameters():
    """A torque model ``tau = params * u`` with unit control scale and ``params = tau_max``
    gives the same residuals as the ideal model with control scale ``tau_max`` (both put
    ``z_u * tau_max`` into the dynamic rows): the model's parameters missing from ``pT``,
    read from the wrong slot, or the torque left out of the equations fail."""
    chain, d = _arm(), 2
    nq = chain.nq
    rng = np.random.default_rng(4)
    ideal = interval_functions(chain.structure, d, IdealTorque(), compiled=False)
    hook = interval_functions(chain.structure, d, _Normalised(), compiled=False)
    z, pT, (sx, su, sT, sr, N) = _inputs(chain, d, rng, nq)
    pT_hook = np.concatenate([chain.param_vector(), [N], sx, np.ones(nq), sT, sr, su])
    a, b = np.asarray(ideal["G"](z, pT)).ravel(), np.asarray(hook["G"](z, pT_hook)).ravel()
    assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
    pT_zero = pT_hook.copy()
    pT_zero[-nq:] = 0.0
    assert np.max(np.abs(np.asarray(hook["G"](z, pT_zero)).ravel() - b)) > 1e-3


def test_library_keyed_on_the_structure_reloads_the_same_functions_and_sparsity(tmp_path, monkeypatch):
    """The second build of a structure loads its compiled library from the key of
    :func:`_structure_digest` without differentiating: its sparsity triplets equal the
    interpreted build's and its Jacobian the interpreted one's (1e-12 relative); another
    degree has another key (a library of degree 2 loaded for degree 3 would give the wrong
    number of rows)."""
    from ocp import codegen
    from ocp.spatial import pitch_nlp

    if not codegen.compilation_enabled():
        pytest.skip("no C compiler")
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    chain, d = _arm(), 3
    torque = IdealTorque()
    assert pitch_nlp._structure_digest(chain.structure, 2, torque) != pitch_nlp._structure_digest(
        chain.structure, d, torque)
    monkeypatch.setattr(pitch_nlp, "_CACHE", {})
    first = interval_functions(chain.structure, d, torque, compiled=True)
    assert first["compiled"] and len(list(tmp_path.glob("ocp_pitch_interval_*.npz"))) == 1
    monkeypatch.setattr(pitch_nlp, "_CACHE", {})
    monkeypatch.setattr(pitch_nlp, "_local", None)  # a reload must not build the expressions
    again = interval_functions(chain.structure, d, torque, compiled=True)
    monkeypatch.undo()
    ref = interval_functions(chain.structure, d, torque, compiled=False)
    for k in ("jr", "jc", "hr", "hc"):
        np.testing.assert_array_equal(again[k], ref[k])
    assert (again["nr"], again["nz"]) == (ref["nr"], ref["nz"])
    z, pT, _ = _inputs(chain, d, np.random.default_rng(3), chain.nq)
    x, y = np.asarray(ref["Jf"](z, pT)[1]).ravel(), np.asarray(again["Jf"](z, pT)[1]).ravel()
    assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(x)))
