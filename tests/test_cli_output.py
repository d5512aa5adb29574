"""``ocp run --out``: a run never deletes what it did not write.

Each test points ``--out`` at a folder a user might have (the study file's own folder, a
folder of their files, a finished sweep, the current directory, a path under a file) and
checks that the run is refused before any computing, with one line saying what the
folder holds and what to do, and that the folder is left exactly as it was; an earlier
result of the same study is replaced only with ``--force``. A forward study of 0.05 s
keeps each run under a second.
"""

import json
import os
import tomllib
from pathlib import Path

import pytest
from test_cli import ROOT, TINY, write

from ocp.io import RESULT_MARKER, result_owner
from ocp.run.cli import build_parser, main

pytestmark = pytest.mark.e2e

FWD = (TINY.replace('kind = "optimal"', 'kind = "forward"').split("[actuators]")[0]
       + "[simulation]\ntorque_Nm = [30.0, 0.0]\nduration_s = 0.05\nevents = []\n"
       + "[outputs]\nplots = false\n")


def _tree(path: Path) -> dict:
    """Every file under ``path`` with its bytes, every folder: what must stay unchanged."""
    return {str(p.relative_to(path)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(path.rglob("*"))}


def _refused(argv, capsys, *says):
    code = main(argv)
    cap = capsys.readouterr()
    assert code == 2, cap.err
    assert "ocp: forward study" not in cap.out  # refused before the run started
    for s in says:
        assert s in cap.err, cap.err
    return cap.err


def test_a_folder_holding_the_study_file_is_refused_even_with_force(tmp_path, capsys):
    f = write(tmp_path, FWD)
    before = _tree(tmp_path)
    for force in ([], ["--force"]):
        _refused(["run", str(f), "--out", str(tmp_path), "-q"] + force, capsys,
                 f"it holds {f}, an input of this run")
    assert _tree(tmp_path) == before


def test_a_folder_of_the_users_files_is_refused_and_kept(tmp_path, capsys):
    f = write(tmp_path, FWD)
    mine = tmp_path / "mine"
    (mine / "sub").mkdir(parents=True)
    (mine / "keep.txt").write_text("mine")
    (mine / "sub" / "notes.md").write_text("notes")
    before = _tree(mine)
    for force in ([], ["--force"]):
        _refused(["run", str(f), "--out", str(mine)] + force, capsys,
                 "files that are not results of this package (keep.txt, sub/)", "never deletes")
    assert _tree(mine) == before


def test_a_finished_sweep_is_not_replaced_by_a_run(tmp_path, capsys):
    f = write(tmp_path, FWD)
    sw = tmp_path / "sweep"
    (sw / "points").mkdir(parents=True)
    (sw / "sweep.json").write_text(json.dumps({"fingerprint": "abc"}))
    (sw / "sweep.csv").write_text("a\n1\n")
    (sw / "points" / "point_0000.json").write_text("{}")
    before = _tree(sw)
    _refused(["run", str(f), "--out", str(sw), "--force"], capsys, "not results of this package")
    assert _tree(sw) == before


def test_an_earlier_result_is_replaced_only_with_force(tmp_path, capsys):
    f = write(tmp_path, FWD)
    out = tmp_path / "res"
    assert main(["run", str(f), "--out", str(out), "-q"]) == 0
    capsys.readouterr()
    assert result_owner(out) == {"study": "tiny", "producer": "ocp run"}  # the marker
    before = _tree(out)
    _refused(["run", str(f), "--out", str(out), "-q"], capsys,
             "holds an earlier result of study 'tiny'; give --force to replace it")
    assert _tree(out) == before
    (out / "summary.csv").write_text("stale")
    assert main(["run", str(f), "--out", str(out), "-q", "--force"]) == 0
    assert (out / "summary.csv").read_text() != "stale"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "study.toml"]  # no .tmp-/.old-
    other = write(tmp_path, FWD.replace('name = "tiny"', 'name = "other"'), "other.toml")
    _refused(["run", str(other), "--out", str(out), "--force"], capsys,
             "the results of another study ('tiny')")


