"""The multi-start: seeded independent streams, best-of selection, failures, parallel = serial."""

import dataclasses

import numpy as np
import pytest

from ocp import StrikeOCP, StrikeProblem, WorkerPool, multistart, paper_arm
from ocp.optimal.search import distinct_optima, screen, seed_sequence, torque_profiles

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
    assert all(np.all(U[1] == 0) for _, U in torque_profiles(8, 20, [30.0, 0.0], seed=1))


def test_child_streams_do_not_overlap():
    """With ``seed + i`` streams, base seed 0's stream 1 is base seed 1's stream 0; with
    SeedSequence children they differ, and deriving a child does not consume the parent."""
    p01 = torque_profiles(6, 20, [30.0, 5.0], seed_sequence(0, 1))
    p10 = torque_profiles(6, 20, [30.0, 5.0], seed_sequence(1, 0))
    assert not any(np.array_equal(x[1], y[1]) for x, y in zip(p01[1:], p10[1:]))
    root = seed_sequence(7)
    assert seed_sequence(root, 2).generate_state(4).tolist() == \
        seed_sequence(root, 2).generate_state(4).tolist()
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        seed_sequence(-1)


def test_screen_scores_speed_and_penalises_rom():
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5))
    U = np.zeros((2, 10))
    U[0] = 30.0
    free, = screen(prob, [U])
    # the paper's free strike at T: 14.13 m/s (closed-form-independent check in test_simulate)
    assert free == pytest.approx(14.13, abs=0.05)
    pen, = screen(prob.replace(rom=(0.0, 1.0)), [U])  # it flexes far beyond 1 rad
    assert pen < free - 10


def test_distinct_optima_merges_near_equal():
    assert distinct_optima([10.0, 10.000001, 9.0, np.nan, 12.0]) == [12.0, 10.000001, 9.0]


@pytest.fixture(scope="module")
def small():
    return StrikeOCP(N=16)


@pytest.fixture(scope="module")
def free_elbow(small):
    """The free-elbow strike: its first start (the forward-simulation guess) is not the
    best optimum, so 'first' and 'best' differ."""
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 0))
    return multistart(small, prob, n_starts=8, seed=5, n_verify=8)


def test_multistart_returns_the_best_verified(free_elbow):
    """Every candidate was verified here (n_verify = starts): the result is the fastest
    verified one, faster than the first converged start, and each start's speed row is
    consistent with the summary."""
    r = free_elbow
    assert r.success and r.search is not None
    verified = [c for c in r.search.candidates if c["status"] == "verified"]
    assert len(verified) >= 2
    assert r.cm_speed_final == pytest.approx(max(c["speed"] for c in verified), rel=1e-9)
    first = r.starts[r.starts["converged"]].iloc[0]
    assert r.cm_speed_final > first["speed"] + 0.1  # the best is not the first
    assert r.search.starts_converged == int(r.starts["converged"].sum())
    assert r.search.chosen_start == int(r.starts.loc[r.starts["verified"].fillna(False)
                                                      & (r.starts["speed"] == r.starts.loc[
                                                          r.search.chosen_start, "speed"]),
                                                      "start"].iloc[0])
    assert "best verified optimum" in r.search.message


def test_rejected_candidates_are_reported():
    """On a 4-interval mesh with no refinement allowed, fast artefacts are rejected by
    verification, and the summary says so."""
    ocp = StrikeOCP(N=4)
    from ocp import VerifyOptions
    r = multistart(ocp, StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 30)), n_starts=6,
                   seed=1, n_verify=6, verify=VerifyOptions(refine=False))
    assert r.search.rejected >= 1
    assert r.search.rejected == sum(c["status"] != "verified" for c in r.search.candidates)
    assert "rejected" in r.search.message
    if not r.success:
        assert r.status == "verification_failed" and "no candidate passed" in r.search.message


def test_multistart_when_every_start_fails():
    ocp = StrikeOCP(N=8, solver_options={"max_iter": 1})
    r = multistart(ocp, StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 10)), n_starts=3, seed=0)
    assert not r.success and r.status == "solver_failed"
    assert "none of the 3 starts converged" in r.message
    assert len(r.starts) == 3 and r.search.starts_converged == 0


def test_warm_results_are_not_changed(small, free_elbow):
    before = (free_elbow.cm_speed_final, len(free_elbow.starts), free_elbow.search)
    prob = free_elbow.problem.replace(tau_max=(30, 5))
    r = multistart(small, prob, n_starts=2, seed=2, warm=[free_elbow])
    assert (free_elbow.cm_speed_final, len(free_elbow.starts), free_elbow.search) == before
    # the nested problem's optimum is a feasible start: the larger problem does as well (1e-6)
    assert r.cm_speed_final >= free_elbow.cm_speed_final * (1 - 1e-6)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.search.rejected = 0


