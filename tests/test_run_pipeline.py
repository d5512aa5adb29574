"""The library pieces the runner and the study scripts share: the reference strike and its
row, the scenarios table's rows, the contact problem, the writers, the sweep helpers."""

import math

import numpy as np
import pandas as pd
import pytest

from ocp.model import paper_arm
from ocp.simulation.forward import simulate
from ocp.tasks.reference import EventNotFound, reference_row, reference_strike


@pytest.fixture(scope="module")
def ref():
    from ocp.tasks.paper import reference_strike as paper_reference

    return paper_reference()


def test_paper_reference_is_the_free_strike_at_its_first_straight_instant(ref):
    """T* = the first straight-arm instant of 30 N m at the shoulder from (pi/4, 0) at rest,
    located on [0, 1] s; the strike, re-simulated on [0, T*] at the default tolerances, ends
    there straight (alpha = beta to 1e-8 rad)."""
    probe = simulate(paper_arm(), np.linspace(0, 1, 1001), [30.0, 0.0], (math.pi / 4, 0.0),
                     events=("straight",))
    assert ref.t_ref == probe.first("straight")
    assert ref.name == "free" and ref.sim.t[-1] == pytest.approx(ref.t_ref, abs=1e-15)
    assert len(ref.sim.t) == 1001
    q = ref.sim.q[-1]
    assert q[0] == pytest.approx(q[1], abs=1e-8)
    assert math.hypot(*ref.hand) == pytest.approx(2.0, rel=1e-9)  # straight: 2 m from the shoulder


def test_reference_event_not_found():
    with pytest.raises(EventNotFound, match="the event 'straight' does not occur within 0.05 s"):
        reference_strike(paper_arm(), [30.0, 0.0], [math.pi / 4, 0.0], search_s=0.05, n_points=51)


def test_reference_row_has_the_keys_of_an_optimum(ref):
    from ocp.optimal.results import StrikeResult

    row = reference_row(ref)
    keys = set(StrikeResult.to_row.__doc__.replace("``", " ").split())  # the documented keys
    assert {"status", "success", "objective", "tau_s_max", "tau_e_max", "horizon_s",
            "cm_speed_final", "first_start_speed", "message"} <= set(row) and "rom" in keys
    assert row["kind"] == "reference" and row["gain_vs_reference_pct"] == 0.0
    assert row["horizon_s"] == ref.t_ref
    assert row["cm_speed_final"] == row["speed_final"] == float(ref.sim.cm_speed[-1])
    assert (row["tau_s_max"], row["tau_e_max"]) == (30.0, 0.0)


def test_scenario_row_of_the_free_strike(ref):
    from ocp.tasks.scenarios import TABLE_COLUMNS, scenario_row

    speed = float(ref.sim.cm_speed[-1])
    row = scenario_row("free", "free", reference_row(ref), speed)
    assert list(row) == [c for c in TABLE_COLUMNS if c not in ("speed_final", "hand_speed_resim")]
    assert row["kind"] == "free" and row["gain_vs_free_pct"] == 0.0
    assert math.isnan(row["first_start_cm_speed"]) and math.isnan(row["first_start_shortfall_pct"])


def test_scenario_row_of_an_optimum():
    from ocp.tasks.scenarios import TABLE_COLUMNS, scenario_row

    base = {k: 0 for k in TABLE_COLUMNS if k not in ("scenario", "kind", "gain_vs_free_pct",
                                                     "first_start_cm_speed", "first_start_shortfall_pct")}
    base.update(cm_speed_final=20.0, first_start_speed=15.0, status="verified")
    row = scenario_row("opt", "optimal", base, 10.0)
    assert list(row) == list(TABLE_COLUMNS)
    assert row["gain_vs_free_pct"] == pytest.approx(100.0)
    assert row["first_start_cm_speed"] == 15.0 and row["first_start_shortfall_pct"] == pytest.approx(25.0)
    contact = scenario_row("c", "contact", base, 10.0)
    assert math.isnan(contact["first_start_cm_speed"])


