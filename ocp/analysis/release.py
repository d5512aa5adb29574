"""The release state of a strike: how the objective point leaves at the final time.

A strike's objective is about one point (the distal CM, the hand or a point mass such as
a ball, :attr:`ocp.optimal.problem.StrikeProblem.speed_key`). Its velocity at the final
time is what a thrown ball would leave with: :func:`release_state` gives its speed, its
angle above the horizontal, its height and its velocity components.

Frame: the shoulder at the origin, ``+x`` forward (the direction ``(1, 0)`` of
:class:`~ocp.optimal.problem.StrikeProblem`), ``+y`` up. The release angle is
``atan2(v_y, v_x)``: 0 is forward horizontal, > 0 upwards, +-180 deg backwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ocp.model.dynamics import point_kinematics, point_selector
from ocp.model.layout import chain_layout

__all__ = ["ReleaseState", "release_state", "point_on_chain"]


@dataclass(frozen=True)
class ReleaseState:
    """The objective point at the final time.

    Attributes
    ----------
    point : str
        ``"cm"`` (the distal CM), ``"hand"`` or a point mass's name.
    t : float, s
        The final time.
    speed : float, m/s
    angle_deg : float, deg
        Direction of the velocity above the forward horizontal, ``atan2(v_y, v_x)``.
    height : float, m
        Height of the point above the shoulder (``y``).
    x : float, m
        Horizontal position of the point, forward of the shoulder.
    vx, vy : float, m/s
        Velocity components (forward, up).
    """

    point: str
    t: float
    speed: float
    angle_deg: float
    height: float
    x: float
    vx: float
    vy: float

    @property
    def angle(self) -> float:
        """The release angle in rad."""
        return math.radians(self.angle_deg)

    def to_dict(self, prefix: str = "release_") -> dict:
        """Flat keys with units: ``release_point``, ``release_speed_m_s``,
        ``release_angle_deg``, ``release_height_m``, ``release_x_m``, ``release_vx_m_s``,
        ``release_vy_m_s``."""
        return {f"{prefix}point": self.point, f"{prefix}speed_m_s": self.speed,
                f"{prefix}angle_deg": self.angle_deg, f"{prefix}height_m": self.height,
                f"{prefix}x_m": self.x, f"{prefix}vx_m_s": self.vx, f"{prefix}vy_m_s": self.vy}


def point_on_chain(chain, name: str) -> tuple[int, float]:
    """``(segment index, distance from its proximal joint in m)`` of a named point: ``"cm"``
    (the distal segment's lumped CM, point masses included), ``"hand"`` or a point mass."""
    n = chain.n
    if name == "cm":
        return n - 1, float(chain.param_vector()[chain_layout(n).com(n - 1)])
    if name == "hand":
        return n - 1, float(chain.lengths[-1])
    pms = {pm.name: pm for pm in chain.point_masses}
    if name not in pms:
        raise ValueError(f"point: {name!r} is not 'cm', 'hand' or a point mass of the chain; its "
                         f"point masses: {sorted(pms) or 'none'}")
    return int(pms[name].segment), float(pms[name].distance)


def release_state(result_or_trajectory, problem=None, point: str | None = None) -> ReleaseState:
    """The objective point's speed, angle, height and velocity at the final time.

    Parameters
    ----------
    result_or_trajectory : StrikeResult or Trajectory
        A strike result (its CVODES re-simulation ``resim`` when it has one, else its
        collocation trajectory) or a trajectory (:class:`ocp.simulation.trajectory.Trajectory`
        or a simulation result).
    problem : StrikeProblem, optional
        Whose objective point (:attr:`~ocp.optimal.problem.StrikeProblem.speed_key`); default
        the result's problem.
    point : str, optional
        The point instead: ``"cm"``, ``"hand"`` or a point mass (default: the problem's,
        else the distal CM).

    Returns
    -------
    ReleaseState

    Raises
    ------
    ValueError
        If the result has no trajectory, or the point is unknown.
    """
    tr = result_or_trajectory
    if hasattr(tr, "verification") and hasattr(tr, "problem"):  # a StrikeResult
        problem = tr.problem if problem is None else problem
        traj = tr.resim if getattr(tr, "resim", None) is not None else tr.trajectory
        if traj is None:
            raise ValueError(f"release_state: the result has no trajectory ({tr.status}: "
                             f"{tr.message})")
        tr = traj
    if point is None:
        point = problem.speed_key if problem is not None else "cm"
    chain = tr.chain
    n = chain.n
    seg, dist = point_on_chain(chain, point)
    q, qd = np.asarray(tr.q, float)[-1], np.asarray(tr.qd, float)[-1]
    pos, vel = point_kinematics(n)(q, qd, chain.param_vector(), point_selector(n, seg), dist)
    (x, y), (vx, vy) = np.asarray(pos, float).ravel(), np.asarray(vel, float).ravel()
    return ReleaseState(point=point, t=float(tr.t[-1]), speed=float(math.hypot(vx, vy)),
                        angle_deg=float(math.degrees(math.atan2(vy, vx))), height=float(y),
                        x=float(x), vx=float(vx), vy=float(vy))
