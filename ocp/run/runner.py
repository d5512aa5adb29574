"""Running a checked study file: what ``ocp run`` and ``ocp sweep`` do.

:func:`run_study_file` takes a :class:`ocp.studyfile.Study` (from
:func:`ocp.studyfile.load_study`) and writes one result directory, like the scripts in
``studies/`` do: checked for writing before any computing, written into a temporary
directory moved into place only when everything succeeded (``ocp.io``), so a failed or
interrupted run leaves earlier results untouched.

Every result directory holds ``study.toml`` (the resolved study file: every default
filled in), ``study_source.toml`` (the file as given), ``summary.json`` (settings, seeds,
problems, results, package versions) and ``report.md``; then, by kind:

* ``forward``: ``trajectory.csv``, ``events.csv``, ``event_states.csv``, ``summary.csv``,
  optionally ``long_run.csv`` and ``joint_angle_extrema.csv``, figures;
* ``optimal`` and ``scenarios``: ``summary.csv`` (one row per strike),
  ``trajectories/<name>.csv`` (the CVODES re-simulation of each optimum),
  ``collocation/<name>.csv``, ``starts/``, ``interaction/``, ``energy/``, figures;
  optionally ``animations/`` and ``sensitivities/``;
* ``sweep``: what :func:`ocp.sweep.run_sweep` writes, plus the files above.

See docs/cli.md and docs/study_files.md.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import time
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ocp.io import StudyError, atomic_output_dir, check_writable, versions, write_json
from ocp.studyfile import Study

__all__ = ["run_study_file", "default_out", "default_workers", "RunResult"]


@dataclasses.dataclass
class RunResult:
    """What a run wrote.

    Attributes
    ----------
    out : Path
        The result directory.
    table : pandas.DataFrame or None
        The summary table (one row per strike, sweep point or forward run).
    all_verified : bool
        Whether every optimum of the run is verified (True for forward runs).
    """

    out: Path
    table: pd.DataFrame | None
    all_verified: bool


def default_out(study: Study, quick: bool, root: str | Path | None = None) -> Path:
    """``results/<name>/`` (``results/quick/<name>/`` with ``quick``) under ``root``
    (default the current directory)."""
    root = Path.cwd() if root is None else Path(root)
    return root / "results" / ("quick" if quick else "") / study.name


def default_workers(study: Study, quick: bool = False) -> int:
    """Worker processes of a run when neither ``--workers`` nor ``[search] workers`` says.

    The cores this process may use (``os.sched_getaffinity``, else ``os.cpu_count()``), as the
    study scripts do, but no more than the largest number of starts of one multi-start of the
    study (a start is the unit of parallel work); 1 means serial, in this process. The result
    is the same whatever the number of workers.

    Parameters
    ----------
    study : Study
    quick : bool
        Count the starts of the ``--quick`` settings.

    Returns
    -------
    int
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    if study.kind in ("forward", "sweep"):
        return max(1, cores)
    starts = [study.search(quick)["n_starts"]]
    for r in study.data.get("scenarios", ()):
        starts.append(study.search(quick, r["name"])["n_starts"])
    return max(1, min(cores, max(starts)))


