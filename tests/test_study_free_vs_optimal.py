"""The free_vs_optimal study in --quick mode writes every output of the contract."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ocp.simulation.trajectory import CONTRACT_COLUMNS
from ocp.tasks.scenarios import canonical_scenarios

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_COLUMNS = ["scenario", "tau_s_max", "tau_e_max", "rom", "horizon_s", "cm_speed_final",
                    "cm_speed_resim", "hand_speed_final", "gain_vs_free_pct", "resim_rel_error",
                    "mesh_intervals", "degree", "iterations", "starts",
                    "starts_converged", "status"]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    out = tmp_path_factory.mktemp("fvo") / "free_vs_optimal"
    subprocess.run([sys.executable, str(ROOT / "studies" / "free_vs_optimal.py"), "--quick",
                    "--out", str(out)], check=True, env=dict(os.environ, MPLBACKEND="Agg"),
                   cwd=ROOT)
    return out


def test_scenarios_table(out):
    df = pd.read_csv(out / "scenarios.csv")
    assert set(SCENARIO_COLUMNS) <= set(df.columns)
    assert list(df["scenario"]) == [s.name for s in canonical_scenarios()]
    free = df.set_index("scenario").loc["free"]
    assert free["gain_vs_free_pct"] == 0.0
    # gains are computed from the speeds (0.01 % rounding slack)
    gain = 100 * (df["cm_speed_final"] / free["cm_speed_final"] - 1)
    np.testing.assert_allclose(df["gain_vs_free_pct"], gain, atol=1e-6)
    opt = df[df["scenario"].str.startswith("opt_")]
    assert (opt["starts"] >= 1).all() and (opt["mesh_intervals"] > 0).all()
    assert np.isfinite(opt["resim_rel_error"]).all()
    # the solve times are kept apart (timings.json), one per row, > 0 where a search ran
    assert "solve_time_s" not in df.columns
    solve = json.loads((out / "timings.json").read_text())["files"]["scenarios.csv"]["solve_time_s"]
    assert len(solve) == len(df) and solve[0] == 0 and all(s > 0 for s in solve[1:])


def test_trajectory_and_interaction_files(out):
    names = [s.name for s in canonical_scenarios()]
    for name in names:
        tr = pd.read_csv(out / "trajectories" / f"{name}.csv")
        assert list(tr.columns) == CONTRACT_COLUMNS + ["cm_vx", "cm_vy", "hand_vx", "hand_vy"]
        assert np.all(np.diff(tr["t"]) > 0)
        en = pd.read_csv(out / "energy" / f"{name}.csv")
        assert {"power_shoulder", "power_elbow", "power_transfer_to_forearm"} <= set(en.columns)
        ia = pd.read_csv(out / "interaction" / f"{name}.csv")
        for seg in ("alpha", "beta"):
            cols = [f"{seg}_ddot_{p}" for p in ("total", "applied", "motion", "gravity")]
            assert set(cols) <= set(ia.columns)
            parts = ia[cols[1]] + ia[cols[2]] + ia[cols[3]]
            assert np.abs(parts - ia[cols[0]]).max() < 1e-6 * (1 + np.abs(ia[cols[0]]).max())


def test_figures_and_report(out):
    for f in ("histories.png", "histories_rom.png", "torques.png", "sticks.png",
              "speed_bars.png", "interaction.png", "report.md", "summary.json"):
        assert (out / f).stat().st_size > 0, f
    text = (out / "report.md").read_text()
    for heading in ("How much faster", "Sequence and shoulder reversal", "What decelerates",
                    "Whip or control", "local optima", "range of motion costs"):
        assert heading in text


def test_direction_range_and_peak_labels(out):
    """Issue 18: gains over the free strike's own peak, forward and backward strikes apart,
    optima outside the elbow's range labelled non-physical."""
    df = pd.read_csv(out / "scenarios.csv").set_index("scenario")
    summary = json.loads((out / "summary.json").read_text())
    peak = summary["free_peak_cm_speed"]
    assert peak["t_s"] < summary["t_star"] and peak["speed_m_s"] > df.loc["free", "cm_speed_final"]
    gain = 100 * (df["cm_speed_final"] / peak["speed_m_s"] - 1)
    np.testing.assert_allclose(df["gain_vs_free_peak_pct"], gain, atol=1e-6)  # 10 digits in the table
    assert set(df["direction"]) <= {"forward", "backward"}
    # a verified optimum with the range of motion imposed keeps it (the verification's check)
    assert df.loc[df["rom"] & df["success"], "within_rom"].all()
    assert df.loc["free", "within_rom"] and df.loc["free", "direction"] == "forward"
    report = (out / "report.md").read_text()
    assert "gain vs free peak" in report and "gain vs free at T*" in report
    for d in set(df["direction"]):
        assert f"### {d.capitalize()} strikes" in report
    for name in df.index[~df["within_rom"].astype(bool)]:
        assert f"{name} (non-physical)" in report, name  # the other tables and the sentences
        speed_row = next(r for r in report.splitlines() if r.startswith(f"| {name} | "))
        assert "| **no** |" in speed_row, speed_row  # the speed tables' physical column


