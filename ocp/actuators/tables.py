"""Default actuator parameters: ONE table, each row with its basis and source, and the default arm.

:data:`DEFAULT_PARAMETERS` (rows :class:`ParameterRow`) and the constructors that read it:
:func:`default_generator`, :func:`default_joint_actuator`, :func:`default_arm_actuators`; the
sign convention of the positive generators, :data:`POSITIVE_LABELS`. See docs/actuators.md.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Mapping

from ocp.actuators.arm import ArmActuators
from ocp.actuators.curves import TAU_ACT, TAU_DEACT
from ocp.actuators.generator import TorqueGenerator
from ocp.actuators.ideal import IdealTorque
from ocp.actuators.joint import _LABELS, JointActuator

__all__ = ["POSITIVE_LABELS", "DEFAULT_PARAMETERS", "ParameterRow", "default_generator",
           "default_joint_actuator", "default_arm_actuators"]

#: Which anatomical direction the positive generator of each arm joint is (see the docstring of
#: :mod:`ocp.actuators`);
#: the wrist's with the forearm supinated, as :func:`ocp.model.human_rom` by default.
POSITIVE_LABELS = {"shoulder": "extension", "elbow": "extension", "wrist": "extension"}
#: Forearm postures of the wrist's sign convention (:func:`ocp.model.human_rom`): pronated swaps it.
_FOREARMS = ("supinated", "pronated")


@dataclass(frozen=True)
class ParameterRow:
    """One default value: who, which joint and direction, which quantity, its value in SI, how it was
    obtained (``basis``: measured / fitted / derived / typical / assumed) and its source."""

    sex: str
    joint: str
    direction: str
    quantity: str
    value: float
    unit: str
    basis: str
    source: str


_GYMNAST = ("'Gymnast' data set of the Millard2016TorqueMuscle model, table GymnastWholeBody in RBDL "
            "addons/muscle/Millard2016TorqueMuscle.cc (github.com/rbdl/rbdl), documented in "
            "Millard2016TorqueMuscle.h (Millard, Kleesattel, Harant & Mombaur, 'A reduced muscle model "
            "and planar musculoskeletal model fit for the synthesis of whole body movements'): one elite "
            "male gymnast (21 y, 69.6 kg, 1.732 m); shoulder "
            "flexion/extension from Jackson (2010, PhD thesis, Loughborough University), elbow from "
            "Kentel, King & Mitchell (2011, J Appl Biomech 27:345-354) scaled to Jackson's subject; "
            "C2 Bezier fits to those studies' subject-specific maximal-torque functions")
_SHOULDER_POP = ("'Dynamic shoulder flexion strength for use in occupational risk analysis and clinical "
                 "assessment' (26 men, 25 women, KIN-COM dynamometer; abstract: mean male static flexion "
                 "torque 89.9 N m at 0 deg, women on average half of men), abstract at "
                 "discovery.researcher.life/article/dynamic-shoulder-flexion-strength-for-use-in-"
                 "occupational-risk-analysis-and-clinical-assessment/b47a5faff0d03305b1b2502dd9eae97c "
                 "(authors and year not established here)")
_SHOULDER_RATIO = ("'Isokinetic testing of shoulder strength: normal values', Arch Phys Med Rehabil "
                   "1985;66(6):384-6, PMID 4004537 (31 volunteers: extension stronger than flexion by "
                   "5:4 at both speeds), abstract at ncbi.nlm.nih.gov/pubmed/4004537")
_ELBOW_WOMEN = ("'Muscle strength and contractile kinetics of isometric elbow flexion in girls and women', "
                "Pediatr Exerc Sci 2009;21(3):354-64, doi:10.1123/pes.21.3.354, PMID 19827458 (15 young "
                "women: isometric peak torque 40.5 +/- 8.3 N m)")
_ELBOW_RATIO = ("Lategan L & Kruger PE (2003). Normative isokinetic peak torque values for elbow flexion "
                "and extension in young South African men. Afr J Phys Health Educ Recreat Dance, special "
                "edition, 165-172 (199 men, Cybex 340: flexion/extension ratio 119 %), "
                "ajol.info/index.php/ajpherd/article/view/24648")
_OPENSIM_ACT = ("OpenSim DeGrooteFregly2016Muscle / MeyerFregly2016Muscle property defaults "
                "(activation_time_constant 0.015 s, deactivation_time_constant 0.060 s; opensim-core, "
                "OpenSim/Actuators/), the model of De Groote, Kinney, Rao & Fregly (2016), Ann Biomed Eng, "
                "doi:10.1007/s10439-016-1591-9; typical values, not measured for the arm")


_GYMNAST_WRIST = ("'Gymnast' data set of the Millard2016TorqueMuscle model, table GymnastWholeBody in RBDL "
                  "addons/muscle/Millard2016TorqueMuscle.cc (github.com/rbdl/rbdl), rows joint 5 (wrist), "
                  "direction 0 (extension) and 1 (flexion); documented in Millard2016TorqueMuscle.h: the "
                  "same elite male gymnast (21 y, 69.6 kg, 1.732 m) as the shoulder rows, 'Wrist "
                  "ext/flexion directly from Jackson' (Jackson 2010, PhD thesis, Loughborough "
                  "University); C2 Bezier fits to that subject's maximal-torque functions")
_WRIST_POP = ("Delp SL, Grierson AE & Buchanan TS (1996), 'Maximum isometric moments generated by the wrist "
              "muscles in flexion-extension and radial-ulnar deviation', J Biomech 29(10):1371-1375: 10 "
              "healthy adult males, shoulder abducted 90 deg, elbow flexed 90 deg, forearm constrained; "
              "peak isometric flexion moment 12.2 +/- 3.7 N m (range 5.2-18.7), extension 7.1 +/- 2.1 N m "
              "(3.4-9.4). Abstract read at discovery.researcher.life/topic/radial-ulnar-deviation/7714312 "
              "(the page does not name the paper: title, authors and journal as commonly cited, "
              "not confirmed there)")
_WRIST_SEX_RATIO = ("Napper AD, Sayal MK, Holmes MWR & Cudlip AC (2023), 'Sex differences in wrist strength: "
                    "a systematic review', PeerJ 11:e16557, doi:10.7717/peerj.16557, PMID 38107569 (25 "
                    "studies: females produce about 60-65 % of male flexion/extension strength), abstract "
                    "at ouci.dntb.gov.ua/en/works/4EweEOK9")
#: Women's wrist flexion/extension strength relative to men's: the middle of Napper et al.'s 60-65 %.
_WRIST_FEMALE_RATIO = 0.625


def _G_from_half(f_half: float) -> float:
    """Hill curvature with f(w_max / 2) = f_half: 0.5 / (1 + G / 2) = f_half -> G = 1 / f_half - 2."""
    return 1.0 / f_half - 2.0


def _rows():
    rows = []
    # male: the Gymnast data set (tau_iso, w_max, tv at -w_max, tv at w_max/2 -> G)
    gym = {("shoulder", "extension"): (127.401, 16.249, 1.1, 0.250134, _GYMNAST),
           ("shoulder", "flexion"): (91.1388, 19.0764, 1.23011, 0.249656, _GYMNAST),
           ("elbow", "extension"): (69.8728, 18.45, 1.31709, 0.189676, _GYMNAST),
           ("elbow", "flexion"): (101.384, 18.1, 1.37223, 0.189909, _GYMNAST),
           ("wrist", "extension"): (15.5653, 36.5472, 1.16875, 0.115356, _GYMNAST_WRIST),
           ("wrist", "flexion"): (39.2252, 36.3901, 1.14, 0.115456, _GYMNAST_WRIST)}
    for (joint, d), (tau, wmax, fecc, fhalf, src) in gym.items():
        rows += [
            ParameterRow("male", joint, d, "tau_iso", tau, "N m", "fitted (elite athlete)", src),
            ParameterRow("male", joint, d, "w_max", wmax, "rad/s", "fitted (elite athlete)", src),
            ParameterRow("male", joint, d, "curvature", round(_G_from_half(fhalf), 4), "-",
                         f"derived: G = 1/f - 2 from the tabulated f(w_max/2) = {fhalf}", src),
            ParameterRow("male", joint, d, "ecc_plateau", fecc, "-",
                         "fitted: the tabulated f_v at -w_max, used as the plateau", src),
        ]
    # female: population data where published, the rest derived or assumed (said per row)
    sf = 0.5 * 89.9
    fem_tau = {
        ("shoulder", "flexion"): (round(sf, 1), "derived: 1/2 x the male mean 89.9 N m of the same study",
                                  _SHOULDER_POP),
        ("shoulder", "extension"): (round(1.25 * sf, 1), "derived: female flexion x 5/4 (sex-pooled ratio)",
                                    f"{_SHOULDER_POP}; {_SHOULDER_RATIO}"),
        ("elbow", "flexion"): (40.5, "measured (isometric, 15 young women)", _ELBOW_WOMEN),
        ("elbow", "extension"): (round(40.5 / 1.19, 1),
                                 "derived: female flexion / 1.19 (ratio measured in men)",
                                 f"{_ELBOW_WOMEN}; {_ELBOW_RATIO}"),
    }
    wrist_src = f"{_WRIST_POP}; {_WRIST_SEX_RATIO}"
    for d, male_mean in (("flexion", 12.2), ("extension", 7.1)):
        fem_tau["wrist", d] = (round(_WRIST_FEMALE_RATIO * male_mean, 1),
                               f"derived: 0.625 x the male population mean {male_mean} N m (isometric, "
                               "10 men; women/men ratio of a systematic review)", wrist_src)
    for (joint, d), (tau, basis, src) in fem_tau.items():
        rows.append(ParameterRow("female", joint, d, "tau_iso", tau, "N m", basis, src))
        for r in [r for r in rows if r.sex == "male" and r.joint == joint and r.direction == d
                  and r.quantity != "tau_iso"]:
            rows.append(replace(r, sex="female", basis="assumed: the male value (no female data found)"))
    for sex in ("male", "female"):
        for joint in _DEFAULT_JOINTS:
            for d in _LABELS:
                rows += [ParameterRow(sex, joint, d, "tau_act", TAU_ACT, "s", "typical", _OPENSIM_ACT),
                         ParameterRow(sex, joint, d, "tau_deact", TAU_DEACT, "s", "typical", _OPENSIM_ACT)]
    return tuple(rows)


_SEXES = ("male", "female")
#: Joints with default parameters, proximal first: the two-segment arm's, then the wrist.
_DEFAULT_JOINTS = ("shoulder", "elbow", "wrist")

#: The one table of default actuator parameters (SI): male from the Gymnast data set, female from
#: population studies where published; every row has its basis and its source.
DEFAULT_PARAMETERS: tuple[ParameterRow, ...] = _rows()


def _lookup(sex: str, joint: str, direction: str) -> dict[str, ParameterRow]:
    if sex not in _SEXES:
        raise ValueError(f"sex must be one of {_SEXES}, got {sex!r}")
    if joint not in _DEFAULT_JOINTS:
        raise ValueError(f"unknown joint {joint!r}: default parameters exist for {_DEFAULT_JOINTS}")
    if direction not in _LABELS:
        raise ValueError(f"unknown direction {direction!r}: must be one of {_LABELS}")
    key = (sex, joint, direction)
    return {r.quantity: r for r in DEFAULT_PARAMETERS if (r.sex, r.joint, r.direction) == key}


def _positive_label(joint: str, forearm: str) -> str:
    """The positive generator's direction at ``joint``: :data:`POSITIVE_LABELS`, the wrist's swapped
    with the forearm pronated (the sign convention of :func:`ocp.model.human_rom`)."""
    if forearm not in _FOREARMS:
        raise ValueError(f"forearm must be one of {_FOREARMS}, got {forearm!r}")
    pos = POSITIVE_LABELS[joint]
    if joint == "wrist" and forearm == "pronated":
        pos = _LABELS[1 - _LABELS.index(pos)]
    return pos


def default_generator(joint: str, direction: str, sex: str = "male", **overrides) -> TorqueGenerator:
    """The default TorqueGenerator of ``joint`` ("shoulder"/"elbow"/"wrist") in ``direction``
    ("flexion"/"extension") from :data:`DEFAULT_PARAMETERS`; ``overrides`` replace fields."""
    rows = _lookup(sex, joint, direction)
    kw = {q: r.value for q, r in rows.items()}
    sources = list(dict.fromkeys(r.source for r in rows.values()))
    kw.update(name=f"{sex} {joint} {direction}", source=" | ".join(sources))
    kw.update(overrides)
    return TorqueGenerator(**kw)


def default_joint_actuator(joint: str, sex: str = "male", forearm: str = "supinated",
                           **overrides) -> JointActuator:
    """The default JointActuator of an arm joint, positive generator per :data:`POSITIVE_LABELS`.

    ``forearm`` ("supinated", default, or "pronated") only matters at the wrist: it decides
    whether a positive wrist torque (towards increasing ``theta_3 = q3 - q2``) is extension
    (supinated) or flexion (pronated), as in :func:`ocp.model.human_rom`.
    """
    if joint not in POSITIVE_LABELS:
        raise ValueError(f"unknown joint {joint!r}: default actuators exist for {tuple(POSITIVE_LABELS)}")
    pos = _positive_label(joint, forearm)
    neg = _LABELS[1 - _LABELS.index(pos)]
    return JointActuator(joint, default_generator(joint, pos, sex, **overrides),
                         default_generator(joint, neg, sex, **overrides), positive_label=pos)


def _segments(segments) -> int:
    if isinstance(segments, bool) or segments not in (2, 3):
        raise ValueError("segments must be 2 (shoulder and elbow) or 3 (shoulder, elbow and wrist), "
                         f"got {segments!r}")
    return int(segments)


def default_arm_actuators(sex: str = "male", ideal: Mapping[str, float] | None = None,
                          segments: int = 2, forearm: str = "supinated", **overrides) -> ArmActuators:
    """The arm's actuators with default parameters: shoulder and elbow, and the wrist for 3 segments.

    Parameters
    ----------
    sex : {"male", "female"}
    ideal : mapping joint -> tau_max (N m), optional
        Joints to drive with a symmetric :class:`IdealTorque` instead (e.g. ``{"shoulder": 30.0}``).
    segments : {2, 3}
        As :func:`ocp.model.de_leva_arm`: 2 (default) for shoulder and elbow, 3 adds the wrist.
    forearm : {"supinated", "pronated"}
        The wrist's sign convention (see :func:`default_joint_actuator`); as
        :func:`ocp.model.human_rom`, supinated by default.
    **overrides
        TorqueGenerator fields for every generator, e.g. ``activation="direct"``.
    """
    joints = _DEFAULT_JOINTS[:_segments(segments)]
    valid = sorted({f.name for f in fields(TorqueGenerator)} - {"name", "source"})
    bad = sorted(set(overrides) - set(valid))
    if bad:
        raise ValueError(f"unknown TorqueGenerator field(s) {bad}; valid: {valid}")
    if forearm not in _FOREARMS:
        raise ValueError(f"forearm must be one of {_FOREARMS}, got {forearm!r}")
    ideal = dict(ideal or {})
    unknown = sorted(set(ideal) - set(joints))
    if unknown:
        raise ValueError(f"ideal: unknown joint(s) {unknown}; joints: {list(joints)}")
    return ArmActuators([IdealTorque(j, ideal[j]) if j in ideal
                         else default_joint_actuator(j, sex, forearm, **overrides) for j in joints])