def test_contact_problem(ref):
    from ocp.tasks.scenarios import RATE_LIMIT, contact_problem

    p = contact_problem(paper_arm(), ref)
    assert p.horizon == pytest.approx((0.5 * ref.t_ref, 1.5 * ref.t_ref))
    assert p.straight and p.hand_target == pytest.approx(ref.hand) and p.rate_limit == RATE_LIMIT
    assert p.objective == "hand_speed" and tuple(p.tau_max) == (30.0, 15.0)


def test_write_strike_files(tmp_path, ref):
    from ocp.run.common import write_strike_files

    write_strike_files(tmp_path, {"free": ref.sim}, {}, starts=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["energy", "interaction", "trajectories"]
    tr = pd.read_csv(tmp_path / "trajectories" / "free.csv")
    from ocp.io import TRAJECTORY_ROWS

    # thinned to its own rows (ocp.io.thin_rows): first and last instant kept
    assert 2 < len(tr) <= TRAJECTORY_ROWS and tr["t"].iloc[0] == 0.0
    assert tr["t"].iloc[-1] == pytest.approx(ref.t_ref, rel=6e-10)
    gap = np.abs(tr["t"].to_numpy()[:, None] - np.asarray(ref.sim.t)[None, :]).min(axis=1)
    assert gap.max() <= 1e-9  # every row is one of the integrator's rows, not interpolated
    assert (tmp_path / "interaction" / "free.csv").stat().st_size > 0


def test_forward_helpers_and_files(tmp_path):
    from ocp.analysis import states_at
    from ocp.run.forward import straight_pose, stroke_end, write_forward_files

    sim = simulate(paper_arm(), np.linspace(0, 0.6, 601), [30.0, 0.0], [math.pi / 4, 0.0],
                   events=("straight", "joint_extremum"))
    t_star = sim.first("straight")
    t, joints = straight_pose(sim, t_star)
    assert t == t_star and joints.shape[0] == 3  # shoulder, elbow, hand
    end = stroke_end(sim, t_star)
    assert end > t_star and end in sim.events["joint_extremum"]
    assert stroke_end(sim, 10.0) == sim.t[-1]  # no extremum after: the run's end
    write_forward_files(tmp_path, sim)
    assert [p.name for p in tmp_path.iterdir()] == ["trajectory.csv"]
    ex = states_at(sim, sim.events["joint_extremum"])
    write_forward_files(tmp_path, sim, sim, ex)
    assert len(pd.read_csv(tmp_path / "joint_angle_extrema.csv")) == len(ex)


def test_mass_points_scale_mass_and_inertia():
    from ocp.optimal.problem import StrikeProblem
    from ocp.run.sweeps import mass_points

    p = StrikeProblem(paper_arm(), horizon=0.3, tau_max=(30.0, 15.0))
    pts = mass_points(p, [0.5, 2.0])
    assert pts == [{"chain.forearm_hand.mass_kg": 0.25, "chain.forearm_hand.inertia_kgm2": 0.01},
                   {"chain.forearm_hand.mass_kg": 1.0, "chain.forearm_hand.inertia_kgm2": 0.04}]


def test_against_trend():
    from ocp.run.sweeps import against_trend

    assert against_trend([]) == 0.0
    assert against_trend([1.0, 2.0, 0.5]) == 0.0
    assert against_trend([1.0, -0.25, 2.0]) == 0.25
    assert against_trend([-1.0, 0.5, -2.0]) == 0.5
    assert against_trend([0.0, 0.0]) == 0.0


def test_solve_sweep_makes_a_foreign_output_a_usage_error(tmp_path, monkeypatch):
    import ocp.sweep as sweep_mod
    from ocp.io import StudyError
    from ocp.run.sweeps import solve_sweep

    def fake(sweep, out, **kw):
        raise ValueError(sweep)

    monkeypatch.setattr(sweep_mod, "run_sweep", fake)
    with pytest.raises(StudyError, match="^out: holds another sweep$"):
        solve_sweep("out: holds another sweep", tmp_path)
    with pytest.raises(ValueError, match="^something else$"):
        solve_sweep("something else", tmp_path)


def test_run_package_reexports():
    import ocp.run
    from ocp.run.runner import default_workers, run_study_file

    assert ocp.run.run_study_file is run_study_file and ocp.run.default_workers is default_workers
    with pytest.raises(AttributeError):
        ocp.run.nothing  # noqa: B018