@pytest.mark.parametrize("start_method", ["fork", "spawn"])
def test_parallel_pool_equals_serial(small, start_method):
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5))
    kw = dict(n_starts=4, seed=11, n_screen=12)  # screening and verification in the pool too
    serial = multistart(small, prob, **kw)
    with WorkerPool(small, 2, start_method=start_method) as pool:
        par = multistart(small, prob, pool=pool, **kw)
    np.testing.assert_allclose(par.starts["speed"], serial.starts["speed"], rtol=1e-12)
    assert par.cm_speed_final == pytest.approx(serial.cm_speed_final, rel=1e-12)
    assert list(par.starts["kind"]) == list(serial.starts["kind"])  # the same screened starts
    assert par.starts["verified"].tolist() == serial.starts["verified"].tolist()
    assert par.search.candidates == serial.search.candidates


def test_pool_screens_and_refines_as_the_serial_functions(small):
    """WorkerPool.screen splits the profiles over the workers and WorkerPool.refine verifies
    in them: the same numbers as screen and StrikeOCP.refine in this process (exactly: the
    same deterministic computations)."""
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5), rom=(0.0, 2.6))
    profiles = [U for _, U in torque_profiles(9, 16, (30, 5), seed=4)]
    r = small.solve(prob, guess=profiles[1], verify=False)
    with WorkerPool(small, 2) as pool:
        np.testing.assert_array_equal(pool.screen(prob, profiles), screen(prob, profiles))
        assert pool.screen(prob, []).size == 0
        v, = pool.refine([r])
    ref = small.refine(r)
    assert (v.status, v.N, v.cm_speed_final) == (ref.status, ref.N, ref.cm_speed_final)


def test_bad_search_settings_raise(small):
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5))
    with pytest.raises(ValueError, match="n_starts must be an integer >= 1"):
        multistart(small, prob, n_starts=0)
    with pytest.raises(ValueError, match="max_verifications must be an integer >= 1"):
        multistart(small, prob, max_verifications=0)
    with pytest.raises(TypeError, match="expected a StrikeProblem"):
        multistart(small, paper_arm())
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        WorkerPool(small, 0)


def test_screened_pool_is_independent_of_the_starts(monkeypatch):
    """The screened pool comes from its own child stream: ranking it in its own order keeps
    its first profiles, and no 'random' profile (continuous levels: no chance equality)
    appears twice among the starts."""
    import ocp.optimal.search as search

    monkeypatch.setattr(search, "screen", lambda problem, profiles: -np.arange(len(profiles), dtype=float))
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5))
    g = search._guesses(StrikeOCP(N=8), prob, 9, 20, seed_sequence(4),
                        dict(max_switches=3, max_levels=6))
    rnd = [U for kind, U in g if kind.endswith("random")]
    assert len(rnd) >= 3
    assert not any(np.array_equal(rnd[i], rnd[j]) for i in range(len(rnd)) for j in range(i))


def test_candidates_are_verified_cheapest_first(small):
    """With n_verify = 1 the first candidate verified is the converged start of lowest cost."""
    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 0))
    r = multistart(small, prob, n_starts=8, seed=5, n_verify=1)
    conv = r.starts[r.starts["converged"]]
    assert r.search.candidates[0]["start"] == int(conv.loc[conv["cost"].idxmin(), "start"])


