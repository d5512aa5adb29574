"""The torque-driven spatial pitch: direct collocation with IPOPT, built once, solved many times.

Decision variables ``w = (T, U, X)``: the release time ``T`` (s, free within the
problem's horizon), the controls ``U`` of the build-time torque model (nu x N, constant
on each of ``N`` equal intervals; for :class:`~ocp.spatial.torque.IdealTorque` the joint
torques, N m, ``tau = u``) and the node states ``X`` (``(q, q')``, 2 nq x (N d + 1), Radau
degree ``d``; consecutive intervals share their end node). Constraints: the implicit
collocation equations ``ID(q, q', q'') - tau(u, q, q', params) = 0`` at every Radau root
(:mod:`ocp.spatial.pitch_nlp`: one interval differentiated and compiled, mapped over
the mesh), with ``h = T / N``; a torque model with actuator states (e.g. activations,
:meth:`~ocp.spatial.torque.TorqueModel.n_states`) adds them to every node's state,
``(q, q', a)``, with their rows ``a' = state_rate(u, a)`` and bounds and start values of their
own (none otherwise: the stateless NLP is unchanged). IPOPT sees the variables and equations divided by the
problem's physical scales (:func:`problem_scales`). Bounds (solve-time arguments, so
one built NLP serves every bound): the torque model's control bounds (ideal:
``|u_i| <= tau_max_i``), ranges of motion on ``q`` at every node, the rate guard on ``q'``,
the start state at rest, the horizon on ``T``. Objective: minimise
``-e . v_ball(T)``, the ball's velocity along the throwing direction ``e`` at release.
The chain's parameters are numbers in the built NLP (symbolic ones double the size of its
Hessian); the throwing direction ``e`` is the NLP's parameter; torque bounds, ranges of
motion, start and horizon are bounds: one built NLP serves every such problem of its chain.

Every optimum is verified (:meth:`SpatialPitch.verify`): its torques re-simulated by
CVODES (:func:`ocp.spatial.simulate.simulate_spatial`), the release velocities compared
and the ranges of motion checked on a dense grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ocp.codegen import compilation_enabled
from ocp.errors import FieldError
from ocp.model.spatial import SpatialChain
from ocp.model.spatial_dynamics import spatial_symbolic
from ocp.optimal.collocation import scheme
from ocp.simulation.interrupt import casadi_call
from ocp.spatial.pitch_guess import dual_start, planned_guess, state_guess
from ocp.spatial.pitch_nlp import (
    assemble,
    bernstein_rows,
    interior_points,
    interior_rows,
    interval_functions,
    interval_indices,
    lagrange_basis,
)
from ocp.spatial.pitch_problem import PitchProblem
from ocp.spatial.simulate import SpatialTrajectory, simulate_spatial
from ocp.spatial.simulate_torque import simulate_torque_model
from ocp.spatial.torque import IdealTorque, TorqueModel

__all__ = ["SpatialPitch", "PitchResult", "PitchCheck", "IPOPT_DEFAULTS", "problem_scales"]

#: IPOPT settings: exact Hessian, MUMPS, tolerance 1e-8 on the scaled problem.
IPOPT_DEFAULTS = {"tol": 1e-8, "max_iter": 1000, "print_level": 0, "sb": "yes", "mu_strategy": "adaptive",
                  "linear_solver": "mumps"}


@dataclass(frozen=True)
class PitchCheck:
    """The re-simulation of an optimum's torques.

    Attributes
    ----------
    release_velocity : float, m/s
        The simulated ball velocity along the throwing direction at ``T``.
    relative_difference : float
        ``|v_sim - v_nlp| / |v_nlp|`` of that velocity.
    rom_violation : float, rad
        The largest excursion of the simulated ``q`` beyond the ranges of motion on the
        dense grid (0 if none).
    rate_violation : float, rad/s
        Likewise for the rate guard.
    trajectory : SpatialTrajectory
        The simulated motion (``per_interval`` points per control interval).
    """

    release_velocity: float
    relative_difference: float
    rom_violation: float
    rate_violation: float
    trajectory: SpatialTrajectory


@dataclass(frozen=True)
class PitchResult:
    """An optimum (or the last iterate) of the pitch.

    Attributes
    ----------
    success : bool
        IPOPT's ``success``.
    status : str
    iterations : int
    solve_time : float, s
        Wall time of the IPOPT call.
    T : float, s
        Release time.
    tau : ndarray (N, nq), N m
        Torques per interval.
    t : ndarray (N d + 1,), s
        Node times.
    X : ndarray (N d + 1, 2 nq)
        Node states ``(q, q')``.
    release_velocity : float, m/s
        Ball velocity along the throwing direction at ``T`` (collocated).
    ball_velocity : ndarray (3,), m/s
        The ball's velocity at ``T`` (collocated).
    w : ndarray
        The NLP's variables, unscaled (a warm start for :meth:`SpatialPitch.solve`).
    check : PitchCheck or None
        The verification, if asked for.
    u : ndarray (N, nu) or None
        The controls per interval (the torque model's units; for ideal torques ``u = tau``).
    a : ndarray (N d + 1, na) or None
        The torque model's actuator states at the nodes (e.g. activations), None if it has none.
    lam_g, lam_x : ndarray or None
        IPOPT's multipliers of the scaled constraints (collocation rows first, then any
        interior rows) and of the scaled variable bounds: a warm start of the dual variables
        for :meth:`SpatialPitch.solve` (``multipliers=``).
    """

    success: bool
    status: str
    iterations: int
    solve_time: float
    T: float
    tau: np.ndarray
    t: np.ndarray
    X: np.ndarray
    release_velocity: float
    ball_velocity: np.ndarray
    w: np.ndarray
    check: PitchCheck | None = field(default=None)
    u: np.ndarray | None = field(default=None)
    a: np.ndarray | None = field(default=None)
    lam_g: np.ndarray | None = field(default=None, repr=False)
    lam_x: np.ndarray | None = field(default=None, repr=False)


def problem_scales(prob: PitchProblem, torque: TorqueModel | None = None) -> dict:
    """The physical scales of a pitch, by which the NLP's variables and equations are divided.

    ``T``: the horizon's upper bound (s); ``u``: the torque model's control scale (for ideal
    torques ``tau_max``, N m); ``x``: 1 rad for the angles and, for each rate, its range of
    motion's span over the horizon's midpoint (rad/s: the mean rate of a sweep of the whole
    range); ``r``: the residual rows, the rate scales (kinematic rows, rad/s) and
    ``tau_max`` (dynamic rows, N m; 1 where ``tau_max`` is 0); ``f``: 10 m/s for the
    objective (a ball velocity). A torque model with actuator states appends to ``x`` their
    scale 1 and to ``r`` its :meth:`~ocp.spatial.torque.TorqueModel.state_rate_scale` (per s).
    """
    torque = IdealTorque() if torque is None else torque
    span = prob.rom[:, 1] - prob.rom[:, 0]
    rate = span / (0.5 * (prob.horizon[0] + prob.horizon[1]))
    tau = np.where(prob.tau_max > 0, prob.tau_max, 1.0)
    nq = len(tau)
    na = torque.n_states(nq)
    return {"T": np.array([prob.horizon[1]]), "u": np.asarray(torque.control_scale(prob), float),
            "x": np.concatenate([np.ones(nq), rate, np.ones(na)]),
            "r": np.concatenate([rate, tau, np.asarray(torque.state_rate_scale(prob), float)]),
            "f": np.array([10.0])}


def _jump_matrix(N: int, nu: int, n_w: int) -> ca.DM:
    """``(nu (N - 1), n_w)``: the jumps ``u_k - u_(k-1)`` of the controls (``w[1:1 + nu N]``,
    interval-major) between consecutive intervals."""
    rows = np.arange(nu * (N - 1))
    cols = 1 + nu + rows
    return ca.DM.triplet(list(map(int, np.concatenate([rows, rows]))),
                         list(map(int, np.concatenate([cols, cols - nu]))),
                         ca.DM(np.concatenate([np.ones(len(rows)), -np.ones(len(rows))])), len(rows), n_w)


class SpatialPitch:
    """The pitch NLP for one chain structure, built once.

    Parameters
    ----------
    chain : SpatialChain, optional
        Default ``PitchProblem().chain`` (the pitcher, 9 rotations).
    N : int
        Control intervals (>= 2).
    degree : int
        Radau collocation points per interval (1..9).
    ipopt : dict, optional
        IPOPT options overriding :data:`IPOPT_DEFAULTS`.
    torque : TorqueModel, optional
        The joint torques as a function of the controls and states
        (:mod:`ocp.spatial.torque`); default :class:`~ocp.spatial.torque.IdealTorque`
        (``tau = u``, ``|u| <= tau_max``).
    scaled : bool
        Scale the variables and equations from the problem's physical scales (default;
        :func:`problem_scales`); False: unit scales (for comparison).
    compiled : bool, optional
        Evaluate the per-interval functions as compiled C (:mod:`ocp.codegen`). None
        (default): when a C compiler is available and ``OCP_COMPILE`` is not 0; False:
        interpreted by CasADi. :attr:`compiled` says which is used.
    interior : {None, "midpoints", "bernstein"}
        How the ranges of motion and the rate guard hold between the nodes (linear rows of
        :func:`ocp.spatial.pitch_nlp.interior_rows`, bounds from :meth:`constraint_bounds`).
        None (default): at the nodes only. ``"midpoints"``: also at the midpoints between
        consecutive nodes (``d`` points per interval; the polynomial may still leave the
        bounds between them). ``"bernstein"``: the inner Bernstein coefficients of every
        state polynomial bounded instead of its inner nodes, which bounds the polynomial
        on the whole interval (convex-hull property; conservative) with no redundant rows.
    smoothing : float
        Weight ``rho`` >= 0 of a control-smoothing term added to the objective (scaled, so
        in units of 10 m/s): ``rho * sum_k sum_i ((u_k,i - u_k-1,i) / s_u,i)^2``, the squared
        jumps of the scaled controls between consecutive intervals. Default 0 (not built).
    """

    def __init__(self, chain: SpatialChain | None = None, N: int = 40, degree: int = 3,
                 ipopt: dict | None = None, torque: TorqueModel | None = None, scaled: bool = True,
                 compiled: bool | None = None, interior: str | None = None, smoothing: float = 0.0):
        chain = PitchProblem().chain if chain is None else chain
        if not isinstance(chain, SpatialChain):
            raise FieldError("chain", f"chain must be a SpatialChain, got {type(chain).__name__}")
        if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 2:
            raise FieldError("N", f"N must be an integer >= 2 (control intervals), got {N!r}")
        torque = IdealTorque() if torque is None else torque
        if not isinstance(torque, TorqueModel):
            raise FieldError("torque", f"torque must be a TorqueModel, got {type(torque).__name__}")
        t0 = time.perf_counter()
        self.chain, self.structure, self.N, self.degree = chain, tuple(chain.structure), int(N), int(degree)
        self.torque, self.scaled = torque, bool(scaled)
        self._p = chain.param_vector()
        sc = scheme("radau", self.degree)
        sym = spatial_symbolic(self.structure)
        nq, n, d = sym.nq, len(self.structure), sc.degree
        nu, ntp, na = torque.n_controls(nq), torque.n_params(nq), torque.n_states(nq)
        nx = 2 * nq + na  # a node's state: (q, q') and the torque model's actuator states
        self.nq, self.nu, self.na, self.nx, self.tau_nodes = nq, nu, na, nx, sc.tau
        K = self.N * d + 1
        self.n_w = 1 + nu * self.N + nx * K
        want = compilation_enabled() if compiled is None else bool(compiled)
        fn = interval_functions(self.structure, d, torque, compiled=want)
        self.compiled = fn["compiled"]
        # NLP parameters: direction, variable scales (T, u, x), residual scales, objective
        # scale, torque-model parameters
        if not (np.isfinite(smoothing) and smoothing >= 0):
            raise FieldError("smoothing", f"smoothing must be >= 0, got {smoothing!r}")
        self.smoothing = float(smoothing)
        o = np.cumsum([0, 3, 1, nu, nx, nx, 1, ntp, 1])
        self._P_slices = dict(zip(("e", "sT", "su", "sx", "sr", "sf", "ptau", "rho"),
                                  (slice(o[i], o[i + 1]) for i in range(8))))
        w, P = ca.MX.sym("w", self.n_w), ca.MX.sym("P", int(o[-1]))
        e, sT, su, sx, sr, sf, ptau, rho = (P[s] for s in self._P_slices.values())
        pT = ca.vertcat(ca.DM(self._p), float(self.N), sx, su, sT, sr, ptau)
        IDX = interval_indices(self.N, nq, nu, d, nx)
        n_g = fn["nr"] * self.N
        # the state polynomials bounded between the nodes too (linear rows, scale-free)
        if interior not in (None, "midpoints", "bernstein"):
            raise FieldError("interior", f"interior must be None, 'midpoints' or 'bernstein', got {interior!r}")
        self.interior = interior
        rows = {None: np.zeros((0, d + 1)), "midpoints": lagrange_basis(sc.tau, interior_points(sc.tau)),
                "bernstein": bernstein_rows(sc.tau) if d > 1 else np.zeros((0, d + 1))}[interior]
        A = interior_rows(self.N, nq, nu, d, rows, nx)
        self.n_interior, self._interior_rows = A.shape[0], A
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g + self.n_interior)
        g, g_j, J, Hc = assemble(fn, IDX, self.n_w, w, pT, lam_g[:n_g])
        self._g = ca.Function("pitch_g", [w, P], [g])
        if self.n_interior:
            Aw = ca.mtimes(ca.MX(A), w)
            g, g_j, J = ca.vertcat(g, Aw), ca.vertcat(g_j, Aw), ca.vertcat(J, ca.MX(A))
        # objective: -e . v_ball(T) / s_f on the scaled end state
        ball = chain.point("ball")
        sel = np.zeros(n)
        sel[ball.segment] = 1.0
        xe, es, sxs, sfs = (ca.SX.sym(nm, k) for nm, k in (("xe", 2 * nq), ("e", 3), ("sx", 2 * nq), ("sf", 1)))
        e0 = self.n_w - nx  # the end node's (q, q'), then its actuator states
        xs = xe * sxs
        _, v = sym.point_kinematics(xs[:nq], xs[nq:], ca.DM(self._p), sel, ball.position)
        fo = -ca.dot(es, v) / sfs
        lo = ca.SX.sym("lo")
        obj = ca.Function("pitch_objective", [xe, es, sxs, sfs], [fo, ca.gradient(fo, xe)])
        obj_h = ca.Function("pitch_objective_hess", [xe, es, sxs, sfs, lo],
                            [ca.triu(ca.hessian(lo * fo, xe)[0])])
        f, grad_e = obj(w[e0:e0 + 2 * nq], e, sx[:2 * nq], sf)
        H_e = obj_h(w[e0:e0 + 2 * nq], e, sx[:2 * nq], sf, lam_f)
        grad = ca.densify(ca.vertcat(ca.MX(e0, 1), grad_e, ca.MX(na, 1)))  # IPOPT reads a dense gradient
        H = Hc + ca.diagcat(ca.MX(e0, e0), H_e, ca.MX(na, na))
        # control smoothing: rho * sum of the squared jumps of the scaled controls between intervals
        # (built only when asked for: its Hessian entries change the sparsity IPOPT factorises)
        if self.smoothing > 0:
            Dm = ca.MX(_jump_matrix(self.N, nu, self.n_w))
            jumps = ca.mtimes(Dm, w)
            f = f + rho * ca.sumsqr(jumps)
            grad = grad + 2 * rho * ca.mtimes(Dm.T, jumps)
            H = H + 2 * rho * lam_f * ca.triu(ca.mtimes(Dm.T, Dm))
        # no CasADi post-solve Lagrangian gradient (lam_p): compiled functions have no derivatives
        opts = {"ipopt": IPOPT_DEFAULTS | (ipopt or {}), "print_time": False, "no_nlp_grad": True,
                "calc_lam_p": False, "calc_lam_x": False, "calc_f": False, "calc_g": False}
        opts["grad_f"] = ca.Function("nlp_grad_f", [w, P], [f, grad], ["x", "p"], ["f", "grad_f_x"])
        opts["jac_g"] = ca.Function("nlp_jac_g", [w, P], [g_j, J], ["x", "p"], ["g", "jac_g_x"])
        opts["hess_lag"] = ca.Function("nlp_hess_l", [w, P, lam_f, lam_g], [ca.triu(H)],
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.solver = ca.nlpsol("spatial_pitch", "ipopt", {"x": w, "p": P, "f": f, "g": g}, opts)
        xe_u = ca.SX.sym("xe", 2 * nq)
        self._ball_end = ca.Function("ball", [xe_u], [sym.point_kinematics(
            xe_u[:nq], xe_u[nq:], ca.DM(self._p), sel, ball.position)[1]])
        self.n_g = n_g
        self.build_time = time.perf_counter() - t0

    def _ball(self, w):
        return self._ball_end(np.asarray(w, float).ravel()[self.n_w - self.nx:self.n_w - self.na])

    def scales(self, prob: PitchProblem) -> dict:
        """The NLP's scales for ``prob`` (:func:`problem_scales`, or ones when built with
        ``scaled=False``): ``T`` (s), ``u`` (the controls' units), ``x`` (rad, rad/s),
        ``r`` (the residual rows: rad/s, N m), ``f`` (m/s)."""
        s = problem_scales(prob, self.torque)
        return {k: np.ones_like(v) for k, v in s.items()} if not self.scaled else s

    def _params(self, prob: PitchProblem, s: dict) -> np.ndarray:
        return np.concatenate([prob.direction, s["T"], s["u"], s["x"], s["r"], s["f"],
                               self.torque.params(prob), [self.smoothing]])

    def _variable_scale(self, s: dict) -> np.ndarray:
        K = self.N * self.degree + 1
        return np.concatenate([s["T"], np.tile(s["u"], self.N), np.tile(s["x"], K)])

    def constraints(self, prob: PitchProblem, w) -> np.ndarray:
        """The scaled collocation residuals at the (unscaled) variables ``w``: rows per
        interval, per root the kinematic rows (/ the rate scale) then the dynamic ones (/ the
        torque scale)."""
        s = self.scales(prob)
        return np.asarray(self._g(np.asarray(w, float) / self._variable_scale(s),
                                  self._params(prob, s))).ravel()

    # -- vectors ---------------------------------------------------------------------
    def _unpack(self, w):
        """``(T, U (N, nu), X (K, 2 nq), A (K, na))`` of the variables ``w``."""
        nu, N, K = self.nu, self.N, self.N * self.degree + 1
        T = float(w[0])
        U = np.asarray(w[1:1 + nu * N]).reshape(N, nu)
        Xa = np.asarray(w[1 + nu * N:]).reshape(K, self.nx)
        return T, U, Xa[:, :2 * self.nq], Xa[:, 2 * self.nq:]

    def _interval_torques(self, U, X, prob, A=None) -> np.ndarray:
        """The torques of each interval (N, nq), N m: the controls for ideal torques, else the
        torque model at each interval's start node (with its actuator states ``A`` there)."""
        if isinstance(self.torque, IdealTorque):
            return np.array(U)
        nq, x0 = self.nq, X[::self.degree][:-1]
        if self.na:
            f = self.torque.state_function(nq).map(self.N)
            a0 = np.asarray(A)[::self.degree][:-1]
            return np.asarray(f(U.T, a0.T, x0[:, :nq].T, x0[:, nq:].T, self.torque.params(prob))[0]).T
        f = self.torque.function(nq).map(self.N)
        return np.asarray(f(U.T, x0[:, :nq].T, x0[:, nq:].T, self.torque.params(prob))).T

    def node_times(self, T: float) -> np.ndarray:
        """The ``N d + 1`` node times for release time ``T``, s."""
        h = T / self.N
        return np.concatenate([[0.0], [h * (k + tau) for k in range(self.N) for tau in self.tau_nodes[1:]]])

    def bounds(self, prob: PitchProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(lbx, ubx)`` of the NLP's variables for ``prob``."""
        nq, N, K = self.nq, self.N, self.N * self.degree + 1
        lo_a, hi_a = self.torque.state_bounds(prob)
        lo_x = np.tile(np.concatenate([prob.rom[:, 0], -prob.rate_limit * np.ones(nq), lo_a]), (K, 1))
        hi_x = np.tile(np.concatenate([prob.rom[:, 1], prob.rate_limit * np.ones(nq), hi_a]), (K, 1))
        if self.interior == "bernstein":  # implied by the coefficients' bounds: not repeated
            inner = np.arange(K) % self.degree != 0
            lo_x[inner], hi_x[inner] = -np.inf, np.inf
        lo_x[0] = hi_x[0] = np.concatenate([prob.start, np.zeros(nq), self.torque.state_start(prob)])
        lo_u, hi_u = self.torque.control_bounds(prob)
        lbx = np.concatenate([[prob.horizon[0]], np.tile(lo_u, N), lo_x.ravel()])
        ubx = np.concatenate([[prob.horizon[1]], np.tile(hi_u, N), hi_x.ravel()])
        return lbx, ubx

    def constraint_bounds(self, prob: PitchProblem, interior: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` of the scaled constraints for ``prob``: 0 for the collocation
        equations, then the ranges of motion and the rate guard (over the state scales) at
        the interior points of every interval (unbounded with ``interior=False``)."""
        nq = self.nq
        sx = self.scales(prob)["x"]
        lo_a, hi_a = self.torque.state_bounds(prob)
        lo = np.concatenate([prob.rom[:, 0], -prob.rate_limit * np.ones(nq), lo_a]) / sx
        hi = np.concatenate([prob.rom[:, 1], prob.rate_limit * np.ones(nq), hi_a]) / sx
        reps = self.n_interior // self.nx
        if not interior:
            lo, hi = np.full_like(lo, -np.inf), np.full_like(hi, np.inf)
        return (np.concatenate([np.zeros(self.n_g), np.tile(lo, reps)]),
                np.concatenate([np.zeros(self.n_g), np.tile(hi, reps)]))

    def default_guess(self, prob: PitchProblem) -> np.ndarray:
        """A dynamically feasible guess (:func:`ocp.spatial.pitch_guess.tracked_guess`): a
        proximal-to-distal motion from the start to the problem's ``release_guess``
        posture, tracked under the torque bounds and simulated by CVODES, released at the
        horizon's midpoint; its controls those of the torque model for its torques (with actuator
        states: :func:`ocp.spatial.pitch_guess.state_guess`, the states driven towards those
        controls)."""
        T = 0.5 * (prob.horizon[0] + prob.horizon[1])
        tau, X = planned_guess(prob, self.N, self.tau_nodes, T)
        starts = X[::self.degree][:-1]
        U = np.array([self.torque.controls_for(prob, t, x[:self.nq], x[self.nq:]) for t, x in zip(tau, starts)])
        if self.na:
            U, A = state_guess(self.torque, prob, U, self.node_times(T), self.degree)
            X = np.hstack([X, A])
        return np.concatenate([[T], U.ravel(), X.ravel()])

    def linear_guess(self, prob: PitchProblem) -> np.ndarray:
        """Linear in time from the start to the problem's ``release_guess`` posture, at the
        horizon's midpoint, with the matching constant rates (zero at the start node) and
        zero controls and actuator states at their start values (the default guess before the
        tracked one; not dynamically feasible)."""
        T = 0.5 * (prob.horizon[0] + prob.horizon[1])
        s = self.node_times(T) / T
        q = prob.start + s[:, None] * (prob.release_guess - prob.start)
        qd = np.tile((prob.release_guess - prob.start) / T, (len(s), 1))
        qd[0] = 0.0
        A = np.tile(self.torque.state_start(prob), (len(s), 1))
        return np.concatenate([[T], np.zeros(self.nu * self.N), np.hstack([q, qd, A]).ravel()])

    # -- solving ---------------------------------------------------------------------
    def _check_problem(self, prob) -> None:
        if not isinstance(prob, PitchProblem):
            raise FieldError("problem", f"problem must be a PitchProblem, got {type(prob).__name__}")
        if not np.array_equal(prob.chain.param_vector(), self._p) or prob.chain.structure != self.structure:
            raise FieldError("chain", "chain: the problem's chain differs from the one the NLP was built "
                             "for (build a SpatialPitch for it)")

    def solve(self, prob: PitchProblem | None = None, guess=None, verify: bool = True,
              per_interval: int = 20, multipliers: PitchResult | None = None) -> PitchResult:
        """Solve the pitch from ``guess`` (default :meth:`default_guess`).

        Parameters
        ----------
        prob : PitchProblem, optional
            Default ``PitchProblem()``.
        guess : array_like (n_w,), optional
            The NLP's variables, e.g. a previous result's ``w``.
        verify : bool
            Re-simulate the optimum (:meth:`verify`).
        per_interval : int
            Output points per interval of the re-simulation.
        multipliers : PitchResult, optional
            A result of a pitch NLP of the same chain, mesh and scales (e.g. this problem with
            the bounds at the nodes only) whose multipliers start IPOPT's dual variables
            (``lam_g0``, ``lam_x0``; rows this NLP has beyond that one's start at 0, and so do
            the bounds this NLP does not have); with IPOPT's ``warm_start_init_point`` they
            are used as given. Default: IPOPT's own start of the multipliers.
        """
        prob = PitchProblem() if prob is None else prob
        self._check_problem(prob)
        w0 = self.default_guess(prob) if guess is None else np.asarray(guess, float).ravel()
        if w0.shape != (self.n_w,):
            raise FieldError("guess", f"guess must have {self.n_w} entries (the NLP variables), "
                             f"got {w0.shape}")
        lbx, ubx = self.bounds(prob)
        s = self.scales(prob)
        S = self._variable_scale(s)
        t0 = time.perf_counter()
        lbg, ubg = self.constraint_bounds(prob)
        duals = {} if multipliers is None else dual_start(multipliers, self.n_g, self.n_g + self.n_interior,
                                                          lbx, ubx)
        sol = casadi_call(self.solver, x0=np.clip(w0, lbx, ubx) / S, p=self._params(prob, s),
                          lbx=lbx / S, ubx=ubx / S, lbg=lbg, ubg=ubg, **duals)
        elapsed = time.perf_counter() - t0
        st = self.solver.stats()
        w = np.asarray(sol["x"]).ravel() * S
        T, U, X, A = self._unpack(w)
        v = np.asarray(self._ball(w)).ravel()
        result = PitchResult(bool(st["success"]), str(st["return_status"]), int(st["iter_count"]), elapsed,
                             T, self._interval_torques(U, X, prob, A), self.node_times(T), X,
                             float(prob.direction @ v), v, w, u=U, a=A if self.na else None,
                             lam_g=np.asarray(sol["lam_g"]).ravel(), lam_x=np.asarray(sol["lam_x"]).ravel())
        if verify:
            result = PitchResult(**{**result.__dict__, "check": self.verify(prob, result, per_interval)})
        return result

    def verify(self, prob: PitchProblem, result: PitchResult, per_interval: int = 20) -> PitchCheck:
        """Re-simulate ``result``'s torques by CVODES from the start at rest (for a non-ideal
        torque model its controls, the torque evaluated inside the ODE and any actuator states
        integrated from their start values: :func:`ocp.spatial.simulate_torque.simulate_torque_model`).

        Returns the release velocity along the direction, its relative difference from the
        collocated one, and the largest range-of-motion and rate excursions on the grid of
        ``per_interval`` points per control interval.
        """
        breaks = np.linspace(0.0, result.T, self.N + 1)
        if isinstance(self.torque, IdealTorque):
            traj = simulate_spatial(prob.chain, breaks, result.tau, prob.start, per_interval=per_interval)
        else:  # the controls piecewise constant, tau(u, q, q') inside the ODE: the system the NLP collocates
            traj = simulate_torque_model(prob.chain, breaks, result.u, prob.start, self.torque,
                                         self.torque.params(prob), per_interval=per_interval,
                                         a0=self.torque.state_start(prob))
        v = float(prob.direction @ traj.point_velocity("ball")[-1])
        rel = abs(v - result.release_velocity) / max(abs(result.release_velocity), 1e-12)
        rom = float(max(np.max(prob.rom[:, 0] - traj.q), np.max(traj.q - prob.rom[:, 1]), 0.0))
        rate = float(max(np.max(np.abs(traj.qd)) - prob.rate_limit, 0.0))
        return PitchCheck(v, rel, rom, rate, traj)
