"""The canonical scenarios of the comparison (STUDY.md section 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Scenario", "canonical_scenarios", "ROM_RANGE", "ELBOW_LEVELS", "PAPER_X0"]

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
        Objective of :class:`ocp.strike.StrikeOCP` (``"cm_speed"``, ``"hand_speed"``).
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