def run_study_file(study: Study, out: str | Path | None = None, *, quick: bool = False,
                   workers: int | None = None, executor: str | None = None,
                   scheduler: str | None = None, progress: bool = True,
                   log: Callable[[str], None] | None = None) -> RunResult:
    """Run a study and write its result directory.

    Parameters
    ----------
    study : Study
        From :func:`ocp.studyfile.load_study`.
    out : str or Path, optional
        Result directory (default :func:`default_out`); replaced atomically.
    quick : bool
        A smoke run: the search settings of ``[search.quick]`` (or
        :data:`ocp.studyfile.QUICK_SEARCH`), figures at 70 dpi; a sweep keeps the first
        and last value of each axis (or the first two points).
    workers : int, optional
        Processes solving starts (optimal, scenarios) or sweep points; default the file's
        (``[search] workers``, ``[sweep] workers``), else :func:`default_workers` for strikes
        and the sweep's own default for sweeps.
    executor : {"local", "dask", "serial"}, optional
        Sweeps only: overrides the file's; ``scheduler`` implies ``"dask"``.
    scheduler : str, optional
        Sweeps only: address of a running Dask scheduler.
    progress : bool
        Progress bars on stderr.
    log : callable, optional
        Receives one line per step (default: print to stdout).

    Returns
    -------
    RunResult

    Raises
    ------
    ocp.io.StudyError
        An unwritable ``out`` (before any computing) or an output the installed package
        cannot make.
    """
    say = log or (lambda msg: print(msg, flush=True))
    out = Path(out) if out is not None else default_out(study, quick)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise StudyError(f"--workers must be a positive integer, got {workers!r}")
    if study.kind != "sweep" and (executor is not None or scheduler is not None):
        raise StudyError(f"--executor and --scheduler are for sweep studies; {study.file} is a "
                         f"{study.kind!r} study")
    _check_optional_modules(study)
    check_writable(out)  # before any computing
    t0 = time.perf_counter()
    say(f"ocp: {study.kind} study {study.name!r} from {study.file} -> {out}"
        + (" (quick)" if quick else ""))
    run = {"forward": _run_forward, "optimal": _run_strikes, "scenarios": _run_strikes,
           "sweep": _run_sweep}[study.kind]
    res = run(study, out, quick=quick, workers=workers, executor=executor, scheduler=scheduler,
              progress=progress, say=say)
    say(f"ocp: wrote {out} in {time.perf_counter() - t0:.1f} s")
    return res


def _check_optional_modules(study: Study):
    """Outputs asking for modules this installation lacks fail before any computing."""
    o = study.data.get("outputs", {})
    need = []
    if o.get("animation"):
        need.append(("ocp.figures.animate", "[outputs] animation = true"))
    if o.get("sensitivities") or study.data.get("sweep", {}).get("sensitivities"):
        need.append(("ocp.optimal.sensitivity", "sensitivities = true"))
    if study.kind == "sweep":
        need.append(("ocp.sweep", "a sweep study"))
    import importlib

    for mod, why in need:
        try:
            importlib.import_module(mod)
        except ImportError as exc:
            raise StudyError(f"{study.file}: {why} needs {mod}, which cannot be imported here "
                             f"({exc})") from None


def _common_files(tmp: Path, study: Study, source_text: str | None):
    (tmp / "study.toml").write_text(study.to_toml())
    if source_text is not None:
        (tmp / "study_source.toml").write_text(source_text)


def _source(study: Study) -> str | None:
    try:
        return Path(study.file).read_text()
    except OSError:
        return None


def _dpi(study: Study, quick: bool) -> int:
    dpi = study.data["outputs"]["dpi"]
    return min(dpi, 70) if quick else dpi


def _savefig(fig, path: Path, dpi: int):
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def _use_agg():
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")  # headless: a run writes PNG files


