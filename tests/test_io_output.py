"""Result folders (ocp.io): a run never deletes what it did not write.

Each test builds the folder a user might point ``--out`` at and checks that
:func:`check_output` refuses it (before any computing) with a message that names what
the folder holds and what to do, or accepts it; and that :func:`atomic_output_dir`
marks its results so that the next run recognises them.
"""

import json
import os

import numpy as np
import pytest

from ocp.io import RESULT_MARKER, StudyError, atomic_output_dir, check_output, result_owner


def _result(path, study):
    with atomic_output_dir(path, study=study, producer="test") as tmp:
        (tmp / "table.csv").write_text("a\n1\n")
    return path


def test_a_new_or_empty_folder_is_accepted_and_resolved(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert check_output("new", "s") == tmp_path / "new"
    (tmp_path / "empty").mkdir()
    assert check_output("empty", "s") == tmp_path / "empty"


def test_the_current_directory_with_files_is_refused_at_once_and_nothing_is_left(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("mine")
    with pytest.raises(StudyError, match=r"keep\.txt.*never deletes; choose an empty or new --out"):
        check_output(".", "s")
    assert sorted(os.listdir(tmp_path)) == ["keep.txt"]  # no probe or temporary directory left


def test_a_folder_of_the_users_files_is_refused_and_kept(tmp_path):
    out = tmp_path / "mine"
    (out / "sub").mkdir(parents=True)
    (out / "keep.txt").write_text("mine")
    with pytest.raises(StudyError, match=r"files that are not results of this package \(keep\.txt, sub/\)"):
        check_output(out, "s")
    assert (out / "keep.txt").read_text() == "mine" and (out / "sub").is_dir()


def test_a_folder_holding_the_study_file_is_refused_even_when_replacing(tmp_path):
    out = _result(tmp_path / "res", "s")
    study = out / "study.toml"
    study.write_text("[study]\n")
    with pytest.raises(StudyError, match=r"it holds .*study\.toml, an input of this run"):
        check_output(out, "s", replace=True, protect=[study])


def test_an_earlier_result_is_replaced_only_when_asked(tmp_path):
    out = _result(tmp_path / "res", "s")
    assert result_owner(out) == {"study": "s", "producer": "test"}
    assert check_output(out, "s", replace=True) == out
    with pytest.raises(StudyError, match=r"earlier result of study 's'; give --force to replace it"):
        check_output(out, "s", replace=False)


def test_another_studys_result_is_refused(tmp_path):
    out = _result(tmp_path / "res", "other")
    with pytest.raises(StudyError, match=r"results of another study \('other'\)"):
        check_output(out, "s")


def test_results_written_before_the_marker_are_recognised_by_their_summary(tmp_path):
    out = tmp_path / "legacy"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"study": "s", "quick": False}))
    assert result_owner(out) == {"study": "s", "producer": None}
    assert check_output(out, "s") == out


def test_a_path_under_a_file_says_which_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(StudyError, match=r"file is a file, not a directory"):
        check_output(f / "sub", "s")
    with pytest.raises(StudyError, match=r"it exists and is not a directory"):
        check_output(f, "s")


def test_the_marker_is_in_the_result_and_a_failed_run_leaves_the_old_result(tmp_path):
    out = _result(tmp_path / "res", "s")
    assert json.loads((out / RESULT_MARKER).read_text())["study"] == "s"
    with pytest.raises(RuntimeError):
        with atomic_output_dir(out, study="s") as tmp:
            (tmp / "table.csv").write_text("half")
            raise RuntimeError("boom")
    assert (out / "table.csv").read_text() == "a\n1\n"
    assert sorted(p.name for p in out.parent.iterdir()) == ["res"]  # no temporary left


def test_exit_process_ends_a_process_whose_shutdown_hangs(tmp_path):
    """A non-daemon thread that never ends stands for an executor thread joining workers
    that are gone (the orphaned study of the reliability issue): sys.exit alone would hang
    forever; exit_process ends the process with its code after the grace period. The wait
    is for the process to end, with a 60 s deadline (a loaded machine), not a fixed sleep."""
    import subprocess
    import sys

    code = ("import threading, time\n"
            "from ocp.io import exit_process\n"
            "threading.Thread(target=lambda: threading.Event().wait()).start()\n"
            "print('ready', flush=True)\n"
            "exit_process(143, grace_s=0.5)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        assert p.wait(timeout=60) == 143
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_write_csv_keeps_ten_significant_digits_and_thins_to_own_rows(tmp_path):
    import numpy as np
    import pandas as pd

    from ocp.io import thin_rows, write_csv

    t = np.linspace(0.0, 1.0, 1001)
    df = pd.DataFrame({"t": t, "x": np.pi * (1 + t), "k": np.arange(t.size)})
    write_csv(df, tmp_path / "a.csv", max_rows=201)
    back = pd.read_csv(tmp_path / "a.csv")
    assert len(back) <= 201 and back["t"].iloc[0] == 0.0 and back["t"].iloc[-1] == 1.0
    rows = np.searchsorted(t, back["t"].to_numpy())  # every kept row is one of the computed rows
    np.testing.assert_allclose(back["t"], t[rows], rtol=1e-10, atol=0)
    np.testing.assert_allclose(back["x"], df["x"].to_numpy()[rows], rtol=6e-10, atol=0)  # 10 digits
    assert (back["k"].to_numpy() == rows).all()  # integers untouched
    assert len(thin_rows(df, 2000)) == 1001 and len(thin_rows(df, 2)) == 2
    with pytest.raises(ValueError, match="max_rows must be >= 2"):
        thin_rows(df, 1)


def test_write_json_rounds_only_when_asked(tmp_path):
    from ocp.io import write_json

    write_json(tmp_path / "a.json", {"x": np.pi, "y": [1 / 3, float("nan")]}, digits=10)
    write_json(tmp_path / "b.json", {"x": np.pi})
    assert json.loads((tmp_path / "a.json").read_text()) == {"x": 3.141592654, "y": [0.3333333333, None]}
    assert json.loads((tmp_path / "b.json").read_text()) == {"x": np.pi}


def test_result_figures_are_stored_as_palette_pngs(tmp_path):
    """The figure written into a result keeps its size and looks the same (mean colour error
    below 2 of 255 per channel on a line plot), in fewer bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    fig, ax = plt.subplots(figsize=(4, 3))
    t = np.linspace(0, 1, 500)
    for k in range(5):
        ax.plot(t, np.sin(2 * np.pi * (k + 1) * t), label=f"line {k}")
    ax.legend()
    fig.savefig(tmp_path / "raw.png", dpi=100)
    with atomic_output_dir(tmp_path / "res", study="s") as tmp:
        fig.savefig(tmp / "fig.png", dpi=100)
    plt.close(fig)
    raw, out = Image.open(tmp_path / "raw.png"), Image.open(tmp_path / "res" / "fig.png")
    assert out.mode == "P" and out.size == raw.size
    diff = np.abs(np.asarray(raw.convert("RGB"), float) - np.asarray(out.convert("RGB"), float))
    assert diff.mean() < 2.0
    assert (tmp_path / "res" / "fig.png").stat().st_size < (tmp_path / "raw.png").stat().st_size
