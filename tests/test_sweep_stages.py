"""A sweep's later stages (ocp.sweep.improve, ocp.sweep.stages): neighbour passes in both
directions across chunks, the independent audit, resuming partly recorded chunks, and a
Dask scheduler without workers refused before anything is written.

The sweeps are small (6 points, a 16-interval mesh); ``n_starts = 1`` and chunks of one
point make each point's own search deliberately thin (the free strike's profile only), so
that the neighbour passes and the audit have something to find.
"""

import json
import shutil

import numpy as np
import pytest
from test_sweep import make_sweep

from ocp.io import StudyError
from ocp.sweep import run_sweep
from ocp.sweep.improve import Improver


def thin(**kw):
    """Every point its own chunk, one start (the free-strike profile): no warm starts."""
    return make_sweep(**dict(dict(n_starts=1, continued_starts=1, chunk_size=1, audit_starts=0), **kw))


@pytest.fixture(scope="module")
def passes(tmp_path_factory):
    out = tmp_path_factory.mktemp("passes") / "serial"
    table = run_sweep(thin(), out, executor="serial", progress=False, plots=False)
    return out, table


def test_neighbour_passes_improve_points_from_both_sides_across_chunks(passes):
    """With chunks of one point no warm start flows at all; the passes re-solve every point
    from both neighbours' optima. Measured: point 3 improves from point 2 (forward) and
    point 4 from point 5 (backward), then a second pass re-solves only their neighbours and
    nothing improves. Nested problems (a larger elbow limit admits every strike of a smaller
    one) then give speeds rising along the sweep."""
    out, table = passes
    meta = json.loads((out / "sweep.json").read_text())
    runs = meta["run"]["neighbour_passes"]
    assert runs[0]["re_solved"] == list(range(6))
    found = dict(zip(table["point"], table["found_by"]))
    backward = [i for i, f in found.items() if f.startswith("pass") and int(f.split()[-1]) == i + 1]
    forward = [i for i, f in found.items() if f.startswith("pass") and int(f.split()[-1]) == i - 1]
    assert backward and forward, found  # both directions, each from another chunk
    assert runs[-1]["improved"] == {}  # stopped because nothing improved
    assert len(runs) <= thin().neighbour_passes
    # the same bound as test_sweep's nested warm starts: 1e-3 relative (verification tolerance)
    assert (np.diff(table["speed_final"]) >= -1e-3 * table["speed_final"][1:]).all()
    for i, f in found.items():  # the adopted optimum's trajectory is the point's
        if f != "search":
            k = f.split()[1]
            assert (out / "trajectories" / f"point_{i:04d}.csv").read_bytes() == \
                (out / "passes" / k / f"point_{i:04d}.csv").read_bytes()


def test_neighbour_passes_are_deterministic_and_resumable(passes, tmp_path):
    """The same table byte for byte with 2 local workers, and after deleting some pass
    records (as a kill would leave them): only those are recomputed."""
    out, _ = passes
    ref = (out / "sweep.csv").read_bytes()
    run_sweep(thin(), tmp_path / "local", executor="local", workers=2, progress=False, plots=False)
    assert (tmp_path / "local" / "sweep.csv").read_bytes() == ref
    again = tmp_path / "resumed"
    shutil.copytree(out, again)
    for p in sorted((again / "passes").glob("*/point_*.json"))[::2]:
        p.unlink()
    (again / "sweep.csv").unlink()
    run_sweep(thin(), again, executor="serial", progress=False, plots=False)
    assert (again / "sweep.csv").read_bytes() == ref


