"""Study files: a whole study (model, actuators, task, search, outputs, sweep) in one TOML file.

:func:`load_study` reads a file, checks every table and key against :data:`SCHEMA` and
builds what the study needs (the chain, the actuators, the strike problems, the
reference strike, the sweep's points), so that a file that loads is a file that runs.
Every error is a :class:`StudyFileError` whose message names the file, the table and the
key and says what is allowed; unknown tables and keys are errors.

Units are in the key names (``_m``, ``_kg``, ``_kgm2``, ``_s``, ``_Nm``, ``_m_s``) or stated
in :data:`SCHEMA`. Angles are given in **degrees** (``..._deg``, ``..._deg_s``) or in
**radians** (``..._rad``, ``..._rad_s``), never both for one setting; the library itself
takes radians, and degrees are converted with :func:`numpy.radians`.

Example::

    from ocp.studyfile import load_study
    study = load_study("examples/free_vs_optimal.toml")
    study.kind, list(study.problems())           # "scenarios", scenario names
    print(study.to_toml())                       # the resolved file, every default filled in

The schema is documented in docs/study_files.md.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["load_study", "loads_study", "Study", "StudyFileError", "SCHEMA", "KINDS",
           "QUICK_SEARCH", "TABLES_OF_KIND", "dump_toml", "Reference"]

#: Study kinds: a forward simulation, one optimal strike, several named strikes solved
#: with continuation, a parameter sweep.
KINDS = ("forward", "optimal", "scenarios", "sweep")

#: Tables each kind accepts (``study`` and ``model`` are required by all).
TABLES_OF_KIND = {
    "forward": ("study", "model", "simulation", "outputs"),
    "optimal": ("study", "model", "actuators", "task", "search", "outputs", "reference"),
    "scenarios": ("study", "model", "actuators", "task", "search", "outputs", "reference",
                  "scenarios"),
    "sweep": ("study", "model", "actuators", "task", "search", "outputs", "reference", "sweep"),
}
_REQUIRED_TABLES = {"forward": ("simulation",), "optimal": ("actuators", "task"),
                    "scenarios": ("actuators", "task", "scenarios"),
                    "sweep": ("actuators", "task", "sweep")}

#: Search settings of ``--quick`` (a smoke run) when ``[search.quick]`` does not set them:
#: each is the smaller of the file's value and this one; ``down_pass`` is off.
QUICK_SEARCH = {"N": 30, "n_starts": 3, "n_screen": 20, "n_verify": 1, "max_N": 60}


class StudyFileError(ValueError):
    """A study file that cannot be run: the message names the file, the table and the key."""


class _Bad(Exception):
    """Raised by a key's checker; the table walker adds where."""


REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One key of a table: its checker, unit, default and meaning (for the docs)."""

    check: Callable[[Any], Any]
    unit: str
    doc: str
    default: Any = None  # None: optional, absent; REQUIRED: must be given
    fill: bool = True  # False: the default is filled in only where the key applies


# -- checkers -----------------------------------------------------------------------------
def _isnum(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _num(lo=None, hi=None, *, integer=False, lo_open=False, finite=True):
    def check(v):
        if integer:
            if isinstance(v, bool) or not isinstance(v, int):
                raise _Bad(f"expected an integer, got {v!r}")
        elif not _isnum(v):
            raise _Bad(f"expected a number, got {v!r}")
        if finite and not math.isfinite(v):
            raise _Bad(f"expected a finite number, got {v!r}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise _Bad(f"must be {'>' if lo_open else '>='} {lo}, got {v!r}")
        if hi is not None and v > hi:
            raise _Bad(f"must be <= {hi}, got {v!r}")
        return v
    return check


def _bool(v):
    if not isinstance(v, bool):
        raise _Bad(f"expected true or false, got {v!r}")
    return v


def _str(v):
    if not isinstance(v, str) or not v.strip():
        raise _Bad(f"expected a non-empty string, got {v!r}")
    return v


def _name(v):
    _str(v)
    if not re.fullmatch(r"[A-Za-z0-9_.+-]+", v):
        raise _Bad(f"expected a name of letters, digits and _ . + - (it names files), got {v!r}")
    return v


def _choice(*options):
    def check(v):
        if v not in options:
            raise _Bad(f"must be one of {list(options)}, got {v!r}")
        return v
    return check


def _nums(length=None, *, lo=None, finite=True):
    def check(v):
        if not isinstance(v, list) or not all(_isnum(x) for x in v):
            raise _Bad(f"expected a list of numbers, got {v!r}")
        if length is not None and len(v) != length:
            raise _Bad(f"expected {length} numbers, got {len(v)}")
        if not v:
            raise _Bad("expected at least one number, got an empty list")
        for x in v:
            if finite and not math.isfinite(x):
                raise _Bad(f"values must be finite, got {v!r}")
            if lo is not None and x < lo:
                raise _Bad(f"values must be >= {lo}, got {v!r}")
        return v
    return check


def _pair(v, what="[lo, hi]", finite=False):
    if not isinstance(v, list) or len(v) != 2 or not all(_isnum(x) for x in v):
        raise _Bad(f"expected {what}: two numbers, got {v!r}")
    if any(math.isnan(x) for x in v) or (finite and not all(math.isfinite(x) for x in v)):
        raise _Bad(f"expected {what} with {'finite' if finite else 'non-NaN'} values, got {v!r}")
    if v[0] > v[1]:
        raise _Bad(f"expected lo <= hi, got {v!r}")
    return v


def _num_or_pair(lo_open=0.0):
    def check(v):
        if _isnum(v):
            return _num(lo_open, lo_open=True)(v)
        _pair(v, "a number or [lo, hi]", finite=True)
        if v[0] <= lo_open:
            raise _Bad(f"must be > {lo_open}, got {v!r}")
        return v
    return check


def _joint_table(finite=False):
    """``[lo, hi]`` (the distal joint) or a table ``{joint = [lo, hi]}``."""
    def check(v):
        if isinstance(v, list):
            return _pair(v, finite=finite)
        if not isinstance(v, dict) or not v:
            raise _Bad(f"expected [lo, hi] (the distal joint) or a table {{joint = [lo, hi]}}, "
                       f"got {v!r}")
        for k, b in v.items():
            try:
                _pair(b, finite=finite)
            except _Bad as exc:
                raise _Bad(f"{k}: {exc}") from None
        return v
    return check


def _bounds_table(v):
    if not isinstance(v, dict) or not v:
        raise _Bad(f"expected a table {{angle = [lo, hi]}} (use -inf / inf for no bound), got {v!r}")
    for k, b in v.items():
        try:
            _pair(b)
        except _Bad as exc:
            raise _Bad(f"{k}: {exc}") from None
    return v


def _torques(v):
    """Ideal torque limits: a list (proximal first) or a table joint -> N m."""
    if isinstance(v, list):
        return _nums(lo=0.0)(v)
    if isinstance(v, dict) and v and all(_isnum(x) for x in v.values()):
        for k, x in v.items():
            if not math.isfinite(x) or x < 0:
                raise _Bad(f"{k}: torque limits must be finite and >= 0 N m, got {x!r}")
        return v
    raise _Bad(f"expected a list of torque limits (N m, proximal joint first) or a table "
               f"{{shoulder = ..., elbow = ...}}, got {v!r}")


def _num_table(lo=None, lo_open=False):
    def check(v):
        if not isinstance(v, dict) or not v:
            raise _Bad(f"expected a table of name = number, got {v!r}")
        for k, x in v.items():
            try:
                _num(lo, lo_open=lo_open)(x)
            except _Bad as exc:
                raise _Bad(f"{k}: {exc}") from None
        return v
    return check


def _strs(v):
    if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
        raise _Bad(f"expected a list of names, got {v!r}")
    return v


def _distance(v):
    if v == "end":
        return v
    return _num(0.0)(v)


def _segment_ref(v):
    if isinstance(v, str) and v:
        return v
    return _num(0, integer=True)(v)


def _hand_target(v):
    if v == "reference":
        return v
    if not isinstance(v, list) or len(v) != 2 or not all(_isnum(x) and math.isfinite(x) for x in v):
        raise _Bad(f"expected [x, y] in m or \"reference\" (the reference strike's hand at its "
                   f"event), got {v!r}")
    return v


def _rom(v):
    if v == "human":
        return v
    return _joint_table()(v)


# -- the schema -----------------------------------------------------------------------------
_ANGLE_DOC = "; give the _deg or the _rad form, not both"
_TASK = {
    "objective": Key(_choice("cm_speed", "hand_speed", "point_speed", "min_time", "min_effort"), "-",
                     "what is optimised: the final speed of the distal CM, the hand or a point "
                     "mass (or its component along direction), the final time, the effort",
                     "cm_speed"),
    "horizon_s": Key(_num_or_pair(), "s", "fixed final time, or [lo, hi] for a free final time; "
                     "give this or horizon_ref"),
    "horizon_ref": Key(_num_or_pair(), "x T_ref", "final time as multiples of the reference strike's "
                       "event instant T_ref ([reference] table): 1.0 is T_ref, [0.5, 1.5] a free final "
                       "time in 0.5-1.5 T_ref; give this or horizon_s"),
    "point": Key(_str, "-", "name of a point mass whose speed point_speed maximises or "
                 "final_speed_m_s constrains"),
    "direction": Key(_nums(2), "-", "[x, y]: maximise the velocity component along it "
                     "(normalised) instead of the speed"),
    "final_speed_m_s": Key(_num(), "m/s", "lower bound on the final speed of point (hand by default), "
                           "or on its component along direction"),
    "q0_deg": Key(_nums(), "deg", "initial absolute segment angles from the horizontal, proximal "
                  "first (default 45 deg, then 0)" + _ANGLE_DOC),
    "q0_rad": Key(_nums(), "rad", "as q0_deg, in radians"),
    "qd0_deg_s": Key(_nums(), "deg/s", "initial angular velocities (default at rest)" + _ANGLE_DOC),
    "qd0_rad_s": Key(_nums(), "rad/s", "as qd0_deg_s, in rad/s"),
    "rom_deg": Key(_rom, "deg", "ranges of motion of joint angles along the path (0 = straight, "
                   "> 0 flexed): [lo, hi] for the distal joint, a table {elbow = [lo, hi], wrist = "
                   "[lo, hi]}, or \"human\" (ocp.model.human_rom: elbow 0-150 deg, wrist -70-80 deg)"
                   + _ANGLE_DOC),
    "rom_rad": Key(_rom, "rad", "as rom_deg, in radians"),
    "terminal_bounds_deg": Key(_bounds_table, "deg", "bounds at the final time on segment angles "
                               "(alpha, beta, q1...) or joint angles (shoulder, elbow, wrist), "
                               "{name = [lo, hi]}, -inf / inf for no bound" + _ANGLE_DOC),
    "terminal_bounds_rad": Key(_bounds_table, "rad", "as terminal_bounds_deg, in radians"),
    "straight": Key(_bool, "-", "distal joint straight at the final time", False),
    "hand_target_m": Key(_hand_target, "m", "[x, y]: the hand there at the final time; \"reference\": "
                         "at the reference strike's hand position at its event instant"),
    "regularisation": Key(_num(0.0), "(N m)^-2", "weight of squared control differences between "
                          "mesh intervals", 0.0),
    "rate_limit_rad_s": Key(_num(0.0, lo_open=True), "rad/s", "bound on every segment's angular "
                            "velocity", 400.0),
}
_ACTUATORS = {
    "tau_max_Nm": Key(_torques, "N m", "ideal joint-torque limits abs(tau_j) <= tau_max_j: a list "
                      "(proximal first) or {shoulder = ..., elbow = ..., wrist = ...}; 0 keeps a "
                      "joint free. Give this or preset"),
    "preset": Key(_choice("default"), "-", "\"default\": muscle-like actuators of "
                  "ocp.actuators.default_arm_actuators (Hill-type flexors and extensors, activation "
                  "dynamics) for every joint of the chain"),
    "sex": Key(_choice("male", "female"), "-", "which parameter set of the preset", "male", fill=False),
    "forearm": Key(_choice("supinated", "pronated"), "-", "the wrist's sign convention of the preset",
                   "supinated", fill=False),
    "activation": Key(_choice("dynamics", "direct"), "-", "\"dynamics\": excitations are the controls, "
                      "activations follow first-order dynamics; \"direct\": activations are the "
                      "controls", "dynamics", fill=False),
    "ideal_Nm": Key(_num_table(0.0), "N m", "joints of the preset driven by a symmetric ideal torque "
                    "instead, {shoulder = 30.0}"),
    "params": Key(_num_table(), "per parameter", "actuator parameters by name "
                  "(ArmActuators.param_names, <joint>.<direction>.<field>, e.g. "
                  "\"elbow.extension.tau_iso\" = 105.0 N m)"),
    "strength": Key(_num_table(0.0, lo_open=True), "-", "factor on both directions' isometric "
                    "torque of a joint, {elbow = 1.5} (applied after params)"),
    "a0": Key(_nums(lo=0.0), "-", "initial activations, one per activation state (default relaxed)"),
}
_SEARCH = {
    "N": Key(_num(1, integer=True), "-", "mesh intervals of the search", 40),
    "degree": Key(_num(1, 9, integer=True), "-", "collocation degree", 3),
    "roots": Key(_choice("radau", "legendre"), "-", "collocation roots", "radau"),
    "n_starts": Key(_num(1, integer=True), "-", "seeded starts per problem", 8),
    "n_screen": Key(_num(0, integer=True), "-", "profiles screened by forward simulation "
                    "(0: none)", 200),
    "n_verify": Key(_num(1, integer=True), "-", "best distinct optima verified by re-simulation", 4),
    "seed": Key(_num(0, integer=True), "-", "root of the random streams (default the [study] seed)"),
    "max_N": Key(_num(1, integer=True), "-", "finest mesh the verification's refinement may reach", 400),
    "verify_tol": Key(_num(0.0, 1.0, lo_open=True), "-", "relative tolerance of the verification "
                      "(objective and states)", 0.01),
    "down_pass": Key(_bool, "-", "scenarios: continuation down as well as up (re-solve each problem "
                     "from the next larger one's optimum)", True),
    "workers": Key(_num(1, integer=True), "-", "processes solving the starts in parallel "
                   "(overridden by --workers; default the machine's cores, at most the number of "
                   "starts; the result is the same)"),
}


def _nofill(keys: dict) -> dict:
    """The same keys, their defaults not filled in (overrides: absent means inherited)."""
    return {k: dataclasses.replace(v, fill=False) for k, v in keys.items()}


_SEARCH_QUICK = _nofill({k: v for k, v in _SEARCH.items() if k not in ("seed", "workers")})

SCHEMA: dict[str, dict[str, Key]] = {
    "study": {
        "name": Key(_name, "-", "the study's name (labels, the default output directory "
                    "results/<name>/)", REQUIRED),
        "kind": Key(_choice(*KINDS), "-", "forward: one forward simulation; optimal: one optimal "
                    "strike; scenarios: several named strikes with continuation; sweep: a "
                    "parameter sweep", REQUIRED),
        "description": Key(_str, "-", "free text, copied into the report"),
        "seed": Key(_num(0, integer=True), "-", "root seed of the study's random streams", 0),
    },
    "model": {
        "preset": Key(_choice("paper", "de_leva"), "-", "\"paper\": the paper's Table 1 arm; "
                      "\"de_leva\": a human arm (de Leva 1996) scaled by body mass and height. "
                      "Give this or [[model.segments]]"),
        "sex": Key(_choice("male", "female"), "-", "de_leva: which column of de Leva's table", "male",
                   fill=False),
        "body_mass_kg": Key(_num(0.0, lo_open=True), "kg", "de_leva: whole-body mass (default the "
                            "reference subject's, 73.0 / 61.9 kg)"),
        "height_m": Key(_num(0.0, 3.0, lo_open=True), "m", "de_leva: stature (default 1.741 / "
                        "1.735 m)"),
        "n_segments": Key(_choice(2, 3), "-", "de_leva: 2 (forearm and hand as one) or 3 segments", 2,
                          fill=False),
        "g_m_s2": Key(_num(0.0), "m/s^2", "gravitational acceleration", 9.81),
        "coordinates": Key(_strs, "-", "explicit segments: names of the segment angles (default "
                           "alpha, beta for two segments, q1...qn otherwise)"),
    },
    "model.segments": {
        "name": Key(_name, "-", "segment name (used by parameter names, chain.<name>.mass_kg)",
                    REQUIRED),
        "length_m": Key(_num(0.0, lo_open=True), "m", "proximal to distal joint", REQUIRED),
        "mass_kg": Key(_num(0.0, lo_open=True), "kg", "segment mass", REQUIRED),
        "com_m": Key(_num(0.0), "m", "CM distance from the proximal joint (default mid-segment)"),
        "inertia_kgm2": Key(_num(0.0), "kg m^2", "moment of inertia about the CM", REQUIRED),
    },
    "model.point_masses": {
        "name": Key(_name, "-", "unique name (e.g. ball; task.point refers to it)", REQUIRED),
        "segment": Key(_segment_ref, "-", "the segment carrying it: a segment name or a 0-based "
                       "index, proximal first", REQUIRED),
        "distance_m": Key(_distance, "m", "distance from the segment's proximal joint, or \"end\" "
                          "(its distal end, e.g. a ball in the hand)", REQUIRED),
        "mass_kg": Key(_num(0.0, lo_open=True), "kg", "mass", REQUIRED),
    },
    "actuators": _ACTUATORS,
    "task": _TASK,
    "search": _SEARCH,
    "search.quick": _SEARCH_QUICK,
    "simulation": {
        "torque_Nm": Key(_nums(), "N m", "constant torques, one per segment, in convention",
                         REQUIRED),
        "convention": Key(_choice("joint", "segment"), "-", "\"joint\": joint torques (shoulder, "
                          "elbow, ...); \"segment\": the paper's moments on each segment", "joint"),
        "duration_s": Key(_num(0.0, 60.0, lo_open=True), "s", "length of the run", REQUIRED),
        "n_points": Key(_num(2, integer=True), "-", "uniform output points (default "
                        "max(1001, 1000 duration_s + 1))"),
        "events": Key(_strs, "-", "events to locate (ocp.simulate.forward.EVENTS: straight, joint_extremum, "
                      "cm_speed_peak, q1_dot_peak, ...)", ["straight"]),
        "extended_s": Key(_num(0.0, 600.0, lo_open=True), "s", "also an extended run of this length "
                          "(1 ms output spacing) whose joint-angle extrema are located "
                          "(long_run.csv, joint_angle_extrema.csv)"),
        "q0_deg": _TASK["q0_deg"], "q0_rad": _TASK["q0_rad"],
        "qd0_deg_s": _TASK["qd0_deg_s"], "qd0_rad_s": _TASK["qd0_rad_s"],
        "rtol": Key(_num(0.0, 1.0, lo_open=True), "-", "CVODES relative tolerance", 1e-10),
        "atol": Key(_num(0.0, 1.0, lo_open=True), "-", "CVODES absolute tolerance", 1e-10),
        "method": Key(_choice("adams", "bdf"), "-", "CVODES multistep method", "adams"),
    },
    "reference": {
        "name": Key(_name, "-", "name of the reference strike's row in the outputs", "free"),
        "torque_Nm": Key(_nums(), "N m", "constant torques of the reference forward simulation "
                         "(from the task's initial state)", REQUIRED),
        "convention": Key(_choice("joint", "segment"), "-", "as in [simulation]", "joint"),
        "event": Key(_str, "-", "the event whose first instant is T_ref (ocp.simulate.forward.EVENTS)",
                     "straight"),
        "search_s": Key(_num(0.0, 60.0, lo_open=True), "s", "the event is searched in [0, search_s]",
                        1.0),
        "n_points": Key(_num(2, integer=True), "-", "output points of the search run and of the "
                        "reference strike on [0, T_ref]", 1001),
    },
    "outputs": {
        "plots": Key(_bool, "-", "write the figures (PNG)", True),
        "dpi": Key(_num(20, 600, integer=True), "-", "figure resolution (--quick: at most 70)", 110),
        "interaction": Key(_bool, "-", "induced accelerations per trajectory (interaction/)", True),
        "energy": Key(_bool, "-", "energy flow per trajectory (energy/)", True),
        "starts": Key(_bool, "-", "the table of starts per optimum (starts/)", True),
        "animation": Key(_bool, "-", "a GIF of every trajectory (animations/, ocp.figures.animate)", False),
        "sensitivities": Key(_bool, "-", "elasticities of every optimum with respect to every "
                             "parameter (sensitivities/, ocp.optimal.sensitivity)", False),
    },
    "scenarios": {
        "name": Key(_name, "-", "the scenario's name (rows, file names)", REQUIRED),
        "kind": Key(_name, "-", "label in the table's kind column", "optimal"),
        "continuation": Key(_bool, "-", "solved in the continuation family (true) or on its own after "
                            "it (false)", True),
        "warm_from": Key(_strs, "-", "earlier scenarios nested in this one, whose optima warm-start "
                         "it (continuation up)", []),
        "down_from": Key(_str, "-", "a later, larger scenario whose optimum re-starts this one "
                         "(continuation down, with search.down_pass)"),
        **_nofill(_TASK),
        **_nofill({k: v for k, v in _ACTUATORS.items() if k in ("tau_max_Nm", "params", "strength",
                                                                "ideal_Nm", "a0")}),
    },
    "scenarios.search": _nofill({k: v for k, v in _SEARCH.items()
                                 if k in ("n_starts", "n_screen", "n_verify")}),
    "sweep": {
        "grid": Key(lambda v: v, "per parameter", "{parameter = [values]} or {parameter = {start, "
                    "stop, num}} (linearly spaced, stop included): the cartesian product of the axes"),
        "points": Key(lambda v: v, "per parameter", "an explicit list of points, [{parameter = value, "
                      "...}, ...]; give grid or points"),
        "executor": Key(_choice("local", "dask", "serial"), "-", "local worker processes, a Dask "
                        "cluster, or in this process", "local"),
        "workers": Key(_num(1, integer=True), "-", "worker processes (local) or LocalCluster workers "
                       "(dask); overridden by --workers"),
        "scheduler": Key(_str, "-", "address of an existing Dask scheduler (tcp://host:port); implies "
                         "executor dask; overridden by --scheduler"),
        "sensitivities": Key(_bool, "-", "add elasticity columns to the table", False),
        "continued_starts": Key(_num(1, integer=True), "-", "seeded starts of a point continued "
                                "from its neighbours' optima (besides those warm starts; default "
                                "max(2, n_starts // 4)); n_starts gives every point the full "
                                "search, for strongly multimodal problems"),
        "chunk_size": Key(_num(1, integer=True), "-", "points per chunk (the unit of work of a "
                          "worker; the first point of a chunk gets the full search)", 8),
    },
}
_SCENARIO_SEARCH_QUICK = dict(SCHEMA["scenarios.search"])
SCHEMA["scenarios.search.quick"] = _SCENARIO_SEARCH_QUICK

#: What to write in a required table that is missing (for the message).
_MISSING_HINT = {
    "model": 'preset = "paper" | "de_leva", or [[model.segments]] tables',
    "actuators": 'tau_max_Nm = [shoulder, elbow] (ideal torque limits, N m) or preset = "default" '
                 "(muscle-like actuators)",
    "task": "horizon_s (the final time, s) and what is asked (objective, q0_deg, rom_deg, ...)",
    "scenarios": "[[scenarios]] tables, each with a name and the task keys it changes",
    "sweep": 'grid = {"tau_max.elbow" = [0.0, 15.0, 30.0]} or points = [{...}, ...]',
    "simulation": "torque_Nm (constant torques, N m) and duration_s (s)",
}

#: Keys that are alternative forms of one setting (a scenario giving one replaces the others).
_ALTERNATIVES = [("horizon_s", "horizon_ref"), ("q0_deg", "q0_rad"), ("qd0_deg_s", "qd0_rad_s"),
                 ("rom_deg", "rom_rad"), ("terminal_bounds_deg", "terminal_bounds_rad"),
                 ("tau_max_Nm", "preset")]


# -- reading and checking -------------------------------------------------------------------
class _Ctx:
    def __init__(self, file: str):
        self.file = file

    def fail(self, table: str, key: str | None, msg: str):
        """Raise a StudyFileError at ``table`` (a table name, or a label such as
        ``[scenarios] #2 (name)``) and ``key``."""
        where = (table if table.startswith("[") else f"[{table}]") + (f" {key}" if key else "")
        raise StudyFileError(f"{self.file}: {where}: {msg}")


def _check_table(ctx: _Ctx, table: str, raw, schema_name: str | None = None, *, label=None,
                 subtables=()) -> dict:
    """Check one table against its schema: types, allowed values, required and unknown keys."""
    label = label or table
    schema = SCHEMA[schema_name or table]
    if not isinstance(raw, dict):
        ctx.fail(label, None, f"expected a table, got {raw!r}")
    unknown = [k for k in raw if k not in schema and k not in subtables]
    if unknown:
        ctx.fail(label, unknown[0], f"unknown key; allowed keys: {', '.join(schema)}"
                 + (f" and sub-tables {', '.join(subtables)}" if subtables else ""))
    out = {}
    for k, key in schema.items():
        if k in raw:
            try:
                out[k] = key.check(raw[k])
            except _Bad as exc:
                unit = "" if key.unit in ("-", "") else f" (unit: {key.unit})"
                ctx.fail(label, k, f"{exc}{unit}")
        elif key.default is REQUIRED:
            ctx.fail(label, k, f"missing (required): {key.doc}")
        elif key.default is not None and key.fill:
            out[k] = list(key.default) if isinstance(key.default, list) else key.default
    for group in _ALTERNATIVES:
        given = [g for g in group if g in raw]
        if len(given) > 1:
            ctx.fail(label, given[1], f"give only one of {' or '.join(group)}, not both")
    return out


def _toml(text: str, file: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{file}: not valid TOML: {exc}") from None


def load_study(path: str | Path) -> "Study":
    """Read, check and build a study file.

    Parameters
    ----------
    path : str or Path
        A TOML study file (schema: :data:`SCHEMA`, docs/study_files.md).

    Returns
    -------
    Study
        The resolved study: every table with its defaults, the chain, actuators,
        strike problems, reference strike and sweep points built (so that a file that
        loads is a file that runs).

    Raises
    ------
    StudyFileError
        On a missing or unreadable file, invalid TOML, an unknown table or key, a bad
        value (the message names the file, the table, the key and what is allowed), or a
        problem the library refuses (its message, with the table and key it came from).
    """
    path = Path(path)
    if not path.exists():
        raise StudyFileError(f"{path}: no such file")
    if path.is_dir():
        raise StudyFileError(f"{path}: is a directory, expected a study file (.toml)")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyFileError(f"{path}: cannot read: {exc}") from None
    return loads_study(text, file=str(path))


def loads_study(text: str, file: str = "<string>") -> "Study":
    """As :func:`load_study`, from the text of a file (``file`` names it in messages)."""
    ctx = _Ctx(file)
    raw = _toml(text, file)
    if "study" not in raw:
        raise StudyFileError(f"{file}: [study]: missing table (required): name and kind")
    study = _check_table(ctx, "study", raw["study"])
    kind = study["kind"]
    allowed = TABLES_OF_KIND[kind]
    a_kind = f"{'an' if kind[0] in 'aeiou' else 'a'} {kind!r} study"
    for t in raw:
        if t not in allowed:
            what = "unknown table" if t not in SCHEMA else f"not used by {a_kind}"
            raise StudyFileError(f"{file}: [{t}]: {what}; tables of {a_kind}: "
                                 f"{', '.join(allowed)}")
    for t in ("model",) + _REQUIRED_TABLES[kind]:
        if t not in raw:
            raise StudyFileError(f"{file}: [{t}]: missing table (required for {a_kind}); add it with "
                                 f"{_MISSING_HINT[t]} (docs/study_files.md)")
    data = {"study": study}
    m = raw["model"]
    data["model"] = _check_table(ctx, "model", m, subtables=("segments", "point_masses"))
    for sub in ("segments", "point_masses"):
        if sub in m:
            if not isinstance(m[sub], list) or not all(isinstance(r, dict) for r in m[sub]):
                ctx.fail(f"model.{sub}", None, f"expected an array of tables [[model.{sub}]]")
            data["model"][sub] = [
                _check_table(ctx, f"model.{sub}", r, label=f"[[model.{sub}]] #{i + 1}")
                for i, r in enumerate(m[sub])]
    for t in ("actuators", "task", "simulation", "reference", "outputs", "sweep"):
        if t in raw or t == "outputs" and t in allowed:
            data[t] = _check_table(ctx, t, raw.get(t, {}))
    if "search" in allowed:
        s = raw.get("search", {})
        data["search"] = _check_table(ctx, "search", s, subtables=("quick",))
        if "quick" in s:
            data["search"]["quick"] = _check_table(ctx, "search.quick", s["quick"])
    if kind == "scenarios":
        sc = raw["scenarios"]
        if not isinstance(sc, list) or not sc or not all(isinstance(r, dict) for r in sc):
            ctx.fail("scenarios", None, "expected an array of tables [[scenarios]], at least one")
        rows = []
        for i, r in enumerate(sc):
            label = f"[scenarios] #{i + 1}" + (f" ({r['name']})" if isinstance(r.get("name"), str) else "")
            row = _check_table(ctx, "scenarios", r, label=label, subtables=("search",))
            if "search" in r:
                srch = r["search"]
                row["search"] = _check_table(ctx, "scenarios.search", srch, label=f"{label} search",
                                             subtables=("quick",))
                if "quick" in srch:
                    row["search"]["quick"] = _check_table(ctx, "scenarios.search.quick",
                                                          srch["quick"], label=f"{label} search.quick")
            rows.append(row)
        data["scenarios"] = rows
    return Study(file, data)


# -- building -------------------------------------------------------------------------------
def _radians(table: dict, stem: str, rate: bool = False):
    """The value of ``stem_deg`` / ``stem_rad`` (or ``_deg_s`` / ``_rad_s``) in radians."""
    d, r = (f"{stem}_deg_s", f"{stem}_rad_s") if rate else (f"{stem}_deg", f"{stem}_rad")
    if d in table:
        return _deg_to_rad(table[d])
    return table.get(r)


def _looks_like_radians(v) -> bool:
    """Whether an angle setting's numbers all lie within one turn in radians (and not all 0)."""
    vals = []

    def walk(x):
        if isinstance(x, dict):
            for y in x.values():
                walk(y)
        elif isinstance(x, list):
            for y in x:
                walk(y)
        elif _isnum(x) and math.isfinite(x):
            vals.append(abs(x))
    walk(v)
    return bool(vals) and max(vals) > 0 and max(vals) <= 2 * math.pi


def _deg_to_rad(v):
    if isinstance(v, dict):
        return {k: _deg_to_rad(x) for k, x in v.items()}
    if isinstance(v, list):
        return [float(np.radians(x)) for x in v]
    if isinstance(v, str):
        return v
    return float(np.radians(v))


@dataclass
class Reference:
    """The reference strike of a study: a forward simulation from the task's initial state.

    Attributes
    ----------
    name : str
    t_ref : float, s
        First instant of the event (T_ref).
    sim : ocp.simulate.forward.SimulationResult
        The strike on ``[0, t_ref]`` (``n_points`` uniform points, no events).
    probe : ocp.simulate.forward.SimulationResult
        The run on ``[0, search_s]`` where the event was located.
    hand : (float, float), m
        Hand position at ``t_ref``.
    """

    name: str
    t_ref: float
    sim: Any
    probe: Any
    hand: tuple


class Study:
    """A checked study file: its resolved tables and what they build.

    Made by :func:`load_study`. ``data`` holds every table with defaults filled in
    (:meth:`to_toml` writes it back as a file that loads to the same study).

    Attributes
    ----------
    file : str
    data : dict
    name, kind : str
    """

    def __init__(self, file: str, data: dict):
        self.file, self.data = file, data
        self.name, self.kind = data["study"]["name"], data["study"]["kind"]
        self._ctx = _Ctx(file)
        self._reference = None
        self._chain = self._build_chain()
        if self.kind == "forward":
            self._check_forward()
            return
        if "reference" in data and data["reference"]:
            self.reference()
        self._actuators = self._build_actuators(data["actuators"], "actuators")
        self._problems = {}
        if self.kind == "scenarios":
            self._check_scenarios()
        else:
            self._problems[self.name] = self._build_problem(data["task"], self._actuators, "task")
        if self.kind == "sweep":
            self._sweep_points = self._check_sweep()

    def __repr__(self) -> str:
        return f"Study({self.name!r}, kind={self.kind!r}, file={self.file!r})"

    def fail(self, table, key, msg):
        self._ctx.fail(table, key, msg)

    # -- model ---------------------------------------------------------------------------
    def _build_chain(self):
        from ocp.model import Chain, PointMass, Segment, de_leva_arm, paper_arm

        m = self.data["model"]
        if ("preset" in m) == ("segments" in m):
            self.fail("model", "preset", "give preset = \"paper\" | \"de_leva\" or explicit "
                      "[[model.segments]] (exactly one)")
        g = m.get("g_m_s2", 9.81)
        human = ("sex", "body_mass_kg", "height_m", "n_segments")
        if "preset" in m:
            if m["preset"] == "paper":
                extra = [k for k in human if k in m]
                if extra:
                    self.fail("model", extra[0], "only with preset = \"de_leva\" (the paper's arm "
                              "is fixed: Table 1)")
                base = paper_arm(g=g)
            else:
                m.setdefault("sex", "male")
                m.setdefault("n_segments", 2)
                try:
                    base = de_leva_arm(m["sex"], m.get("body_mass_kg"), m.get("height_m"),
                                       segments=m["n_segments"], g=g)
                except ValueError as exc:
                    self.fail("model", None, str(exc))
            if "coordinates" in m:
                self.fail("model", "coordinates", "only with explicit [[model.segments]]")
            segs, coords = base.segments, ()
        else:
            extra = [k for k in human if k in m]
            if extra:
                self.fail("model", extra[0], "only with preset = \"de_leva\"")
            segs = []
            for i, s in enumerate(m["segments"]):
                com = s.get("com_m", 0.5 * s["length_m"])
                try:
                    segs.append(Segment(s["length_m"], s["mass_kg"], com, s["inertia_kgm2"],
                                        name=s["name"]))
                except ValueError as exc:
                    self.fail(f"[[model.segments]] #{i + 1} ({s['name']})", None, str(exc))
            coords = tuple(m.get("coordinates", ()))
        names = [s.name for s in segs]
        if len(set(names)) != len(names):
            self.fail("[[model.segments]]", "name", f"segment names must be unique, got {names}")
        pms = []
        for i, p in enumerate(m.get("point_masses", [])):
            where = f"[[model.point_masses]] #{i + 1} ({p['name']})"
            k = p["segment"]
            if isinstance(k, str):
                if k not in names:
                    self.fail(where, "segment", f"no segment named {k!r}; segments: {names}")
                k = names.index(k)
            elif k >= len(segs):
                self.fail(where, "segment", f"index {k} out of range: the chain has {len(segs)} "
                          f"segments, 0..{len(segs) - 1} ({names})")
            d = segs[k].length if p["distance_m"] == "end" else p["distance_m"]
            try:
                pms.append(PointMass(k, d, p["mass_kg"], name=p["name"]))
            except ValueError as exc:
                self.fail(where, None, str(exc))
        try:
            return Chain(tuple(segs), g=g, coordinate_names=coords, point_masses=tuple(pms))
        except (ValueError, TypeError) as exc:
            self.fail("model", None, str(exc))

    @property
    def chain(self):
        """The arm, an :class:`ocp.model.Chain`."""
        return self._chain

    # -- actuators -----------------------------------------------------------------------
    def _build_actuators(self, a: dict, label: str):
        """``None`` for ideal torque limits (then the problem's ``tau_max``), else an ArmActuators."""
        from ocp.model.conventions import joint_names

        joints = list(joint_names(self._chain.n))
        if ("tau_max_Nm" in a) == ("preset" in a):
            self.fail(label, "tau_max_Nm", "give tau_max_Nm (ideal joint torques, N m) or "
                      "preset = \"default\" (muscle-like actuators), exactly one")
        if "tau_max_Nm" in a:
            extra = [k for k in ("ideal_Nm", "params", "strength", "a0") if k in a]
            if extra:
                self.fail(label, extra[0], "only with preset = \"default\" (ideal torque limits "
                          "have no other parameters)")
            return None
        from ocp.actuators import default_arm_actuators

        for k in ("sex", "forearm", "activation"):
            a.setdefault(k, _ACTUATORS[k].default)
        try:
            act = default_arm_actuators(a.get("sex", "male"), ideal=a.get("ideal_Nm"),
                                        segments=self._chain.n, forearm=a.get("forearm", "supinated"),
                                        activation=a.get("activation", "dynamics"))
        except ValueError as exc:
            self.fail(label, "ideal_Nm" if "joint" in str(exc) else "preset", str(exc))
        if a.get("params"):
            try:
                act = act.with_params(a["params"])
            except (ValueError, KeyError) as exc:
                self.fail(label, "params", str(exc).strip("'\""))
        for j, f in (a.get("strength") or {}).items():
            if j not in joints:
                self.fail(label, "strength", f"unknown joint {j!r}; joints of this chain: {joints}")
            try:
                act = act.scaled(j, f)
            except ValueError as exc:
                self.fail(label, "strength", str(exc))
        return act

    def _tau_max(self, a: dict, label: str):
        from ocp.model.conventions import joint_names

        joints = list(joint_names(self._chain.n))
        t = a["tau_max_Nm"]
        if isinstance(t, dict):
            unknown = [k for k in t if k not in joints]
            if unknown:
                self.fail(label, "tau_max_Nm", f"unknown joint {unknown[0]!r}; joints of this "
                          f"chain: {joints}")
            return tuple(float(t.get(j, 0.0)) for j in joints)
        if len(t) != len(joints):
            self.fail(label, "tau_max_Nm", f"expected {len(joints)} torque limits ({', '.join(joints)}"
                      f"), got {len(t)}")
        return tuple(float(v) for v in t)

    # -- reference -----------------------------------------------------------------------
    def reference(self) -> Reference | None:
        """The reference strike (``[reference]``), simulated once; None without one."""
        r = self.data.get("reference")
        if not r:
            return None
        if self._reference is not None:
            return self._reference
        from ocp.model.dynamics import dynamics_for
        from ocp.simulate.forward import EVENTS, simulate

        n = self._chain.n
        if r["event"] not in EVENTS:
            self.fail("reference", "event", f"unknown event {r['event']!r}; events: {sorted(EVENTS)}")
        if len(r["torque_Nm"]) != n:
            self.fail("reference", "torque_Nm", f"expected {n} torques, one per segment, got "
                      f"{len(r['torque_Nm'])}")
        q0, qd0 = self._initial(self.data["task"], "task")
        try:
            probe = simulate(self._chain, np.linspace(0.0, r["search_s"], r["n_points"]),
                             list(r["torque_Nm"]), q0, qd0, convention=r["convention"],
                             events=(r["event"],))
        except ValueError as exc:
            self.fail("reference", None, str(exc))
        t_ref = probe.first(r["event"])
        if not np.isfinite(t_ref) or t_ref <= 0:
            self.fail("reference", "search_s", f"the event {r['event']!r} does not occur within "
                      f"{r['search_s']:g} s; raise search_s or change the torques")
        sim = simulate(self._chain, np.linspace(0.0, t_ref, r["n_points"]), list(r["torque_Nm"]),
                       q0, qd0, convention=r["convention"], events=())
        xs = probe.state_at(t_ref)
        hand = dynamics_for(self._chain).kinematics(xs[None, :n], xs[None, n:])["hand"][0]
        self._reference = Reference(r["name"], float(t_ref), sim, probe,
                                    (float(hand[0]), float(hand[1])))
        return self._reference

    # -- the task --------------------------------------------------------------------------
    def _initial(self, t: dict, label: str):
        n = self._chain.n
        big = [v for v in t.get("q0_rad", ()) if abs(v) > 2 * math.pi]
        if big:
            self.fail(label, "q0_rad", f"{big[0]!r} rad is beyond one turn (2 pi rad): did you give "
                      f"degrees? write q0_deg = {t['q0_rad']!r}, or convert them to radians")
        q0 = _radians(t, "q0")
        qd0 = _radians(t, "qd0", rate=True)
        if q0 is None:
            q0 = [math.pi / 4] + [0.0] * (n - 1)
        if qd0 is None:
            qd0 = None
        for nm, v in (("q0", q0), ("qd0", qd0)):
            if v is not None and len(v) != n:
                key = next((k for k in t if k.startswith(nm + "_")), nm)
                self.fail(label, key, f"expected {n} values, one per segment "
                          f"({', '.join(self._chain.coordinate_names)}), got {len(v)}")
        return list(q0), None if qd0 is None or not any(qd0) else list(qd0)

    def _build_problem(self, t: dict, act, label: str, act_table: dict | None = None,
                       act_label: str = "actuators"):
        from ocp.model import human_rom
        from ocp.optimal.problem import StrikeProblem

        n = self._chain.n
        if ("horizon_s" in t) == ("horizon_ref" in t):
            self.fail(label, "horizon_s", "give horizon_s (s) or horizon_ref (multiples of the "
                      "reference strike's event instant), exactly one")
        if "horizon_ref" in t or t.get("hand_target_m") == "reference":
            ref = self.reference()
            if ref is None:
                key = "horizon_ref" if "horizon_ref" in t else "hand_target_m"
                self.fail(label, key, "refers to the reference strike, but the file has no "
                          "[reference] table")
        if "horizon_s" in t:
            h = t["horizon_s"]
            horizon = float(h) if _isnum(h) else (float(h[0]), float(h[1]))
        else:
            h = t["horizon_ref"]
            horizon = h * ref.t_ref if _isnum(h) else (h[0] * ref.t_ref, h[1] * ref.t_ref)
        if t["objective"] == "min_time":
            if _isnum(horizon):
                self.fail(label, "horizon_s" if "horizon_s" in t else "horizon_ref",
                          "objective \"min_time\" minimises the final time: give a free final time "
                          "[lo, hi], not a fixed one")
            if not any(t.get(k) for k in ("final_speed_m_s", "hand_target_m", "straight",
                                          "terminal_bounds_deg", "terminal_bounds_rad")):
                self.fail(label, "objective", "\"min_time\" needs something to reach at the final "
                          "time (final_speed_m_s, hand_target_m, straight or terminal_bounds_deg); "
                          "without it the fastest strike is the lower bound of horizon")
        q0, qd0 = self._initial(t, label)
        x0 = tuple(q0) + (tuple(qd0) if qd0 is not None else (0.0,) * n)
        rom = _radians(t, "rom")
        if rom == "human":
            if n not in (2, 3):
                self.fail(label, "rom_deg" if "rom_deg" in t else "rom_rad",
                          "\"human\" needs a 2- or 3-segment arm")
            rom = {j: b for j, b in zip(("elbow", "wrist"), human_rom(n)[1:])}
        tb = _radians(t, "terminal_bounds")
        target = t.get("hand_target_m")
        if target == "reference":
            target = ref.hand
        kw = dict(horizon=horizon, objective=t["objective"], x0=x0, rom=rom,
                  straight=t["straight"], hand_target=None if target is None else tuple(target),
                  regularisation=t["regularisation"], rate_limit=t["rate_limit_rad_s"],
                  point=t.get("point"), direction=None if "direction" not in t else tuple(t["direction"]),
                  final_speed=t.get("final_speed_m_s"), terminal_bounds=tb)
        src = act_table if act_table is not None else self.data.get("actuators", {})
        if act is None:
            kw["tau_max"] = self._tau_max(src, act_label)
        else:
            kw["actuators"] = act
            if src.get("a0") is not None:
                kw["a0"] = tuple(src["a0"])
        try:
            return StrikeProblem(self._chain, **kw)
        except (ValueError, TypeError) as exc:
            msg = str(exc)
            field = re.match(r"(\w+)", msg).group(1) if re.match(r"\w+", msg) else ""
            keys = {"horizon": ("horizon_s", "horizon_ref"), "x0": ("q0_deg", "q0_rad", "qd0_deg_s",
                    "qd0_rad_s"), "rom": ("rom_deg", "rom_rad"), "terminal_bounds":
                    ("terminal_bounds_deg", "terminal_bounds_rad"), "hand_target": ("hand_target_m",),
                    "final_speed": ("final_speed_m_s",), "rate_limit": ("rate_limit_rad_s",),
                    "point": ("point",), "direction": ("direction",), "objective": ("objective",)}
            key = next((k for k in keys.get(field, ()) if k in t), None)
            if key is not None and msg.startswith(f"{field}: "):
                msg = msg[len(field) + 2:]  # the key names the field already
            if key is not None and key.endswith("_deg") and _looks_like_radians(t[key]):
                msg += (f" (every value of {key} is within 2 pi: if they are radians, write "
                        f"{key[:-4]}_rad instead)")
            if key is not None and key.endswith("_rad") and "give degrees" in msg:
                msg += f"; in a study file, write {key[:-4]}_deg = ... instead"
            if field in ("tau_max", "a0", "actuators"):
                self.fail(act_label, {"tau_max": "tau_max_Nm", "a0": "a0"}.get(field), msg)
            self.fail(label, key, msg)

    # -- scenarios -----------------------------------------------------------------------
    def _scenario_tables(self, row: dict) -> tuple[dict, dict]:
        """The scenario's task and actuator tables: the base ones with its keys over them."""
        task, act = dict(self.data["task"]), dict(self.data["actuators"])
        for group in _ALTERNATIVES:
            if any(g in row for g in group):
                for g in group:
                    task.pop(g, None)
                    act.pop(g, None)
        for k, v in row.items():
            if k in _TASK:
                task[k] = v
            elif k in _ACTUATORS:
                act[k] = v
        return task, act

    def _check_scenarios(self):
        rows = self.data["scenarios"]
        seen = {}
        for i, row in enumerate(rows):
            label = f"[scenarios] #{i + 1} ({row['name']})"
            if row["name"] in seen:
                self.fail(label, "name", f"used twice (also scenario #{seen[row['name']] + 1}); "
                          "scenario names must be unique")
            if self.reference() is not None and row["name"] == self.reference().name:
                self.fail(label, "name", f"{row['name']!r} is the reference strike's name "
                          "([reference] name)")
            seen[row["name"]] = i
        family = [r["name"] for r in rows if r["continuation"]]
        for i, row in enumerate(rows):
            label = f"[scenarios] #{i + 1} ({row['name']})"
            for src in row["warm_from"]:
                if src not in seen:
                    self.fail(label, "warm_from", f"unknown scenario {src!r}; scenarios: {list(seen)}")
                if not (row["continuation"] and src in family
                        and family.index(src) < family.index(row["name"])):
                    self.fail(label, "warm_from", f"{src!r} must be a continuation scenario listed "
                              "before this one (continuation = true)")
            d = row.get("down_from")
            if d is not None:
                if d not in seen:
                    self.fail(label, "down_from", f"unknown scenario {d!r}; scenarios: {list(seen)}")
                if not (row["continuation"] and d in family):
                    self.fail(label, "down_from", f"{d!r} must be a continuation scenario "
                              "(continuation = true), as this one")
            task, act = self._scenario_tables(row)
            own = any(k in row for k in _ACTUATORS)
            a_label = label if own else "actuators"
            a = self._build_actuators(act, a_label)
            self._problems[row["name"]] = self._build_problem(task, a, label, act, a_label)
        structures = {(p.actuators is None) for p in self._problems.values()}
        if len(structures) > 1:
            self.fail("scenarios", None, "all scenarios must use the same kind of actuators (ideal "
                      "torque limits or the preset): they share one built NLP")

    # -- forward ---------------------------------------------------------------------------
    def _check_forward(self):
        from ocp.simulate.forward import EVENTS

        s = self.data["simulation"]
        n = self._chain.n
        if len(s["torque_Nm"]) != n:
            self.fail("simulation", "torque_Nm", f"expected {n} torques, one per segment, got "
                      f"{len(s['torque_Nm'])}")
        bad = [e for e in s["events"] if e not in EVENTS]
        if bad:
            self.fail("simulation", "events", f"unknown event {bad[0]!r}; events: {sorted(EVENTS)}")
        self._initial(s, "simulation")
        if "extended_s" in s and s["extended_s"] < s["duration_s"]:
            self.fail("simulation", "extended_s", f"must be >= duration_s = {s['duration_s']} s")

    def forward_settings(self) -> dict:
        """What :func:`ocp.simulate.forward.simulate` needs for a forward study: ``t`` (s), ``torque``
        (N m), ``q0`` (rad), ``qd0`` (rad/s or None), ``convention``, ``events``, ``rtol``,
        ``atol``, ``method``, and ``extended_s`` (s or None)."""
        if self.kind != "forward":
            raise ValueError(f"forward_settings: this is a {self.kind!r} study")
        s = self.data["simulation"]
        q0, qd0 = self._initial(s, "simulation")
        npts = s.get("n_points") or max(1001, int(round(s["duration_s"] * 1000)) + 1)
        return dict(t=np.linspace(0.0, s["duration_s"], npts), torque=list(s["torque_Nm"]), q0=q0,
                    qd0=qd0, convention=s["convention"], events=tuple(s["events"]), rtol=s["rtol"],
                    atol=s["atol"], method=s["method"], extended_s=s.get("extended_s"))

    # -- sweep -----------------------------------------------------------------------------
    def _check_sweep(self):
        sw = self.data["sweep"]
        if ("grid" in sw) == ("points" in sw):
            self.fail("sweep", "grid", "give grid = {parameter = [values]} or points = [{...}], "
                      "exactly one")
        axes, points = None, None
        if "grid" in sw:
            g = sw["grid"]
            if not isinstance(g, dict) or not g:
                self.fail("sweep", "grid", f"expected a table {{parameter = [values]}}, got {g!r}")
            axes = {}
            for name, vals in g.items():
                if isinstance(vals, dict):
                    extra = sorted(set(vals) - {"start", "stop", "num"})
                    if extra or len(vals) != 3:
                        self.fail("sweep", f"grid.{name}", "a range is {start = ..., stop = ..., "
                                  f"num = ...}} (num >= 2 values, stop included), got {vals!r}")
                    for key, check in (("start", _num()), ("stop", _num()),
                                       ("num", _num(2, integer=True))):
                        try:
                            check(vals[key])
                        except _Bad as exc:
                            self.fail("sweep", f"grid.{name}.{key}", str(exc))
                    vals = [float(v) for v in np.linspace(vals["start"], vals["stop"], vals["num"])]
                try:
                    _nums()(vals)
                except _Bad as exc:
                    self.fail("sweep", f"grid.{name}", f"{exc}; give a list of values or "
                              "{start, stop, num}")
                axes[name] = [float(v) for v in vals]
            names = list(axes)
        else:
            p = sw["points"]
            if not isinstance(p, list) or not p or not all(isinstance(x, dict) and x for x in p):
                self.fail("sweep", "points", "expected a non-empty list of tables [{parameter = "
                          "value, ...}, ...]")
            for i, pt in enumerate(p):
                for k, v in pt.items():
                    if not _isnum(v) or not math.isfinite(v):
                        self.fail("sweep", f"points[{i}].{k}", f"expected a finite number, got {v!r}")
            points = [{k: float(v) for k, v in pt.items()} for pt in p]
            names = sorted({k for pt in points for k in pt})
        base = self.problem()
        try:
            from ocp.optimal.parameters import parameter_names, set_parameter
        except ImportError:  # the parameters module is not installed: names are checked by the sweep
            return axes, points
        from ocp.optimal.parameters import get_parameter

        known = parameter_names(base)
        for nm in names:
            if nm not in known:
                try:  # the parameters module's message: a close name, or why this problem lacks it
                    get_parameter(base, nm)
                    why = ""
                except (ValueError, KeyError) as exc:
                    why = str(exc.args[0] if exc.args else exc).split("; this problem's parameters")[0]
                    why = why.replace(f"unknown parameter {nm!r}", "").strip()
                self.fail("sweep", ("grid." if axes is not None else "points.") + nm,
                          "unknown parameter for this problem" + (f" {why}" if why else "")
                          + f"; its parameters: {', '.join(known)}")
        for pt in (points or [{k: v[0] for k, v in axes.items()}, {k: v[-1] for k, v in axes.items()}]):
            prob = base
            for k, v in pt.items():
                try:
                    prob = set_parameter(prob, k, v)
                except ValueError as exc:
                    self.fail("sweep", ("grid." if axes is not None else "points.") + k,
                              f"value {v!r}: {exc}")
        try:  # everything else the sweep checks (distinct values, every point's problem)
            from ocp.sweep import Sweep
        except ImportError:
            return axes, points
        try:
            Sweep(base=base, axes=axes, points=points)
        except ValueError as exc:
            self.fail("sweep", "grid" if axes is not None else "points", str(exc))
        return axes, points

    def sweep_spec(self) -> tuple[dict | None, list | None]:
        """``(axes, points)`` of a sweep study (one of them None), values as floats."""
        if self.kind != "sweep":
            raise ValueError(f"sweep_spec: this is a {self.kind!r} study")
        return self._sweep_points

    # -- what the runner needs -------------------------------------------------------------
    def problem(self, name: str | None = None):
        """The strike problem of an optimal or sweep study (its base problem), or of the
        scenario ``name``."""
        if self.kind == "forward":
            raise ValueError("problem: a forward study has no strike problem")
        if name is None:
            if self.kind == "scenarios":
                raise ValueError("problem: name a scenario: " + ", ".join(self._problems))
            return self._problems[self.name]
        if name not in self._problems:
            raise KeyError(f"no scenario {name!r}; scenarios: {list(self._problems)}")
        return self._problems[name]

    def problems(self) -> dict:
        """Every strike problem by name (the scenarios, or the study's one problem)."""
        return dict(self._problems)

    def actuators(self):
        """The base ``[actuators]`` as an :class:`ocp.actuators.ArmActuators`, or None for
        ideal torque limits."""
        return getattr(self, "_actuators", None)

    def seed(self) -> int:
        """The root seed: ``[search] seed``, else ``[study] seed``."""
        return int(self.data.get("search", {}).get("seed", self.data["study"]["seed"]))

    def search(self, quick: bool = False, scenario: str | None = None) -> dict:
        """Search settings (``[search]``, a scenario's ``search`` over it, and in ``quick``
        mode the ``quick`` sub-tables or :data:`QUICK_SEARCH`)."""
        s = {k: v for k, v in self.data["search"].items() if k != "quick"}
        s.setdefault("seed", self.data["study"]["seed"])
        row = next((r for r in self.data.get("scenarios", ()) if r["name"] == scenario), None)
        if row is not None and "search" in row:
            s.update({k: v for k, v in row["search"].items() if k != "quick"})
        if quick:
            q = self.data["search"].get("quick", {})
            for k, v in QUICK_SEARCH.items():
                s[k] = q.get(k, min(s[k], v))
            for k in ("degree", "roots", "verify_tol", "n_screen", "down_pass"):
                if k in q:
                    s[k] = q[k]
            if "down_pass" not in q:
                s["down_pass"] = False
            if row is not None and "search" in row and "quick" in row["search"]:
                s.update(row["search"]["quick"])
        return s

    def to_toml(self) -> str:
        """The resolved study file (defaults filled in) as TOML text; loading it gives the
        same study."""
        header = (f"# Resolved study file of {self.file}: every default filled in.\n"
                  "# `ocp run` on this file gives the same study.\n\n")
        return header + dump_toml(self.data)


# -- writing TOML (for the resolved study file) ------------------------------------------------
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_value(k)


def _is_table_array(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _dump_table(lines: list, prefix: str, d: dict, array: bool = False):
    lines.append(f"[[{prefix}]]" if array else f"[{prefix}]")
    subs = []
    for k, v in d.items():
        if v is None:
            continue
        if (isinstance(v, dict) and k in ("quick", "search")) or (_is_table_array(v) and k in
                                                                  ("segments", "point_masses")):
            subs.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    lines.append("")
    for k, v in subs:
        if isinstance(v, dict):
            _dump_table(lines, f"{prefix}.{k}", v)
        else:
            for row in v:
                _dump_table(lines, f"{prefix}.{k}", row, array=True)


def dump_toml(data: dict) -> str:
    """TOML text of a study's resolved tables (``None`` values left out).

    Parameters
    ----------
    data : dict
        Table name -> dict of keys (``scenarios``: a list of tables).

    Returns
    -------
    str
    """
    lines: list[str] = []
    for table, d in data.items():
        if isinstance(d, list):
            for row in d:
                _dump_table(lines, table, row, array=True)
        else:
            _dump_table(lines, table, d)
    return "\n".join(lines).rstrip() + "\n"
