"""Typed result records of the optimiser: a strike, its verification, its search.

Records are frozen: a function that returns one never changes it afterwards
(derive a new one with :func:`dataclasses.replace`). Every record has a
``message`` in words and a compact ``repr``.

Status of a :class:`StrikeResult` (``success`` is True only for ``"verified"``):

``"verified"``
    IPOPT converged and the re-simulation of the optimal torques by CVODES agrees
    with the collocation solution within the tolerance.
``"verification_failed"``
    IPOPT converged but the re-simulation disagrees, also on the finest mesh
    allowed: the reported optimum is a discretisation artefact, not a strike.
``"not_verified"``
    IPOPT converged; verification was not requested.
``"solver_failed"``
    IPOPT did not converge (its own status is in ``solver_status``), or no start
    of a multi-start could be solved.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ocp.optimal.problem import StrikeProblem
from ocp.simulation.trajectory import Trajectory

__all__ = ["Verification", "SearchSummary", "StrikeResult", "STATUSES"]

STATUSES = ("verified", "verification_failed", "not_verified", "solver_failed")


@dataclass(frozen=True)
class Verification:
    """Re-simulation of a strike's optimal torques by CVODES, compared with collocation.

    Attributes
    ----------
    passed : bool
        ``resim_rel_error <= tolerance``, ``state_rel_dev <= tolerance``,
        ``constraint_rel_violation <= constraint_tolerance`` and ``exact_curve_rel_error <=
        exact_curve_tolerance`` (or NaN).
    tolerance : float
        Relative tolerance of both checks (default 0.01).
    speed : str
        Which final speed the error is about: the objective point's (``"cm"``, ``"hand"``
        or a point mass), suffixed ``"·direction"`` when it is the velocity component
        along the problem's direction; the distal CM's for time and effort objectives.
    speed_collocation, speed_resim : float, m/s
        That speed at the final time, from collocation and from the re-simulation.
    cm_speed_resim, hand_speed_resim : float, m/s
        Final speeds of the re-simulation.
    resim_rel_error : float
        ``|speed_collocation - speed_resim| / speed_resim``.
    max_angle_dev_rad, max_rate_dev_rad_s : float
        Largest deviation of the collocation states from the re-simulation at the
        mesh and collocation points.
    state_rel_dev : float
        The larger of the angle deviation over the angles' range and the rate
        deviation over the largest rate.
    refinements : tuple of (int, float, float)
        ``(N, resim_rel_error, state_rel_dev)`` of every mesh tried, coarse to fine.
    message : str
    constraint : str
        The constraint the re-simulated path violates most (``"rom elbow"``, ``"terminal
        alpha"``, ``"straight elbow"``, ``"hand_target x"``, ``"final_speed"``,
        ``"rate_limit"``; ``""`` when none), checked on a dense grid (ranges of motion, rate
        limit) and at the final time (terminal constraints).
    max_constraint_violation : float
        By how much, in that constraint's unit (rad for angles, m, m/s, rad/s; 0 when none).
    constraint_unit : str
        Its unit.
    constraint_rel_violation : float
        The same on the scale of ``constraint_tolerance`` (rad for angles, over the reach for
        the hand, over the bound for speeds and the rate limit).
    constraint_tolerance : float
        ``VerifyOptions.constraint_tol`` (default 0.005).
    speed_exact_curve : float, m/s
        The objective's speed re-simulated with the exact (sharp) torque-velocity curve; NaN
        without torque generators.
    exact_curve_rel_error : float
        ``|speed_resim - speed_exact_curve| / speed_exact_curve``: the smoothing's effect on
        the objective; NaN without torque generators.
    exact_curve_tolerance : float
        ``VerifyOptions.exact_curve_tol`` (default 0.002).
    mesh_passed : bool
        The checks a finer mesh can change (objective, states, constraints) passed; refinement
        runs while they fail. ``passed`` also needs ``exact_curve_rel_error`` within its tolerance.
    """

    passed: bool
    tolerance: float
    speed: str
    speed_collocation: float
    speed_resim: float
    cm_speed_resim: float
    hand_speed_resim: float
    resim_rel_error: float
    max_angle_dev_rad: float
    max_rate_dev_rad_s: float
    state_rel_dev: float
    refinements: tuple = ()
    message: str = ""
    constraint: str = ""
    max_constraint_violation: float = 0.0
    constraint_unit: str = ""
    constraint_rel_violation: float = 0.0
    constraint_tolerance: float = float("nan")
    speed_exact_curve: float = float("nan")
    exact_curve_rel_error: float = float("nan")
    exact_curve_tolerance: float = float("nan")
    mesh_passed: bool = True

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__} | {
            "refinements": [list(r) for r in self.refinements]}

    def __repr__(self) -> str:
        return (f"Verification(passed={self.passed}, resim_rel_error={self.resim_rel_error:.2e}, "
                f"state_rel_dev={self.state_rel_dev:.2e}, tolerance={self.tolerance:g}, "
                f"constraint_violation={self.max_constraint_violation:.2e}"
                f"{' (' + self.constraint + ')' if self.constraint else ''}, "
                f"exact_curve_rel_error={self.exact_curve_rel_error:.2e}, "
                f"meshes={[r[0] for r in self.refinements]})")


@dataclass(frozen=True)
class SearchSummary:
    """What a multi-start did and found.

    Attributes
    ----------
    strategy : str
    n_starts : int
        Starts solved (generated, screened and warm).
    starts_converged : int
        Starts at which IPOPT converged (the ``success`` column of the starts table).
    seed : dict
        ``entropy`` and ``spawn_key`` of the :class:`numpy.random.SeedSequence` used.
    n_verify : int
        How many of the best distinct converged optima were to be verified.
    verifications : int
        How many were verified (at most ``max_verifications``).
    candidates : tuple of dict
        Every verified candidate: ``start``, ``kind``, ``speed_unverified`` (m/s, the
        collocation value on the search mesh), ``status``, ``speed`` (m/s after
        refinement), ``resim_rel_error``, ``state_rel_dev``, ``N``, ``moved`` (bool).
    rejected : int
        Candidates that failed verification (discretisation artefacts).
    moved : int
        Candidates (verified or not) whose mesh was refined and whose objective value
        (final speed, final time for ``"min_time"``, cost for ``"min_effort"``) changed
        on refinement by more than :data:`ocp.optimal.search.MOVED_RTOL` (1e-4) relative
        (:func:`ocp.optimal.search.moved_by_refinement`): the search mesh's value (the
        progress bar's "best converged") was not the refined optimum's.
    distinct_optima : tuple of float
        Distinct converged speeds, m/s, descending (merged within 0.1 %).
    first_start_speed : float
        Speed of the first start (the forward-simulation guess), m/s; NaN if it failed.
    first_start_converged : bool
    chosen_start : int
        Row of the starts table of the returned optimum (-1 when none).
    message : str
    """

    strategy: str
    n_starts: int
    starts_converged: int
    seed: dict
    n_verify: int
    verifications: int
    candidates: tuple
    rejected: int
    moved: int
    distinct_optima: tuple
    first_start_speed: float
    first_start_converged: bool
    chosen_start: int
    message: str = ""

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["candidates"] = [dict(c) for c in self.candidates]
        out["distinct_optima"] = list(self.distinct_optima)
        return out

    def __repr__(self) -> str:
        return (f"SearchSummary(n_starts={self.n_starts}, converged={self.starts_converged}, "
                f"verified={self.verifications}, rejected={self.rejected}, "
                f"distinct_optima={len(self.distinct_optima)})")


@dataclass(frozen=True, eq=False)
class StrikeResult:
    """An optimised strike.

    Attributes
    ----------
    problem : StrikeProblem
        What was solved.
    status : {"verified", "verification_failed", "not_verified", "solver_failed"}
        See the module docstring. ``success`` is ``status == "verified"``.
    message : str
        The status in words: why a result is not verified, what to try.
    converged : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    solver_status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations, summed over mesh refinements.
    build_time, solve_time : float, s
        NLP construction (0 when reused) and IPOPT wall time, summed over refinements.
    cost : float
        Value of the NLP objective (lower is better).
    horizon : float, s
        Final time.
    cm_speed_final, hand_speed_final : float, m/s
        Distal CM and hand speed at the final time of the collocation solution.
    speed_final : float, m/s
        The objective's final value: the speed of the objective point (distal CM, hand or
        a point mass), or its velocity component along the problem's direction.
    torques : ndarray, shape (N, n) or (N + 1, n), N m
        Joint torques per interval (constant controls) or per mesh point (linear).
    trajectory : Trajectory or None
        The collocation solution at the mesh and collocation points.
    N, degree : int
        Mesh intervals (after refinement) and collocation degree.
    roots, control : str
    verification : Verification or None
        None when not verified.
    resim : Trajectory or None
        The CVODES re-simulation of ``torques`` on a uniform grid (when verified).
    search : SearchSummary or None
        Filled by :func:`ocp.optimal.search.multistart`.
    starts : DataFrame or None
        One row per start of a multi-start.
    settings : dict
        Mesh, scheme and solver settings (IPOPT options), and ``rate_limit_active``.
    """

    problem: StrikeProblem
    status: str
    message: str
    converged: bool
    solver_status: str
    iterations: int
    build_time: float
    solve_time: float
    cost: float
    horizon: float
    cm_speed_final: float
    hand_speed_final: float
    speed_final: float
    torques: np.ndarray | None
    trajectory: Trajectory | None
    N: int
    degree: int
    roots: str
    control: str
    verification: Verification | None = None
    resim: Trajectory | None = None
    search: SearchSummary | None = None
    starts: pd.DataFrame | None = None
    settings: dict = field(default_factory=dict)
    w: np.ndarray | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """True only when IPOPT converged and the optimum passed verification."""
        return self.status == "verified"

    @property
    def objective(self) -> str:
        return self.problem.objective

    def to_row(self) -> dict:
        """One flat row: the problem's limits, the optimum, its verification and search.

        Keys (units in the names or SI): ``status``, ``success``, ``objective``,
        ``tau_*_max``, ``rom``, ``horizon_s``, ``cm_speed_final``, ``hand_speed_final``
        (m/s, collocation), ``cm_speed_resim``, ``hand_speed_resim`` (m/s, CVODES),
        ``resim_rel_error``, ``state_rel_dev``, ``max_constraint_violation`` (in the unit of
        ``constraint``, the constraint violated most), ``exact_curve_rel_error``,
        ``mesh_intervals``, ``degree``,
        ``iterations``, ``solve_time_s``, ``starts``, ``starts_converged``,
        ``starts_rejected``, ``starts_moved_by_refinement``, ``distinct_optima``, ``first_start_speed``,
        ``rate_limit_active``, ``solver_status``, ``message``.
        """
        p, v, s = self.problem, self.verification, self.search
        nan = float("nan")
        names = ["tau_s_max", "tau_e_max"] if p.n == 2 else [f"tau_{i + 1}_max" for i in range(p.n)]
        return {
            "status": self.status, "success": self.success, "objective": p.objective,
            **(dict(zip(names, p.tau_max)) if p.tau_max is not None
               else {"actuators": " ".join(p.actuators.names)}), "rom": p.rom is not None,
            "horizon_s": self.horizon, "cm_speed_final": self.cm_speed_final,
            "hand_speed_final": self.hand_speed_final, "speed_final": self.speed_final,
            "cm_speed_resim": v.cm_speed_resim if v else nan,
            "hand_speed_resim": v.hand_speed_resim if v else nan,
            "resim_rel_error": v.resim_rel_error if v else nan,
            "state_rel_dev": v.state_rel_dev if v else nan,
            "max_constraint_violation": v.max_constraint_violation if v else nan,
            "constraint": v.constraint if v else "",
            "exact_curve_rel_error": v.exact_curve_rel_error if v else nan,
            "mesh_intervals": self.N, "degree": self.degree, "iterations": self.iterations,
            "solve_time_s": float(self.starts["solve_time_s"].sum()) if self.starts is not None
            else self.solve_time,
            "starts": s.n_starts if s else 1,
            "starts_converged": s.starts_converged if s else int(self.converged),
            "starts_rejected": s.rejected if s else int(self.status == "verification_failed"),
            "starts_moved_by_refinement": s.moved if s else 0,
            "distinct_optima": len(s.distinct_optima) if s else 1,
            "first_start_speed": s.first_start_speed if s else nan,
            "rate_limit_active": bool(self.settings.get("rate_limit_active", False)),
            "solver_status": self.solver_status, "message": self.message,
        }

    def to_dataframe(self) -> pd.DataFrame:
        """The collocation trajectory with the contract's columns (SI units)."""
        if self.trajectory is None:
            raise ValueError(f"this result has no trajectory ({self.status}: {self.message})")
        return self.trajectory.to_dataframe()

    def __repr__(self) -> str:
        if self.trajectory is None:
            return f"StrikeResult(status={self.status!r}, message={self.message!r})"
        v = self.verification
        ver = "" if v is None else f", resim_rel_error={v.resim_rel_error:.1e}"
        what = self.problem.speed_key + ("_velocity_along_direction" if self.problem.direction
                                         else "_speed")
        return (f"StrikeResult(status={self.status!r}, {what}="
                f"{self.speed_final:.3f} m/s, horizon={self.horizon:.4f} s, N={self.N}, "
                f"iterations={self.iterations}{ver})")
