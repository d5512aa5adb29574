"""The canonical scenarios of the free-versus-optimal comparison (see docs/scenarios.md).

All start from the paper's initial state on the paper's arm: the free strike
(30 N m shoulder torque, free elbow), the optimised free-elbow strike and four
elbow-torque levels, each with and without the elbow's range of motion, and a
free-final-time contact strike. :func:`continuation_plan` gives the nesting of
the optimised ones for :func:`ocp.optimal.continuation.solve_family`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ocp.model import Chain
from ocp.optimal.problem import StrikeProblem

__all__ = ["Scenario", "canonical_scenarios", "continuation_plan", "ROM_RANGE", "ELBOW_LEVELS",
           "PAPER_X0", "SHOULDER_LIMIT", "RATE_LIMIT", "contact_problem", "scenario_row",
           "TABLE_COLUMNS"]

#: Elbow range of motion on the relative angle alpha - beta, rad (0 = straight).
ROM_RANGE = (0.0, 2.6)
#: Elbow-torque limits of the optimised scenarios, N m.
ELBOW_LEVELS = (5.0, 10.0, 15.0, 30.0)
#: The paper's initial state (alpha, beta, alpha', beta'), rad and rad/s.
PAPER_X0 = (np.pi / 4, 0.0, 0.0, 0.0)
SHOULDER_LIMIT = 30.0
#: Bound on every segment's angular velocity, rad/s: never binding at the verified optima
#: (checked per row, ``rate_limit_active``).
RATE_LIMIT = 400.0
#: Columns of the scenarios table (``scenarios.csv``, docs/outputs.md) in order, before the
#: strike metrics; the free strike's row leaves ``speed_final`` and ``hand_speed_resim`` empty.
TABLE_COLUMNS = (
    "scenario", "kind", "objective", "tau_s_max", "tau_e_max", "rom", "horizon_s", "cm_speed_final",
    "cm_speed_resim", "hand_speed_final", "gain_vs_free_pct", "resim_rel_error", "state_rel_dev",
    "mesh_intervals", "degree", "iterations", "solve_time_s", "starts", "starts_converged",
    "starts_rejected", "starts_moved_by_refinement", "distinct_optima", "first_start_cm_speed",
    "first_start_shortfall_pct", "rate_limit_active", "status", "success", "solver_status", "message",
    "speed_final", "hand_speed_resim")
_LEAD = ("objective", "tau_s_max", "tau_e_max", "rom", "horizon_s", "cm_speed_final",
         "cm_speed_resim", "hand_speed_final")


@dataclass(frozen=True)
class Scenario:
    """One strike to compute.

    Attributes
    ----------
    name : str
    kind : {"free", "optimal", "contact"}
    tau_s_max, tau_e_max : float, N m
        Joint-torque limits (for ``free``: the constant shoulder torque, no elbow torque).
    rom : (float, float) or None, rad
        Bounds on alpha - beta along the path.
    objective : str
        Objective of :class:`ocp.optimal.strike.StrikeOCP` (``"cm_speed"``, ``"hand_speed"``).
    """

    name: str
    kind: str
    tau_s_max: float
    tau_e_max: float
    rom: tuple[float, float] | None = None
    objective: str = "cm_speed"

    @property
    def tau_max(self) -> tuple[float, float]:
        return (self.tau_s_max, self.tau_e_max)

    def problem(self, chain: Chain, horizon, **task) -> StrikeProblem:
        """The scenario's strike problem on ``chain`` from the paper's initial state.

        ``task`` adds or overrides fields of :class:`~ocp.optimal.problem.StrikeProblem`
        (for instance ``straight=True, hand_target=...`` for the contact strike).
        """
        if self.kind == "free":
            raise ValueError("the free strike is a forward simulation, not an optimisation problem")
        return StrikeProblem(chain, horizon=horizon, tau_max=self.tau_max, objective=self.objective,
                             x0=PAPER_X0, rom=self.rom, **task)


def canonical_scenarios(contact: bool = True) -> list[Scenario]:
    """The free strike, the optimised free-elbow strike, four elbow-torque levels,
    each optimised one with and without the range of motion, and (optionally) the
    free-final-time contact strike."""
    out = [Scenario("free", "free", SHOULDER_LIMIT, 0.0)]
    for rom in (None, ROM_RANGE):
        sfx = "_rom" if rom else ""
        out.append(Scenario(f"opt_free_elbow{sfx}", "optimal", SHOULDER_LIMIT, 0.0, rom))
        for e in ELBOW_LEVELS:
            out.append(Scenario(f"opt_elbow_{int(e)}{sfx}", "optimal", SHOULDER_LIMIT, e, rom))
    if contact:
        out.append(Scenario("contact_elbow_15_rom", "contact", SHOULDER_LIMIT, 15.0, ROM_RANGE,
                            objective="hand_speed"))
    return out


def continuation_plan() -> tuple[list[str], dict[str, list[str]], dict[str, str]]:
    """Solve order and nesting of the optimised canonical scenarios.

    Returns
    -------
    order : list of str
        With ROM first (smaller admissible sets), then without; elbow limits increasing.
    warm_from : dict
        Each scenario's nested scenarios (the next lower elbow limit, and the same
        limit with ROM for a scenario without ROM).
    down_from : dict
        Each scenario's next larger elbow limit (same ROM setting), for the down pass.
    """
    order, warm_from, down_from = [], {}, {}
    for sfx in ("_rom", ""):
        names = [f"opt_free_elbow{sfx}"] + [f"opt_elbow_{int(e)}{sfx}" for e in ELBOW_LEVELS]
        for lower, name in zip([None] + names[:-1], names):
            warm_from[name] = ([lower] if lower else []) + ([f"{name}_rom"] if not sfx else [])
            if lower:
                down_from[lower] = name
        order += names
    return order, warm_from, down_from


def contact_problem(chain: Chain, ref, rate_limit: float = RATE_LIMIT) -> StrikeProblem:
    """The free-final-time contact strike: the hand at the reference strike's hand point at
    T*, the arm straight, maximal hand speed, abs(tau_s) <= 30, abs(tau_e) <= 15 N m, with ROM,
    the final time in [0.5, 1.5] T*.

    Parameters
    ----------
    chain : ocp.model.Chain
    ref : ocp.tasks.reference.Reference
        The free strike (:func:`ocp.tasks.paper.reference_strike`): ``t_ref`` is T* (s),
        ``hand`` the hand's position there (m).
    rate_limit : float, rad/s

    Returns
    -------
    StrikeProblem
    """
    sc = next(s for s in canonical_scenarios() if s.kind == "contact")
    return sc.problem(chain, (0.5 * ref.t_ref, 1.5 * ref.t_ref), straight=True,
                      hand_target=tuple(ref.hand), rate_limit=rate_limit)


def scenario_row(name: str, kind: str, row: dict, free_speed: float) -> dict:
    """A row of the scenarios table (``scenarios.csv``).

    Parameters
    ----------
    name : str
    kind : {"free", "optimal", "contact"}
    row : dict
        :meth:`ocp.optimal.results.StrikeResult.to_row` of the strike, or for ``free``
        :func:`ocp.tasks.reference.reference_row` of the free strike.
    free_speed : float, m/s
        The free strike's distal CM speed at T*.

    Returns
    -------
    dict
        The columns of :data:`TABLE_COLUMNS` the strike has (``free``: every one but
        ``speed_final`` and ``hand_speed_resim``), with ``gain_vs_free_pct`` (%),
        ``first_start_cm_speed`` (m/s) and ``first_start_shortfall_pct`` (%; both NaN but for
        ``optimal``).
    """
    row = {k: v for k, v in row.items() if k not in ("scenario", "kind", "gain_vs_reference_pct")}
    if kind == "free":
        row = {k: v for k, v in row.items() if k not in ("speed_final", "hand_speed_resim")}
    first = row.pop("first_start_speed")
    speed = row["cm_speed_final"]
    opt = kind == "optimal"
    out = dict(scenario=name, kind=kind, **{k: row.pop(k) for k in _LEAD},
               gain_vs_free_pct=100 * (speed / free_speed - 1),
               first_start_cm_speed=first if opt else np.nan,
               first_start_shortfall_pct=100 * (1 - first / speed) if opt else np.nan, **row)
    return {k: out[k] for k in TABLE_COLUMNS if k in out}