def test_report_invariants_of_nested_problems(out):
    """Claims the report makes, as invariants of the verified optima: the ROM optimum is
    never above the unconstrained one, and the optimum never falls as the elbow limit
    grows (each larger problem contains the smaller one). Slack 1 %: the verification
    tolerance of each optimum."""
    df = pd.read_csv(out / "scenarios.csv").set_index("scenario")
    opt = df[df["kind"] == "optimal"]
    assert opt["success"].all(), opt[["status", "message"]]
    names = ["opt_free_elbow"] + [f"opt_elbow_{e}" for e in (5, 10, 15, 30)]
    for n in names:
        assert df.loc[f"{n}_rom", "cm_speed_final"] <= df.loc[n, "cm_speed_final"] * 1.01, n
    for sfx in ("", "_rom"):
        v = df.loc[[n + sfx for n in names], "cm_speed_final"].to_numpy()
        assert np.all(v[1:] >= v[:-1] * 0.99), (sfx, v)


def test_starts_tables_agree_with_scenarios(out):
    """'starts converged' and 'rejected' in scenarios.csv are the counts of starts/*.csv."""
    df = pd.read_csv(out / "scenarios.csv").set_index("scenario")
    for name, row in df[df["kind"] != "free"].iterrows():
        st = pd.read_csv(out / "starts" / f"{name}.csv")
        assert row["starts"] == len(st), name
        assert row["starts_converged"] == int(st["converged"].sum()), name
        assert row["starts_rejected"] == int((st["verified"] == False).sum()), name  # noqa: E712