def test_the_audit_beats_a_thin_sweep_warns_and_is_adopted(tmp_path, capfd):
    """Without neighbour passes, point 4's own one-start search stops at a local optimum
    (measured 22.59 m/s); the audit (6 starts from its own stream) finds 23.155 m/s. The
    table reports the audit's speed and gap, the log and sweep.json warn, and the audit's
    optimum is adopted (speed and trajectory)."""
    out = tmp_path / "audit"
    table = run_sweep(thin(neighbour_passes=0, audit_starts=6, audit_every=4), out,
                      executor="serial", progress=True, plots=False)
    audited = table["audit_speed"].notna()
    assert list(table.loc[audited, "point"]) == [0, 4, 5]  # the ends and every 4th
    assert table.loc[~audited, "audit_gap"].isna().all()
    beaten = table[table["audit_gap"] > 1e-4]
    assert list(beaten["point"]) == [4], table[["point", "speed_final", "audit_speed", "audit_gap"]]
    row = beaten.iloc[0]
    assert row["found_by"] == "audit" and row["speed_final"] == row["audit_speed"]
    # every point at least the audit's speed, to the adoption margin (1e-4 relative: the same
    # optimum found twice agrees to ~1e-13 here, not exactly)
    assert (table["speed_final"] >= (1 - 1e-4) * table["audit_speed"].fillna(-np.inf)).all()
    meta = json.loads((out / "sweep.json").read_text())
    [warning] = meta["run"]["audit"]["warnings"]
    assert "beats the sweep at point 4" in warning and "adopted" in warning
    assert "WARNING: the audit (6 starts, 0 screened) beats the sweep at point 4" in capfd.readouterr().err
    assert (out / "trajectories" / "point_0004.csv").read_bytes() == \
        (out / "audit" / "point_0004.csv").read_bytes()


class _Log:
    def __init__(self):
        self.said = []

    def say(self, text):
        self.said.append(text)


def _rec(i, speed, found_by="search"):
    return {"point": i, "warm": {"N": 1}, "row": {"success": True, "speed_final": speed,
                                                  "found_by": found_by}}


def test_an_adopted_audit_optimum_is_propagated_by_the_passes():
    """The improver's logic alone (made-up records, no solving): a point the audit beats
    takes the audit's optimum, then the passes carry it to its neighbours, one pass a step,
    until nothing improves; a pass adopts only after all its points are re-solved."""
    sw = make_sweep(audit_every=1)  # 6 points in a line, all audited
    current = {i: _rec(i, 10.0) for i in range(6)}
    asked = []

    def run(d, tasks):  # a neighbour's optimum faster than the point's: it gets that speed
        asked.append((d, [t["point"] for t in tasks]))
        out = {}
        for t in tasks:
            best = max(current[j]["row"]["speed_final"] for j, _ in t["sources"])
            up = best > t["current_speed"] * (1 + 1e-4)
            out[t["point"]] = {"inputs": t["inputs"], "improved": up,
                               "candidate": _rec(t["point"], best, f"{d} from")}
        return out

    def task(kind, i, d, sources, current_speed, pass_):
        return {"point": i, "sources": sources, "current_speed": current_speed,
                "inputs": [current_speed, [j for j, _ in sources]]}

    imp = Improver(sw, run, task, current, _Log())
    gaps = imp.audit({i: _rec(i, 12.0 if i == 2 else 10.0, "audit") for i in range(6)})
    assert gaps[2] == (12.0, pytest.approx(2 / 12)) and gaps[0] == (10.0, 0.0)
    assert [current[i]["row"]["speed_final"] for i in range(6)] == [12.0] * 6
    assert imp.source[2] == "audit" and len(imp.warnings) == 1
    # pass 1 re-solves the audited point's neighbours, each pass one step further
    assert asked[0] == ("passes/1", [1, 3])
    assert asked[1] == ("passes/2", [0, 2, 4])


