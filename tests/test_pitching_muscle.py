"""The pitching study's muscle-driven pitch (ocp.tasks.pitching_muscle): the seeded perturbed
starts, the choice of the best start, and a small solve through the
study's table and report (coarse mesh, weak strengths: a verified-or-labelled result)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ocp.errors import FieldError
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_problem import PitchProblem
from ocp.tasks import pitching_muscle as pm
from ocp.tasks.pitching_report import fmt, write_report
from ocp.tasks.pitching_study import ROWS, comparison_table, pitch_quantities, pitch_status

PROB = PitchProblem()


def _record(k, v, ok):
    return pm.MuscleStart(k, None if k == 0 else (k - 1,), "Solve_Succeeded", 10, "Solve_Succeeded", 5, 1.0,
                          1.0, v, v, ok, "verified" if ok else "re-simulated release velocity differs")


def test_best_start_is_the_fastest_verified_one():
    """A faster unverified start never beats a verified one; with none verified the fastest is
    returned (and the run is then unverified); no start at all is refused naming the field."""
    recs = [_record(0, 20.0, True), _record(1, 30.0, False), _record(2, 25.0, True)]
    assert pm.best_start(recs) == 2
    assert pm.best_start([_record(0, 20.0, False), _record(1, 30.0, False)]) == 1
    with pytest.raises(FieldError, match="records"):
        pm.best_start([])


def test_perturbed_guesses_are_seeded_streams():
    """The same stream gives the same guess, two spawned streams different ones, sigma = 0 the
    default guess itself; a negative sigma is refused naming it. Catches starts drawn from one
    shared generator (not reproducible start by start) and a perturbation that is ignored."""
    pitch = SpatialPitch(PROB.chain, N=6, degree=4)
    s1, s2 = np.random.SeedSequence(pm.MUSCLE_SEED).spawn(2)
    a = pm.perturbed_guess(pitch, PROB, np.random.default_rng(s1))
    again = np.random.SeedSequence(pm.MUSCLE_SEED).spawn(1)[0]
    b = pm.perturbed_guess(pitch, PROB, np.random.default_rng(again))
    c = pm.perturbed_guess(pitch, PROB, np.random.default_rng(s2))
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert np.array_equal(pm.perturbed_guess(pitch, PROB, np.random.default_rng(s1), sigma=0.0),
                          pitch.default_guess(PROB))
    with pytest.raises(FieldError, match="sigma"):
        pm.perturbed_guess(pitch, PROB, np.random.default_rng(s1), sigma=-0.1)


def test_the_study_s_muscle_path_gives_a_verified_or_labelled_row(tmp_path):
    """The study's muscle path on a coarse mesh (N = 8) with weak strengths (0.3 x the table),
    two starts: every start is recorded (start 0 from the default guess, start 1 from a spawned
    stream), the run's verification is pitch_status of the returned result, the returned start
    is best_start's, and the comparison table's ``muscle_pitch`` column holds the re-simulation's
    ball speed (its ball's |v| at release) with every row's unit; the report labels the muscle
    numbers UNVERIFIED exactly when the run is not verified, quotes the table's ball speed and
    labels it physical or not. Catches a muscle column filled from another result, a report
    that calls an unverified muscle optimum verified, and a start left out of the record."""
    prob = PROB.replace(tau_bounds=0.3 * PROB.tau_bounds)
    run = pm.solve_muscle_pitch(8, problem=prob, starts=2)
    assert [r.start for r in run.starts] == [0, 1]
    assert run.starts[0].seed is None and run.starts[1].seed == (0,)
    assert run.best == pm.best_start(run.starts)
    ok, why = pitch_status(run.result)
    assert run.verified is ok and run.starts[run.best].why == why
    q = pitch_quantities(run.result)
    table = comparison_table({}, {}, None, q)
    assert list(table["quantity"]) == [r[0] for r in ROWS] and list(table["unit"]) == [r[1] for r in ROWS]
    t = table.set_index("quantity")
    v_ball = np.linalg.norm(run.result.check.trajectory.point_velocity("ball")[-1])
    assert t.loc["ball_speed", "muscle_pitch"] == pytest.approx(v_ball, rel=1e-12)
    assert np.isfinite(t.loc["peak_elbow_extension_velocity", "muscle_pitch"])
    assert np.isnan(t.loc["ball_speed", "model_pitch"])  # the other columns untouched
    check = SimpleNamespace(relative_difference=0.0, rom_violation=0.0, rate_violation=0.0,
                            release_velocity=30.0)
    stand = SimpleNamespace(success=True, status="Solve_Succeeded", iterations=1, T=0.3, release_velocity=30.0,
                            check=check)
    torque_run = SimpleNamespace(result=stand, N=8, n_variables=1, n_constraints=1,
                                 problem=SimpleNamespace(rate_limit=100.0))
    path = tmp_path / "report.md"
    write_report(path, table, torque_run, SimpleNamespace(status="verified", message="verified"),
                 (True, "verified"), {"planar_N": 24, "planar_max_N": 120}, quick=True, muscle=run)
    text = path.read_text()
    assert "## The muscle-driven pitch" in text
    assert ("Every number of the muscle-driven pitch is UNVERIFIED" in text) is (not ok)
    assert f"muscle-driven {fmt(t.loc['ball_speed', 'muscle_pitch'])} m/s" in text
    write_report(path, table, torque_run, SimpleNamespace(status="verified", message="verified"),
                 (False, "re-simulation differs"), {"planar_N": 24, "planar_max_N": 120}, quick=True,
                 muscle=run)
    assert "torque-driven n/a m/s (UNVERIFIED)" in path.read_text()  # the torque-driven pitch's own label
    assert text.count("* start ") == 2
    assert "* Muscle-driven pitch: " in text  # its physical/non-physical line


@pytest.mark.parametrize("call, field", [
    (lambda: pm.solve_muscle_pitch(8, starts=0), "starts"),
    (lambda: pm.solve_muscle_pitch(8, starts=True), "starts"),
    (lambda: pm.MusclePitch(N=8, activation="dynamics"), "activation")])
def test_bad_input_is_refused_at_once_naming_the_field(call, field):
    """Refused before any NLP is built (the raise comes first in both), the message naming the
    field: a zero start count would otherwise fail later in best_start with another message."""
    with pytest.raises(FieldError, match=field) as err:
        call()
    assert err.value.field == field
