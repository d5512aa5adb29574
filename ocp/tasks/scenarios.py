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
           "PAPER_X0", "SHOULDER_LIMIT"]

#: Elbow range of motion on the relative angle alpha - beta, rad (0 = straight).
ROM_RANGE = (0.0, 2.6)
#: Elbow-torque limits of the optimised scenarios, N m.
ELBOW_LEVELS = (5.0, 10.0, 15.0, 30.0)
#: The paper's initial state (alpha, beta, alpha', beta'), rad and rad/s.
PAPER_X0 = (np.pi / 4, 0.0, 0.0, 0.0)
SHOULDER_LIMIT = 30.0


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
