"""The human study's presets (ocp.tasks.human_config), make_case's activation form, and
their wiring into studies/human_strike.py."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ocp.errors import FieldError
from ocp.optimal.search import seed_sequence
from ocp.optimal.strike import StrikeOCP
from ocp.strategies import delay_search, optimise
from ocp.tasks import human
from ocp.tasks.human_config import PRESETS, study_config

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "human_strike.py"


def test_thorough_preset_meets_the_issue_settings():
    """Issue 19: N >= 50 and >= 16 starts on every case (two and three segments), and the
    verification can refine past the mesh. Catches a preset that sets the two-segment fields
    only (the three-segment ones fall back to the full run's 24 / 4)."""
    cfg = study_config("thorough")
    assert cfg["N"] >= 50 and cfg["N_3seg"] >= 50
    assert cfg["starts"] >= 16 and cfg["starts_3seg"] >= 16
    assert cfg["max_N"] >= max(cfg["N"], cfg["N_3seg"])
    assert cfg["activation"] == "drive_smoothed" and cfg["window_start"] == "warm"
    assert study_config("full")["activation"] == "dynamics"  # the default run is unchanged


def test_overrides_replace_fields_and_leave_the_preset_alone():
    cfg = study_config("full", starts=7, activation="drive_smoothed")
    assert cfg["starts"] == 7 and cfg["activation"] == "drive_smoothed"
    assert PRESETS["full"]["starts"] != 7 and PRESETS["full"]["activation"] == "dynamics"


@pytest.mark.parametrize("kw, field", [
    (dict(preset="fast"), "preset"),
    (dict(starts=0), "starts"),
    (dict(starts_3seg=True), "starts_3seg"),
    (dict(N=24.0), "N"),
    (dict(screen=-1), "screen"),
    (dict(N_3seg=200), "max_N"),
    (dict(activation="drive"), "activation"),
    (dict(window_start="hot"), "window_start"),
    (dict(arms=("male", "child")), "arms"),
    (dict(mesh=50), "mesh"),
])
def test_bad_settings_are_refused_naming_the_field(kw, field):
    """Each bad value raises at once with its field: catches a check that reads the wrong key
    (e.g. the two-segment starts for the three-segment ones) or lets a bool pass as 1."""
    preset = kw.pop("preset", "full")
    with pytest.raises(FieldError) as err:
        study_config(preset, **kw)
    assert err.value.field == field and str(err.value).startswith(f"{field}:")


def test_make_case_activation_form():
    """The drive form changes the muscle problem's controls (u -> v), not its states, nor the
    ideal problem; an unknown form is refused naming the field."""
    dyn = human.make_case("male", 2, "hand")
    drv = human.make_case("male", 2, "hand", activation="drive_smoothed")
    gd, gv = dyn.problems["muscle"].actuators, drv.problems["muscle"].actuators
    assert all(g.activation == "drive_smoothed" for j in gv.joints for _, _, g in j.generators)
    assert all(g.activation == "dynamics" for j in gd.joints for _, _, g in j.generators)
    assert drv.problems["ideal"].actuators.to_dict() == dyn.problems["ideal"].actuators.to_dict()
    with pytest.raises(FieldError, match="^activation:"):
        human.make_case("male", 2, "hand", activation="sharp")


def test_drive_form_optimum_is_verified_and_beats_its_own_warm_start():
    """A coarse, few-start optimisation of the male two-segment hand strike in the drive form:
    verified by re-simulation, and at least the delay strategy's speed, whose profile is one
    of its starts (1e-3: the re-simulated optimum may lose up to the verification's error
    against the collocation value that beat the start). Catches a drive-form warm start or
    mesh control that is misread (e.g. excitations passed as drives)."""
    case = human.make_case("male", 2, "hand", activation="drive_smoothed")
    dl = delay_search(case, "muscle", grid_points=9, maxiter=8, search_points=401, n_out=401)
    ocp = StrikeOCP(n_segments=2, N=16, actuators=case.problems["muscle"].actuators)
    op = optimise(case, "muscle", ocp, None, n_starts=2, n_screen=6, n_verify=1, max_N=64,
                  seed=seed_sequence(7), warm=dl)
    assert op.status == "verified", op.message
    assert op.speed >= dl.speed * (1 - 1e-3)


def test_cli_refuses_bad_settings_before_computing(tmp_path):
    """Exit 2 with the field in the message, and nothing written."""
    for args, text in ((["--starts", "0"], "starts: expected an integer >= 1"),
                       (["--quick", "--thorough"], "not allowed with")):
        p = subprocess.run([sys.executable, str(STUDY), *args, "--out", str(tmp_path / "o")],
                           capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 2 and text in p.stderr, p.stderr
        assert not (tmp_path / "o").exists()


@pytest.mark.e2e
def test_quick_run_in_the_drive_form_is_wired(tmp_path):
    """``--quick --activation drive_smoothed --window-start warm``: the settings reach the
    summary, the muscle problems are in the drive form and every optimum is verified. Catches
    an option parsed but not passed to make_case or to the active-bounds section."""
    out = tmp_path / "hs"
    subprocess.run([sys.executable, str(STUDY), "--quick", "--activation", "drive_smoothed",
                    "--window-start", "warm", "--share-eps", "0", "--out", str(out)], check=True,
                   env=dict(os.environ, MPLBACKEND="Agg"), cwd=ROOT, capture_output=True)
    s = json.loads((out / "summary.json").read_text())
    assert s["settings"]["activation"] == "drive_smoothed" and s["settings"]["window_start"] == "warm"
    for group, arm in s["arms"].items():
        gens = [g for j in arm["problems"]["muscle"]["actuators"]["joints"]
                for g in j["generators"].values()]
        assert gens and all(g["activation"] == "drive_smoothed" for g in gens), group
    assert all(o["status"] == "verified" for o in s["optimised"].values()), s["optimised"]
    assert "smoothed drive form" in (out / "report.md").read_text()
