"""Presets of the mechanical model: the paper's arm and human arms.

:func:`paper_arm` is the paper's Table 1 arm; :func:`de_leva_arm` builds human
arms from de Leva (1996), male and female, scaled by body mass and height;
:func:`human_rom` gives sagittal-plane ranges of motion of the elbow and wrist.
"""

from __future__ import annotations

import math
import operator
from typing import NamedTuple

from ocp.model.chain import G_EARTH, Chain, Segment, _combine, check_real

__all__ = ["paper_arm", "de_leva_arm", "human_rom", "DE_LEVA_REFERENCE", "DE_LEVA_ARM",
           "DeLevaSegment", "HUMAN_ROM_DEG", "HUMAN_ROM_SOURCES"]


def paper_arm(g: float = G_EARTH) -> Chain:
    """The paper's Table 1 arm: L = 1 m, m = 0.5 kg, I = 0.02 kg m^2, CM mid-segment.

    Returns
    -------
    Chain
        Two segments, ``upper_arm`` and ``forearm_hand``, coordinates
        ``alpha`` and ``beta``.
    """
    return Chain.from_arrays(
        lengths=[1.0, 1.0], masses=[0.5, 0.5], inertias=[0.02, 0.02], g=g,
        names=["upper_arm", "forearm_hand"],
    )


class DeLevaSegment(NamedTuple):
    """One row of de Leva (1996) Table 4, in the table's own units.

    ``length_mm`` is the mean longitudinal length of the reference subjects
    (:data:`DE_LEVA_REFERENCE`), ``mass_pct`` the segment mass in % of body mass,
    ``com_pct`` the CM position in % of the length from the proximal endpoint
    (``endpoints[0]``), and ``r_sag_pct``, ``r_trans_pct``, ``r_long_pct`` the radii
    of gyration about the CM in % of the length, about the sagittal (antero-posterior),
    transverse (medio-lateral) and longitudinal axes.
    """

    endpoints: tuple[str, str]
    length_mm: float
    mass_pct: float
    com_pct: float
    r_sag_pct: float
    r_trans_pct: float
    r_long_pct: float


#: de Leva (1996) reference subjects: (body mass kg, stature m), the mean values of
#: Zatsiorsky et al.'s samples (100 men, 15 women) that Table 4's lengths belong to.
DE_LEVA_REFERENCE = {"male": (73.0, 1.741), "female": (61.9, 1.735)}

#: de Leva (1996), Table 4, the arm rows ("Upper arm" SJC-EJC, "Forearm" EJC-WJC,
#: "Hand" WJC-MET3). SJC, EJC, WJC: shoulder, elbow, wrist joint centres; MET3: the
#: 3rd metacarpale, the distal end of the 3rd metacarpal (the knuckle of the middle
#: finger), **not** the fingertip. Checked against BMClab/BMC data/BSPmale_ZdeLeva.txt
#: and BSPfemale_ZdeLeva.txt (mass, CM, radii), R. Gurchiek's deleva.m (gurchiek/nms-dyn;
#: lengths, mass, CM, radii), pyomeca/biobuddy biobuddy/characteristics/de_leva.py (upper
#: arm and forearm: lengths over stature, mass, CM, radii) and pyomeca/biorbd
#: examples/python3/de_leva (mass, CM, radii): all agree on these rows. The MET3 hand row
#: is also consistent with Table 4's alternative hand WJC-DAC3 (187.9 / 170.1 mm, CM
#: 36.24 / 34.27 %, Sag 28.8 / 24.4 %, Trans 23.5 / 20.8 %, male / female): the CM and
#: the radii are the same distances in mm. Disagreements between the copies (other rows)
#: are listed in docs/model.md.
DE_LEVA_ARM = {
    "male": {
        "upper_arm": DeLevaSegment(("SJC", "EJC"), 281.7, 2.71, 57.72, 28.5, 26.9, 15.8),
        "forearm": DeLevaSegment(("EJC", "WJC"), 268.9, 1.62, 45.74, 27.6, 26.5, 12.1),
        "hand": DeLevaSegment(("WJC", "MET3"), 86.2, 0.61, 79.00, 62.8, 51.3, 40.1),
    },
    "female": {
        "upper_arm": DeLevaSegment(("SJC", "EJC"), 275.1, 2.55, 57.54, 27.8, 26.0, 14.8),
        "forearm": DeLevaSegment(("EJC", "WJC"), 264.3, 1.38, 45.59, 26.1, 25.7, 9.4),
        "hand": DeLevaSegment(("WJC", "MET3"), 78.0, 0.56, 74.74, 53.1, 45.4, 33.5),
    },
}

#: Sagittal-plane ranges of motion, degrees from the neutral (straight) position, in the
#: anatomical sense: the AAOS values (American Academy of Orthopaedic Surgeons, 1965,
#: *Joint Motion: Method of Measuring and Recording*), as tabulated in Norkin & White,
#: *Measurement of Joint Motion: A Guide to Goniometry*, Table A.1: elbow flexion
#: 0-150 deg with extension to 0 (no hyperextension), wrist flexion 0-80 deg and
#: extension 0-70 deg. See :data:`HUMAN_ROM_SOURCES` for the comparison values.
HUMAN_ROM_DEG = {
    "elbow": {"flexion": 150.0, "extension": 0.0},
    "wrist": {"flexion": 80.0, "extension": 70.0},
}

