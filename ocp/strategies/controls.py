"""Controls of the forward strategies: each joint's agonist fully on from its onset.

A strategy is given by the onset time of each joint's agonist (s; ``inf``: never): the
free whip (shoulder only), simultaneous activation (every joint at t = 0) and the delay
strategy (the distal joints at d). The *agonist* of a joint is its positive generator (or
the ideal source's positive side): the one that turns the distal segment forward
(:func:`ocp.analysis.timing.agonist_index`).
"""

from __future__ import annotations

import math

import numpy as np

from ocp.actuators import ArmActuators
from ocp.analysis.timing import agonist_index
from ocp.simulation.inputs import Piecewise

__all__ = ["agonist_index", "agonist_vector", "onsets_of", "control_input", "mesh_controls"]


def agonist_vector(act: ArmActuators, joints) -> np.ndarray:
    """Controls with the agonists of ``joints`` at their upper bound, everything else at rest."""
    lb, ub = act.control_bounds()
    u = np.clip(0.0, lb, ub)
    for j in joints:
        k = agonist_index(act)[j]
        u[k] = ub[k]
    return u


def onsets_of(strategy: str, n: int, d: float = 0.0) -> list[float]:
    """Onset time of each joint's agonist (s; inf: never) of a forward strategy.

    Parameters
    ----------
    strategy : {"free_whip", "simultaneous", "delay"}
    n : int
        Number of joints (segments).
    d : float
        The delay strategy's onset of the distal agonists, s.
    """
    if strategy == "free_whip":
        return [0.0] + [math.inf] * (n - 1)
    if strategy == "simultaneous":
        return [0.0] * n
    return [0.0] + [float(d)] * (n - 1)


def control_input(act: ArmActuators, onsets, t_end: float):
    """The controls of ``onsets`` on [0, t_end] (s): a constant vector, or a
    :class:`~ocp.simulation.inputs.Piecewise` input switching at each onset."""
    times = sorted({0.0} | {o for o in onsets if 0.0 < o < t_end})
    rows = [agonist_vector(act, [j for j, o in enumerate(onsets) if o <= t]) for t in times]
    if len(times) == 1:
        return rows[0]
    return Piecewise(np.r_[times, t_end], np.array(rows))


def mesh_controls(act: ArmActuators, onsets, T: float, N: int) -> np.ndarray:
    """The same profile on an N-interval mesh over [0, T] (nu, N): a start for the optimiser."""
    mids = (np.arange(N) + 0.5) * T / N
    return np.array([agonist_vector(act, [j for j, o in enumerate(onsets) if o <= t])
                     for t in mids]).T

