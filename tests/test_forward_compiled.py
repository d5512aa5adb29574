"""The fast forward path: compiled functions, the on-disk cache, integrator reuse.

Compiled functions are generated from the same expression graphs as the interpreted
ones and compiled without floating-point contraction, so compiled and interpreted runs
must agree to rounding (1e-12 here; in practice they are bit-identical). The cached
integrators are keyed on the model's structure with the parameters passed as ``p``:
the tests below would fail if a second arm reused the first arm's numbers.
"""

import importlib
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ocp import codegen
from ocp.model import Chain, Segment, paper_arm
from ocp.model.dynamics import Dynamics
from ocp.simulation.forward import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference import paper_rhs  # noqa: E402

sim_mod = importlib.import_module("ocp.simulation.ode")  # the integrators and their caches
dyn_mod = importlib.import_module("ocp.model.dynamics")
needs_compiler = pytest.mark.skipif(not codegen.compilation_enabled(),
                                    reason="no C compiler (or OCP_COMPILE=0): nothing compiled to test")

T = np.linspace(0.0, 0.5, 201)  # s; past the first straight instant (0.356 s)
Q0 = [np.pi / 4, 0.0]


def _paper(chain=None, **kw):
    return simulate(chain or paper_arm(), T, [30.0, 0.0], Q0, convention="segment", **kw)


def _heavier_forearm():
    """The paper's arm with a forearm twice as heavy (same structure, other parameters)."""
    arm = paper_arm()
    s = arm.segments[1]
    fore = Segment(length=s.length, mass=2 * s.mass, com=s.com, inertia=2 * s.inertia, name=s.name)
    return Chain((arm.segments[0], fore), g=arm.g)


@needs_compiler
def test_compiled_and_interpreted_simulations_agree():
    # same expressions, compiled or interpreted: agreement to rounding. 1e-12 (rad, rad/s,
    # J, s) is far below the integration tolerance (1e-10 relative) and far above the
    # rounding of one evaluation, so a compiled function with a wrong sign, index or
    # constant, or an integrator built on other functions, fails it.
    a, b = _paper(compiled=True), _paper(compiled=False)
    assert a.settings["compiled"] is True and b.settings["compiled"] is False
    for name in ("q", "qd", "qdd", "tau", "kinetic", "potential", "work", "cm_speed", "hand_speed"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12, err_msg=name)
    assert abs(a.first("straight") - b.first("straight")) < 1e-12
    # state_at integrates with the run's own (compiled or interpreted) integrator
    np.testing.assert_allclose(a.state_at(0.2345), b.state_at(0.2345), rtol=0, atol=1e-12)


@needs_compiler
def test_compiled_dynamics_match_interpreted_on_random_states():
    # every function of the numerical Dynamics, compiled vs interpreted, on random states
    # of a three-segment chain (a chain size the paper case does not exercise)
    from ocp.model import de_leva_arm

    chain = de_leva_arm(segments=3)
    rng = np.random.default_rng(3)
    q, qd, Q = (rng.uniform(-2, 2, (50, 3)) for _ in range(3))
    dc, di = Dynamics(chain, compiled=True), Dynamics(chain, compiled=False)
    assert dc.compiled and not di.compiled
    ec, ei = dc.evaluate(q, qd, Q), di.evaluate(q, qd, Q)
    # relative 1e-12: rounding only (accelerations reach ~1e3 rad/s^2 on random states)
    for k in ("qdd", "T", "U"):
        np.testing.assert_allclose(ec[k], ei[k], rtol=1e-12, atol=1e-12, err_msg=k)
    for k in ec["kin"]:
        np.testing.assert_allclose(ec["kin"][k], ei["kin"][k], rtol=1e-12, atol=1e-12, err_msg=k)
    for fc, fi in [(dc.bias(q, qd), di.bias(q, qd)), ((dc.inverse(q, qd, Q),), (di.inverse(q, qd, Q),)),
                   ((dc.residual(q, qd, Q, Q),), (di.residual(q, qd, Q, Q),))]:
        for x, y in zip(fc, fi):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
    # a single state gives the single-state shapes, and the same numbers as the batch
    np.testing.assert_allclose(dc.forward(q[7], qd[7], Q[7]), ec["qdd"][7], rtol=1e-12)


