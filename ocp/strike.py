"""Torque-limited strikes as optimal-control problems on the chain.

The chain's Lagrange residual (from :mod:`ocp.dynamics`) is the implicit
dynamics of a :class:`~ocp.transcription.DirectCollocation` NLP whose controls
are **joint torques** (shoulder, elbow; :mod:`ocp.actuation`). Objectives:

* ``"cm_speed"``: maximise the squared distal CM speed at the final time;
* ``"hand_speed"``: maximise the squared hand speed at the final time;
* ``"min_time"``: minimise the final time;
* ``"min_effort"``: minimise the integral of the squared joint torques.

Constraints: joint-torque boxes (a free elbow is ``tau_max = 0`` for the
elbow), the elbow range of motion ``lo <= alpha - beta <= hi`` at every mesh
and collocation point, a straight arm at the end, the hand at a target point
at the end. Every optimum can be verified by re-simulating its torques with
CVODES (:meth:`StrikeOCP.verify`); above a tolerance the mesh is refined.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from .actuation import joint_matrix
from .dynamics import symbolic_dynamics
from .inputs import Piecewise
from .model import Chain
from .simulate import simulate
from .trajectory import Trajectory
from .transcription import DirectCollocation, OCPFunctions, SolverSettings

__all__ = ["StrikeOCP", "StrikeResult", "OBJECTIVES", "strike_functions"]

#: Objective name -> weight vector (cm speed^2, hand speed^2, time, effort).
#: Speeds are scaled by 1/100 so that a 10 m/s strike costs O(1).
OBJECTIVES = {
    "cm_speed": (-1e-2, 0.0, 0.0, 0.0),
    "hand_speed": (0.0, -1e-2, 0.0, 0.0),
    "min_time": (0.0, 0.0, 1.0, 0.0),
    "min_effort": (0.0, 0.0, 0.0, 1e-2),
}
VERIFY_TOL = 0.01  # relative: objective error and state deviation that trigger refinement


def strike_functions(n: int) -> OCPFunctions:
    """The strike OCP's CasADi functions for an ``n``-segment chain (joint torques)."""
    sym = symbolic_dynamics(n)
    x, xd = ca.SX.sym("x", 2 * n), ca.SX.sym("xd", 2 * n)
    u, p = ca.SX.sym("u", n), ca.SX.sym("p", 4 * n + 1)
    target = ca.SX.sym("target", 2)
    q, qd = x[:n], x[n:]
    Q = ca.mtimes(ca.DM(joint_matrix(n)), u)
    r = ca.vertcat(xd[:n] - qd, sym.residual(q, qd, xd[n:], Q, p))
    _, _, cm_vel, hand, hand_vel = sym.kinematics(q, qd, p)
    v_cm = cm_vel[:, -1]
    rel = q[-2] - q[-1]
    return OCPFunctions(
        residual=ca.Function("residual", [x, xd, u, p], [r]),
        terminal_cost=ca.Function("terminal_cost", [x, p],
                                  [ca.vertcat(ca.dot(v_cm, v_cm), ca.dot(hand_vel, hand_vel))]),
        path=ca.Function("path", [x, p], [rel]),
        terminal=ca.Function("terminal", [x, p, target], [ca.vertcat(rel, hand - target)]),
        n_target=2,
    )


