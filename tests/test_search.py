"""The multi-start: seeded profiles, best-of selection, parallel equals serial."""

import numpy as np
import pytest

from ocp.model import paper_arm
from ocp.search import WorkerPool, distinct_optima, multistart, screen, torque_profiles
from ocp.strike import StrikeOCP

T = 0.356


def test_profiles_are_seeded_and_within_limits():
    a = torque_profiles(12, 20, [30.0, 5.0], seed=3)
    b = torque_profiles(12, 20, [30.0, 5.0], seed=3)
    c = torque_profiles(12, 20, [30.0, 5.0], seed=4)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    assert not all(np.array_equal(x[1], y[1]) for x, y in zip(a[1:], c[1:]))
    assert a[0][0] == "simulation" and np.all(a[0][1][0] == 30.0) and np.all(a[0][1][1] == 0.0)
    for _, U in a:
        assert U.shape == (2, 20)
        assert np.all(np.abs(U[0]) <= 30.0) and np.all(np.abs(U[1]) <= 5.0)
    # a free elbow stays free in every profile
    assert all(np.all(U[1] == 0) for _, U in torque_profiles(8, 20, [30.0, 0.0], seed=1))


def test_screen_scores_speed_and_penalises_rom():
    ch = paper_arm()
    x0 = np.array([np.pi / 4, 0, 0, 0])
    U = np.zeros((2, 10))
    U[0] = 30.0
    free, = screen(ch, x0, T, [U])
    assert free == pytest.approx(14.13, abs=0.05)  # the paper's free strike at T*
    pen, = screen(ch, x0, T, [U], rom=(0.0, 0.5))  # it flexes far beyond 0.5 rad
    assert pen < free - 10


def test_distinct_optima_merges_near_equal():
    assert distinct_optima([10.0, 10.000001, 9.0, np.nan, 12.0]) == [12.0, 10.000001, 9.0]


@pytest.fixture(scope="module")
def small():
    return StrikeOCP(N=16)


def test_multistart_returns_best_verified(small):
    r = multistart(small, paper_arm(), n_starts=6, seed=5, horizon=T, tau_max=(30, 10),
                   rom=(0.0, 2.6))
    assert r.success and r.verification["passed"]
    conv = r.starts[r.starts["success"]]
    # the chosen optimum is at least as good as every converged start (within 1e-6 m/s,
    # besides refinement, which re-solves on a finer mesh)
    if r.N == 16:
        assert r.cm_speed_final >= conv["speed"].max() - 1e-6
    s = r.settings["search"]
    assert s["n_starts"] == 6 and s["starts_converged"] == len(conv)


def test_parallel_pool_equals_serial(small):
    kw = dict(n_starts=4, seed=11, horizon=T, tau_max=(30, 5))
    serial = multistart(small, paper_arm(), **kw)
    with WorkerPool(small, 2) as pool:
        par = multistart(small, paper_arm(), pool=pool, **kw)
    np.testing.assert_allclose(par.starts["speed"], serial.starts["speed"], rtol=1e-12)
    assert par.cm_speed_final == pytest.approx(serial.cm_speed_final, rel=1e-12)
