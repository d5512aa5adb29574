"""The human strike's task: de Leva arms with muscle-like actuators striking forward.

The cases of docs/human_strike.md: both sexes' de Leva (1996) reference arms, two
segments (and three with the hand), the package's default Hill-type torque generators
(and ideal torque sources at their isometric strengths), the AAOS ranges of motion,
gravity; two tasks, the hand's or a held ball's forward velocity at release. Every
parameter with its source (:data:`TASK_SOURCES`) and the published human values the
report compares with (:data:`LITERATURE`). The strategies are :mod:`ocp.strategies`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ocp.actuators import DEFAULT_PARAMETERS, ArmActuators, IdealTorque, default_arm_actuators
from ocp.errors import FieldError
from ocp.model import DE_LEVA_REFERENCE, Chain, PointMass, de_leva_arm, human_rom
from ocp.model.conventions import joint_names
from ocp.optimal.problem import StrikeProblem
from ocp.strategies.outcome import Outcome
from ocp.strategies.physical import is_physical
from ocp.tasks.pitching_data import LICENCE, summary_value

__all__ = [
    "SHOULDER0_DEG", "ELBOW0_RAD", "WRIST0_RAD", "FOREARM", "HORIZON", "RELEASE_ALPHA_MAX",
    "SHOULDER_FLEXION_MAX_DEG", "BALL_MASS", "DIRECTION", "TASKS", "ARMS", "KINDS", "ACTIVATIONS", "FORWARD",
    "STRATEGIES", "TASK_SOURCES", "LITERATURE", "PITCHING_SOURCE", "Case", "wrist_support", "muscle_actuators",
    "ideal_actuators", "initial_angles", "ranges_of_motion", "make_case", "actuator_table",
    "outcome_row",
]

# the task, stated once (docs/human_strike.md)
SHOULDER0_DEG = 100.0   # upper arm 10 deg in front of the vertical (alpha from the backward horizontal)
ELBOW0_RAD = 2.0        # elbow flexed 2.0 rad (114.6 deg): the forearm behind the head
WRIST0_RAD = 0.5        # 3 segments: the wrist cocked, extended 0.5 rad (28.6 deg)
FOREARM = "pronated"    # 3 segments: palm leading, wrist flexion turns the hand forward
HORIZON = (0.05, 0.40)  # s: bounds of the release time
RELEASE_ALPHA_MAX = math.pi   # rad: at release the upper arm has not passed the forward horizontal
SHOULDER_FLEXION_MAX_DEG = 180.0  # AAOS: the upper arm never goes behind the vertical
BALL_MASS = 0.145       # kg: a baseball
DIRECTION = (1.0, 0.0)  # forward horizontal
TASKS = ("hand", "ball")
ARMS = ("male", "female")
KINDS = ("muscle", "ideal")
ACTIVATIONS = ("dynamics", "drive_smoothed")  # forms of the muscle arms' activation dynamics
FORWARD = ("free_whip", "simultaneous", "delay")
STRATEGIES = FORWARD + ("optimised",)

#: Every parameter of the task with its source (the report's table).
TASK_SOURCES = {
    "arm segments": "de Leva (1996) Table 4 via ocp.model.de_leva_arm, reference subjects "
                    "(male 73.0 kg, 1.741 m; female 61.9 kg, 1.735 m); transverse radii of gyration",
    "joint actuators": "ocp.actuators.default_arm_actuators: Hill-type flexor/extensor torque "
                       "generators, activation dynamics; sources per row in summary.json "
                       "(actuator_table) and docs/actuators.md",
    "elbow range": "AAOS 0-150 deg (ocp.model.human_rom; Norkin & White Table A.1)",
    "wrist range": "AAOS flexion 80, extension 70 deg (ocp.model.human_rom, forearm pronated)",
    "shoulder range": "AAOS flexion <= 180 deg (Norkin & White Table A.1): alpha >= pi/2 along the "
                      "path; extension side irrelevant here (alpha <= 3 pi/2)",
    "ball mass": "0.145 kg, a baseball (the task brief's value)",
    "initial posture": "chosen here: upper arm 100 deg from the backward horizontal (shoulder flexion "
                       "170 deg), elbow flexed 2.0 rad, at rest, muscles relaxed (a = 0)",
    "release bounds": "chosen here: 0.05-0.40 s; alpha <= pi at release",
    "gravity": "9.81 m/s^2 (ocp.model.G_EARTH)",
}

#: The source line of the rows derived from the pitching data.
PITCHING_SOURCE = ("quartiles (medians for the energies) computed by ocp.tasks.pitching_data from The "
                    "OpenBiomechanics Project (Driveline Baseball), baseball_pitching point-of-interest "
                    f"data; {LICENCE}")

#: Published human values the report compares with (found with the search tool; see
#: docs/references.md). The last three rows are the package's own statistics of 411 measured
#: fastballs (:mod:`ocp.tasks.pitching_data`: quartiles, derived from The OpenBiomechanics
#: Project's data, CC BY-NC-SA 4.0).
LITERATURE = [
    dict(what="overarm baseball pitch, collegiate pitchers, ball speed", low=33.3, high=37.4,
         unit="m/s", source="Kageyama et al. (2014), J Sports Sci Med 13:742-750 (low/high "
         "velocity groups, 33.3 +/- 0.8 and 37.4 +/- 0.8 m/s)"),
    dict(what="team-handball 7 m throw, elite, ball speed", low=19.2, high=21.1, unit="m/s",
         source="'Gender differences in the kinematics and ball velocity of overarm throwing in "
         "elite team handball players', J Sports Sci 2012;30(8):807-813, doi:10.1080/"
         "02640414.2012.671529 (female 19.2, male 21.1 m/s)"),
    dict(what="volleyball power jump serve, youth elite men, ball speed", low=round((103.0 - 7.0) / 3.6, 1),
         high=round((103.0 + 7.0) / 3.6, 1), unit="m/s",
         source="Lima et al. (2020), Proc IMechE Part P: J Sports Eng Technol, doi:10.1177/"
         "1754337120971448 (150 serves of the French youth national team, 103.0 +/- 7.0 km/h; "
         "the band is mean +/- SD)"),
    dict(what="baseball fastball, 411 pitches by 100 pitchers, ball speed",
         low=round(summary_value("ball_speed", "q1"), 1), high=round(summary_value("ball_speed", "q3"), 1),
         unit="m/s", source=PITCHING_SOURCE),
    dict(what="baseball fastball, peak elbow extension velocity",
         low=round(math.degrees(summary_value("peak_elbow_extension_velocity", "q1"))),
         high=round(math.degrees(summary_value("peak_elbow_extension_velocity", "q3"))),
         unit="deg/s", source=PITCHING_SOURCE),
]



def wrist_support() -> tuple[bool, str]:
    """Whether the package has default wrist actuators (three-segment arms)."""
    try:
        act = default_arm_actuators("male", segments=3, forearm=FOREARM)
        de_leva_arm("male", segments=3)
        human_rom(3, forearm=FOREARM)
    except (TypeError, ValueError, KeyError) as exc:
        return False, f"ocp.actuators.default_arm_actuators has no wrist actuators ({exc})"
    if act.n != 3:
        return False, f"default_arm_actuators(segments=3) returned {act.n} joints"
    return True, "default_arm_actuators(sex, segments=3, forearm=...) has wrist actuators"


def muscle_actuators(sex: str, n: int) -> ArmActuators:
    """The default torque generators of ``sex``'s arm of ``n`` segments (three: forearm
    :data:`FOREARM`), ``ocp.actuators.default_arm_actuators``."""
    if n == 2:
        return default_arm_actuators(sex)
    return default_arm_actuators(sex, segments=n, forearm=FOREARM)


def ideal_actuators(act: ArmActuators) -> ArmActuators:
    """Ideal torque sources at the isometric strengths of ``act``'s generators: no
    torque-velocity limit, instant activation (IdealTorque, tau_max_pos/neg = tau_iso)."""
    vals = act.unpack(act.default_params())
    out = []
    for j in act.joints:
        (_, lp, _), (_, ln, _) = j.generators
        out.append(IdealTorque(j.name, vals[f"{j.name}.{lp}.tau_iso"], vals[f"{j.name}.{ln}.tau_iso"]))
    return ArmActuators(out)


@dataclasses.dataclass
class Case:
    """One arm and task: the chain, and the strike problem with either kind of actuators."""

    sex: str
    n: int
    task: str
    chain: Chain
    problems: dict

    @property
    def group(self) -> str:
        return f"{self.sex}_{self.n}seg_{self.task}"


def initial_angles(n: int) -> tuple[float, ...]:
    """The initial segment angles (rad): upper arm at :data:`SHOULDER0_DEG`, elbow flexed
    :data:`ELBOW0_RAD`, (three segments) the wrist extended :data:`WRIST0_RAD`."""
    q1 = math.radians(SHOULDER0_DEG)
    q = [q1, q1 - ELBOW0_RAD]
    if n == 3:
        q.append(q[1] - WRIST0_RAD)  # joint angle q2 - q3 = +WRIST0: extension (pronated)
    return tuple(q)


def ranges_of_motion(n: int) -> dict:
    """The joints' ranges of motion (rad, joint angles of ``ocp.model.human_rom``): the
    shoulder's alpha in [3 pi/2 - 180 deg, 3 pi/2], elbow and wrist by AAOS."""
    rom = human_rom(n) if n == 2 else human_rom(n, forearm=FOREARM)
    # flexion angle = 3 pi/2 - alpha (hanging: alpha = 3 pi/2, forward horizontal: pi, overhead: pi/2)
    out = {"shoulder": (1.5 * math.pi - math.radians(SHOULDER_FLEXION_MAX_DEG), 1.5 * math.pi)}
    for name, r in zip(joint_names(n)[1:], rom[1:]):
        out[name] = tuple(r)
    return out