# -- forward --------------------------------------------------------------------------------
def _run_forward(study: Study, out: Path, *, quick, progress, say, **_):
    from ocp.analysis import states_at
    from ocp.figures.plotting import joint_angle_long, paper_fig3, stick_figure
    from ocp.model.dynamics import dynamics_for
    from ocp.simulate.forward import simulate

    _use_agg()
    fs = study.forward_settings()
    chain = study.chain
    kw = dict(convention=fs["convention"], rtol=fs["rtol"], atol=fs["atol"], method=fs["method"])
    say(f"  simulating {fs['t'][-1]:g} s on {len(fs['t'])} points, events {list(fs['events'])}")
    sim = simulate(chain, fs["t"], fs["torque"], fs["q0"], fs["qd0"], events=fs["events"], **kw)
    long = extrema = None
    if fs["extended_s"]:
        ext = fs["extended_s"]
        say(f"  extended run of {ext:g} s (joint-angle extrema)")
        long = simulate(chain, np.linspace(0.0, ext, int(round(ext * 1000)) + 1), fs["torque"],
                        fs["q0"], fs["qd0"], events=("joint_extremum",), **kw)
        extrema = states_at(long, long.events["joint_extremum"])
    ev_rows = [{"event": e, "index": i, "t": float(t)} for e in fs["events"]
               for i, t in enumerate(sim.events[e])]
    events = pd.DataFrame(ev_rows, columns=["event", "index", "t"])
    states = states_at(sim, events["t"].to_numpy())
    states.insert(0, "event", events["event"].to_numpy())
    residual = float(np.abs(sim.work_energy_residual).max())
    row = {"study": study.name, "duration_s": float(sim.t[-1]), "points": len(sim.t),
           "cm_speed_end": float(sim.cm_speed[-1]), "hand_speed_end": float(sim.hand_speed[-1]),
           "max_work_energy_residual_J": residual}
    for e in fs["events"]:
        row[f"first_{e}_s"] = sim.first(e)
    if "straight" in fs["events"] and np.isfinite(sim.first("straight")):
        at = states_at(sim, [sim.first("straight")]).iloc[0]
        row["cm_speed_at_first_straight"] = float(at["cm_speed"])
        row["hand_speed_at_first_straight"] = float(at["hand_speed"])
    table = pd.DataFrame([row])
    t_star = row.get("first_straight_s", float("nan"))
    with atomic_output_dir(out) as tmp:
        _common_files(tmp, study, _source(study))
        sim.to_dataframe().to_csv(tmp / "trajectory.csv", index=False)
        events.to_csv(tmp / "events.csv", index=False)
        states.to_csv(tmp / "event_states.csv", index=False)
        table.to_csv(tmp / "summary.csv", index=False)
        if long is not None:
            long.to_dataframe().to_csv(tmp / "long_run.csv", index=False)
            extrema.to_csv(tmp / "joint_angle_extrema.csv", index=False)
        if study.data["outputs"]["plots"]:
            dpi = _dpi(study, quick)
            t_end = float(sim.t[-1])
            straight = None
            if np.isfinite(t_star):
                n = chain.n
                xs = sim.state_at(t_star)
                straight = (t_star, dynamics_for(chain).kinematics(xs[None, :n], xs[None, n:])["joints"][0])
                if "joint_extremum" in sim.events:
                    after = sim.events["joint_extremum"][sim.events["joint_extremum"] > t_star]
                    t_end = float(after[0]) if after.size else t_end
            _savefig(stick_figure(sim, t_end, straight, title=f"{study.name}: stick figures to "
                                  f"t = {t_end:.3f} s"), tmp / "stick.png", dpi)
            _savefig(paper_fig3(sim, sim.events.get("straight", []), f" ({study.name})"),
                     tmp / "panels.png", dpi)
            if long is not None:
                _savefig(joint_angle_long(long, extrema, f"{study.name}: joint angle over "
                                          f"{fs['extended_s']:g} s, {len(extrema)} extrema"),
                         tmp / "joint_angle_long.png", dpi)
        if study.data["outputs"]["animation"]:
            _animate(tmp / "trajectory.csv", tmp, out, "animations", chain, say)
        write_json(tmp / "summary.json", {
            "study": study.name, "kind": "forward", "quick": quick, "file": study.file,
            "summary": row, "events": {e: sim.events[e].tolist() for e in fs["events"]},
            "parameters": chain.to_dict(), "initial_state": {"q0_rad": fs["q0"], "qd0_rad_s": fs["qd0"]},
            "torques": {"convention": fs["convention"], "values_Nm": fs["torque"]},
            "integrator": sim.settings, "versions": versions()})
        _forward_report(tmp / "report.md", study, row, events, residual, long, extrema)
    say(f"  {', '.join(f'{k} = {v:.6g}' for k, v in row.items() if k.startswith('first_'))}")
    return _result(out, table, True)


def _forward_report(path, study, row, events, residual, long, extrema):
    L = [f"# {study.name}: forward simulation", ""]
    if study.data["study"].get("description"):
        L += [study.data["study"]["description"], ""]
    s = study.data["simulation"]
    L += [f"Chain: {study.chain.n} segments ({', '.join(x.name for x in study.chain.segments)}), "
          f"{study.chain.total_mass:.3g} kg. Constant torques {s['torque_Nm']} N m "
          f"({s['convention']} convention), {row['duration_s']:g} s on {row['points']} points, "
          f"CVODES ({s['method']}) rtol = {s['rtol']:g}, atol = {s['atol']:g}.",
          f"Largest work-energy residual: {residual:.2e} J (accuracy check).", "",
          "| event | first instant (s) | count |", "|---|---|---|"]
    for e in s["events"]:
        k = int((events["event"] == e).sum())
        L.append(f"| {e} | {row[f'first_{e}_s']:.6f} | {k} |")
    if "cm_speed_at_first_straight" in row:
        L += ["", f"At the first straight instant: distal CM speed {row['cm_speed_at_first_straight']:.3f} "
              f"m/s, hand speed {row['hand_speed_at_first_straight']:.3f} m/s."]
    if long is not None:
        L += ["", f"Extended run of {s['extended_s']:g} s: {len(extrema)} joint-angle extrema "
              "(joint_angle_extrema.csv)."]
    L += ["", "## Files", "", "- `trajectory.csv`: the run (trajectory columns, docs/outputs.md)",
          "- `events.csv`, `event_states.csv`: every event instant, and the state there",
          "- `summary.csv`, `summary.json`: the numbers above; `study.toml`: the resolved study file"]
    path.write_text("\n".join(L) + "\n")