def test_cached_integrator_takes_the_new_arms_parameters():
    # Both arms share one cached integrator (same structure); the parameters enter as p.
    # The heavier-forearm run is compared with an independent integration of its own
    # equations (scipy DOP853 on the hand-written closed form) at 1e-7 rad, well above
    # both integrators' errors (~2e-9 rad) and far below the difference between the two
    # arms (~3 rad by 0.5 s): a cache that reused the first arm's numbers fails.
    heavy = _heavier_forearm()
    first = _paper()
    other = _paper(heavy)
    again = _paper()
    s = heavy.segments
    ref = solve_ivp(paper_rhs(L1=s[0].length, c1=s[0].com, c2=s[1].com, m1=s[0].mass, m2=s[1].mass,
                              I1=s[0].inertia, I2=s[1].inertia, g=heavy.g),
                    (T[0], T[-1]), [*Q0, 0, 0], method="DOP853", t_eval=T, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(other.q, ref.y[:2].T, rtol=0, atol=1e-7)
    assert np.abs(other.q - first.q).max() > 1e-2
    # and going back to the first arm gives its numbers again, exactly
    np.testing.assert_array_equal(again.q, first.q)
    np.testing.assert_array_equal(again.work, first.work)


def test_repeated_runs_reuse_the_integrator():
    # same structure and output grid: the integrator is built once, then reused
    sim_mod._affine_integrator.cache_clear()
    _paper()
    _paper(_heavier_forearm())
    info = sim_mod._affine_integrator.cache_info()
    assert info.misses >= 1 and info.hits >= 1


def test_interpreted_fallback_without_a_compiler(monkeypatch, tmp_path):
    # no compiler on PATH and none in CC: nothing is compiled, the results are unchanged
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty directory: no gcc, no cc
    monkeypatch.delenv("CC", raising=False)
    assert codegen.compiler() is None and not codegen.compilation_enabled()
    f = ca.Function("sq", [x := ca.SX.sym("x")], [x * x])
    assert codegen.compile_functions([f]) is None
    monkeypatch.setattr(sim_mod, "_ORACLES", {})  # as in a fresh process
    monkeypatch.setattr(dyn_mod, "_COMPILED", {})
    sim_mod._affine_integrator.cache_clear()
    try:
        r = _paper(compiled=True)  # asked for, not available: interpreted, and says so
        assert r.settings["compiled"] is False
        assert abs(r.first("straight") - 0.356114) < 1e-6  # the paper's T* (tests/test_paper_claims)
        assert not Dynamics(paper_arm(), compiled=True).compiled
    finally:
        sim_mod._affine_integrator.cache_clear()
    assert list(tmp_path.iterdir()) == []  # and nothing was written


def test_a_failing_compiler_falls_back(monkeypatch, tmp_path):
    # a "compiler" that fails (exit status 1): compile_functions returns None, no error
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", "false")
    if codegen.compiler() is None:
        pytest.skip("no `false` program on PATH")
    f = ca.Function("cube", [x := ca.SX.sym("x")], [x * x * x])
    assert codegen.compile_functions([f], stem="failing") is None
    assert not list(tmp_path.glob("*.so"))


def test_compilation_can_be_switched_off(monkeypatch):
    monkeypatch.setenv("OCP_COMPILE", "0")
    assert not codegen.compilation_enabled()
    f = ca.Function("neg", [x := ca.SX.sym("x")], [-x])
    assert codegen.compile_functions([f]) is None


@needs_compiler
def test_library_is_cached_on_disk_and_loaded_without_compiling(monkeypatch, tmp_path):
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y")
    f = ca.Function("f_cache_test", [x, y], [ca.sin(x) * y, ca.dot(x, x)], ["x", "y"], ["a", "b"])
    (g, ) = codegen.compile_functions([f], stem="cache_test")
    libs = list(tmp_path.glob("cache_test_*.so"))
    assert len(libs) == 1
    # a new process: the in-process table is empty, the library is on disk; loading it
    # must not run the compiler (which would raise here)
    monkeypatch.setattr(codegen, "_loaded", {})
    monkeypatch.setattr(codegen, "_build", lambda *a: (_ for _ in ()).throw(AssertionError("recompiled")))
    (h, ) = codegen.compile_functions([f], stem="cache_test")
    args = ([0.3, -1.2], 2.5)
    for fun in (g, h):
        for u, v in zip(fun(*args), f(*args)):
            np.testing.assert_allclose(np.asarray(u), np.asarray(v), rtol=1e-15, atol=0)
    assert g.name_in() == ["x", "y"] and g.name_out() == ["a", "b"]


@needs_compiler
def test_a_corrupt_cached_library_is_rebuilt(monkeypatch, tmp_path):
    # learn the library's cache name in one directory, then plant a corrupt file under
    # that name in a fresh one (never loaded by this process): it must be rebuilt
    f = ca.Function("f_corrupt_test", [x := ca.SX.sym("x")], [ca.exp(x)])
    first, second = tmp_path / "first", tmp_path / "second"
    monkeypatch.setenv("OCP_CACHE_DIR", str(first))
    codegen.compile_functions([f], stem="corrupt_test")
    (lib,) = first.glob("corrupt_test_*.so")
    second.mkdir()
    (second / lib.name).write_bytes(b"not a shared library")
    monkeypatch.setenv("OCP_CACHE_DIR", str(second))
    monkeypatch.setattr(codegen, "_loaded", {})
    (g,) = codegen.compile_functions([f], stem="corrupt_test")
    assert float(g(1.0)) == pytest.approx(np.e, rel=1e-15)
    assert (second / lib.name).read_bytes() != b"not a shared library"


def test_call_matches_the_ordinary_call():
    # the buffer-based evaluation: column-major layout and shapes, dense and sparse outputs
    x = ca.SX.sym("x", 3)
    M = ca.vertcat(ca.horzcat(x[0], x[1]), ca.horzcat(x[2], 2 * x[0]), ca.horzcat(1, x[1] * x[2]))
    S = ca.SX(3, 2)
    S[0, 1] = x[0]  # structurally sparse output: takes the fallback path
    f = ca.Function("lay", [x], [M, S, ca.sum1(x)])
    xv = np.array([1.0, 2.0, 3.0])
    got = codegen.call(f, {0: xv}, (0, 1, 2))
    for g, ref in zip(got, f(xv)):
        assert g.shape == ref.shape
        np.testing.assert_array_equal(g, np.asarray(ca.densify(ref)))


def test_compiled_argument_is_validated():
    with pytest.raises(TypeError, match="compiled: expected True, False or None"):
        _paper(compiled="yes")
