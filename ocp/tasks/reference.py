"""The reference strike: a forward simulation under constant torques, up to the first
instant of an event (the free strike of the paper, up to its first straight-arm instant T*).

:func:`reference_strike` is the one definition of it: the study-file builder
(``[reference]`` tables, :mod:`ocp.studyfile`), the runner (:mod:`ocp.run`), the studies
and :func:`ocp.tasks.paper.reference_strike` (the paper's free strike) all call it.
:func:`reference_row` is its row in a table of strikes, with the keys of
:meth:`ocp.optimal.results.StrikeResult.to_row`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Reference", "EventNotFound", "reference_strike", "reference_row"]


@dataclass
class Reference:
    """The reference strike of a study: a forward simulation from the task's initial state.

    Attributes
    ----------
    name : str
    t_ref : float, s
        First instant of the event (T_ref).
    sim : ocp.simulation.forward.SimulationResult
        The strike on ``[0, t_ref]`` (``n_points`` uniform points, no events).
    probe : ocp.simulation.forward.SimulationResult
        The run on ``[0, search_s]`` where the event was located.
    hand : (float, float), m
        Hand position at ``t_ref``.
    """

    name: str
    t_ref: float
    sim: Any
    probe: Any
    hand: tuple


class EventNotFound(ValueError):
    """The reference strike's event does not occur within the searched time."""


def reference_strike(chain, torque, q0, qd0=None, *, convention: str = "joint",
                     event: str = "straight", search_s: float = 1.0, n_points: int = 1001,
                     name: str = "free") -> Reference:
    """Simulate a strike under constant torques up to the first instant of ``event``.

    Parameters
    ----------
    chain : ocp.model.Chain
    torque : sequence of float, N m
        Constant torques, one per segment, in ``convention``.
    q0 : sequence of float, rad
        Initial segment angles.
    qd0 : sequence of float, rad/s, optional
        Initial angular velocities (default at rest).
    convention : {"joint", "segment"}
    event : str
        An event of :data:`ocp.simulation.forward.EVENTS`; its first instant is T_ref.
    search_s : float, s
        The event is located in a run on ``[0, search_s]`` (``n_points`` points).
    n_points : int
        Output points of that run and of the strike on ``[0, T_ref]``.
    name : str
        The strike's name (its row in tables, its trajectory file).

    Returns
    -------
    Reference

    Raises
    ------
    EventNotFound
        The event does not occur in ``(0, search_s]``.
    ValueError
        Inputs :func:`ocp.simulation.forward.simulate` refuses.
    """
    from ocp.model.dynamics import dynamics_for
    from ocp.simulation.forward import simulate

    n = chain.n
    probe = simulate(chain, np.linspace(0.0, search_s, n_points), list(torque), q0, qd0,
                     convention=convention, events=(event,))
    t_ref = probe.first(event)
    if not np.isfinite(t_ref) or t_ref <= 0:
        raise EventNotFound(f"the event {event!r} does not occur within {search_s:g} s")
    sim = simulate(chain, np.linspace(0.0, t_ref, n_points), list(torque), q0, qd0,
                   convention=convention, events=())
    xs = probe.state_at(t_ref)
    hand = dynamics_for(chain).kinematics(xs[None, :n], xs[None, n:])["hand"][0]
    return Reference(name, float(t_ref), sim, probe, (float(hand[0]), float(hand[1])))


def reference_row(ref: Reference) -> dict:
    """The reference strike's row in a table of strikes.

    The keys of :meth:`ocp.optimal.results.StrikeResult.to_row` (torque limits: the
    absolute constant torques; speeds: the simulation's at ``t_ref``; search and mesh
    columns 0), after ``scenario`` and ``kind`` (``"reference"``), and
    ``gain_vs_reference_pct`` (0).

    Parameters
    ----------
    ref : Reference

    Returns
    -------
    dict
    """
    sim = ref.sim
    n = len(sim.tau[0])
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
