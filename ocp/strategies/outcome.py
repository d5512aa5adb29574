"""One strategy at its optimum: the strike from rest to release and how it was found."""

from __future__ import annotations

import dataclasses

import pandas as pd

__all__ = ["Outcome"]


@dataclasses.dataclass
class Outcome:
    """One strategy at its optimum, with the trajectory from rest to release.

    ``case`` is the arm and task struck: any object with ``n`` (segments), ``group`` (a
    name) and ``problems`` (kind of actuators -> :class:`~ocp.optimal.problem.StrikeProblem`),
    for instance :class:`ocp.tasks.human.Case`. ``kind`` is ``"muscle"`` or ``"ideal"``.
    Times in s, speeds in m/s.
    """

    case: object
    strategy: str
    kind: str
    traj: object
    t_release: float
    speed: float
    bound: str
    status: str
    message: str
    delay: float = float("nan")
    lock_until: float = 0.0
    speed_ignoring_rom: float = float("nan")
    t_release_ignoring_rom: float = float("nan")
    rom: dict = dataclasses.field(default_factory=dict)
    result: object = None          # the StrikeResult of an optimised strategy
    search: pd.DataFrame | None = None

    @property
    def name(self) -> str:
        return f"{self.strategy}_ideal" if self.kind == "ideal" else self.strategy

    @property
    def label(self) -> str:
        return f"{self.case.group}_{self.name}"
