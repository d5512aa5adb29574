"""The mechanical model: segments and chains, presets, joint conventions, dynamics.

``chain`` (segments, point masses, chains), ``presets`` (the paper's arm, de Leva
arms, human ranges of motion), ``conventions`` (joint torques and generalised
forces), ``dynamics`` (the Lagrangian equations of motion as CasADi functions),
``layout`` (where each quantity sits in the packed parameter, state, target, terminal-row
and weight vectors).
"""

from ocp.model.chain import G_EARTH, Chain, PointMass, Segment, _combine, check_real
from ocp.model.layout import ChainLayout, WeightLayout, chain_layout
from ocp.model.presets import (
    DE_LEVA_ARM,
    DE_LEVA_REFERENCE,
    HUMAN_ROM_DEG,
    HUMAN_ROM_SOURCES,
    DeLevaSegment,
    de_leva_arm,
    human_rom,
    paper_arm,
)

__all__ = ["Segment", "PointMass", "Chain", "G_EARTH", "check_real", "paper_arm", "de_leva_arm",
           "human_rom", "DE_LEVA_REFERENCE", "DE_LEVA_ARM", "DeLevaSegment", "HUMAN_ROM_DEG",
           "HUMAN_ROM_SOURCES", "_combine", "ChainLayout", "WeightLayout", "chain_layout"]