# -- optimal and scenarios ------------------------------------------------------------------
def _row(name, kind, r, ref_speed):
    row = {"scenario": name, "kind": kind, **r.to_row()}
    row["gain_vs_reference_pct"] = (100 * (r.cm_speed_final / ref_speed - 1)
                                    if ref_speed else float("nan"))
    return row


def _reference_row(ref, n):
    sim = ref.sim
    names = ["tau_s_max", "tau_e_max"] if n == 2 else [f"tau_{i + 1}_max" for i in range(n)]
    return {"scenario": ref.name, "kind": "reference", "status": "simulated (CVODES)",
            "success": True, "objective": "none (forward simulation)",
            **{nm: float(abs(v)) for nm, v in zip(names, sim.tau[0])}, "rom": False,
            "horizon_s": ref.t_ref, "cm_speed_final": float(sim.cm_speed[-1]),
            "hand_speed_final": float(sim.hand_speed[-1]), "speed_final": float(sim.cm_speed[-1]),
            "cm_speed_resim": float(sim.cm_speed[-1]), "hand_speed_resim": float(sim.hand_speed[-1]),
            "resim_rel_error": 0.0, "state_rel_dev": 0.0, "mesh_intervals": 0, "degree": 0,
            "iterations": 0, "solve_time_s": 0.0, "starts": 0, "starts_converged": 0,
            "starts_rejected": 0, "starts_moved_by_refinement": 0, "distinct_optima": 0,
            "first_start_speed": float("nan"), "rate_limit_active": False, "solver_status": "",
            "message": "", "gain_vs_reference_pct": 0.0}


