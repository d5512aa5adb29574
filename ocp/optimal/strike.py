"""Torque-limited strikes as optimal-control problems on the chain.

The chain's Lagrange residual (from :mod:`ocp.model.dynamics`) is the implicit
dynamics of a :class:`~ocp.optimal.transcription.DirectCollocation` NLP whose controls
are **joint torques** (shoulder, elbow; :mod:`ocp.model.conventions`). Objectives:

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

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.model.conventions import joint_matrix
from ocp.model.dynamics import symbolic_dynamics
from ocp.optimal.collocation import scheme
from ocp.optimal.problem import OBJECTIVES, StrikeProblem
from ocp.optimal.results import StrikeResult, Verification
from ocp.optimal.transcription import DirectCollocation, OCPFunctions, SolverSettings
from ocp.simulate.forward import simulate
from ocp.simulate.inputs import Piecewise
from ocp.simulate.trajectory import Trajectory

__all__ = ["StrikeOCP", "VerifyOptions", "OBJECTIVES", "strike_functions", "VERIFY_TOL",
           "FULL_REACH_RTOL"]

VERIFY_TOL = 0.01  # relative: objective error and state deviation that trigger refinement
_MAX_NLPS = 8  # built NLPs kept per StrikeOCP (least recently used dropped)
#: A hand target counts as at full reach when its distance from the shoulder is within this
#: fraction of the chain's length (see :meth:`StrikeOCP.formulation`).
FULL_REACH_RTOL = 1e-9


@dataclass(frozen=True)
class VerifyOptions:
    """How an optimum is verified: re-simulation by CVODES, mesh refinement.

    Parameters
    ----------
    tol : float
        Relative tolerance on the objective's final speed and on the largest state
        deviation (default 0.01, i.e. 1 %).
    refine : bool
        While verification fails, double the mesh and re-solve (warm-started).
    max_N : int
        Finest mesh refinement may reach (mesh intervals).
    n_out : int
        Points of the uniform re-simulation grid kept in ``StrikeResult.resim``.
    """

    tol: float = VERIFY_TOL
    refine: bool = True
    max_N: int = 400
    n_out: int = 1001

    def __post_init__(self):
        if not (isinstance(self.tol, (int, float)) and 0 < self.tol < 1):
            raise ValueError(f"tol must be a relative tolerance in (0, 1), got {self.tol!r}")
        _check_N(self.max_N, "max_N")
        if not (isinstance(self.n_out, (int, np.integer)) and self.n_out >= 2):
            raise ValueError(f"n_out must be an integer >= 2, got {self.n_out!r}")


def _check_N(N, name="N"):
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise ValueError(f"{name} must be a positive integer number of mesh intervals, got {N!r}")
    return int(N)


@lru_cache(maxsize=8)
def strike_functions(n: int, actuators=None, full_reach: bool = False) -> OCPFunctions:
    """The strike OCP's CasADi functions for an ``n``-segment chain.

    * ``residual(x, x', u, p)``: Lagrange's equation from :mod:`ocp.model.dynamics`, with
      ``x = (q, q')`` and ``u`` the joint torques -- or, with ``actuators``
      (:class:`~ocp.actuators.ArmActuators`), ``x = (q, q', activations)``, ``u`` the
      actuators' controls, the joint torques from the actuators' ``torque`` function
      and the activation dynamics appended; ``p`` = (chain parameters, actuator
      parameters);
    * ``terminal_cost(x, p, target)``: the objective point's squared speed and its
      velocity component along the direction;
    * ``path(x, p)``: the joint angles ``(q_1, q_1 - q_2, ..., q_{n-1} - q_n)``;
    * ``terminal(x, p, target)``: joint angles (n), segment angles (n), hand minus target
      (2), squared speed of the objective point and its directional component; with
      ``full_reach`` also, per segment, the cross and dot products of its direction
      ``(-cos q_i, sin q_i)`` with the hand target's direction (n + n rows: 0 and 1 when
      the segment points at the target);
    * ``point(x, p, target)``: position and velocity of the objective point;
    * ``joint_torque(x, u, p)``: the joint torques (N m).

    ``target = (hand target (2), one-hot segment of the point (n), its distance from
    that segment's proximal joint (m), direction (2))`` (see
    :meth:`ocp.optimal.problem.StrikeProblem.target_vector`).
    """
    sym = symbolic_dynamics(n)
    ns = 0 if actuators is None else actuators.n_states
    nu = n if actuators is None else actuators.n_controls
    npa = 0 if actuators is None else actuators.n_params
    x, xd = ca.SX.sym("x", 2 * n + ns), ca.SX.sym("xd", 2 * n + ns)
    u, p = ca.SX.sym("u", nu), ca.SX.sym("p", 4 * n + 1 + npa)
    target = ca.SX.sym("target", n + 5)
    q, qd, xa = x[:n], x[n:2 * n], x[2 * n:]
    pc, pa = p[:4 * n + 1], p[4 * n + 1:]
    if actuators is None:
        tau = u
        act_res = ca.SX(0, 1)
    else:
        D = ca.DM(np.eye(n) - np.eye(n, k=-1))  # joint angles theta = D q
        tau = actuators.torque(xa, u, ca.mtimes(D, q), ca.mtimes(D, qd), pa)
        act_res = xd[2 * n:] - actuators.state_derivative(xa, u, pa)
    Q = ca.mtimes(ca.DM(joint_matrix(n)), tau)
    r = ca.vertcat(xd[:n] - qd, sym.residual(q, qd, xd[n:2 * n], Q, pc), act_res)
    joints, _, _, hand, _ = sym.kinematics(q, qd, pc)
    onehot, dist, direction = target[2:2 + n], target[2 + n], target[3 + n:5 + n]
    pos = 0
    for k in range(n):
        pos += onehot[k] * (joints[:, k] + dist * ca.vertcat(-ca.cos(q[k]), ca.sin(q[k])))
    vel = ca.jtimes(pos, q, qd)
    jang = ca.vertcat(q[0], q[:-1] - q[1:])
    speed = ca.vertcat(ca.dot(vel, vel), ca.dot(vel, direction))
    term = [jang, q, hand - target[:2], speed]
    if full_reach:
        tx, ty = target[0], target[1]
        rt = ca.sqrt(tx ** 2 + ty ** 2)
        term += [(ty * ca.cos(q) + tx * ca.sin(q)) / rt, (ty * ca.sin(q) - tx * ca.cos(q)) / rt]
    return OCPFunctions(
        residual=ca.Function("residual", [x, xd, u, p], [r]),
        terminal_cost=ca.Function("terminal_cost", [x, p, target], [speed]),
        path=ca.Function("path", [x, p], [jang]),
        terminal=ca.Function("terminal", [x, p, target], [ca.vertcat(*term)]),
        n_target=n + 5,
        point=ca.Function("point", [x, p, target], [pos, vel], ["x", "p", "target"],
                          ["position", "velocity"]),
        joint_torque=ca.Function("joint_torque", [x, u, p], [tau], ["x", "u", "p"], ["tau"]),
    )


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
        :class:`~ocp.optimal.transcription.SolverSettings` fields; unknown names raise.
    derivatives : {"assembled", "symbolic"}
        How the NLP derivatives are built (see :class:`~ocp.optimal.transcription.DirectCollocation`).
    actuators : ocp.actuators.ArmActuators, optional
        The actuators whose *structure* (controls, activation states, parameters) the NLP
        is built for; problems solved with it must have actuators of the same structure
        (their parameter values are NLP parameters, changed without rebuilding). None
        (default): ideal joint torques, the problems give ``tau_max``.
    compiled : bool, optional
        Evaluate the NLP's per-interval functions as compiled C code (see
        :class:`~ocp.optimal.transcription.DirectCollocation`); None (default) when a C compiler is
        available, False never.
    """

    def __init__(self, n_segments: int = 2, N: int = 50, roots: str = "radau", degree: int = 3,
                 control: str = "constant", solver_options: dict | None = None,
                 derivatives: str = "assembled", actuators=None, compiled: bool | None = None):
        if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)) \
                or n_segments < 2:
            raise ValueError(f"n_segments must be an integer >= 2, got {n_segments!r}")
        self.n = int(n_segments)
        self.derivatives = derivatives
        self.N, self.roots, self.degree, self.control = _check_N(N), roots, degree, control
        self.solver_settings = SolverSettings.from_options(solver_options)
        if actuators is not None:
            from ocp.actuators import ArmActuators

            if not isinstance(actuators, ArmActuators):
                raise TypeError(f"actuators: expected an ocp.actuators.ArmActuators, got "
                                f"{type(actuators).__name__}")
            if actuators.n != self.n:
                raise ValueError(f"actuators: {actuators.n} joints for {self.n} segments")
        self.actuators = actuators
        if compiled not in (None, True, False):
            raise ValueError(f"compiled must be None, True or False, got {compiled!r}")
        self.compiled = compiled
        self.funcs = strike_functions(self.n, actuators)
        self._nlps: OrderedDict[tuple, DirectCollocation] = OrderedDict()
        self.nlp(self.N)  # build (and validate the settings) at once

    def config(self) -> dict:
        """Constructor arguments that rebuild an equal builder (for worker processes)."""
        return dict(n_segments=self.n, N=self.N, roots=self.roots, degree=self.degree,
                    control=self.control, solver_options=self.solver_settings.to_dict(),
                    derivatives=self.derivatives, actuators=self.actuators, compiled=self.compiled)

    def __repr__(self) -> str:
        act = "" if self.actuators is None else f", actuators={self.actuators!r}"
        return (f"StrikeOCP(n_segments={self.n}, N={self.N}, roots={self.roots!r}, "
                f"degree={self.degree}, control={self.control!r}{act})")

    def nlp(self, N: int, free_time: bool = False, rows=None,
            full_reach: bool = False) -> DirectCollocation:
        """The (cached) NLP on ``N`` intervals, with fixed or free final time, and the
        path and terminal constraint ``rows`` a problem bounds
        (:meth:`~ocp.optimal.problem.StrikeProblem.constraint_rows`; default all); with
        ``full_reach``, on the terminal function with the segment-direction rows (see
        :meth:`formulation`).

        At most 8 NLPs are kept; the least recently used is dropped.
        """
        key = self._key(N, free_time, rows, full_reach)
        if key in self._nlps:
            self._nlps.move_to_end(key)
        else:
            path_rows, terminal_rows = (None, None) if rows is None else rows
            funcs = strike_functions(self.n, self.actuators, True) if full_reach else self.funcs
            self._nlps[key] = DirectCollocation(funcs, N, self.roots, self.degree,
                                                self.control, self.solver_settings, free_time,
                                                self.derivatives, path_rows, terminal_rows,
                                                compiled=self.compiled)
            while len(self._nlps) > _MAX_NLPS:
                self._nlps.popitem(last=False)
        return self._nlps[key]

    @staticmethod
    def _key(N, free_time, rows, full_reach):
        return (_check_N(N), bool(free_time), None if rows is None else tuple(map(tuple, rows)),
                bool(full_reach))

    def is_built(self, N: int, free_time: bool = False, rows=None, full_reach: bool = False) -> bool:
        """Whether that NLP is built already."""
        return self._key(N, free_time, rows, full_reach) in self._nlps

    def formulation(self, problem: StrikeProblem):
        """How ``problem`` enters the NLP: ``(full_reach, rows, inputs)``, the arguments of
        :meth:`nlp` and of :meth:`~ocp.optimal.transcription.DirectCollocation.solve`.

        Usually ``problem.constraint_rows()`` and ``problem.nlp_inputs()``. A hand target at
        the chain's full reach (its distance from the shoulder within ``FULL_REACH_RTOL`` of
        the chain's length) can only be reached with every segment pointing at it, every
        joint straight; its two hand rows (and a straight-joint row) are then degenerate
        constraints (their Jacobian loses rank exactly there), which slows IPOPT to a crawl
        and makes its linear solver struggle. They are replaced by the equivalent regular
        conditions: each segment's direction has zero cross product and positive dot product
        with the target's direction (``full_reach = True``). The feasible strikes are the
        same; the hand ends within ``FULL_REACH_RTOL`` times the reach of the target.
        """
        inputs, rows = problem.nlp_inputs(), problem.constraint_rows()
        if problem.hand_target is None:
            return False, rows, inputs
        reach = float(np.sum(problem.chain.lengths))
        if float(np.hypot(*problem.hand_target)) < reach * (1.0 - FULL_REACH_RTOL):
            return False, rows, inputs
        n = self.n
        lo, hi = np.array(inputs["terminal_lb"], float), np.array(inputs["terminal_ub"], float)
        lo[2 * n:2 * n + 2], hi[2 * n:2 * n + 2] = -np.inf, np.inf  # hand rows: replaced
        straight = (lo[:n] == 0.0) & (hi[:n] == 0.0)                 # implied at full reach
        lo[:n][straight], hi[:n][straight] = -np.inf, np.inf
        lo = np.r_[lo, np.zeros(n), np.zeros(n)]
        hi = np.r_[hi, np.zeros(n), np.full(n, np.inf)]
        inputs = dict(inputs, terminal_lb=lo, terminal_ub=hi)
        term_rows = tuple(int(i) for i in np.flatnonzero(np.isfinite(lo) | np.isfinite(hi)))
        return True, (rows[0], term_rows), inputs

    def _problem_nlp(self, problem: StrikeProblem, N: int):
        """The NLP of ``problem`` on ``N`` intervals, its solve inputs, and whether it was
        built by this call."""
        reach, rows, inputs = self.formulation(problem)
        free = problem.free_time
        fresh = not self.is_built(N, free, rows, reach)
        return self.nlp(N, free, rows, reach), inputs, fresh

    # -- guesses ------------------------------------------------------------
    def node_times(self, T: float, N: int) -> np.ndarray:
        """Times of the mesh and collocation points of an ``N``-interval mesh, (N, d + 1), s."""
        tau = scheme(self.roots, self.degree).tau
        return (np.arange(N)[:, None] + tau[None, :]) * (T / N)

    def simulate_controls(self, problem: StrikeProblem, T: float, U: np.ndarray, N: int,
                          t_out=None):
        """Forward-simulate mesh controls ``U`` (nu, N or N + 1) with CVODES, through the
        problem's actuators (joint torques when it has none).

        Outputs on ``t_out`` (default: the mesh and collocation points).
        """
        knots = np.linspace(0.0, T, N + 1)
        inp = Piecewise(knots, U.T, "constant" if self.control == "constant" else "linear")
        if t_out is None:
            t_out = np.unique(np.round(self.node_times(T, N).ravel(), 14))
            t_out = np.union1d(t_out, [T])
        x0 = np.asarray(problem.x0, float)
        return simulate(problem.chain, t_out, inp, x0[:self.n], x0[self.n:], events=(),
                        actuators=problem.actuators, a0=problem.a0)

    def guess_from_controls(self, problem: StrikeProblem, T: float, U: np.ndarray,
                            N: int | None = None, free_time: bool = False):
        """Initial guess ``w0`` from the forward simulation of mesh controls ``U``.

        Parameters
        ----------
        U : ndarray, shape (nu, N) (constant) or (nu, N + 1) (linear)
            Joint torques (N m), or the actuators' controls.
        """
        N = self.N if N is None else _check_N(N)
        nlp = self._problem_nlp(problem, N)[0]
        sim = self.simulate_controls(problem, T, U, N)
        tn = nlp.node_times(T)
        act = [] if problem.actuators is None else [sim.extra[nm][:, None]
                                                    for nm in problem.actuators.state_names]
        states = np.hstack([sim.q, sim.qd, *act])

        def at(times):
            idx = np.searchsorted(sim.t, np.round(times, 14) - 1e-12)
            return states[np.clip(idx, 0, len(sim.t) - 1)].T

        nodes = at(tn.ravel()).reshape(states.shape[1], N, -1)
        return nlp.pack_guess(nodes, at(np.array([T]))[:, 0], U, T)

    # -- solving --------------------------------------------------------------
    def solve(self, problem: StrikeProblem, *, guess=None, N: int | None = None,
              verify: VerifyOptions | bool = True) -> StrikeResult:
        """Solve one strike problem from one initial guess, and verify the optimum.

        Parameters
        ----------
        problem : StrikeProblem
            What to solve (arm, horizon, limits, objective, constraints).
        guess : StrikeResult, ndarray of torques (nu, N) or (nu, N + 1), or decision vector, optional
            Initial guess; default the forward simulation of ``+tau_max`` on the
            shoulder and no other torque. Torques are clipped to the limits.
        N : int, optional
            Mesh intervals (default the builder's ``N``).
        verify : VerifyOptions or bool
            ``True`` (default): verify with :class:`VerifyOptions` defaults (re-simulate,
            refine the mesh while the objective or the states disagree by more than
            1 %). ``False``: skip verification (status ``"not_verified"``).

        Returns
        -------
        StrikeResult
            ``success`` only when IPOPT converged and the optimum passed verification;
            ``status`` and ``message`` say otherwise why not.
        """
        if not isinstance(problem, StrikeProblem):
            raise TypeError("solve: expected a StrikeProblem (ocp.StrikeProblem(chain, horizon=..., "
                            f"tau_max=...)), got {type(problem).__name__}")
        if problem.n != self.n:
            raise ValueError(f"problem: the chain has {problem.n} segments, this StrikeOCP was "
                             f"built for {self.n}")
        if (problem.actuators is None) != (self.actuators is None) or (
                self.actuators is not None and not self.actuators.same_structure(problem.actuators)):
            raise ValueError("problem: its actuators do not match this StrikeOCP's (build "
                             "StrikeOCP(actuators=problem.actuators), or give tau_max for ideal "
                             "torques to a StrikeOCP built without actuators)")
        N = self.N if N is None else _check_N(N)
        opts = _verify_options(verify)
        w0 = self._initial_guess(problem, guess, N)
        nlp, inputs, fresh = self._problem_nlp(problem, N)
        raw = nlp.solve(w0=w0, **inputs)
        res = self._result(problem, nlp, raw, build_time=nlp.build_time if fresh else 0.0)
        if opts is not None and res.converged:
            res = self.refine(res, opts)
        return res

    def refine(self, res: StrikeResult, options: VerifyOptions | None = None) -> StrikeResult:
        """Verify ``res`` by re-simulation; while it fails, double N and re-solve.

        The re-solve on the finer mesh is warm-started from the torques of the
        coarser solution (each interval split in two), re-simulated for consistent
        states. Returns a new result (``res`` is not changed) whose
        ``verification.refinements`` lists ``(N, resim_rel_error, state_rel_dev)``
        of every mesh met on the way.
        """
        opts = options or VerifyOptions()
        problem = res.problem
        free = problem.free_time
        if not res.converged:
            raise ValueError(f"refine: the result did not converge, nothing to verify ({res.message})")
        refinements = []
        build_time, solve_time, iters = res.build_time, res.solve_time, res.iterations
        note = ""
        while True:
            v = self.verify(res, opts)
            refinements.append((res.N, v.resim_rel_error, v.state_rel_dev))
            if v.passed or not opts.refine or 2 * res.N > opts.max_N:
                break
            N = 2 * res.N
            U = self._resample(res.torques.T, self.n_controls(N))
            nlp, inputs, fresh = self._problem_nlp(problem, N)
            w0 = self.guess_from_controls(problem, res.horizon, U, N, free)
            raw = nlp.solve(w0=w0, **inputs)
            build_time += nlp.build_time if fresh else 0.0
            solve_time += raw.solve_time
            iters += raw.iterations
            if not raw.success:  # keep the last converged solution, say why refinement stopped
                note = f"; the re-solve on N = {N} did not converge ({raw.status})"
                break
            res = self._result(problem, nlp, raw)
        v = dataclasses.replace(v, refinements=tuple(refinements))
        v = dataclasses.replace(v, message=_verification_message(v, opts) + note)
        resim = self.simulate_controls(problem, res.horizon, res.torques.T, res.N,
                                       t_out=np.linspace(0.0, res.horizon, opts.n_out))
        status = "verified" if v.passed else "verification_failed"
        return dataclasses.replace(
            res, status=status, message=_status_message(status, res, v, opts), verification=v,
            resim=resim, build_time=build_time, solve_time=solve_time, iterations=iters)

    def verify(self, res: StrikeResult, options: VerifyOptions | None = None) -> Verification:
        """Re-simulate the optimal torques with CVODES and compare with collocation.

        The relative error is that of the objective's final speed (the hand's for
        ``"hand_speed"``, else the distal CM's); the state deviation is the larger of
        the angle deviation over the angles' range and the rate deviation over the
        largest rate, both at the collocation solution's points. Both must be within
        ``options.tol``.

        Returns
        -------
        Verification
        """
        opts = options or VerifyOptions()
        if res.trajectory is None:
            raise ValueError(f"verify: the result has no solution to verify ({res.message})")
        problem, tr = res.problem, res.trajectory
        sim = self.simulate_controls(problem, res.horizon, res.torques.T, res.N, t_out=tr.t)
        dq = float(np.abs(sim.q - tr.q).max())
        dqd = float(np.abs(sim.qd - tr.qd).max())
        rel_state = max(dq / max(float(np.ptp(tr.q)), 1e-9), dqd / max(float(np.abs(tr.qd).max()), 1e-9))
        key = problem.speed_key + ("·direction" if problem.direction else "")
        ref = self._objective_speed(problem, np.r_[sim.q[-1], sim.qd[-1]])
        col = res.speed_final
        rel = abs(col - ref) / max(abs(ref), 1e-9)
        return Verification(
            passed=bool(rel <= opts.tol and rel_state <= opts.tol), tolerance=opts.tol, speed=key,
            speed_collocation=float(col), speed_resim=ref,
            cm_speed_resim=float(sim.cm_speed[-1]), hand_speed_resim=float(sim.hand_speed[-1]),
            resim_rel_error=float(rel), max_angle_dev_rad=dq, max_rate_dev_rad_s=dqd,
            state_rel_dev=float(rel_state), refinements=((res.N, float(rel), float(rel_state)),))

    # -- helpers ----------------------------------------------------------------
    def _objective_speed(self, problem: StrikeProblem, x: np.ndarray) -> float:
        """The objective's speed at state ``x`` (m/s): the point's speed or its velocity
        component along the direction (the NLP's own point function)."""
        x = np.r_[np.asarray(x, float).ravel()[:2 * self.n], np.zeros(self.funcs.nx - 2 * self.n)]
        _, vel = self.funcs.point(x, problem.model_params(), problem.target_vector())
        vel = np.asarray(vel).ravel()
        if problem.direction is not None:
            return float(vel @ np.asarray(problem.direction))
        return float(np.linalg.norm(vel))

    def _resample(self, U: np.ndarray, nU: int) -> np.ndarray:
        """Mesh torques (nu, columns) onto a uniform mesh with ``nU`` columns."""
        if U.shape[1] == nU:
            return U
        if self.control == "constant":  # value of the old interval holding each new midpoint
            mids = (np.arange(nU) + 0.5) / nU
            return U[:, np.minimum((mids * U.shape[1]).astype(int), U.shape[1] - 1)]
        s_old, s_new = np.linspace(0, 1, U.shape[1]), np.linspace(0, 1, nU)
        return np.vstack([np.interp(s_new, s_old, row) for row in U])

    def n_controls(self, N: int) -> int:
        """Torque columns of an ``N``-interval mesh (N constant, N + 1 linear)."""
        return N + (self.control == "linear")

    def _initial_guess(self, problem: StrikeProblem, guess, N: int):
        free, T = problem.free_time, problem.nominal_horizon
        nU = self.n_controls(N)
        lb, ub = (b[:, None] for b in problem.control_bounds())
        if guess is None:  # the free strike: first control at its upper bound, the rest at rest
            U = np.repeat(np.clip(0.0, lb, ub), nU, axis=1)
            U[0] = ub[0]
            return self.guess_from_controls(problem, T, U, N, free)
        if isinstance(guess, StrikeResult):
            if guess.torques is None:
                raise ValueError(f"guess: the result has no torques ({guess.message})")
            if guess.torques.shape[1] != lb.shape[0]:
                raise ValueError(f"guess: the result has {guess.torques.shape[1]} controls, this "
                                 f"problem {lb.shape[0]}")
            U = np.clip(self._resample(guess.torques.T, nU), lb, ub)
            return self.guess_from_controls(problem, guess.horizon if free else T, U, N, free)
        guess = np.asarray(guess, dtype=float)
        nu = lb.shape[0]
        if guess.ndim == 2:
            if guess.shape != (nu, nU):
                raise ValueError(f"guess: control array must have shape ({nu}, {nU}) "
                                 f"(controls, mesh columns), got {guess.shape}")
            return self.guess_from_controls(problem, T, np.clip(guess, lb, ub), N, free)
        size = self._problem_nlp(problem, N)[0].layout.size
        if guess.shape != (size,):
            raise ValueError(f"guess: expected a decision vector of {size} values, "
                             f"a control array ({nu}, {nU}) or a StrikeResult")
        return guess

    def _result(self, problem: StrikeProblem, nlp: DirectCollocation, raw,
                build_time: float = 0.0) -> StrikeResult:
        n, sc = self.n, nlp.scheme
        chain = problem.chain
        tn = nlp.node_times(raw.T)                      # (N, d + 1)
        nodes = nlp.node_states(raw.X, raw.XC)          # (nx, N, d + 1)
        nx, N, nd = nodes.shape
        p = problem.model_params()
        # joint torques at the nodes with each interval's own controls (the left value at a
        # mesh point), and the work of the applied moments integrated exactly on each
        # interval's polynomial
        u_nodes = nlp.control_nodes(raw.U)              # (nu, N, d + 1)
        tau_f = self.funcs.joint_torque.map(N * nd)
        tau_nodes = np.asarray(tau_f(nodes.reshape(nx, -1), u_nodes.reshape(u_nodes.shape[0], -1),
                                     np.repeat(p[:, None], N * nd, 1))).reshape(n, N, nd)
        Q_nodes = np.einsum("ij,jkl->ikl", joint_matrix(n), tau_nodes)
        power = np.sum(Q_nodes * nodes[n:2 * n], axis=0)  # (N, d + 1), W
        h = raw.T / nlp.N
        inc = h * power @ sc.A                          # (N, d + 2): to each node, then to 1
        W_mesh = np.concatenate([[0.0], np.cumsum(inc[:, -1])])
        W_nodes = W_mesh[:-1, None] + inc[:, :-1]
        t_all = np.concatenate([tn.ravel(), [raw.T]])
        X_all = np.hstack([nodes.reshape(nx, -1), raw.X[:, -1:]])
        W_all = np.concatenate([W_nodes.ravel(), [W_mesh[-1]]])
        order = np.argsort(t_all, kind="stable")
        t_all, X_all, W_all = t_all[order], X_all[:, order], W_all[order]
        keep = np.concatenate([np.diff(t_all) > 1e-12, [True]])  # Radau: last root = next mesh point
        t_all, X_all, W_all = t_all[keep], X_all[:, keep], W_all[keep]
        u_all = nlp.control_at(raw.U, raw.T, t_all)     # (n_t, nu)
        tau = np.asarray(self.funcs.joint_torque.map(t_all.size)(
            X_all, u_all.T, np.repeat(p[:, None], t_all.size, 1))).T
        extra = {}
        if problem.actuators is not None:
            act = problem.actuators
            extra = {nm: u_all[:, i] for i, nm in enumerate(act.control_names)}
            extra.update({nm: X_all[2 * n + i] for i, nm in enumerate(act.state_names)})
        traj = Trajectory.from_states(chain, t_all, X_all[:n].T, X_all[n:2 * n].T, tau, work=W_all,
                                      extra=extra)
        status = "not_verified" if raw.success else "solver_failed"
        rate_active = bool(np.abs(traj.qd).max() >= 0.999 * problem.rate_limit)
        lo_T, hi_T = problem.horizon_bounds
        at_bound = problem.free_time and min(abs(raw.T - lo_T), abs(raw.T - hi_T)) <= 1e-6 * hi_T
        res = StrikeResult(
            problem=problem, status=status, message="", converged=raw.success,
            solver_status=raw.status, iterations=raw.iterations, build_time=build_time,
            solve_time=raw.solve_time, cost=raw.objective, horizon=raw.T,
            cm_speed_final=float(traj.cm_speed[-1]), hand_speed_final=float(traj.hand_speed[-1]),
            speed_final=self._objective_speed(problem, raw.X[:, -1]), torques=raw.U.T.copy(),
            trajectory=traj, N=nlp.N, degree=sc.degree, roots=sc.roots,
            control=self.control, w=raw.w,
            settings={"N": nlp.N, "roots": sc.roots, "degree": sc.degree, "control": self.control,
                      "derivatives": self.derivatives, "torque_convention": "joint",
                      "full_reach_target": nlp.funcs is not self.funcs,
                      "ipopt": self.solver_settings.to_dict(), "rate_limit_active": rate_active,
                      "horizon_at_bound": bool(at_bound)})
        return dataclasses.replace(res, message=_status_message(status, res, None, None))