#: Where :data:`HUMAN_ROM_DEG` comes from, and what other normative data say (mean
#: values, degrees; Norkin & White Table A.1 lists all of them).
HUMAN_ROM_SOURCES = {
    "AAOS (1965), via Norkin & White Table A.1 (used)":
        {"elbow_flexion": 150, "elbow_extension": 0, "wrist_flexion": 80, "wrist_extension": 70},
    "Boone & Azen (1979), J Bone Joint Surg Am 61:756-759, 109 males, means":
        {"elbow_flexion": 143, "wrist_flexion": 76, "wrist_extension": 75},
    "AMA Guides (normal at least these), via Norkin & White Table A.1":
        {"elbow_flexion": 140, "elbow_extension": 0, "wrist_flexion": 60, "wrist_extension": 60},
}

_SEXES = ("male", "female")


def _positive(value, name: str, unit: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = check_real(value, name)
    if v <= 0:
        raise ValueError(f"{name} must be > 0 {unit}, got {v}")
    return v


def _segment_count(segments) -> int:
    ok = not isinstance(segments, bool)
    try:
        k = operator.index(segments) if ok else None
    except TypeError:
        k = None
    if k not in (2, 3):
        raise ValueError("segments must be 2 (upper arm; forearm and hand as one segment) or 3 "
                         f"(upper arm, forearm, hand), got {segments!r}")
    return k


def de_leva_arm(sex: str = "male", body_mass: float | None = None, height: float | None = None,
                segments: int = 2, g: float = G_EARTH) -> Chain:
    """A human arm from de Leva (1996), Table 4, scaled by body mass and height.

    de Leva, P. (1996). Adjustments to Zatsiorsky-Seluyanov's segment inertia
    parameters. *J. Biomech.* 29(9), 1223-1230, Table 4 (values used, male / female;
    lengths are those of the reference subjects, 73.0 kg / 1.741 m and
    61.9 kg / 1.735 m):

    ========== ========= ============= =========== ============== ===============
    segment    endpoints length (mm)   mass (%)    CM (% of L     r about the CM
                                                   from proximal) (Trans, % of L)
    ========== ========= ============= =========== ============== ===============
    upper arm  SJC-EJC   281.7 / 275.1 2.71 / 2.55 57.72 / 57.54  26.9 / 26.0
    forearm    EJC-WJC   268.9 / 264.3 1.62 / 1.38 45.74 / 45.59  26.5 / 25.7
    hand       WJC-MET3  86.2 / 78.0   0.61 / 0.56 79.00 / 74.74  51.3 / 45.4
    ========== ========= ============= =========== ============== ===============

    **Which radius of gyration.** Table 4 gives radii about the sagittal (Sag),
    transverse (Trans) and longitudinal axes. The *sagittal axis* is the
    antero-posterior axis (it lies in the sagittal plane; rotation about it is
    ab/adduction in the frontal plane), the *transverse axis* the medio-lateral axis
    (rotation about it is flexion/extension in the sagittal plane). A sagittal-plane
    (overarm) strike rotates about the medio-lateral axis, so this preset uses the
    **Trans** column (26.9 / 26.5 / 51.3 % male), not the Sag one (28.5 / 27.6 /
    62.8 %) used before. The shapes confirm the reading: the flat hand and the wide
    trunk have their larger radius in the Sag column (about the antero-posterior
    axis, across their width), the head, deeper than wide, in the Trans column
    (R. Gurchiek's deleva.m reaches the same reading; BMClab's notes give Trans as
    "rotation at the sagittal plane"). The longitudinal radius (about the segment's
    own axis) plays no role in a planar model.

    Parameters
    ----------
    sex : {"male", "female"}
        Which of de Leva's columns. For compatibility, a number in this first place
        is the body mass (``de_leva_arm(73.0)`` is the male arm of 73 kg).
    body_mass : float, kg, optional
        Whole-body mass; segment masses are its de Leva fractions. Default the
        reference subject's (73.0 kg male, 61.9 kg female).
    height : float, m, optional
        Stature; segment lengths scale with ``height / reference stature`` (1.741 m
        male, 1.735 m female), CM positions and radii of gyration are fractions of
        length, so the inertias scale with ``body_mass * height**2``. Default the
        reference stature.
    segments : {2, 3}
        3: ``upper_arm``, ``forearm``, ``hand`` (coordinates q1, q2, q3). 2:
        ``upper_arm`` and ``forearm_hand`` (alpha, beta), the hand laid along the
        forearm axis (a straight wrist) and lumped with it: total mass, mass-weighted
        CM, inertia about the combined CM by the parallel-axis theorem.
    g : float, m/s^2

    Returns
    -------
    Chain
        The distal endpoint ("hand") of the chain is de Leva's MET3, the 3rd
        metacarpale (the middle finger's knuckle), not the fingertip; the fingers'
        mass is in the hand segment.

    Raises
    ------
    ValueError
        Non-positive or non-finite body mass or height (height in metres: more than
        10 is refused as a likely centimetre value), unknown sex, ``segments`` not 2
        or 3.
    """
    if not isinstance(sex, str):  # legacy call de_leva_arm(body_mass, ...)
        if body_mass is not None:
            raise ValueError(f"body_mass given twice: positionally ({sex!r}, in place of sex) "
                             f"and as body_mass={body_mass!r}")
        sex, body_mass = "male", sex
    key = sex.strip().lower()
    if key not in _SEXES:
        raise ValueError(f"sex must be 'male' or 'female', got {sex!r} (if this was meant as the "
                         "body mass: body_mass must be a real number, in kg)")
    ref_mass, ref_height = DE_LEVA_REFERENCE[key]
    body_mass = ref_mass if body_mass is None else _positive(body_mass, "body_mass", "kg")
    height = ref_height if height is None else _positive(height, "height", "m")
    if height > 10.0:
        raise ValueError(f"height must be the stature in metres, got {height} (centimetres?)")
    n = _segment_count(segments)
    scale = height / ref_height
    rows = DE_LEVA_ARM[key]
    parts = {}
    for name, row in rows.items():
        L = row.length_mm / 1000.0 * scale
        m = row.mass_pct / 100.0 * body_mass
        parts[name] = (L, m, row.com_pct / 100.0 * L, m * (row.r_trans_pct / 100.0 * L) ** 2)
    ua, fa, ha = parts["upper_arm"], parts["forearm"], parts["hand"]
    upper = Segment(*ua, name="upper_arm")
    if n == 3:
        return Chain((upper, Segment(*fa, name="forearm"), Segment(*ha, name="hand")), g=g)
    m2, c2, i2 = _combine([(fa[1], fa[2], fa[3]), (ha[1], fa[0] + ha[2], ha[3])])
    return Chain((upper, Segment(fa[0] + ha[0], m2, c2, i2, name="forearm_hand")), g=g)


def human_rom(segments: int = 2, forearm: str = "supinated") -> tuple:
    """Sagittal-plane ranges of motion of the human presets' joints, in this package's angles.

    The joint angle of joint j >= 1 (0-based segments j-1 and j) is the relative
    angle ``q_{j-1} - q_j``: 0 when the two segments are aligned, > 0 when the
    distal one is turned counterclockwise relative to the proximal one (x right,
    y up), which is elbow **flexion**, the way the paper's arm starts
    (``alpha - beta = pi/4``)::

                            /  distal segment turned counterclockwise:
                           /   q_j < q_{j-1}, joint angle > 0 (flexion)
        o=================o - - - - - - -  aligned: joint angle 0 (straight)
        proximal segment   \\
        (angle q_{j-1})     \\  distal segment turned clockwise:
                                q_j > q_{j-1}, joint angle < 0 (extension)

    (x to the right, y up; increasing angles turn a segment clockwise.)

    For the wrist the sign depends on which way the palm faces. With the forearm
    supinated, as in the anatomical position, the palm faces the flexor side of the
    elbow, and palmar flexion turns the hand the same way elbow flexion turns the
    forearm: wrist flexion is ``q2 - q3 > 0``, extension (dorsiflexion) < 0. With
    the forearm pronated (palm facing the extensor side) the two swap.

    Parameters
    ----------
    segments : {2, 3}
        As in :func:`de_leva_arm`: 2 gives the shoulder and the elbow (the wrist is
        rigid, straight), 3 adds the wrist.
    forearm : {"supinated", "pronated"}
        Which way the palm faces (wrist sign, see above).

    Returns
    -------
    tuple
        One entry per joint, proximal first: ``None`` for the shoulder (no range
        given here), then ``(lo, hi)`` in rad: the elbow ``(0, 150 deg)`` and, for
        3 segments, the wrist ``(-70 deg, 80 deg)`` (supinated) or
        ``(-80 deg, 70 deg)`` (pronated): :data:`HUMAN_ROM_DEG`, the AAOS values.
        For :class:`ocp.optimal.problem.StrikeProblem`, ``rom=dict(zip(("elbow", "wrist"),
        human_rom(3)[1:]))``.
    """
    n = _segment_count(segments)
    if forearm not in ("supinated", "pronated"):
        raise ValueError(f"forearm must be 'supinated' or 'pronated', got {forearm!r}")
    elbow = HUMAN_ROM_DEG["elbow"]
    out = [None, (0.0 - math.radians(elbow["extension"]), math.radians(elbow["flexion"]))]
    if n == 3:
        wrist = HUMAN_ROM_DEG["wrist"]
        flex, ext = math.radians(wrist["flexion"]), math.radians(wrist["extension"])
        out.append((-ext, flex) if forearm == "supinated" else (-flex, ext))
    return tuple(out)