def test_the_first_pass_skips_the_warm_starts_the_chunks_already_solved():
    """Made-up records, no solving: point i's chunk search was warm-started from point
    i - 1's optimum (``warm_from``), so the first pass re-solves i from i + 1 only (the solve
    from i - 1 would repeat it: the same guess and NLP). Point 3 starts a chunk (no warm
    start), so it is re-solved from both sides; once point 1 has a new optimum, point 2 is
    re-solved from it again. Catches the skip dropped (every point from both sides), the
    wrong neighbour skipped (i + 1), and a skip that outlives the optimum it was about."""
    sw = make_sweep()  # 6 points in a line
    current = {i: _rec(i, 10.0) for i in range(6)}
    for i in range(6):
        current[i]["row"]["warm_from"] = "" if i in (0, 3) else str(i - 1)
    asked = []

    def run(d, tasks):
        asked.append((d, {t["point"]: [j for j, _ in t["sources"]] for t in tasks}))
        return {t["point"]: {"inputs": t["inputs"], "improved": d == "passes/1" and t["point"] == 1,
                             "candidate": _rec(t["point"], 11.0, f"{d} from")} for t in tasks}

    def task(kind, i, d, sources, current_speed, pass_):
        return {"point": i, "sources": sources, "current_speed": current_speed,
                "inputs": [current_speed, [j for j, _ in sources]]}

    imp = Improver(sw, run, task, current, _Log())
    assert imp.tried_in_chunk(2, 1) and not imp.tried_in_chunk(1, 2) and not imp.tried_in_chunk(3, 2)
    imp.neighbour_passes(set(range(6)))
    assert asked[0] == ("passes/1", {0: [1], 1: [2], 2: [3], 3: [2, 4], 4: [5]})
    # point 1 improved: its new optimum was never tried by point 2's chunk
    assert not imp.tried_in_chunk(2, 1)
    assert asked[1] == ("passes/2", {0: [1], 2: [1]})


def test_a_partly_recorded_chunk_is_completed_on_resume(tmp_path):
    """A sweep stopped mid-chunk leaves some of a chunk's records (made here from a full
    run: chunk 0 keeps its head only, chunk 1 its tail only, chunk 2 nothing). Resumed,
    every missing point is computed (none of a partly recorded chunk is skipped), the kept
    records are untouched, and the table is byte-identical to the uninterrupted run."""
    sw = make_sweep(audit_starts=0)
    full = tmp_path / "full"
    run_sweep(sw, full, executor="serial", progress=False, plots=False)
    ref = (full / "sweep.csv").read_bytes()
    assert [list(c) for c in sw.chunks] == [[0, 1], [2, 3], [4, 5]]
    part = tmp_path / "part"
    shutil.copytree(full, part)
    shutil.rmtree(part / "passes")
    (part / "sweep.csv").unlink()
    keep = {0, 3}
    for i in range(len(sw)):
        if i not in keep:
            (part / "points" / f"point_{i:04d}.json").unlink()
            (part / "trajectories" / f"point_{i:04d}.csv").unlink()
    kept = {i: (part / "points" / f"point_{i:04d}.json").read_bytes() for i in keep}
    table = run_sweep(sw, part, executor="serial", progress=False, plots=False)
    assert table.attrs["computed"] == len(sw) - len(keep) and table.attrs["resumed"] == len(keep)
    for i in range(len(sw)):
        assert (part / "points" / f"point_{i:04d}.json").exists(), f"point {i} never computed"
    assert {i: (part / "points" / f"point_{i:04d}.json").read_bytes() for i in keep} == kept
    assert (part / "sweep.csv").read_bytes() == ref


def test_a_scheduler_without_workers_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    """A scheduler with no worker: one StudyError after the (shortened) timeout, and the
    output directory is not created (no points/, trajectories/ or sweep.json)."""
    import logging

    import ocp.sweep.executors as sweep_mod

    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(sweep_mod, "DASK_CONNECT_TIMEOUT_S", 2.0)
    cluster = distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None,
                                       silence_logs=logging.CRITICAL)
    try:
        with pytest.raises(StudyError, match=r"has no worker after 2 s; start some"):
            run_sweep(make_sweep(), tmp_path / "d", executor="dask",
                      scheduler=cluster.scheduler_address, progress=False)
    finally:
        cluster.close()
    assert not (tmp_path / "d").exists()