def make_case(sex: str, n: int, task: str, activation: str = "dynamics") -> Case:
    """The case of ``sex``'s arm of ``n`` segments and ``task`` (``"hand"`` or ``"ball"``).

    Parameters
    ----------
    sex : {"male", "female"}
    n : {2, 3}
        Segments (three: with the hand).
    task : {"hand", "ball"}
        The objective: the hand's forward velocity, or that of a :data:`BALL_MASS` kg ball
        (a point mass at the distal end of the distal segment).
    activation : {"dynamics", "drive_smoothed"}
        The form of the muscle generators' activation dynamics (the same model,
        docs/activation_drive.md): ``"dynamics"`` (default) has the excitations as controls,
        ``"drive_smoothed"`` the drives of the same rates (fewer IPOPT iterations). The ideal
        problem has no activation and is the same in both.

    Returns
    -------
    Case
        Its problems ``"muscle"`` (default generators) and ``"ideal"``
        (:func:`ideal_actuators`): release in :data:`HORIZON` s, alpha <= pi at release,
        the ranges of motion along the path, at rest and relaxed at t = 0.

    Raises
    ------
    FieldError
        An unknown ``activation`` (field ``"activation"``).
    """
    if activation not in ACTIVATIONS:
        raise FieldError("activation", f"activation: expected one of {ACTIVATIONS}, got {activation!r}")
    base = de_leva_arm(sex, segments=n)
    if task == "ball":
        chain = Chain(base.segments, g=base.g, coordinate_names=base.coordinate_names,
                      point_masses=(PointMass(n - 1, float(base.lengths[-1]), BALL_MASS, "ball"),))
        kw = dict(objective="point_speed", point="ball")
    else:
        chain, kw = base, dict(objective="hand_speed")
    act = muscle_actuators(sex, n)
    problems = {}
    muscle = act if activation == "dynamics" else act.with_activation(activation)
    for kind, a in (("muscle", muscle), ("ideal", ideal_actuators(act))):
        problems[kind] = StrikeProblem(
            chain, horizon=HORIZON, actuators=a, direction=DIRECTION,
            x0=initial_angles(n) + (0.0,) * n, rom=ranges_of_motion(n),
            terminal_bounds={chain.coordinate_names[0]: (-np.inf, RELEASE_ALPHA_MAX)}, **kw)
    return Case(sex, n, task, chain, problems)