def _run_strikes(study: Study, out: Path, *, quick, workers, progress, say, **_):
    from ocp.optimal.continuation import solve_family
    from ocp.optimal.search import WorkerPool, multistart, seed_sequence
    from ocp.optimal.strike import StrikeOCP, VerifyOptions

    _use_agg()
    problems = study.problems()
    ref = study.reference()
    rows_in = study.data.get("scenarios") or [{"name": study.name, "kind": "optimal",
                                               "continuation": False}]
    base = study.search(quick)
    first = next(iter(problems.values()))
    ocp = StrikeOCP(n_segments=first.n, N=base["N"], roots=base["roots"], degree=base["degree"],
                    actuators=first.actuators)
    chosen = workers or base.get("workers")  # --workers, then [search] workers
    workers = chosen or default_workers(study, quick)
    say(f"  {workers} worker process{'es' if workers > 1 else ''}"
        + (" (the machine's cores; --workers N to change)" if not chosen else ""))
    seeds = {}
    results = {}
    # the pool's context stops its workers at once on Ctrl-C, SIGTERM or an error
    with (WorkerPool(ocp, workers) if workers > 1 else contextlib.nullcontext()) as pool:
        if study.kind == "optimal":
            s = base
            verify = VerifyOptions(tol=s["verify_tol"], max_N=s["max_N"])
            seeds[study.name] = {"seed": s["seed"]}
            say(f"  {study.name}: {s['n_starts']} starts on N = {s['N']}, seed {s['seed']}")
            results[study.name] = multistart(ocp, problems[study.name], n_starts=s["n_starts"],
                                             n_screen=s["n_screen"], n_verify=s["n_verify"],
                                             seed=s["seed"], verify=verify, pool=pool,
                                             progress=progress, label=study.name)
        else:
            root = seed_sequence(study.seed())
            verify = VerifyOptions(tol=base["verify_tol"], max_N=base["max_N"])
            family = [r for r in rows_in if r["continuation"]]
            if family:
                order = [r["name"] for r in family]
                warm = {r["name"]: list(r["warm_from"]) for r in family}
                down = {r["name"]: r["down_from"] for r in family if r.get("down_from")}
                say(f"  continuation family of {len(order)} scenarios: {base['n_starts']} starts each "
                    f"on N = {base['N']}, down pass {'on' if base['down_pass'] and down else 'off'}")
                for i, nm in enumerate(order):
                    seeds[nm] = {"seed": study.seed(), "spawn_key": [0, i]}
                results.update(solve_family(
                    ocp, {n: problems[n] for n in order}, order, warm,
                    down if base["down_pass"] else None, seed=seed_sequence(root, 0),
                    n_starts=base["n_starts"], n_screen=base["n_screen"], n_verify=base["n_verify"],
                    verify=verify, pool=pool, progress=progress, log=say))
            alone = [r for r in rows_in if not r["continuation"]]
            for k, r in enumerate(alone, start=1):
                s = study.search(quick, r["name"])
                seeds[r["name"]] = {"seed": study.seed(), "spawn_key": [k]}
                res = multistart(ocp, problems[r["name"]], n_starts=s["n_starts"], n_screen=s["n_screen"],
                                 n_verify=s["n_verify"], seed=seed_sequence(root, k), verify=verify,
                                 pool=pool, progress=progress, label=r["name"])
                say(f"  {r['name']:<22} {res.speed_final:7.3f} m/s  {res.status}  N = {res.N}  "
                    f"t_f = {res.horizon:.4f} s")
                results[r["name"]] = res
    sens, sens_skipped = {}, {}
    if study.data["outputs"]["sensitivities"]:
        from ocp.optimal.sensitivity import sensitivities

        for nm, r in results.items():
            if not r.success:
                sens_skipped[nm] = f"the optimum is not verified ({r.status})"
            else:
                say(f"  sensitivities of {nm}")
                try:
                    sens[nm] = sensitivities(ocp, r)
                except ValueError as exc:  # the re-solve failed or moved to another optimum
                    sens_skipped[nm] = str(exc)
            if nm in sens_skipped:
                say(f"  sensitivities of {nm} skipped: {sens_skipped[nm]}")
    ref_speed = None if ref is None else float(ref.sim.cm_speed[-1])
    rows = [] if ref is None else [_reference_row(ref, first.n)]
    for r in rows_in:
        rows.append(_row(r["name"], r.get("kind", "optimal"), results[r["name"]], ref_speed))
    table = pd.DataFrame(rows)
    if ref is not None:
        table = table.rename(columns={"gain_vs_reference_pct": f"gain_vs_{ref.name}_pct"})
    else:
        table = table.drop(columns="gain_vs_reference_pct")
    trajs = {} if ref is None else {ref.name: ref.sim}
    for nm, r in results.items():
        if r.resim is not None:
            trajs[nm] = r.resim
    _write_strikes(study, out, quick, table, results, trajs, sens, sens_skipped, seeds, base, ocp,
                   verify, workers, say)
    return _result(out, table, all(r.success for r in results.values()))


