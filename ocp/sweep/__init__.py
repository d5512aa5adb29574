"""Parameter sweeps: a verified optimum at every point of a grid, resumable and deterministic.

A :class:`Sweep` is a base :class:`~ocp.optimal.problem.StrikeProblem` and the values of some of its
parameters (named as in :mod:`ocp.optimal.parameters`): a grid (the cartesian product of ``axes``)
or an explicit list of ``points``. :func:`run_sweep` finds a verified optimum at every
point and writes one tidy table (``sweep.csv``: one row per point with the parameters,
the optimum, its verification, the search statistics and the whip share), a record and a
trajectory per point, the settings (``sweep.json``) and plots.

How the points are solved (documented in docs/sweeps.md):

* **continuation order**: the points are ordered so that consecutive points are
  neighbours (a grid is traversed in a snake, the last axis fastest; explicit points in
  the order given), and that order is cut into fixed **chunks** of ``chunk_size`` points,
  which are the units of distribution. Neither depends on the executor or the number of
  workers.
* **warm starts**: within a chunk, every point is multi-started with the verified optima
  of its neighbours solved before it in the chunk (up to ``max_warm``) as extra starts,
  plus ``continued_starts`` seeded starts; the first point of a chunk (or one whose
  neighbours failed) gets the full search of ``n_starts`` seeded starts with ``n_screen``
  screened profiles. Point ``i`` always uses the random stream
  ``seed_sequence(seed, i)``.
* **built once per worker**: each worker process builds one :class:`~ocp.optimal.strike.StrikeOCP`
  and re-solves its NLPs for every point of every chunk it gets.
* **records**: each point's record (``points/point_<i>.json``) is written atomically as
  soon as the point is solved, after its trajectory. A warm start only depends on the
  neighbour's mesh, horizon and torques, which the record keeps exactly (JSON round-trips
  floats), so a sweep stopped at any moment and run again computes only the missing points
  and gives the same table as an uninterrupted run.

Executors: ``"serial"`` (this process), ``"local"`` (worker processes, the default) and
``"dask"`` (a ``distributed`` cluster: an existing one at ``scheduler``, or a
``LocalCluster`` of ``workers`` processes). The table is the same, byte for byte,
whatever the executor and the number of workers.

Example::

    from ocp.sweep import Sweep, run_sweep
    sweep = Sweep(base=problem, axes={"tau_max.elbow": [0.0, 5.0, 10.0, 15.0]}, N=40)
    table = run_sweep(sweep, out="sweeps/elbow", executor="local", workers=2)
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import pickle
import secrets
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from ocp.io import StudyError, check_writable, to_json_safe, versions
from ocp.optimal.parameters import parameter_names, parameter_unit, set_parameters
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.results import StrikeResult
from ocp.optimal.search import multistart, seed_sequence
from ocp.optimal.strike import StrikeOCP, VerifyOptions

__all__ = ["Sweep", "run_sweep", "load_sweep", "plot_sweep", "EXECUTORS", "TABLE_COLUMNS"]

#: Executors of :func:`run_sweep`.
EXECUTORS = ("local", "dask", "serial")

#: Columns of ``sweep.csv`` after ``point`` and the parameter columns (units in
#: docs/sweeps.md), before any ``elasticity[<name>]`` columns and ``message``.
TABLE_COLUMNS = (
    "chunk", "status", "success", "speed_final", "speed_resim", "cm_speed_final",
    "hand_speed_final", "horizon_s", "resim_rel_error", "state_rel_dev", "mesh_intervals",
    "iterations", "starts", "starts_converged", "starts_rejected", "distinct_optima",
    "warm_starts", "warm_from", "chosen_start_kind", "whip_share", "distal_transfer_J",
    "distal_energy_gain_J", "rate_limit_active",
)

_RECORD_VERSION = 1
_POLL_S = 0.25


def _integer(value, name: str, lo: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    return int(value)


def _finite(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{what}: expected a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{what}: values must be finite, got {v}")
    return v


def _snake(shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Multi-indices of a grid in an order where consecutive ones are neighbours."""
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    sub = _snake(shape[1:])
    out = []
    for i in range(shape[0]):
        out += [(i,) + s for s in (sub if i % 2 == 0 else sub[::-1])]
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class Sweep:
    """A parameter sweep: a base problem and the parameter values of every point (validated).

    Parameters
    ----------
    base : StrikeProblem
        The problem every point modifies.
    axes : mapping name -> sequence of float, optional
        A grid: the cartesian product of the values of each parameter (names of
        :func:`ocp.optimal.parameters.parameter_names`, values in their units, finite, distinct
        within an axis). Points are numbered in C order (the last axis fastest).
    points : sequence of mapping name -> float, optional
        Or an explicit list of points, each setting the same parameters. Give ``axes`` or
        ``points``.
    N : int
        Mesh intervals of the search (default 40); verification may refine it.
    degree : int
        Collocation degree (default 3, Radau).
    n_starts : int
        Seeded starts of a full search (a point without a verified neighbour).
    n_screen : int
        Profiles screened by forward simulation in a full search (see
        :func:`ocp.optimal.search.multistart`).
    seed : int
        Root of the random streams; point ``i`` uses ``seed_sequence(seed, i)``.
    verify : VerifyOptions, optional
        Verification settings (default :class:`~ocp.optimal.strike.VerifyOptions`).
    sensitivities : bool
        Add ``elasticity[<name>]`` columns (% speed per % parameter) from
        :func:`ocp.optimal.sensitivity.sensitivities` at every verified optimum.
    n_verify : int
        Best distinct candidates verified per point (as :func:`~ocp.optimal.search.multistart`).
    continued_starts : int, optional
        Seeded starts of a point that has verified neighbours' optima as warm starts
        (default ``max(2, n_starts // 4)``; give ``n_starts`` for strongly multimodal
        problems).
    continued_screen : int, optional
        Screened profiles of such a point (default ``n_screen // 4``; 0 when
        ``continued_starts`` is too small for multistart to use screened profiles).
    chunk_size : int
        Points per chunk of the continuation order (default 8): the unit of distribution.
    max_warm : int
        Most neighbours' optima used as warm starts of a point (default 2).
    solver_options : dict, optional
        IPOPT settings of the :class:`~ocp.optimal.strike.StrikeOCP` (see
        :class:`~ocp.optimal.transcription.SolverSettings`).

    Raises
    ------
    ValueError
        On a bad field, naming it and saying what is allowed (an unknown parameter name
        lists the base problem's names; a value the model refuses names the point).
    """

    base: StrikeProblem
    axes: Mapping[str, Sequence[float]] | None = None
    points: Sequence[Mapping[str, float]] | None = None
    N: int = 40
    degree: int = 3
    n_starts: int = 8
    n_screen: int = 200
    seed: int = 0
    verify: VerifyOptions | None = None
    sensitivities: bool = False
    n_verify: int = 4
    continued_starts: int | None = None
    continued_screen: int | None = None
    chunk_size: int = 8
    max_warm: int = 2
    solver_options: dict | None = None

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if not isinstance(self.base, StrikeProblem):
            raise TypeError(f"base: expected an ocp.StrikeProblem, got {type(self.base).__name__}")
        for name, lo in (("N", 1), ("degree", 1), ("n_starts", 1), ("n_screen", 0), ("seed", 0),
                         ("n_verify", 1), ("chunk_size", 1), ("max_warm", 0)):
            set_(name, _integer(getattr(self, name), name, lo))
        cs = max(2, self.n_starts // 4) if self.continued_starts is None else self.continued_starts
        set_("continued_starts", _integer(cs, "continued_starts", 1))
        scr = self.n_screen // 4 if self.continued_screen is None else self.continued_screen
        set_("continued_screen", _integer(scr, "continued_screen", 0))
        if self.verify is not None and not isinstance(self.verify, VerifyOptions):
            raise TypeError(f"verify: expected an ocp.optimal.strike.VerifyOptions or None, got "
                            f"{type(self.verify).__name__}")
        if not isinstance(self.sensitivities, (bool, np.bool_)):
            raise ValueError(f"sensitivities must be True or False, got {self.sensitivities!r}")
        set_("sensitivities", bool(self.sensitivities))
        if self.sensitivities:
            try:
                from ocp.optimal import sensitivity  # noqa: F401
            except ImportError as exc:
                raise ValueError(f"sensitivities=True needs ocp.optimal.sensitivity, which cannot be "
                                 f"imported here ({exc})") from None
        if self.solver_options is not None and not isinstance(self.solver_options, Mapping):
            raise TypeError("solver_options: expected a mapping of IPOPT settings or None")
        known = parameter_names(self.base)
        if (self.axes is None) == (self.points is None):
            raise ValueError("axes, points: give exactly one: axes (a grid, {name: [values]}) or "
                             "points (a list of {name: value})")
        if self.axes is not None:
            names, values, shape = self._grid(known)
        else:
            names, values, shape = self._points(known)
        set_("_names", names)
        set_("_values", values)
        set_("_shape", shape)
        problems = []
        for i, vals in enumerate(values):
            try:
                problems.append(set_parameters(self.base, dict(zip(names, vals))))
            except ValueError as exc:
                where = "axes" if shape is not None else f"points[{i}]"
                raise ValueError(f"{where}: point {i} ({self._describe(vals)}): {exc}") from None
        set_("_problems", tuple(problems))
        self._plan()

    # -- validation helpers --------------------------------------------------------
    def _check_name(self, name, known, where: str) -> str:
        if not isinstance(name, str):
            raise ValueError(f"{where}: parameter names must be strings, got {name!r}")
        if name not in known:
            from ocp.optimal.parameters import _lookup

            try:
                _lookup(self.base, name)
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from None
        return name

    def _grid(self, known):
        if not isinstance(self.axes, Mapping):
            raise ValueError(f"axes: expected a mapping {{name: [values]}}, got {type(self.axes).__name__}")
        if not self.axes:
            raise ValueError("axes: give at least one parameter, {name: [values]}")
        names, vals = [], []
        for name, seq in self.axes.items():
            self._check_name(name, known, "axes")
            if isinstance(seq, (str, bytes)) or np.ndim(seq) != 1:
                raise ValueError(f"axes[{name!r}]: expected a sequence of numbers, got {seq!r}")
            v = tuple(_finite(x, f"axes[{name!r}]") for x in seq)
            if not v:
                raise ValueError(f"axes[{name!r}]: the axis is empty; give at least one value")
            if len(set(v)) != len(v):
                raise ValueError(f"axes[{name!r}]: values must be distinct, got {list(v)}")
            names.append(name)
            vals.append(v)
        shape = tuple(len(v) for v in vals)
        values = tuple(tuple(c) for c in itertools.product(*vals))
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("axes", {n: v for n, v in zip(names, vals)})
        return tuple(names), values, shape

    def _points(self, known):
        pts = self.points
        if isinstance(pts, Mapping) or isinstance(pts, (str, bytes)) or not isinstance(pts, Sequence):
            raise ValueError("points: expected a list of {name: value} mappings")
        if len(pts) == 0:
            raise ValueError("points: the list is empty; give at least one point")
        names = None
        values = []
        for i, p in enumerate(pts):
            if not isinstance(p, Mapping) or not p:
                raise ValueError(f"points[{i}]: expected a non-empty mapping {{name: value}}, got {p!r}")
            keys = tuple(p)
            for k in keys:
                self._check_name(k, known, f"points[{i}]")
            if names is None:
                names = keys
            elif set(keys) != set(names):
                raise ValueError(f"points[{i}]: every point must set the same parameters; "
                                 f"points[0] sets {list(names)}, this one {list(keys)}")
            values.append(tuple(_finite(p[k], f"points[{i}][{k!r}]") for k in names))
        object.__setattr__(self, "points", tuple(dict(zip(names, v)) for v in values))
        return tuple(names), tuple(values), None

    def _describe(self, vals) -> str:
        return ", ".join(f"{n} = {v:g}" for n, v in zip(self._names, vals))

    def _plan(self) -> None:
        """Continuation order, chunks and warm-start neighbours (fixed by the sweep alone)."""
        P = len(self._values)
        if self._shape is not None:
            multi = _snake(self._shape)
            order = [int(np.ravel_multi_index(m, self._shape)) for m in multi]
            pos = {i: m for i, m in zip(order, multi)}
            adjacent = lambda a, b: sum(abs(x - y) for x, y in zip(pos[a], pos[b])) == 1  # noqa: E731
        else:
            order = list(range(P))
            adjacent = lambda a, b: abs(a - b) == 1  # noqa: E731
        n_chunks = -(-P // self.chunk_size)
        chunks = [tuple(int(i) for i in c) for c in np.array_split(np.array(order), n_chunks)]
        warm_from = {}
        for chunk in chunks:
            for k, i in enumerate(chunk):
                earlier = [j for j in reversed(chunk[:k]) if adjacent(i, j)]
                warm_from[i] = tuple(earlier[:self.max_warm])
        object.__setattr__(self, "_order", tuple(order))
        object.__setattr__(self, "_chunks", tuple(chunks))
        object.__setattr__(self, "_warm_from", warm_from)

    # -- views -------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The swept parameters' names, in column order."""
        return self._names

    @property
    def values(self) -> tuple[tuple[float, ...], ...]:
        """Parameter values of every point, in point order."""
        return self._values

    @property
    def shape(self) -> tuple[int, ...] | None:
        """Grid shape (points per axis), or None for explicit points."""
        return self._shape

    @property
    def problems(self) -> tuple[StrikeProblem, ...]:
        """The validated problem of every point."""
        return self._problems

    @property
    def order(self) -> tuple[int, ...]:
        """Point indices in continuation order."""
        return self._order

    @property
    def chunks(self) -> tuple[tuple[int, ...], ...]:
        """The continuation order cut into chunks (the units of distribution)."""
        return self._chunks

    @property
    def warm_from(self) -> dict[int, tuple[int, ...]]:
        """For each point, the neighbours (solved before it in its chunk) whose optima warm-start it."""
        return dict(self._warm_from)

    def __len__(self) -> int:
        return len(self._values)

    def point(self, i: int) -> dict[str, float]:
        """Parameter values of point ``i``."""
        return dict(zip(self._names, self._values[i]))

    def __repr__(self) -> str:
        what = (" x ".join(f"{n}[{len(v)}]" for n, v in self.axes.items()) if self._shape
                else f"{len(self)} points of {', '.join(self._names)}")
        return (f"Sweep({what}; N={self.N}, n_starts={self.n_starts}, continued_starts="
                f"{self.continued_starts}, {len(self._chunks)} chunks)")

    def ocp_config(self) -> dict:
        """Arguments of the :class:`~ocp.optimal.strike.StrikeOCP` every worker builds once."""
        return dict(n_segments=self.base.n, N=self.N, degree=self.degree,
                    solver_options=dict(self.solver_options) if self.solver_options else None,
                    actuators=self.base.actuators)

    def to_dict(self) -> dict:
        """The sweep's settings as plain JSON-able data (what ``sweep.json`` records)."""
        return {
            "base": self.base.to_dict(),
            "parameters": [{"name": n, "unit": parameter_unit(n)} for n in self._names],
            "axes": None if self._shape is None else {n: list(v) for n, v in self.axes.items()},
            "points": None if self._shape is not None else [self.point(i) for i in range(len(self))],
            "N": self.N, "degree": self.degree, "roots": "radau", "n_starts": self.n_starts,
            "n_screen": self.n_screen, "seed": self.seed, "n_verify": self.n_verify,
            "continued_starts": self.continued_starts, "continued_screen": self.continued_screen,
            "chunk_size": self.chunk_size, "max_warm": self.max_warm,
            "verify": dataclasses.asdict(self.verify or VerifyOptions()),
            "sensitivities": self.sensitivities, "solver_options": self.solver_options,
            "continuation_order": list(self._order), "chunks": [list(c) for c in self._chunks],
        }

    def fingerprint(self) -> str:
        """A hash of the settings and the package version: records of another sweep (or of
        another version of the package) are never mixed into this one."""
        from ocp import __version__

        text = json.dumps(to_json_safe({"sweep": self.to_dict(), "ocp": __version__,
                                        "record": _RECORD_VERSION}), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# --------------------------------------------------------------------------------------
# one chunk: runs in a worker (or in this process)
# --------------------------------------------------------------------------------------
_OCPS: dict[bytes, StrikeOCP] = {}


def _worker_ocp(config: dict) -> StrikeOCP:
    """The worker's StrikeOCP for ``config``, built once per process."""
    key = pickle.dumps(config)
    if key not in _OCPS:
        _OCPS[key] = StrikeOCP(**config)
    return _OCPS[key]


def _atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a temporary sibling, fsync, rename)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{threading.get_ident()}.tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _stem(i: int, P: int) -> str:
    return f"point_{i:0{max(4, len(str(P - 1)))}d}"


def _read_record(path: Path, fingerprint: str) -> dict | None:
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and rec.get("fingerprint") == fingerprint else None


def _warm_guess(rec: dict, problem: StrikeProblem) -> StrikeResult:
    """A warm start rebuilt from a neighbour's record: all a warm start depends on is the
    neighbour's torques, horizon and mesh, kept exactly."""
    w = rec["warm"]
    nan = float("nan")
    return StrikeResult(problem=problem, status="verified", message="warm start", converged=True,
                        solver_status="", iterations=0, build_time=0.0, solve_time=0.0, cost=nan,
                        horizon=float(w["horizon_s"]), cm_speed_final=nan, hand_speed_final=nan,
                        speed_final=nan, torques=np.asarray(w["torques"], dtype=float),
                        trajectory=None, N=int(w["N"]), degree=0, roots="radau", control="constant")


def _whip(result: StrikeResult) -> dict:
    from ocp.analysis import energy_budget

    nan = float("nan")
    if result.resim is None:
        return {"whip_share": nan, "distal_transfer_J": nan, "distal_energy_gain_J": nan}
    n = result.problem.n
    b = energy_budget(result.resim)
    if n == 2:
        return {"whip_share": b["transfer_share"], "distal_transfer_J": b["transfer_to_forearm_J"],
                "distal_energy_gain_J": b["forearm_energy_gain_J"]}
    return {"whip_share": b[f"transfer_share_joint{n}"], "distal_transfer_J": b[f"transfer_joint{n}_J"],
            "distal_energy_gain_J": b[f"subchain{n}_energy_gain_J"]}


def _solve_point(ocp: StrikeOCP, task: dict, i: int, params: dict, problem: StrikeProblem,
                 warm_recs: list[tuple[int, dict]]) -> tuple[dict, str | None]:
    s = task["settings"]
    t0 = time.perf_counter()
    warm = [_warm_guess(r, problem) for _, r in warm_recs]
    if warm:
        k, screen = s["continued_starts"], s["continued_screen"]
    else:
        k, screen = s["n_starts"], s["n_screen"]
    if (2 * (k - 1)) // 3 == 0:
        screen = 0  # multistart would screen and use none of them
    verify = VerifyOptions(**s["verify"])
    r = multistart(ocp, problem, n_starts=k, n_screen=screen, seed=seed_sequence(s["seed"], i),
                   warm=warm, n_verify=s["n_verify"], verify=verify)
    v, srch = r.verification, r.search
    nan = float("nan")
    chosen = (str(r.starts["kind"].iloc[srch.chosen_start])
              if srch is not None and srch.chosen_start >= 0 else "")
    if chosen == "warm":  # which neighbour: warm starts follow the generated ones
        chosen = f"warm-from-{warm_recs[srch.chosen_start - (len(r.starts) - len(warm))][0]}"
    row = {"point": i, **params, "chunk": task["chunk"], "status": r.status,
           "success": r.success, "speed_final": r.speed_final,
           "speed_resim": v.speed_resim if v else nan, "cm_speed_final": r.cm_speed_final,
           "hand_speed_final": r.hand_speed_final, "horizon_s": r.horizon,
           "resim_rel_error": v.resim_rel_error if v else nan,
           "state_rel_dev": v.state_rel_dev if v else nan, "mesh_intervals": r.N,
           "iterations": int(r.starts["iterations"].sum()) if r.starts is not None else r.iterations,
           "starts": srch.n_starts if srch else 0,
           "starts_converged": srch.starts_converged if srch else 0,
           "starts_rejected": srch.rejected if srch else 0,
           "distinct_optima": len(srch.distinct_optima) if srch else 0,
           "warm_starts": len(warm), "warm_from": " ".join(str(j) for j, _ in warm_recs),
           "chosen_start_kind": chosen, **_whip(r),
           "rate_limit_active": bool(r.settings.get("rate_limit_active", False))}
    row.update(params)  # a swept result column (horizon_s) keeps the parameter's value exactly
    note = ""
    if task["sensitivities"] and r.success:
        from ocp.optimal.sensitivity import sensitivities

        try:
            sens = sensitivities(ocp, r)
        except (ValueError, RuntimeError) as exc:  # e.g. the re-solve found another optimum
            note = f" [sensitivities not computed: {exc}]"
        else:
            for _, srow in sens.iterrows():
                row[f"elasticity[{srow['parameter']}]"] = float(srow["elasticity"])
    row["message"] = r.message + note
    record = {
        "fingerprint": task["fingerprint"], "point": i, "parameters": params, "row": row,
        "warm": None if not r.success else {"N": int(r.N), "horizon_s": float(r.horizon),
                                           "torques": np.asarray(r.torques).tolist()},
        "search": None if srch is None else srch.to_dict(),
        "starts": None if r.starts is None else json.loads(r.starts.to_json(orient="records")),
        "timing": {"wall_s": time.perf_counter() - t0,
                   "solve_s": float(r.starts["solve_time_s"].sum()) if r.starts is not None else 0.0,
                   "pid": os.getpid()},
    }
    record = json.loads(json.dumps(to_json_safe(record), allow_nan=False))
    traj = None if r.resim is None else r.resim.to_dataframe().to_csv(index=False)
    return record, traj


def _solve_chunk(task: dict, on_point=None) -> list[tuple[dict, str | None]]:
    """Solve the points of one chunk in continuation order; resume from known records.

    Records already known (passed in, or found on disk when the worker shares the output
    directory) are not recomputed; they provide the warm starts of the next points.
    Returns ``(record, trajectory CSV or None)`` per point computed here.
    """
    out = Path(task["out"]) if task["out"] else None
    ocp = _worker_ocp(task["config"])
    done: dict[int, dict] = dict(task["known"])
    new = []
    for i, params, problem, warm_from in task["points"]:
        if i not in done and out is not None:
            rec = _read_record(out / "points" / f"{task['stems'][i]}.json", task["fingerprint"])
            if rec is not None:
                done[i] = rec
        if i in done:
            continue
        warm_recs = [(j, done[j]) for j in warm_from if j in done and done[j].get("warm")]
        rec, traj = _solve_point(ocp, task, i, params, problem, warm_recs)
        if out is not None:  # trajectory first: the record says the point is complete
            if traj is not None:
                _atomic_write(out / "trajectories" / f"{task['stems'][i]}.csv", traj)
            _atomic_write(out / "points" / f"{task['stems'][i]}.json", json.dumps(rec, indent=1))
        done[i] = rec
        new.append((rec, traj))
        if on_point is not None:
            on_point(rec)
    return new


#: Seconds between two checks, in a local worker, that the process which started it is alive.
_PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Stop this worker process as soon as ``parent`` (the sweep's process) is gone.

    A parent killed by SIGKILL cannot stop its workers, and a ``ProcessPoolExecutor``
    worker then waits for work forever (an orphan holding memory and a core's worth of
    solves). On Linux the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``);
    everywhere a daemon thread also polls the parent's pid every ``_PARENT_POLL_S`` s. The
    worker's files are written atomically, so stopping it at any moment loses only the point
    it was solving.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(_PARENT_POLL_S)

    if os.getppid() != parent:  # died before the death signal was set
        os._exit(1)
    threading.Thread(target=watch, name="ocp-sweep-parent-watch", daemon=True).start()


def _init_local_worker(parent: int | None = None):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler: just stop
    if parent is not None:
        _exit_with_parent(parent)


# --------------------------------------------------------------------------------------
# running a sweep
# --------------------------------------------------------------------------------------
class _Log:
    """One line per point on stderr (silent when disabled)."""

    def __init__(self, sweep: Sweep, enabled: bool):
        self.sweep, self.enabled, self.t0, self.k = sweep, enabled, time.perf_counter(), 0

    def say(self, text: str):
        if self.enabled:
            sys.stderr.write(f"sweep: {text}\n")
            sys.stderr.flush()

    def point(self, rec: dict, total: int):
        self.k += 1
        if not self.enabled:
            return
        r = rec["row"]
        speed = r["speed_final"]
        sp = "nan" if speed is None else f"{speed:.3f}"
        sys.stderr.write(f"  [{self.k}/{total}] point {rec['point']:>3} "
                         f"{self.sweep._describe(self.sweep.values[rec['point']])}: {sp} m/s "
                         f"{r['status']} ({r['chosen_start_kind'] or 'no start'}, "
                         f"{r['starts']} starts)  {time.perf_counter() - self.t0:6.1f} s\n")
        sys.stderr.flush()


def _prepare_out(sweep: Sweep, out) -> Path:
    out = check_writable(out)
    fp = sweep.fingerprint()
    meta = out / "sweep.json"
    if out.exists():
        if meta.exists():
            try:
                there = json.loads(meta.read_text())
            except ValueError:
                there = {}
            there = there if isinstance(there, dict) else {}
            old = there.get("fingerprint")
            if old != fp:
                raise ValueError(f"out: {out} holds another sweep ({_differences(sweep, there)}); "
                                 "choose another directory, or remove it to start this sweep there")
        elif any(p for p in out.iterdir() if not p.name.startswith(".")):
            raise ValueError(f"out: {out} exists and is not a sweep directory (no sweep.json); "
                             "choose a new or empty directory")
    for sub in ("", "points", "trajectories"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    for d in (out / "points", out / "trajectories"):  # leftovers of a killed run
        for p in d.glob(".*.tmp"):
            p.unlink(missing_ok=True)
    return out


def _differences(sweep: Sweep, there: dict, most: int = 4) -> str:
    """What makes the sweep recorded in a ``sweep.json`` (``there``) another sweep, in words."""
    from ocp import __version__

    mine = json.loads(json.dumps(to_json_safe(sweep.to_dict())))
    theirs = there.get("sweep")
    if not isinstance(theirs, dict):
        return "its sweep.json is not readable"
    found = []

    def walk(a, b, path):
        if isinstance(a, dict) and isinstance(b, dict):
            for k in list(dict.fromkeys([*b, *a])):
                walk(a.get(k), b.get(k), f"{path}.{k}" if path else str(k))
        elif a != b:
            found.append((path, a, b))

    walk(mine, theirs, "")
    skip = {"continuation_order", "chunks"}  # follow from axes, points and chunk_size
    found = [f for f in found if f[0] not in skip]

    def short(v):
        text = json.dumps(v)
        return text if len(text) <= 40 else text[:37] + "..."

    words = [f"{path} = {short(b)} there, {short(a)} in this sweep" for path, a, b in found[:most]]
    if len(found) > most:
        words.append(f"and {len(found) - most} more differences")
    if there.get("ocp_version") != __version__:
        words.append(f"written by ocp {there.get('ocp_version')}, this is ocp {__version__}")
    return "; ".join(words) or f"settings fingerprint {there.get('fingerprint')}, this sweep's " \
                                f"{sweep.fingerprint()}"


def _load_records(sweep: Sweep, out: Path, stems: dict) -> dict[int, dict]:
    fp = sweep.fingerprint()
    recs = {}
    for i, stem in stems.items():
        rec = _read_record(out / "points" / f"{stem}.json", fp)
        if rec is not None:
            recs[i] = rec
    return recs


def _tasks(sweep: Sweep, out: Path | None, records: dict, stems: dict) -> list[dict]:
    settings = dict(n_starts=sweep.n_starts, n_screen=sweep.n_screen, seed=sweep.seed,
                    n_verify=sweep.n_verify, continued_starts=sweep.continued_starts,
                    continued_screen=sweep.continued_screen,
                    verify=dataclasses.asdict(sweep.verify or VerifyOptions()))
    tasks = []
    for c, chunk in enumerate(sweep.chunks):
        if all(i in records for i in chunk):
            continue
        tasks.append(dict(
            chunk=c, config=sweep.ocp_config(), settings=settings, fingerprint=sweep.fingerprint(),
            sensitivities=sweep.sensitivities, out=None if out is None else str(out),
            stems={i: stems[i] for i in chunk},
            known={i: records[i] for i in chunk if i in records},
            points=[(i, sweep.point(i), sweep.problems[i], sweep.warm_from[i]) for i in chunk]))
    return tasks


def _table(sweep: Sweep, records: dict) -> pd.DataFrame:
    rows = [records[i]["row"] for i in range(len(sweep))]
    # a swept parameter that is also a result column (horizon_s) is one column, the parameter's
    fixed = list(dict.fromkeys(["point", *sweep.names, *TABLE_COLUMNS]))
    extra = []
    for r in rows:
        extra += [k for k in r if k not in fixed and k != "message" and k not in extra]
    table = pd.DataFrame(rows)
    for col in extra:
        if col not in table:
            table[col] = np.nan
    return table[fixed + extra + ["message"]]


def _new_records(out: Path, stems: dict, have: dict, fp: str) -> list[dict]:
    """Records a worker wrote since the last look (progress of the local executors)."""
    names = {f"{s}.json": i for i, s in stems.items() if i not in have}
    found = []
    try:
        listing = os.listdir(out / "points")
    except OSError:
        return found
    for nm in sorted(listing):
        if nm in names:
            rec = _read_record(out / "points" / nm, fp)
            if rec is not None:
                found.append(rec)
    return found


def _run_local(tasks, workers, out, stems, records, log, total, fp):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    ex = ProcessPoolExecutor(min(workers, len(tasks)), mp.get_context(),
                             initializer=_init_local_worker, initargs=(os.getpid(),))
    try:
        futures = [ex.submit(_solve_chunk, t) for t in tasks]
        pending = set(futures)
        while pending:
            time.sleep(_POLL_S)
            for rec in _new_records(out, stems, records, fp):
                records[rec["point"]] = rec
                log.point(rec, total)
            for f in [f for f in pending if f.done()]:
                pending.discard(f)
                try:
                    results = f.result()
                except BrokenProcessPool:
                    raise RuntimeError(
                        f"a worker process of the sweep died; the completed points are kept in "
                        f"{out / 'points'}: run the sweep again to compute the missing ones") from None
                for rec, _ in results:
                    if rec["point"] not in records:
                        records[rec["point"]] = rec
                        log.point(rec, total)
    except BaseException:
        procs = list(getattr(ex, "_processes", {}).values())
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)
        raise
    ex.shutdown(wait=True)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _run_dask(tasks, workers, scheduler, out, stems, records, log, total, fp):
    import logging

    from distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        # the workers ignore Ctrl-C (a terminal sends it to the whole process group): it is
        # this process's to handle, which closes the cluster; the scheduler's HTTP server
        # (started even without a dashboard) on a free port, not on a busy 8787 with a warning
        previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
        if previous is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the spawned workers
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR,
                                   scheduler_kwargs={"dashboard_address": ":0"})
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        client = Client(cluster)
        log.say(f"dask LocalCluster of {workers} worker processes at {cluster.scheduler_address}")
    else:
        client = _dask_connect(Client, scheduler)
    try:
        _check_dask_workers(client, scheduler or cluster.scheduler_address, log, scheduler is not None)
        # do the workers see the output directory? then they write the records themselves
        probe = out / "points" / f".probe-{secrets.token_hex(8)}"
        probe.write_text("")
        try:
            seen = client.run(os.path.exists, str(probe))
        finally:
            probe.unlink(missing_ok=True)
        shared = bool(seen) and all(seen.values())
        if not shared:
            log.say("the workers do not share the output directory: records are written here "
                    "as their chunks finish")
            tasks = [dict(t, out=None) for t in tasks]
        futures = [client.submit(_solve_chunk, t, key=f"ocp-sweep-{fp}-chunk-{t['chunk']}",
                                 pure=False) for t in tasks]
        pending = set(futures)
        alone_since, checked = None, time.monotonic()
        while pending:
            time.sleep(_POLL_S)
            if time.monotonic() - checked > 2.0:  # every worker gone: tasks would wait forever
                checked = time.monotonic()
                if client.nthreads():
                    alone_since = None
                elif alone_since is None:
                    alone_since = checked
                elif checked - alone_since > DASK_NO_WORKER_TIMEOUT_S:
                    raise RuntimeError(
                        f"no Dask worker left at {scheduler or cluster.scheduler_address} for "
                        f"{DASK_NO_WORKER_TIMEOUT_S:g} s (they died or left); the completed "
                        f"points are kept in {out / 'points'}: run the sweep again")
            if shared:
                for rec in _new_records(out, stems, records, fp):
                    records[rec["point"]] = rec
                    log.point(rec, total)
            for f in [f for f in pending if f.done()]:
                pending.discard(f)
                for rec, traj in f.result():
                    i = rec["point"]
                    if not shared:
                        if traj is not None:
                            _atomic_write(out / "trajectories" / f"{stems[i]}.csv", traj)
                        _atomic_write(out / "points" / f"{stems[i]}.json", json.dumps(rec, indent=1))
                    if i not in records:
                        records[i] = rec
                        log.point(rec, total)
    except BaseException:
        for f in locals().get("futures", ()):
            f.cancel()
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


#: Seconds to wait for an existing Dask scheduler to answer, and for it to have a worker.
DASK_CONNECT_TIMEOUT_S = 30.0
#: Seconds a Dask sweep waits, once every usable worker is gone, before giving up.
DASK_NO_WORKER_TIMEOUT_S = 60.0


def _dask_connect(Client, scheduler: str):
    """A client of the scheduler at ``scheduler``, or a one-line :class:`StudyError`."""
    try:
        return Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise StudyError(f"scheduler: cannot connect to the Dask scheduler at {scheduler!r} ({msg}; "
                         f"connections time out after {DASK_CONNECT_TIMEOUT_S:g} s): is it running, "
                         "and is the address tcp://host:port?") from None


def _check_dask_workers(client, address: str, log, existing: bool) -> list[str]:
    """The workers that import this version of ``ocp``; a :class:`StudyError` when none does.

    A worker that cannot import the package cannot even unpickle a task: Dask then closes
    it and reschedules the task elsewhere, so a cluster of such workers only would leave the
    sweep waiting forever. Each worker is asked for ``ocp.__version__`` (by ``eval`` of a
    string: a built-in, which any worker can unpickle). The others are reported; tasks are
    not pinned to the usable workers (Dask's own restarts give a worker a new address).
    """
    from ocp import __version__

    try:
        client.wait_for_workers(1, timeout=DASK_CONNECT_TIMEOUT_S)
    except TimeoutError:
        raise StudyError(f"scheduler: the Dask scheduler at {address} has no worker after "
                         f"{DASK_CONNECT_TIMEOUT_S:g} s; start some (dask worker {address})") from None
    answers = client.run(eval, "__import__('ocp.sweep').__version__", on_error="return")
    usable, bad = [], []
    for worker, answer in sorted(answers.items()):
        if isinstance(answer, BaseException):
            bad.append(f"{worker}: cannot import ocp.sweep ({type(answer).__name__}: {answer})")
        elif answer != __version__:
            bad.append(f"{worker}: ocp {answer}, this process has ocp {__version__}")
        else:
            usable.append(worker)
    if not usable:
        raise StudyError(f"scheduler: no worker of the Dask cluster at {address} can run the sweep: "
                         + "; ".join(bad) + "; install this package (the same version) where the "
                         "workers run")
    if existing or bad:
        log.say(f"dask cluster at {address}: {len(usable)} workers with ocp {__version__}"
                + (f"; {len(bad)} that cannot run the sweep: " + "; ".join(bad) if bad else ""))
    return usable


def run_sweep(sweep: Sweep, out, executor: str = "local", workers: int | None = None,
              scheduler: str | None = None, progress: bool = True, plots: bool = True) -> pd.DataFrame:
    """Solve every point of ``sweep``; write the table, records, trajectories and plots.

    Parameters
    ----------
    sweep : Sweep
    out : str or Path
        Output directory (created; a directory holding this sweep's records is resumed:
        only the missing points are computed). Checked writable before any computing.
    executor : {"local", "dask", "serial"}
        Worker processes on this machine (default), a Dask ``distributed`` cluster, or
        this process alone.
    workers : int, optional
        Worker processes of ``"local"`` or of the Dask ``LocalCluster`` (default the
        machine's cores; never more than there are chunks to compute for ``"local"``).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); needs
        ``executor="dask"``. Workers that do not share ``out``'s file system return their
        records, written here as each chunk finishes.
    progress : bool
        One line per solved point on stderr.
    plots : bool
        Write the PNG plots (speed and whip share against the parameters).

    Returns
    -------
    pandas.DataFrame
        The table of ``sweep.csv``, one row per point in point order; ``attrs`` holds
        ``computed`` and ``resumed`` (points solved by this call and found on disk).

    Raises
    ------
    ValueError
        Bad arguments, or ``out`` holding another sweep or other files.
    ocp.io.StudyError
        ``out`` cannot be written; or, with ``scheduler``, the scheduler does not answer
        within :data:`DASK_CONNECT_TIMEOUT_S` s, has no worker, or none of its workers
        imports this version of ``ocp``.
    RuntimeError
        Dask only: every worker left and none came back within
        :data:`DASK_NO_WORKER_TIMEOUT_S` s (the completed points are kept).
    KeyboardInterrupt
        On Ctrl-C, after stopping the workers; the completed points are kept.
    """
    if not isinstance(sweep, Sweep):
        raise TypeError(f"sweep: expected an ocp.sweep.Sweep, got {type(sweep).__name__}")
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if workers is not None:
        workers = _integer(workers, "workers", 1)
    if scheduler is not None:
        if executor != "dask":
            raise ValueError(f"scheduler: an existing Dask scheduler needs executor='dask', "
                             f"got executor={executor!r}")
        if not isinstance(scheduler, str) or not scheduler:
            raise ValueError(f"scheduler: expected an address such as 'tcp://host:8786', got "
                             f"{scheduler!r}")
        if workers is not None:
            raise ValueError("workers: an existing Dask cluster has its own workers; give "
                             "scheduler or workers, not both")
    out = _prepare_out(sweep, out)
    fp = sweep.fingerprint()
    P = len(sweep)
    stems = {i: _stem(i, P) for i in range(P)}
    from ocp import __version__

    meta = {"fingerprint": fp, "sweep": sweep.to_dict(), "versions": _versions(),
            "ocp_version": __version__, "points": P}
    _atomic_write(out / "sweep.json", json.dumps(to_json_safe(meta), indent=2, allow_nan=False) + "\n")
    records = _load_records(sweep, out, stems)
    resumed = len(records)
    log = _Log(sweep, progress)
    tasks = _tasks(sweep, out, records, stems)
    n_workers = workers or os.cpu_count() or 1
    todo = P - resumed
    log.say(f"{P} points in {len(sweep.chunks)} chunks" + (f"; {resumed} found in {out}, "
            f"{todo} to compute" if resumed else "") + (f"; {executor} executor" if todo else ""))
    t0 = time.perf_counter()
    if tasks:
        if executor == "serial":
            def on_point(rec):
                records[rec["point"]] = rec
                log.point(rec, todo)

            for t in tasks:
                _solve_chunk(t, on_point)
        elif executor == "local":
            _run_local(tasks, n_workers, out, stems, records, log, todo, fp)
        else:
            _run_dask(tasks, n_workers, scheduler, out, stems, records, log, todo, fp)
    wall = time.perf_counter() - t0
    records.update(_load_records(sweep, out, stems))  # anything written by a retried task
    missing = [i for i in range(P) if i not in records]
    if missing:
        raise RuntimeError(f"points {missing} have no record after the run; run the sweep again")
    table = _table(sweep, records)
    _atomic_write(out / "sweep.csv", table.to_csv(index=False))
    if plots:
        plot_sweep(table, sweep, out)
    meta["run"] = {"executor": executor, "workers": None if executor == "serial" else
                   (n_workers if scheduler is None else "cluster"), "scheduler": scheduler,
                   "computed": P - resumed, "resumed": resumed, "wall_time_s": wall,
                   "point_wall_time_s": {str(i): records[i]["timing"]["wall_s"] for i in range(P)}}
    _atomic_write(out / "sweep.json", json.dumps(to_json_safe(meta), indent=2, allow_nan=False) + "\n")
    verified = int(table["success"].sum())
    log.say(f"{verified}/{P} points verified; {P - resumed} computed in {wall:.1f} s -> "
            f"{out / 'sweep.csv'}")
    table.attrs.update(computed=P - resumed, resumed=resumed, wall_time_s=wall)
    return table


def _versions() -> dict:
    v = versions()
    from importlib import metadata

    for pkg in ("dask", "distributed"):
        try:
            v[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return v


def load_sweep(out) -> pd.DataFrame:
    """The table of a finished sweep directory (``sweep.csv``), with the settings from
    ``sweep.json`` in ``attrs["sweep"]``."""
    out = Path(out)
    if not (out / "sweep.csv").exists():
        raise ValueError(f"out: {out} has no sweep.csv (not a finished sweep directory)")
    table = pd.read_csv(out / "sweep.csv")
    meta = json.loads((out / "sweep.json").read_text()) if (out / "sweep.json").exists() else {}
    table.attrs["sweep"] = meta.get("sweep", {})
    return table


# --------------------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------------------
_QUANTITIES = (("speed_final", "optimal speed (m/s)", "speed",
                "optimal speed (objective's final speed)"),
               ("whip_share", "whip share (1)", "whip_share",
                "whip share: energy through the distal joint / distal segment's gain"))


def _label(name: str) -> str:
    unit = parameter_unit(name)
    return f"{name} ({'dimensionless' if unit == '1' else unit})"


def plot_sweep(table: pd.DataFrame, sweep: Sweep, out) -> list[Path]:
    """The optimum and the whip share against the swept parameters, as PNG files in ``out``.

    One swept parameter (or explicit points): line plots against the first parameter
    (``speed.png``, ``whip_share.png``). Two axes: heat maps (``speed.png``,
    ``whip_share.png``) and line plots with one line per value of the second axis
    (``speed_lines.png``, ``whip_share_lines.png``). More axes: line plots against the
    first axis, one line per combination of the others. Points not verified are drawn as
    open markers (line plots) or hatched cells (heat maps).

    Returns
    -------
    list of Path
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = Path(out)
    files = []
    names = list(sweep.names)
    ok = table["success"].astype(bool).to_numpy()

    def save(fig, name):
        FigureCanvasAgg(fig)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        files.append(path)

    def lines(ax, col, ylabel):
        x = names[0]
        others = names[1:]
        groups = [((), table)] if not others else list(table.groupby(others, sort=True))
        for key, g in groups:
            g = g.sort_values(x)
            lab = ", ".join(f"{n} = {v:g}" for n, v in zip(others, np.atleast_1d(key))) or None
            line, = ax.plot(g[x], g[col], "-", lw=1.2, label=lab)
            good = g["success"].astype(bool)
            ax.plot(g[x][good], g[col][good], "o", ms=4, color=line.get_color())
            ax.plot(g[x][~good], g[col][~good], "o", ms=5, mfc="none", color=line.get_color())
        ax.set_xlabel(_label(x))
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if others and len(groups) <= 12:
            ax.legend(fontsize=7)

    for col, ylabel, stem, title in _QUANTITIES:
        if sweep.shape is not None and len(sweep.shape) == 2:
            fig = Figure(figsize=(6.4, 4.8))
            ax = fig.add_subplot()
            a, b = names
            xs, ys = np.asarray(sweep.axes[a]), np.asarray(sweep.axes[b])
            Z = table[col].to_numpy(float).reshape(sweep.shape)  # C order: axis 0 = a
            ia, ib = np.argsort(xs), np.argsort(ys)
            Z = Z[np.ix_(ia, ib)]
            mesh = ax.pcolormesh(_edges(ys[ib]), _edges(xs[ia]), Z, shading="flat", cmap="viridis")
            bad = ~ok.reshape(sweep.shape)[np.ix_(ia, ib)]
            for (r, c) in zip(*np.nonzero(bad)):
                ax.text(ys[ib][c], xs[ia][r], "x", ha="center", va="center", color="w")
            fig.colorbar(mesh, ax=ax, label=ylabel)
            ax.set_xlabel(_label(b))
            ax.set_ylabel(_label(a))
            ax.set_title(f"{title}\n(x: not verified)", fontsize=9)
            save(fig, f"{stem}.png")
            fig = Figure(figsize=(6.4, 4.2))
            ax = fig.add_subplot()
            lines(ax, col, ylabel)
            ax.set_title(title, fontsize=9)
            save(fig, f"{stem}_lines.png")
        else:
            fig = Figure(figsize=(6.4, 4.2))
            ax = fig.add_subplot()
            lines(ax, col, ylabel)
            ax.set_title(f"{title} (open markers: not verified)", fontsize=9)
            save(fig, f"{stem}.png")
    return files


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (midpoints; half a step beyond the ends)."""
    c = np.asarray(centres, float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