def test_continuation_keeps_the_better_and_adopts_nested(small, monkeypatch):
    """improve_from never replaces the current optimum by a worse verified one; adopt_nested
    takes a nested problem's verified strike when it beats the search and is feasible,
    and refuses it when it violates the larger problem's ranges of motion."""
    from ocp.optimal.continuation import adopt_nested, improve_from

    prob = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 5))
    cur = multistart(small, prob, n_starts=2, seed=2)
    worse = dataclasses.replace(cur, cost=cur.cost + 1.0, speed_final=cur.speed_final - 1.0)
    monkeypatch.setattr(small, "solve", lambda *a, **k: worse)
    kept = improve_from(small, cur, cur, "down-test")
    monkeypatch.undo()
    assert kept.cost == cur.cost and kept.search.chosen_start == cur.search.chosen_start
    assert len(kept.starts) == len(cur.starts) + 1
    # a 'nested' strike that is better and feasible (same torques, limits larger) is adopted
    better = dataclasses.replace(cur, cost=cur.cost - 1.0, speed_final=cur.speed_final + 1.0)
    larger = prob.replace(tau_max=(30, 10))
    cur_l = dataclasses.replace(cur, problem=larger)
    got = adopt_nested(cur_l, better, "nested-test")
    assert got.cost == better.cost and got.problem == larger and got.success
    assert got.search.chosen_start == len(cur.starts) and got.starts.iloc[-1]["kind"] == "nested-test"
    # ... but not when the larger problem has a range of motion the strike leaves
    rel = cur.trajectory.q[:, 0] - cur.trajectory.q[:, 1]
    tight = prob.replace(tau_max=(30, 10), rom=(0.0, float(rel.max()) * 0.5))
    assert adopt_nested(dataclasses.replace(cur, problem=tight), better, "x").cost == cur.cost


def test_family_down_pass_in_the_pool_equals_serial(small):
    """solve_family's down pass, run as independent chains in the pool's workers, gives the
    same results and starts tables as the serial pass (exactly: the same computations)."""
    from ocp.optimal.continuation import _down_chains, solve_family

    base = StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 0))
    problems = {f"e{e}{s}": base.replace(tau_max=(30, e), rom=(0.0, 2.6) if s else None)
                for e in (0, 5, 10) for s in ("_rom", "")}
    order = [f"e{e}{s}" for s in ("_rom", "") for e in (0, 5, 10)]
    warm = {n: [] for n in order}
    down = {f"e{lo}{s}": f"e{hi}{s}" for s in ("_rom", "") for lo, hi in ((0, 5), (5, 10))}
    assert len(_down_chains(order, down)) == 2  # one chain per ROM setting
    kw = dict(seed=3, n_starts=2, n_verify=1)
    serial = solve_family(small, problems, order, warm, down, **kw)
    with WorkerPool(small, 2) as pool:
        par = solve_family(small, problems, order, warm, down, pool=pool, **kw)
    for n in order:
        assert par[n].cm_speed_final == serial[n].cm_speed_final, n
        assert par[n].starts["kind"].tolist() == serial[n].starts["kind"].tolist(), n
        assert par[n].search.chosen_start == serial[n].search.chosen_start, n


def test_starts_moved_by_refinement_counts_every_change_on_refinement():
    """On a 6-interval mesh both verified candidates are refined: one from 26.377 to 26.190
    m/s (0.7 %, which the former 1 % rule did not count), one from 25.9 to 30.8 m/s. Both
    moved: their objective changed by more than MOVED_RTOL (1e-4) relative when the mesh
    was refined; the count, the flags and the message agree."""
    from ocp.optimal.search import MOVED_RTOL

    r = multistart(StrikeOCP(N=6), StrikeProblem(paper_arm(), horizon=T, tau_max=(30, 15)),
                   n_starts=4, seed=1, n_verify=2, progress=False)
    cands = r.search.candidates
    for c in cands:
        change = abs(c["speed"] - c["speed_unverified"]) / abs(c["speed_unverified"])
        assert c["moved"] == (c["N"] != 6 and change > MOVED_RTOL), c
    assert r.search.moved == sum(c["moved"] for c in cands) == 2
    small_moves = [c for c in cands if c["moved"]
                   and abs(c["speed"] - c["speed_unverified"]) < 0.01 * abs(c["speed"])]
    assert small_moves                      # a move below 1 % is counted
    assert r.to_row()["starts_moved_by_refinement"] == 2
    assert "moved when its mesh was refined" in r.search.message


def test_moved_by_refinement_definition(free_elbow):
    """Same mesh: not moved whatever the value; another mesh: moved above 1e-4 relative."""
    from ocp.optimal.search import moved_by_refinement

    r = free_elbow
    same = dataclasses.replace(r, speed_final=r.speed_final * 1.01)
    assert not moved_by_refinement(r, same)
    finer = dataclasses.replace(r, N=2 * r.N, speed_final=r.speed_final * (1 + 2e-4))
    assert moved_by_refinement(r, finer)
    assert not moved_by_refinement(r, dataclasses.replace(finer, speed_final=r.speed_final * (1 + 5e-5)))
    t = dataclasses.replace(r, problem=r.problem.replace(horizon=(0.2, 0.5), objective="min_time",
                                                         final_speed=5.0))
    assert moved_by_refinement(t, dataclasses.replace(t, N=2 * r.N, horizon=t.horizon * 1.001))