def _write_strikes(study, out, quick, table, results, trajs, sens, sens_skipped, seeds, search, ocp,
                   verify, workers, say):
    from ocp.analysis import energy_flow, induced_accelerations
    from ocp.figures.plotting import overlay_histories, speed_bars, stick_figures_side_by_side, torque_histories

    o = study.data["outputs"]
    ref = study.reference()
    with atomic_output_dir(out) as tmp:
        _common_files(tmp, study, _source(study))
        table.to_csv(tmp / "summary.csv", index=False)
        subs = ["trajectories", "collocation"] + [s for s in ("interaction", "energy", "starts") if o[s]]
        for sub in subs + (["sensitivities"] if sens else []):
            (tmp / sub).mkdir()
        for nm, tr in trajs.items():
            tr.to_dataframe().to_csv(tmp / "trajectories" / f"{nm}.csv", index=False)
            if o["interaction"]:
                induced_accelerations(tr).to_csv(tmp / "interaction" / f"{nm}.csv", index=False)
            if o["energy"]:
                energy_flow(tr).to_csv(tmp / "energy" / f"{nm}.csv", index=False)
        for nm, r in results.items():
            if r.trajectory is not None:
                r.to_dataframe().to_csv(tmp / "collocation" / f"{nm}.csv", index=False)
            if o["starts"] and r.starts is not None:
                r.starts.to_csv(tmp / "starts" / f"{nm}.csv", index=False)
        for nm, df in sens.items():
            df.to_csv(tmp / "sensitivities" / f"{nm}.csv", index=False)
        if o["plots"] and trajs:
            dpi = _dpi(study, quick)
            refname = ref.name if ref is not None else next(iter(trajs))
            _savefig(overlay_histories(trajs, refname, f"{study.name}: time histories"),
                     tmp / "histories.png", dpi)
            _savefig(torque_histories(trajs, refname, f"{study.name}: joint torques"),
                     tmp / "torques.png", dpi)
            _savefig(stick_figures_side_by_side(dict(list(trajs.items())[:8])), tmp / "sticks.png", dpi)
            if ref is not None and len(table) > 1:
                _savefig(speed_bars(list(table["scenario"]), list(table["cm_speed_final"]),
                                    float(ref.sim.cm_speed[-1]), f"{study.name}: distal CM speed at "
                                    "the final time"), tmp / "speed_bars.png", dpi)
        if o["animation"]:
            for nm in trajs:
                _animate(tmp / "trajectories" / f"{nm}.csv", tmp, out, "animations", study.chain, say)
        write_json(tmp / "summary.json", {
            "study": study.name, "kind": study.kind, "quick": quick, "file": study.file,
            "chain": study.chain.to_dict(), "workers": workers,
            "search": search, "seeds": seeds, "verification": dataclasses.asdict(verify),
            "solver": ocp.solver_settings.to_dict(), "mesh": {k: v for k, v in ocp.config().items()
                                                              if k != "actuators"},
            "reference": None if ref is None else {"name": ref.name, "t_ref_s": ref.t_ref,
                                                   "hand_m": list(ref.hand)},
            "results": {nm: {"problem": r.problem, "status": r.status, "message": r.message,
                             "speed_final": r.speed_final, "verification": r.verification,
                             "search": r.search, "settings": r.settings} for nm, r in results.items()},
            "sensitivities": None if not o["sensitivities"] else {
                "computed": {nm: {"file": f"sensitivities/{nm}.csv", "of": df.attrs.get("of"),
                                  "optimum": df.attrs.get("optimum")} for nm, df in sens.items()},
                "skipped": sens_skipped},
            "versions": versions()})
        _strikes_report(tmp / "report.md", study, table, search, quick, verify, results, sens,
                        sens_skipped)


def _at_bound_notes(results) -> list[str]:
    """Strikes with a free final time that ended at one of its bounds (the optimum is the
    bound's: widening it would change the answer)."""
    notes = []
    for nm, r in results.items():
        h = r.problem.horizon
        if isinstance(h, tuple) and r.success:
            for side, b in (("lower", h[0]), ("upper", h[1])):
                if abs(r.horizon - b) <= 1e-6 * max(1.0, abs(b)):
                    notes.append(f"`{nm}`: the free final time ended at its {side} bound, {b:.4f} s: "
                                 f"the optimum is limited by the bound (horizon_s = [{h[0]:.4g}, "
                                 f"{h[1]:.4g}] s); widen it to see whether the strike is better "
                                 "beyond.")
    return notes


def _sensitivity_lines(sens, skipped, top=5) -> list[str]:
    L = ["", "## Sensitivities", "",
         "Elasticity: % change of the optimum's objective per % change of the parameter, from "
         "IPOPT's multipliers (envelope theorem, docs/sensitivities.md); every parameter in "
         "`sensitivities/<name>.csv` (columns `parameter`, `value`, `unit`, `derivative`, "
         "`elasticity`, ...)."]
    for nm, df in sens.items():
        of = df.attrs.get("of", "speed_final")
        d = df.assign(_a=df["elasticity"].abs()).sort_values("_a", ascending=False).head(top)
        L += ["", f"`{nm}` (of `{of}`), the {len(d)} largest of {len(df)}:", "",
              "| parameter | value | unit | derivative (per unit) | elasticity |", "|---|---|---|---|---|"]
        L += [f"| {r['parameter']} | {r['value']:.4g} | {r['unit']} | {r['derivative']:.4g} | "
              f"{r['elasticity']:+.3f} |" for _, r in d.iterrows()]
    if skipped:
        L += ["", "Skipped (no sensitivities written): "
              + "; ".join(f"`{nm}`: {why}" for nm, why in skipped.items())]
    return L