def actuator_table(sexes, segments) -> list[dict]:
    """The default-parameter rows used (docs/actuators.md), plus the ideal sources' box."""
    joints = set(joint_names(max(segments)))
    return [dataclasses.asdict(r) for r in DEFAULT_PARAMETERS if r.sex in sexes and r.joint in joints]


def outcome_row(o: Outcome, budget: dict, tim: dict) -> dict:
    """One row of ``strategies.csv`` (docs/human_strike.md): the outcome, its energy split
    (``budget`` of :func:`ocp.analysis.energy_split`) and timing
    (:func:`ocp.analysis.strike_timing`)."""
    n = o.case.n
    tr = o.traj
    row = dict(case=o.label, group=o.case.group, arm=o.case.sex, segments=n, task=o.case.task,
               strategy=o.name, base_strategy=o.strategy, actuators=o.kind,
               body_mass_kg=DE_LEVA_REFERENCE[o.case.sex][0], height_m=DE_LEVA_REFERENCE[o.case.sex][1],
               objective="ball forward velocity" if o.case.task == "ball" else "hand forward velocity",
               speed_forward_m_s=o.speed, hand_speed_m_s=float(tr.hand_speed[-1]),
               release_time_s=o.t_release, release_bound=o.bound, delay_s=o.delay,
               lock_until_s=o.lock_until, status=o.status, success=o.status == "verified",
               speed_ignoring_rom_m_s=o.speed_ignoring_rom,
               release_time_ignoring_rom_s=o.t_release_ignoring_rom,
               leaves_rom=bool(np.isfinite(o.rom.get("t", np.nan))),
               t_leaves_rom_s=o.rom.get("t", np.nan), rom_joint=o.rom.get("joint", ""),
               rom_side=o.rom.get("side", ""), rom_worst_deg=o.rom.get("worst_deg", 0.0),
               physical=is_physical(tr, o.case.problems[o.kind], o.speed),  # issue 18: within every range
               alpha_release_rad=float(tr.q[-1, 0]),
               max_work_energy_residual_J=float(np.abs(tr.work_energy_residual).max()))
    r = o.result
    if r is not None:
        v, s = r.verification, r.search
        row.update(speed_collocation_m_s=r.speed_final, resim_rel_error=v.resim_rel_error,
                   state_rel_dev=v.state_rel_dev, mesh_intervals=r.N, iterations=r.iterations,
                   starts=s.n_starts, starts_converged=s.starts_converged, starts_rejected=s.rejected,
                   distinct_optima=len(s.distinct_optima),
                   solve_time_s=float(r.starts["solve_time_s"].sum()))
    else:
        row.update(speed_collocation_m_s=np.nan, resim_rel_error=np.nan, state_rel_dev=np.nan,
                   mesh_intervals=0, iterations=0, starts=0, starts_converged=0, starts_rejected=0,
                   distinct_optima=0, solve_time_s=0.0)
    # the brief's names for the forearm (sub-chain 2: forearm and hand)
    row.update(forearm_energy_gain_J=budget["subchain2_energy_gain_J"],
               transfer_to_forearm_J=budget["transfer_joint2_J"],
               lock_work_on_forearm_J=budget["lock_work_on_subchain2_J"],
               distal_muscle_work_on_forearm_J=budget["actuator_work_on_subchain2_J"],
               whip_share=budget["whip_share_joint2"], control_share=budget["actuator_share_joint2"],
               # both splits by name (docs/joint_power.md): whip_share is the segment-power one
               whip_share_segment_power=budget["whip_share_segment_power_joint2"],
               whip_share_joint_power=budget["whip_share_joint_power_joint2"],
               moment_transfer_to_forearm_J=budget["subchain2_moment_transfer_J"],
               generation_at_distal_joints_J=budget["subchain2_generation_J"])
    row.update({k: v for k, v in budget.items()})
    row.update(tim)
    row["message"] = o.message
    return row