@dataclass
class StrikeResult:
    """An optimised strike.

    Attributes
    ----------
    success : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    status : str
        IPOPT's return status.
    iterations : int
    build_time, solve_time : float, s
        NLP construction (0 when reused) and IPOPT wall time (summed over refinements).
    objective : str
    cost : float
        Value of the NLP objective.
    horizon : float, s
    cm_speed_final, hand_speed_final : float, m/s
        Speeds at the final time of the collocation solution.
    torques : ndarray, shape (N, n) or (N + 1, n), N m
        Joint torques per interval (constant) or per mesh point (linear).
    trajectory : Trajectory
        The collocation solution at mesh and collocation points.
    N, degree, roots, control : mesh and scheme used (after refinement).
    verification : dict
        Re-simulation with CVODES: ``cm_speed_resim``, ``resim_rel_error``,
        ``max_angle_dev_rad``, ``max_rate_dev_rad_s``, ``state_rel_dev``, ``passed``,
        ``refinements`` (list of (N, rel error)).
    resim : Trajectory or None
        The CVODES re-simulation on a uniform grid.
    starts : DataFrame or None
        Multi-start table (filled by :func:`ocp.search.multistart`).
    settings : dict
        Problem and solver settings (limits, constraints, weights, IPOPT options).
    """

    success: bool
    status: str
    iterations: int
    build_time: float
    solve_time: float
    objective: str
    cost: float
    horizon: float
    cm_speed_final: float
    hand_speed_final: float
    torques: np.ndarray
    trajectory: Trajectory
    N: int
    degree: int
    roots: str
    control: str
    verification: dict = field(default_factory=dict)
    resim: Trajectory | None = None
    starts: pd.DataFrame | None = None
    settings: dict = field(default_factory=dict)
    w: np.ndarray | None = field(default=None, repr=False)
    problem: dict = field(default_factory=dict, repr=False)  # NLP inputs, for refinement

    def to_dataframe(self) -> pd.DataFrame:
        """The collocation trajectory with the contract's columns."""
        return self.trajectory.to_dataframe()


def _check_limits(tau_max, n):
    tau_max = np.asarray(tau_max, dtype=float).reshape(-1)
    names = ["tau_s_max", "tau_e_max"] if n == 2 else [f"tau_{i + 1}_max" for i in range(n)]
    if tau_max.shape != (n,):
        raise ValueError(f"tau_max: expected {n} limits ({', '.join(names)}), got {tau_max.size}")
    for nm, v in zip(names, tau_max):
        if not np.isfinite(v) or v < 0:
            raise ValueError(f"{nm} must be a finite torque limit >= 0 N m, got {v}")
    if np.all(tau_max == 0):
        raise ValueError("tau_max: all torque limits are 0 N m, nothing can move the arm")
    return tau_max


def _check_horizon(horizon):
    if np.ndim(horizon) == 0:
        lo = hi = float(horizon)
    else:
        if len(horizon) != 2:
            raise ValueError(f"horizon: give a final time (s) or bounds (lo, hi), got {horizon!r}")
        lo, hi = (float(v) for v in horizon)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo <= 0:
        raise ValueError(f"horizon must be > 0 s and finite, got {horizon!r}")
    if lo > hi:
        raise ValueError(f"horizon bounds are inconsistent: lo = {lo} s > hi = {hi} s")
    return lo, hi