def _strikes_report(path, study, table, search, quick, verify, results=None, sens=None, skipped=None):
    gain = next((c for c in table.columns if c.startswith("gain_vs_")), None)
    L = [f"# {study.name}", ""]
    if quick:
        L += ["**Quick mode**: few starts and a coarse mesh; numbers are a smoke test, not results.", ""]
    if study.data["study"].get("description"):
        L += [study.data["study"]["description"], ""]
    ref = study.reference()
    L += [f"Chain: {study.chain.n} segments ({', '.join(s.name for s in study.chain.segments)}), "
          f"{study.chain.total_mass:.3g} kg. Search: {search['n_starts']} seeded starts on a "
          f"{search['N']}-interval {search['roots'].capitalize()}-{search['degree']} mesh "
          f"({search['n_screen']} screened profiles); the best {search['n_verify']} optima verified by "
          f"CVODES re-simulation (tolerance {100 * verify.tol:g} %, mesh refined up to "
          f"N = {verify.max_N}); seed {study.seed()}."]
    if ref is not None:
        L += [f"Reference strike `{ref.name}`: constant torques, first `{study.data['reference']['event']}` "
              f"event at T_ref = {ref.t_ref:.6f} s."]
    L += ["", "| strike | kind | objective | final time (s) | objective's final speed (m/s) | distal CM "
          "speed (m/s) | hand speed (m/s) |" + (" gain vs reference |" if gain else "")
          + " status | re-sim error | mesh N | starts converged |",
          "|---|---|---|---|---|---|---|" + ("---|" if gain else "") + "---|---|---|---|"]
    for _, r in table.iterrows():
        L.append(f"| {r['scenario']} | {r['kind']} | {r['objective']} | {r['horizon_s']:.4f} | "
                 f"{r['speed_final']:.3f} | {r['cm_speed_final']:.3f} | {r['hand_speed_final']:.3f} |"
                 + (f" {r[gain]:+.1f} % |" if gain else "")
                 + f" {r['status']} | {r['resim_rel_error']:.1e} | {r['mesh_intervals']} | "
                 f"{r['starts_converged']}/{r['starts']} |")
    bad = table[(table["kind"] != "reference") & ~table["success"].astype(bool)]
    L += ["", "Every optimum is verified." if bad.empty else
          "NOT VERIFIED: " + "; ".join(f"{r['scenario']} ({r['status']}: {r['message']})"
                                       for _, r in bad.iterrows())]
    notes = _at_bound_notes(results or {})
    if notes:
        L += [""] + [f"Note: {n}" for n in notes]
    o = study.data["outputs"]
    if o["sensitivities"]:
        L += _sensitivity_lines(sens or {}, skipped or {})
    L += ["", "## Files", "",
          "- `summary.csv`: one row per strike (columns: docs/cli.md)",
          "- `trajectories/<name>.csv`: the CVODES re-simulation of each optimum (trajectory columns, "
          "docs/outputs.md); `collocation/<name>.csv`: the collocation solution",
          "- `starts/`, `interaction/`, `energy/`: the starts of each search, induced accelerations, "
          "energy flow", "- `summary.json`: settings, seeds, problems, results, versions; "
          "`study.toml`: the resolved study file"]
    if o["sensitivities"] and sens:
        L.append("- `sensitivities/<name>.csv`: derivative and elasticity of each optimum with "
                 "respect to every parameter")
    if o["animation"]:
        L.append("- `animations/<name>.gif`: an animation of each trajectory")
    path.write_text("\n".join(L) + "\n")


def _animate(csv: Path, tmp: Path, out: Path, sub: str, chain, say):
    """Animate ``csv`` into ``tmp/sub``; report the path it will have in ``out``."""
    from ocp.figures.animate import animate

    (tmp / sub).mkdir(exist_ok=True)
    for p in animate(csv, out=tmp / sub, chain=chain, progress=False):
        say(f"  animation {out / sub / Path(p).name}")