def test_summary_is_strict_json(out):
    text = (out / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    for name in ("opt_elbow_15_rom", "contact_elbow_15_rom"):
        sc = data["scenarios"][name]
        assert sc["status"] == "verified" and sc["problem"]["tau_max_Nm"][1] == 15.0
    assert data["versions"]["casadi"]


def _run(args, **kw):
    return subprocess.run([sys.executable, str(ROOT / "studies" / "free_vs_optimal.py"), *args],
                          capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"),
                          cwd=ROOT, **kw)


def test_unwritable_out_fails_at_once_in_one_line(tmp_path):
    """An --out that cannot be written is found before any computing: exit 2, one line."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    t0 = time.perf_counter()
    p = _run(["--quick", "--out", str(blocker / "sub" / "fvo")])
    assert p.returncode == 2, p.stderr
    lines = [x for x in p.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "cannot write results" in lines[0] and "--out" in lines[0]
    assert "Traceback" not in p.stderr
    assert time.perf_counter() - t0 < 20  # no multi-start ran (the quick run takes ~20 s)


def test_ctrl_c_leaves_results_and_exits_130(tmp_path):
    """SIGINT in the middle of the search: one line on stderr, exit status 130, the
    previous results directory untouched, no temporary directory left behind."""
    from ocp.io import atomic_output_dir

    out = tmp_path / "fvo"
    # an earlier result of the study (a folder of other files is refused before any computing)
    with atomic_output_dir(out, study="free_vs_optimal", producer="test") as tmp:
        (tmp / "keep.txt").write_text("old results")
    proc = subprocess.Popen([sys.executable, str(ROOT / "studies" / "free_vs_optimal.py"),
                             "--quick", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, MPLBACKEND="Agg"),
                            # a suite started in the background has SIGINT ignored, which a
                            # child inherits: give the study the default, as a terminal does
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # wait until the search has started (the first scenario line), then interrupt
    for line in proc.stdout:
        if "free strike" in line:
            break
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "try a looser" not in err
    assert "interrupted" in err
    assert (out / "keep.txt").read_text() == "old results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fvo"]


def test_sigterm_stops_the_workers_and_exits_143(tmp_path):
    """SIGTERM during the search: exit status 143, one line, and no worker process left."""
    out = tmp_path / "fvo"
    proc = subprocess.Popen([sys.executable, str(ROOT / "studies" / "free_vs_optimal.py"),
                             "--quick", "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, MPLBACKEND="Agg"))
    for line in proc.stdout:  # the first scenario is done: the workers exist (started lazily)
        if "starts converged" in line:
            break
    time.sleep(0.5)
    children = [int(c) for c in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()]
    assert children, "the study should have started its workers"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    time.sleep(0.5)
    alive = [c for c in children if Path(f"/proc/{c}").exists()
             and "Z" not in Path(f"/proc/{c}/stat").read_text().split()[2]]
    assert not alive, alive
    assert not out.exists()


SHARE_SPLITS = ("segment_power", "joint_power")


def test_share_bounds_columns_report_figure(out):
    """Issue 18: every optimised strike's share as [low, high] under both splits, with the
    optimum's own value, in scenarios.csv, summary.json, the report and share_bounds.png."""
    df = pd.read_csv(out / "scenarios.csv").set_index("scenario")
    cols = [c for s in SHARE_SPLITS for c in (f"whip_share_{s}_nlp", f"whip_share_{s}_low",
                                              f"whip_share_{s}_high")]
    assert set(cols + ["share_bounds_status"]) <= set(df.columns)
    assert np.isnan(df.loc["free", cols].astype(float)).all()  # the forward strike: no bounds
    # the free strike's own share: all of the forearm's gain through the joint (no elbow
    # torque); 1e-3: the trapezoidal rule's error on the 1001-point trajectory
    assert abs(df.loc["free", "whip_share_segment_power"] - 1) < 1e-3
    opt = df[df["kind"] != "free"]  # --quick bounds every optimum
    assert len(opt) == len(df) - 1 and opt["share_bounds_status"].notna().all()
    for s in SHARE_SPLITS:
        own, lo, hi = (opt[f"whip_share_{s}{x}"].to_numpy(float) for x in ("_nlp", "_low", "_high"))
        ok = np.isfinite(lo) & np.isfinite(hi)
        verified = (opt["share_bounds_status"] == "verified").to_numpy()
        # verified rows have both bounds; a bound that failed is NaN and its status says so
        # (quick mode: a coarse mesh can fail a bound's verification). Most rows are bounded.
        assert np.all(ok[verified]) and verified.sum() >= len(opt) // 2, s
        assert np.all(~ok[~verified]) or all("fail" in st or "not" in st for st in
                                             opt["share_bounds_status"][~verified]), s
        # the optimum is feasible for both bound NLPs: low <= own <= high up to IPOPT's tol
        # (1e-8 on the objective; 1e-6 leaves room). Catches swapped senses or columns.
        assert np.all(lo[ok] <= own[ok] + 1e-6) and np.all(own[ok] <= hi[ok] + 1e-6), s
    summary = json.loads((out / "summary.json").read_text())
    b = summary["share_bounds"]
    assert b["eps"] == 0.01 and b["bounded"] == "all" and set(b["scenarios"]) == set(opt.index)
    # the own value by the NLP's quadrature agrees with the re-simulation's (the energy
    # budget's, and the table's whip_share_<split>) (docs/whip_share_bounds.md: the
    # trapezoidal rule's straddle of the control steps costs ~1e-3 on N = 30..50; 1e-2 leaves
    # room), split by split: catches a split written under the other's name (the two differ
    # by 0.1-0.3 at 10-15 N m) or a wrong joint
    for nm, e in summary["energy_budget"].items():
        if nm in opt.index:
            nlp = df.loc[nm, ["whip_share_segment_power_nlp", "whip_share_joint_power_nlp"]]
            assert abs(nlp.iloc[0] - e["transfer_share"]) < 1e-2, nm
            assert abs(nlp.iloc[1] - e["whip_share_joint_power"]) < 1e-2, nm
            assert df.loc[nm, "whip_share_segment_power"] == pytest.approx(e["transfer_share"],
                                                                           rel=1e-8)
    text = (out / "report.md").read_text()
    assert "## The whip share of near-optimal strikes" in text
    assert "belongs to a set of near-optimal strikes, not to one optimum" in text
    assert "| opt_elbow_15 (non-physical) |" in text  # labelled as in the other tables
    assert (out / "share_bounds.png").stat().st_size > 0


@pytest.mark.parametrize("eps", ["1", "-0.1", "nan", "x"])
def test_share_eps_out_of_range_is_a_usage_error(tmp_path, eps):
    """--share-eps outside [0, 1): exit 2 naming the option, before any computing."""
    p = _run(["--quick", "--share-eps", eps, "--out", str(tmp_path / "fvo")])
    assert p.returncode == 2 and "--share-eps" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "fvo").exists()