def test_relative_paths_work_and_the_current_directory_is_refused(tmp_path, monkeypatch, capsys):
    f = write(tmp_path, FWD)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["run", str(f), "--out", "rel/res", "-q"]) == 0
    assert capsys.readouterr().out == f"{work / 'rel' / 'res'}\n"
    assert (work / "rel" / "res" / "trajectory.csv").is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)
    for out in (".", str(empty), ".."):  # a result replaces its folder: never the one we are in
        _refused(["run", str(f), "--out", out, "--force"], capsys, "it is the current directory",
                 "--out results/tiny")
    assert list(empty.iterdir()) == [] and sorted(os.listdir(tmp_path)) == ["empty", "study.toml", "work"]


def test_a_path_under_a_file_and_a_binary_study_file_are_said_plainly(tmp_path, capsys):
    f = write(tmp_path, FWD)
    (tmp_path / "file").write_text("x")
    _refused(["run", str(f), "--out", str(tmp_path / "file" / "sub")], capsys,
             f"{tmp_path / 'file'} is a file, not a directory; choose another --out")
    png = tmp_path / "figure.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    err = _refused(["run", str(png)], capsys,
                   f"{png}: is not a text file: a study file is TOML text (docs/study_files.md)")
    assert "codec" not in err
    assert main(["check", str(png)]) == 2
    assert "is not a text file" in capsys.readouterr().err


def test_quiet_prints_only_where_the_results_went(tmp_path, capsys):
    f = write(tmp_path, FWD)
    out = tmp_path / "q"
    assert main(["run", str(f), "--out", str(out), "--quiet"]) == 0
    cap = capsys.readouterr()
    assert cap.out == f"{out}\n" and cap.err == ""


def test_the_help_says_what_out_and_force_do(capsys):
    sub = build_parser()._subparsers._group_actions[0].choices
    sweep = " ".join(sub["sweep"].format_help().split())
    assert "resumed in place" in sweep and "replaced only when" not in sweep
    run = " ".join(sub["run"].format_help().split())
    assert "--force" in run and "a folder of other files is refused" in run


def test_both_entries_end_through_exit_process():
    """The console script and ``python -m ocp`` call ``ocp.run.cli.entry`` (main, then
    ocp.io.exit_process: a hung worker thread cannot keep the process alive)."""
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["ocp"] == "ocp.run.cli:entry"
    assert "entry()" in (ROOT / "ocp" / "__main__.py").read_text()


def test_a_sweep_resumes_in_place_and_carries_the_marker(tmp_path, capsys):
    pytest.importorskip("ocp.sweep")
    from test_cli import SWEEP

    f = write(tmp_path, SWEEP)
    out = tmp_path / "sw"
    assert main(["sweep", str(f), "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / RESULT_MARKER).read_text())["study"] == "tinysweep"
    assert main(["sweep", str(f), "--out", str(out), "--quiet"]) == 0  # resumed: no --force needed
    assert "found on disk: 2" in (out / "report.md").read_text()


def test_the_relaxed_elbow_example_is_solved_and_verified(tmp_path, capsys):
    """examples/relaxed_elbow.toml (a PassiveJoint elbow from the registry) as shipped: its own
    settings, no --quick; a few seconds."""
    import pandas as pd

    out = tmp_path / "re"
    assert main(["run", str(ROOT / "examples" / "relaxed_elbow.toml"), "--out", str(out), "-q"]) == 0
    row = pd.read_csv(out / "summary.csv").iloc[0]
    assert row["status"] == "verified" and row["actuators"] == "shoulder elbow"
    # the re-simulation of the optimum (CVODES) reaches the collocation's final speed within the
    # verification's 1 % tolerance (it is usually far closer)
    assert row["cm_speed_resim"] == pytest.approx(row["speed_final"], rel=0.01)


@pytest.mark.parametrize("script", ["paper_forward", "free_vs_optimal", "human_strike", "sweeps"])
def test_the_study_scripts_refuse_a_folder_of_other_files_at_once(script, tmp_path):
    """The scripts replace their own earlier results (make run) but nothing else: checked
    before any computing (exit 2 in about the time of their imports)."""
    import subprocess
    import sys

    from test_cli import ENV

    out = tmp_path / "mine"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    p = subprocess.run([sys.executable, str(ROOT / "studies" / f"{script}.py"), "--quick", "--out", str(out)],
                       capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "not results of this package (keep.txt)" in p.stderr
    assert sorted(os.listdir(out)) == ["keep.txt"] and sorted(os.listdir(tmp_path)) == ["mine"]