def _result(out, table, ok):
    return RunResult(out=Path(out), table=table, all_verified=bool(ok))


# -- sweep ----------------------------------------------------------------------------------
def _run_sweep(study: Study, out: Path, *, quick, workers, executor, scheduler, progress, say):
    from ocp.optimal.strike import VerifyOptions
    from ocp.sweep import Sweep, run_sweep

    sw = study.data["sweep"]
    axes, points = study.sweep_spec()
    if quick:
        axes = None if axes is None else {k: sorted({v[0], v[-1]}, key=v.index) for k, v in axes.items()}
        points = None if points is None else points[:2]
    s = study.search(quick)
    scheduler = scheduler or sw.get("scheduler")
    if executor is None:
        executor = "dask" if scheduler else sw["executor"]
    if scheduler and executor != "dask":
        raise StudyError(f"--scheduler needs the dask executor, got executor {executor!r}")
    workers = workers or sw.get("workers")
    sweep = Sweep(base=study.problem(), axes=axes, points=points, N=s["N"], degree=s["degree"],
                  n_starts=s["n_starts"], n_screen=s["n_screen"], n_verify=s["n_verify"], seed=s["seed"],
                  verify=VerifyOptions(tol=s["verify_tol"], max_N=s["max_N"]),
                  sensitivities=bool(sw["sensitivities"] or study.data["outputs"]["sensitivities"]),
                  continued_starts=sw.get("continued_starts"), chunk_size=sw["chunk_size"])
    n_pts = len(points) if points is not None else int(np.prod([len(v) for v in axes.values()]))
    say(f"  sweep of {n_pts} points, executor {executor}"
        + (f", {workers} workers" if workers else "") + (f", scheduler {scheduler}" if scheduler else ""))
    try:
        table = run_sweep(sweep, out, executor=executor, workers=workers, scheduler=scheduler,
                          progress=progress, plots=study.data["outputs"]["plots"])
    except ValueError as exc:  # the output directory holds another sweep: a usage error
        if not str(exc).startswith("out: "):
            raise                # anything else is not the user's input: a traceback (exit 1)
        raise StudyError(str(exc)) from None
    _write_atomic(out / "study.toml", study.to_toml())
    src = _source(study)
    if src is not None:
        _write_atomic(out / "study_source.toml", src)
    _write_atomic(out / "run.json", json.dumps({
        "study": study.name, "kind": "sweep", "quick": quick, "file": study.file,
        "executor": executor, "workers": workers, "scheduler": scheduler, "search": s,
        "axes": axes, "points": points, "versions": versions()}, indent=2) + "\n")
    ok = bool(table["success"].astype(bool).all()) if "success" in getattr(table, "columns", ()) else True
    _write_atomic(out / "report.md", _sweep_report(study, table, sweep, s, executor, quick))
    return _result(out, table, ok)


def _sweep_report(study, table, sweep, search, executor, quick) -> str:
    names = list(sweep.names)
    ok = table["success"].astype(bool)
    L = [f"# {study.name}: sweep", ""]
    if quick:
        L += ["**Quick mode**: first and last value of each axis, few starts; a smoke test.", ""]
    if study.data["study"].get("description"):
        L += [study.data["study"]["description"], ""]
    L += [f"{len(table)} points over {', '.join(f'`{n}`' for n in names)}; {int(ok.sum())} verified. "
          f"Search: {search['n_starts']} starts on N = {search['N']} (seed {search['seed']}), "
          f"executor {executor}. Computed by this run: {table.attrs.get('computed', 'all')}, "
          f"found on disk: {table.attrs.get('resumed', 0)}.", "",
          "| point | " + " | ".join(names) + " | speed (m/s) | status |",
          "|---|" + "---|" * len(names) + "---|---|"]
    for _, r in table.iterrows():
        L.append(f"| {r['point']} | " + " | ".join(f"{r[n]:g}" for n in names)
                 + f" | {r['speed_final']:.3f} | {r['status']} |")
    L += ["", "## Files", "", "- `sweep.csv`: one row per point (docs/sweeps.md); `points/`, "
          "`trajectories/`: per-point records and trajectories; PNG plots",
          "- `study.toml`: the resolved study file; `run.json`: executor, settings, versions"]
    return "\n".join(L) + "\n"


def _write_atomic(path: Path, text: str):
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