def _verify_options(verify) -> VerifyOptions | None:
    if verify is True:
        return VerifyOptions()
    if verify is False or verify is None:
        return None
    if isinstance(verify, VerifyOptions):
        return verify
    raise TypeError(f"verify: expected True, False or a VerifyOptions, got {verify!r}")


def _verification_message(v: Verification, opts: VerifyOptions) -> str:
    meshes = ", ".join(f"N = {N}: {e:.1e}" for N, e, _ in v.refinements)
    if v.passed:
        return (f"re-simulation agrees: {v.speed} speed error {v.resim_rel_error:.1e}, state "
                f"deviation {v.state_rel_dev:.1e} (tolerance {v.tolerance:g}; meshes {meshes})")
    return (f"re-simulation disagrees: {v.speed} speed {v.speed_collocation:.3f} m/s by collocation, "
            f"{v.speed_resim:.3f} m/s by CVODES (error {v.resim_rel_error:.1%}), state deviation "
            f"{v.state_rel_dev:.1%}, tolerance {v.tolerance:.0%} (meshes {meshes})")


def _status_message(status: str, res: StrikeResult, v: Verification | None,
                    opts: VerifyOptions | None) -> str:
    ipopt = f"IPOPT: {res.solver_status} after {res.iterations} iterations"
    if status == "solver_failed":
        msg = (f"not converged ({ipopt}); try another initial guess (ocp.multistart), more "
               "iterations (solver_options={'max_iter': ...}) or a finer mesh")
    elif status == "not_verified":
        msg = (f"converged ({ipopt}) but NOT VERIFIED (verify=False): verify with "
               "StrikeOCP.refine(result) before trusting the speed")
    elif status == "verified":
        msg = f"converged ({ipopt}) and verified: {v.message}"
    else:
        msg = (f"VERIFICATION FAILED: converged ({ipopt}), but {v.message}. The collocation "
               f"optimum exploits discretisation error on the meshes allowed (max_N = "
               f"{opts.max_N}): do not use it. Try a larger max_N, a finer N or a shorter horizon")
    if res.problem.free_time and res.trajectory is not None:
        lo, hi = res.problem.horizon_bounds
        side = ("lower" if abs(res.horizon - lo) <= 1e-6 * hi else
                "upper" if abs(res.horizon - hi) <= 1e-6 * hi else None)
        if side is not None:
            msg += (f". Note: the final time {res.horizon:.4f} s sits at its {side} bound: the "
                    f"optimum of this problem lies at or beyond it; widen horizon to find it")
    if res.settings.get("rate_limit_active"):
        msg += (f". Note: the angular-velocity guard rate_limit = {res.problem.rate_limit:g} rad/s "
                "binds at this solution; raise it to see whether a faster strike exists")
    return msg