class StrikeOCP:
    """Builder and solver of strike OCPs; NLPs are built once per mesh size and reused.

    Parameters
    ----------
    n_segments : int
        Segments of the chain (2 for the arm).
    N : int
        Default number of mesh intervals.
    roots : {"radau", "legendre"}
        Collocation roots (default Radau).
    degree : int
        Collocation degree (default 3).
    control : {"constant", "linear"}
        Torques piecewise constant per interval (default) or piecewise linear.
    solver_options : dict, optional
        :class:`~ocp.transcription.SolverSettings` fields; unknown names raise.
    derivatives : {"assembled", "symbolic"}
        How the NLP derivatives are built (see :class:`~ocp.transcription.DirectCollocation`).
    """

    def __init__(self, n_segments: int = 2, N: int = 50, roots: str = "radau", degree: int = 3,
                 control: str = "constant", solver_options: dict | None = None,
                 derivatives: str = "assembled"):
        self.n = int(n_segments)
        self.derivatives = derivatives
        self.N, self.roots, self.degree, self.control = int(N), roots, degree, control
        self.solver_settings = SolverSettings.from_options(solver_options)
        self.funcs = strike_functions(self.n)
        self._nlps: dict[tuple[int, bool], DirectCollocation] = {}
        self.nlp(self.N)  # build (and validate the settings) at once

    def nlp(self, N: int, free_time: bool = False) -> DirectCollocation:
        """The (cached) NLP on ``N`` intervals, with fixed or free final time."""
        key = (int(N), bool(free_time))
        if key not in self._nlps:
            self._nlps[key] = DirectCollocation(self.funcs, N, self.roots, self.degree,
                                                self.control, self.solver_settings, free_time,
                                                self.derivatives)
        return self._nlps[key]

    # -- guesses ------------------------------------------------------------
    def simulate_torques(self, chain: Chain, x0, T: float, U: np.ndarray, N: int,
                         t_out=None):
        """Forward-simulate mesh torques ``U`` (nu, N or N + 1) with CVODES.

        Outputs on ``t_out`` (default: the mesh and collocation points).
        """
        nlp = self.nlp(N)
        knots = np.linspace(0.0, T, N + 1)
        inp = Piecewise(knots, U.T, "constant" if self.control == "constant" else "linear")
        if t_out is None:
            t_out = np.unique(np.round(nlp.node_times(T).ravel(), 14))
            t_out = np.union1d(t_out, [T])
        x0 = np.asarray(x0, float)
        return simulate(chain, t_out, inp, x0[:self.n], x0[self.n:], events=())

    def guess_from_torques(self, chain: Chain, x0, T: float, U: np.ndarray, N: int | None = None,
                           free_time: bool = False):
        """Initial guess ``w0`` from the forward simulation of torques ``U``.

        Parameters
        ----------
        U : ndarray, shape (nu, N) (constant) or (nu, N + 1) (linear), N m
        """
        N = N or self.N
        nlp = self.nlp(N, free_time)
        sim = self.simulate_torques(chain, x0, T, U, N)
        tn = nlp.node_times(T)
        states = np.hstack([sim.q, sim.qd])

        def at(times):
            idx = np.searchsorted(sim.t, np.round(times, 14) - 1e-12)
            return states[np.clip(idx, 0, len(sim.t) - 1)].T

        nodes = at(tn.ravel()).reshape(2 * self.n, N, -1)
        return nlp.pack_guess(nodes, at(np.array([T]))[:, 0], U, T)

    # -- solving --------------------------------------------------------------
    def solve(self, chain: Chain, *, horizon, tau_max, objective: str = "cm_speed", x0=None,
              rom=None, straight: bool = False, hand_target=None, guess=None,
              regularisation: float = 0.0, rate_limit: float = 150.0, N: int | None = None,
              verify: bool = True, refine: bool = True, max_N: int = 400) -> StrikeResult:
        """Solve one strike OCP.

        Parameters
        ----------
        chain : Chain
        horizon : float or (float, float), s
            Fixed final time, or bounds of a free final time.
        tau_max : sequence of float, N m
            Joint-torque limits ``|tau_i| <= tau_max[i]``; 0 fixes a joint torque at 0.
        objective : {"cm_speed", "hand_speed", "min_time", "min_effort"}
        x0 : sequence, optional
            Initial state ``(q, q')`` in rad and rad/s; default the paper's
            ``(pi/4, 0, 0, 0)``.
        rom : (float, float), optional, rad
            Bounds on the elbow's relative angle ``alpha - beta`` along the path.
        straight : bool
            Require ``alpha = beta`` at the final time.
        hand_target : (float, float), optional, m
            Hand position required at the final time.
        guess : ndarray (w0), StrikeResult, or ndarray of torques (nu, N), optional
            Initial guess; default the forward simulation of ``+tau_max`` on the
            shoulder and zero elbow torque.
        regularisation : float
            Weight of the squared torque differences between intervals (N m)^-2;
            0 by default, reported in ``settings``.
        rate_limit : float, rad/s
            Bound on every segment's angular velocity at every mesh and collocation
            point (default 150 rad/s, far above the optima found here, 60-90 rad/s).
            It keeps IPOPT out of spurious, unresolved fast-spinning solutions that a
            coarse mesh admits; ``settings["rate_limit_active"]`` reports if it binds.
        N : int, optional
            Mesh intervals (default the builder's).
        verify, refine : bool
            Re-simulate with CVODES; refine the mesh (double N up to ``max_N``)
            while the relative objective error or state deviation exceeds 1 %.
        """
        n = self.n
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {sorted(OBJECTIVES)}, got {objective!r}")
        tau_max = _check_limits(tau_max, n)
        T_lb, T_ub = _check_horizon(horizon)
        x0 = np.array([np.pi / 4, 0.0, 0.0, 0.0] if x0 is None else x0, dtype=float).reshape(-1)
        if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0: expected {2 * n} finite values (angles rad, rates rad/s)")
        if rom is not None:
            lo, hi = (float(v) for v in rom)
            if lo > hi:
                raise ValueError(f"rom: lower bound {lo} rad exceeds upper bound {hi} rad")
            if not lo <= x0[n - 2] - x0[n - 1] <= hi:
                raise ValueError(f"rom: the initial relative angle {x0[n - 2] - x0[n - 1]:.4f} rad "
                                 f"lies outside [{lo}, {hi}] rad; the problem is infeasible")
        if hand_target is not None:
            hand_target = np.asarray(hand_target, float).reshape(-1)
            if hand_target.shape != (2,):
                raise ValueError("hand_target: expected (x, y) in m")
            if np.linalg.norm(hand_target) > chain.lengths.sum() + 1e-12:
                raise ValueError(f"hand_target at {np.linalg.norm(hand_target):.3f} m from the "
                                 f"shoulder is beyond reach ({chain.lengths.sum():.3f} m)")
        if not rate_limit > 0:
            raise ValueError(f"rate_limit must be > 0 rad/s, got {rate_limit}")
        if np.any(np.abs(x0[n:]) > rate_limit):
            raise ValueError(f"x0: initial angular velocities exceed rate_limit = {rate_limit} rad/s")
        if regularisation < 0:
            raise ValueError(f"regularisation must be >= 0, got {regularisation}")
        if chain.n != n:
            raise ValueError(f"chain has {chain.n} segments, this problem was built for {n}")
        N = int(N or self.N)
        weights = np.array([*OBJECTIVES[objective], regularisation])
        # terminal g = (alpha - beta, hand - target): the target is an NLP parameter, so an
        # active hand constraint is g = 0 and an inactive one is unbounded
        hand_b = 0.0 if hand_target is not None else np.inf
        term_lb = np.array([0.0 if straight else -np.inf, -hand_b, -hand_b])
        term_ub = np.array([0.0 if straight else np.inf, hand_b, hand_b])
        settings = {
            "objective": objective, "tau_max": tau_max.tolist(), "horizon": [T_lb, T_ub],
            "rom": None if rom is None else [float(rom[0]), float(rom[1])],
            "straight": straight,
            "hand_target": None if hand_target is None else hand_target.tolist(),
            "regularisation": regularisation, "weights": weights.tolist(),
            "rate_limit": rate_limit,
            "x0": x0.tolist(), "roots": self.roots, "degree": self.degree,
            "control": self.control, "torque_convention": "joint", "ipopt": self.solver_settings.to_dict(),
        }
        problem = dict(x0=x0, p=chain.param_vector(), weights=weights, u_lb=-tau_max,
                       u_ub=tau_max, T_lb=T_lb, T_ub=T_ub,
                       target=np.zeros(2) if hand_target is None else hand_target,
                       path_lb=None if rom is None else [rom[0]],
                       path_ub=None if rom is None else [rom[1]],
                       terminal_lb=term_lb, terminal_ub=term_ub,
                       x_lb=np.r_[np.full(n, -np.inf), np.full(n, -rate_limit)],
                       x_ub=np.r_[np.full(n, np.inf), np.full(n, rate_limit)])
        free = T_lb != T_ub
        w0 = self._initial_guess(chain, x0, 0.5 * (T_lb + T_ub), tau_max, guess, N, free)

        fresh = (N, free) not in self._nlps
        nlp = self.nlp(N, free)
        raw = nlp.solve(w0=w0, **problem)
        res = self._result(chain, nlp, raw, objective, settings)
        res.build_time = nlp.build_time if fresh else 0.0
        res.problem = problem
        if verify:
            res = self.refine(res, chain, refine=refine, max_N=max_N)
        res.settings["rate_limit_active"] = bool(
            np.abs(res.trajectory.qd).max() >= 0.999 * rate_limit)
        return res

    def refine(self, res: StrikeResult, chain: Chain, refine: bool = True,
               max_N: int = 400) -> StrikeResult:
        """Verify ``res`` by re-simulation; while it fails, double N and re-solve.

        The re-solve on the finer mesh is warm-started from the torques of the
        coarser solution (each interval split in two), re-simulated for consistent
        states. Returns the final result, with ``verification["refinements"]`` the
        list of ``(N, resim_rel_error, state_rel_dev)`` met on the way.
        """
        problem = res.problem
        x0 = problem["x0"]
        free = problem["T_lb"] != problem["T_ub"]
        refinements = []
        build_time, solve_time, iters = res.build_time, res.solve_time, res.iterations
        while True:
            self.verify(res, chain, x0)
            refinements.append((res.N, res.verification["resim_rel_error"],
                                res.verification["state_rel_dev"]))
            if res.verification["passed"] or not refine or 2 * res.N > max_N:
                break
            N = res.N
            U = self._resample(res.torques.T, 2 * N + (self.control == "linear"))
            fresh = (2 * N, free) not in self._nlps
            nlp = self.nlp(2 * N, free)
            w0 = self.guess_from_torques(chain, x0, res.horizon, U, 2 * N, free)
            raw = nlp.solve(w0=w0, **problem)
            res = self._result(chain, nlp, raw, res.objective, res.settings)
            res.problem = problem
            build_time += nlp.build_time if fresh else 0.0
            solve_time += raw.solve_time
            iters += raw.iterations
        res.build_time, res.solve_time, res.iterations = build_time, solve_time, iters
        res.verification["refinements"] = refinements
        return res

    def _resample(self, U: np.ndarray, nU: int) -> np.ndarray:
        """Mesh torques (nu, columns) onto a uniform mesh with ``nU`` columns."""
        if U.shape[1] == nU:
            return U
        if self.control == "constant":  # value of the old interval holding each new midpoint
            mids = (np.arange(nU) + 0.5) / nU
            return U[:, np.minimum((mids * U.shape[1]).astype(int), U.shape[1] - 1)]
        s_old, s_new = np.linspace(0, 1, U.shape[1]), np.linspace(0, 1, nU)
        return np.vstack([np.interp(s_new, s_old, row) for row in U])

    def _initial_guess(self, chain, x0, T, tau_max, guess, N, free):
        nlp = self.nlp(N, free)
        nU = nlp.layout.shapes["U"][1]
        if guess is None:
            U = np.zeros((self.n, nU))
            U[0] = tau_max[0]
            return self.guess_from_torques(chain, x0, T, U, N, free)
        if isinstance(guess, StrikeResult):
            U = np.clip(self._resample(guess.torques.T, nU), -tau_max[:, None], tau_max[:, None])
            return self.guess_from_torques(chain, x0, guess.horizon if free else T, U, N, free)
        guess = np.asarray(guess, dtype=float)
        if guess.ndim == 2:
            if guess.shape != (self.n, nU):
                raise ValueError(f"guess: torque array must have shape ({self.n}, {nU}), got {guess.shape}")
            return self.guess_from_torques(chain, x0, T, np.clip(guess, -tau_max[:, None],
                                                                 tau_max[:, None]), N, free)
        if guess.shape != (nlp.layout.size,):
            raise ValueError(f"guess: expected a decision vector of {nlp.layout.size} values")
        return guess

    def _result(self, chain, nlp, raw, objective, settings) -> StrikeResult:
        n = self.n
        tn = nlp.node_times(raw.T)
        nodes = nlp.node_states(raw.X, raw.XC)
        t_all = np.concatenate([tn.ravel(), [raw.T]])
        X_all = np.hstack([nodes.reshape(2 * n, -1), raw.X[:, -1:]])
        order = np.argsort(t_all, kind="stable")
        t_all, X_all = t_all[order], X_all[:, order]
        keep = np.concatenate([np.diff(t_all) > 1e-12, [True]])  # Radau: last root = next mesh point
        keep[-1] = True
        t_all, X_all = t_all[keep], X_all[:, keep]
        tau = nlp.control_at(raw.U, raw.T, t_all)
        traj = Trajectory.from_states(chain, t_all, X_all[:n].T, X_all[n:].T, tau)
        return StrikeResult(
            success=raw.success, status=raw.status, iterations=raw.iterations,
            build_time=nlp.build_time, solve_time=raw.solve_time, objective=objective,
            cost=raw.objective, horizon=raw.T, cm_speed_final=float(traj.cm_speed[-1]),
            hand_speed_final=float(traj.hand_speed[-1]), torques=raw.U.T.copy(),
            trajectory=traj, N=nlp.N, degree=nlp.scheme.degree, roots=nlp.scheme.roots,
            control=self.control, settings=dict(settings, N=nlp.N), w=raw.w)

    # -- verification ----------------------------------------------------------
    def verify(self, res: StrikeResult, chain: Chain, x0, n_out: int = 1001) -> dict:
        """Re-simulate the optimal torques with CVODES and compare (fills ``res.verification``).

        Returns
        -------
        dict
            ``cm_speed_resim``, ``hand_speed_resim`` (m/s), ``resim_rel_error``
            (relative error of the objective's speed, or of the CM speed for
            time/effort objectives), ``max_angle_dev_rad``, ``max_rate_dev_rad_s``,
            ``state_rel_dev`` (largest deviation over the state's range), ``passed``.
        """
        x0 = np.asarray(x0, float)
        tr = res.trajectory
        sim = self.simulate_torques(chain, x0, res.horizon, res.torques.T, res.N, t_out=tr.t)
        dq = np.abs(sim.q - tr.q).max()
        dqd = np.abs(sim.qd - tr.qd).max()
        rel_state = max(dq / max(np.ptp(tr.q), 1e-9), dqd / max(np.abs(tr.qd).max(), 1e-9))
        if res.objective == "hand_speed":
            ref, col = sim.hand_speed[-1], res.hand_speed_final
        else:
            ref, col = sim.cm_speed[-1], res.cm_speed_final
        rel = abs(col - ref) / max(abs(ref), 1e-9)
        t_fine = np.linspace(0.0, res.horizon, n_out)
        res.resim = self.simulate_torques(chain, x0, res.horizon, res.torques.T, res.N, t_out=t_fine)
        res.verification = {
            "cm_speed_resim": float(sim.cm_speed[-1]), "hand_speed_resim": float(sim.hand_speed[-1]),
            "resim_rel_error": float(rel), "max_angle_dev_rad": float(dq),
            "max_rate_dev_rad_s": float(dqd), "state_rel_dev": float(rel_state),
            "passed": bool(rel <= VERIFY_TOL and rel_state <= VERIFY_TOL),
            "tolerance": VERIFY_TOL,
        }
        return res.verification
