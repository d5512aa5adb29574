"""Study files: the schema (:data:`SCHEMA`: every table, key, unit, default and meaning),
the study kinds and the tables each accepts. docs/study_files.md documents it."""

from __future__ import annotations

import dataclasses

from ocp.studyfile.checks import (
    REQUIRED,
    Key,
    _bool,
    _bounds_table,
    _choice,
    _distance,
    _fraction,
    _hand_target,
    _name,
    _num,
    _num_or_pair,
    _num_table,
    _nums,
    _rom,
    _segment_ref,
    _str,
    _strs,
    _torques,
)
from ocp.studyfile.joints import check_joints

__all__ = ["SCHEMA", "KINDS", "TABLES_OF_KIND", "QUICK_SEARCH"]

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
    "release_angle_deg": Key(_num_or_pair(float("-inf")), "deg", "the objective point's velocity "
                             "direction at the final time above the forward horizontal: a number "
                             "(exact) or [lo, hi]" + _ANGLE_DOC),
    "release_angle_rad": Key(_num_or_pair(float("-inf")), "rad", "as release_angle_deg, in radians"),
    "q0_deg": Key(_nums(), "deg", "initial absolute segment angles from the horizontal, proximal "
                  "first (default 45 deg, then 0)" + _ANGLE_DOC),
    "q0_rad": Key(_nums(), "rad", "as q0_deg, in radians"),
    "qd0_deg_s": Key(_nums(), "deg/s", "initial angular velocities (default at rest)" + _ANGLE_DOC),
    "qd0_rad_s": Key(_nums(), "rad/s", "as qd0_deg_s, in rad/s"),
    "rom_deg": Key(_rom, "deg", "ranges of motion of joint angles along the path (0 = straight, "
                   "> 0 flexed): [lo, hi] for the distal joint, a table {elbow = [lo, hi], wrist = "
                   "[lo, hi]}, or \"human\" (ocp.model.human_rom: elbow 0-150 deg, wrist -70-80 deg with the "
                   "forearm supinated, its sign swapped with [actuators] forearm = \"pronated\")"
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
    "forearm": Key(_choice("supinated", "pronated"), "-", "which way the palm faces, the wrist's "
                   "sign convention (ocp.model.human_rom): of the preset's wrist actuator and of "
                   "[task] rom_deg = \"human\" alike (one setting for both; also with tau_max_Nm)",
                   "supinated", fill=False),
    "activation": Key(_choice("dynamics", "direct", "drive", "drive_smoothed"), "-", "\"dynamics\": "
                      "excitations are the controls, activations follow first-order dynamics; "
                      "\"direct\": activations are the controls; \"drive\": the sharp first-order "
                      "dynamics driven by v in [0, 1]; \"drive_smoothed\": the dynamics of "
                      "\"dynamics\" driven by v in [0, 1], the same optima in fewer iterations "
                      "(docs/activation_drive.md)", "dynamics", fill=False),
    "ideal_Nm": Key(_num_table(0.0), "N m", "joints of the preset driven by a symmetric ideal torque "
                    "instead, {shoulder = 30.0}"),
    "params": Key(_num_table(), "per parameter", "actuator parameters by name "
                  "(ArmActuators.param_names, <joint>.<direction>.<field>, e.g. "
                  "\"elbow.extension.tau_iso\" = 105.0 N m)"),
    "strength": Key(_num_table(0.0, lo_open=True), "-", "factor on both directions' isometric "
                    "torque of a joint, {elbow = 1.5} (applied after params)"),
    "a0": Key(_nums(lo=0.0), "-", "initial activations, one per activation state (default relaxed)"),
    "joints": Key(check_joints, "per parameter", "sub-tables [actuators.joints.<joint>]: that joint's "
                  "actuator instead, of any registered type (ocp.actuators.registry), type = "
                  "\"PassiveJoint\" with stiffness_Nm_rad, damping_Nms_rad, rest_angle_deg (or "
                  "_rad); keys are the type's fields with their units"),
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
        "events": Key(_strs, "-", "events to locate (ocp.simulation.forward.EVENTS: straight, joint_extremum, "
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
        "event": Key(_str, "-", "the event whose first instant is T_ref (ocp.simulation.forward.EVENTS)",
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
        "share_bounds_eps": Key(_fraction, "1", "bound every optimum's whip share (both splits) "
                                "over the strikes within this fraction of its speed "
                                "(ocp.optimal.share_bounds; two more NLPs per split and optimum); "
                                "0: no bounds. Default 0.01 for optimal and scenarios studies, 0 "
                                "for sweeps (they would add four NLPs per point)"),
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
        "neighbour_passes": Key(_num(0, integer=True), "-", "most passes re-solving every point "
                                "from its neighbours' optima on both sides after the chunks (and "
                                "after the audit adopted an optimum); 0: none", 4),
        "audit_starts": Key(_num(0, integer=True), "-", "seeded starts of the audit, an independent "
                            "full search at the audited points; 0: no audit", 32),
        "audit_screen": Key(_num(0, integer=True), "-", "profiles screened by the audit", 400),
        "audit_every": Key(_num(1, integer=True), "-", "the audited points: both ends of the "
                           "continuation order and every audit_every-th point along it (1: every "
                           "point)", 4),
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
                 ("tau_max_Nm", "preset"), ("release_angle_deg", "release_angle_rad")]
