"""Direct collocation: transcribe an implicit-dynamics OCP into one parametric NLP.

The problem is given as CasADi functions (see :class:`OCPFunctions`); the NLP
is built once, for a mesh of ``N`` intervals and a collocation scheme, with

* decision variables ``w``: mesh states ``X`` (nx, N+1), collocation states
  ``XC`` (nx, N d), controls ``U`` (nu, N) piecewise constant or (nu, N+1)
  piecewise linear, and the horizon ``T``;
* parameters ``P``: initial state, model parameters, terminal target and the
  objective weights;
* everything else (control bounds, horizon bounds -- equal for a fixed final
  time --, path-constraint and terminal-constraint bounds) is a bound passed
  at solve time.

So torque limits, horizon, initial state, segment parameters, objective and
which constraints are active change between solves without rebuilding.
:class:`Layout` is the one place that packs and unpacks ``w`` and ``g``.


The records (:class:`OCPFunctions`, :class:`SolverSettings`, :class:`Layout`,
:class:`NLPSolution`) are in :mod:`ocp.optimal.nlp_types`, the assembled derivatives in
:mod:`ocp.optimal.assembly`; all are importable from here.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ocp.model.layout import WeightLayout
from ocp.optimal.assembly import _INTERVAL_CACHE, AssembledDerivatives  # noqa: F401
from ocp.optimal.collocation import scheme
from ocp.optimal.nlp_types import Layout, NLPSolution, OCPFunctions, SolverSettings
from ocp.simulation.interrupt import casadi_call

__all__ = ["OCPFunctions", "Layout", "DirectCollocation", "SolverSettings", "NLPSolution"]


class DirectCollocation(AssembledDerivatives):
    """A parametric collocation NLP, built once and solved many times.

    Parameters
    ----------
    funcs : OCPFunctions
    N : int
        Number of mesh intervals (uniform).
    roots : {"radau", "legendre"}
    degree : int
    control : {"constant", "linear"}
        Controls piecewise constant per interval, or piecewise linear.
    solver : SolverSettings
    free_time : bool
        The horizon ``T`` is a decision variable (bounded at solve time) when True;
        otherwise it is a parameter (a smaller, cheaper NLP for fixed final time).
    derivatives : {"assembled", "symbolic"}
        How IPOPT's constraint Jacobian and Lagrangian Hessian are built.
        ``"symbolic"``: CasADi differentiates the whole NLP as one SX graph.
        ``"assembled"`` (default): CasADi differentiates *one* interval's collocation
        equations; the mesh-wide derivatives are that function mapped over the
        intervals and scattered into the global sparsity (an order of magnitude
        faster to build, the same numbers; tested against ``"symbolic"``).
    path_rows, terminal_rows : sequence of int, optional
        The rows of the path and terminal functions the NLP is built with (default all).
    terms : sequence of str, optional
        Names of optional objective terms of ``funcs.extra_terms`` to build in (for the
        strike ``work.<joint>``, ``subchain_work.<joint>``, ``subchain_gain.<joint>``); their
        weights follow the others' (:class:`~ocp.model.layout.WeightLayout`). Default none:
        the terminal cost terms, time, effort and smoothness.
    compiled : bool, optional
        With ``"assembled"`` derivatives, evaluate the per-interval functions (collocation
        residuals, their Jacobian, the Lagrangian Hessian, the effort gradient) as C code
        compiled once per problem structure and cached on disk (:mod:`ocp.codegen`): the
        same numbers, several times faster. None (default): compiled when a C compiler is
        available and ``OCP_COMPILE`` is not 0; False: interpreted by CasADi; True: as None
        (falls back to interpreted when compilation is unavailable). :attr:`compiled` says
        which is used.

    Notes
    -----
    With Radau roots the last collocation point is the interval's end, so the
    continuity condition is imposed by sharing that variable with the next mesh
    state (``XC`` then holds only the ``d - 1`` interior points per interval).
    """

    def __init__(self, funcs: OCPFunctions, N: int = 50, roots: str = "radau", degree: int = 3,
                 control: str = "constant", solver: SolverSettings | None = None,
                 free_time: bool = False, derivatives: str = "assembled",
                 path_rows=None, terminal_rows=None, compiled: bool | None = None, terms=()):
        if not (isinstance(N, (int, np.integer)) and N >= 1):
            raise ValueError(f"N must be a positive integer number of intervals, got {N!r}")
        if control not in ("constant", "linear"):
            raise ValueError(f"control must be 'constant' or 'linear', got {control!r}")
        if derivatives not in ("assembled", "symbolic"):
            raise ValueError(f"derivatives must be 'assembled' or 'symbolic', got {derivatives!r}")
        if compiled not in (None, True, False):
            raise ValueError(f"compiled must be None, True or False, got {compiled!r}")
        self.derivatives = derivatives
        self.compiled = False  # set by the build: whether compiled functions are in use
        self._want_compiled = compiled is not False and derivatives == "assembled"
        # the rows of the path and terminal functions that enter the NLP (rows a problem
        # leaves unbounded are left out: free rows change IPOPT's path for nothing)
        n_p = funcs.path.size1_out(0) if funcs.path is not None else 0
        n_t = funcs.terminal.size1_out(0) if funcs.terminal is not None else 0
        self.path_rows = tuple(range(n_p)) if path_rows is None else tuple(int(r) for r in path_rows)
        self.terminal_rows = (tuple(range(n_t)) if terminal_rows is None
                              else tuple(int(r) for r in terminal_rows))
        t0 = time.perf_counter()
        self.funcs, self.N, self.control = funcs, int(N), control
        self.free_time = bool(free_time)
        self.scheme = scheme(roots, degree)
        self.shared_end = bool(abs(self.scheme.tau[-1] - 1.0) < 1e-14)
        self.solver_settings = solver or SolverSettings()
        nx, nu, d = funcs.nx, funcs.nu, self.scheme.degree
        nU = self.N if control == "constant" else self.N + 1
        self.n_inner = d - 1 if self.shared_end else d
        #: algebraic variables per collocation point (a lifted NLP, ``SolverSettings.lifted``)
        self.n_alg = funcs.n_alg if (self.solver_settings.lifted
                                     and funcs.residual_lifted is not None) else 0
        blocks = [("X", (nx, self.N + 1)), ("XC", (nx, self.N * self.n_inner)), ("U", (nu, nU))]
        if self.n_alg:  # Z: the algebraic variables at every interval's d collocation points
            blocks.append(("Z", (self.n_alg, self.N * d)))
        self.layout = Layout(blocks + ([("T", (1,))] if self.free_time else []))
        #: the objective's named terms (:mod:`ocp.model.terms`) and their slots in the weights
        self.extra_terms = _chosen_terms(funcs, terms)
        self.objective_terms = funcs.terms + self.extra_terms
        self.weight_layout = WeightLayout(tuple(t.name for t in funcs.terms if t.kind == "terminal"),
                                          tuple(t.name for t in self.extra_terms))
        self.n_weights = self.weight_layout.size
        self.plan = Layout([("x0", (nx,)), ("p", (funcs.np,)), ("target", (funcs.n_target,)),
                            ("weights", (self.n_weights,))]
                           + ([] if self.free_time else [("T", (1,))]))
        self._build() if derivatives == "symbolic" else self._build_assembled()
        self.build_time = time.perf_counter() - t0

    # -- building ---------------------------------------------------------
    def _small_parts(self, ws, Ps):
        """The NLP apart from the collocation equations, as SX in ``w`` and ``P``:
        the objective without the effort term, the initial-state rows (head) and the
        path and terminal rows (tail)."""
        f, L, N = self.funcs, self.layout, self.N
        X, XC, U = (L.unpack(ws, k_) for k_ in ("X", "XC", "U"))
        T = L.unpack(ws, "T") if self.free_time else self.plan.unpack(Ps, "T")
        x0, p = self.plan.unpack(Ps, "x0"), self.plan.unpack(Ps, "p")
        target, wts = self.plan.unpack(Ps, "target"), self.plan.unpack(Ps, "weights")
        pts = ca.horzcat(X, XC)
        self.n_path_points = pts.shape[1]
        head = [("initial", X[:, 0] - x0)]
        tail = []
        if f.path is not None and self.path_rows:
            vals = f.path.map(self.n_path_points)(pts, p)
            tail.append(("path", ca.vec(vals[list(self.path_rows), :])))
        if f.terminal is not None and self.terminal_rows:
            tail.append(("terminal", f.terminal(X[:, N], p, target)[list(self.terminal_rows)]))
        W, terms = self.weight_layout, self._small_terms(X, U, T, p, target)
        f_small = (ca.dot(wts[W.terminal], terms["terminal"]) + wts[W.time] * terms["time"]
                   + wts[W.smoothness] * terms["smoothness"])
        if self.extra_terms:  # the optional terms, over the whole decision vector
            extra = self._extra_values(X, XC, U, T, x0, p, target)
            f_small = f_small + ca.dot(wts[W.extra], extra)
            self._extra_fn = ca.Function("extra_terms", [ws, Ps], [extra])
        return f_small, head, tail

    def _extra_values(self, X, XC, U, T, x0, p, target):
        """The optional terms' values (SX): a terminal one at ``X_N`` (minus at ``x0`` when
        relative), an integral one by the collocation quadrature ``sum_k sum_j B_j h
        f(x_kj, u_kj)`` at every interval's collocation nodes (as the effort)."""
        sc, N, m = self.scheme, self.N, self.n_inner
        h = T / N
        nodes = []  # (state, control, weight) at every collocation node
        for k in range(N):
            for j in range(sc.degree):
                x = X[:, k + 1] if (self.shared_end and j == sc.degree - 1) else XC[:, k * m + j]
                tj = sc.tau[j + 1]
                u = U[:, k] if self.control == "constant" else (1 - tj) * U[:, k] + tj * U[:, k + 1]
                nodes.append((x, u, sc.B[j] * h))
        out = []
        for t in self.extra_terms:
            if t.kind == "terminal":
                v = t.function(X[:, N], p, target)
                out.append(v - t.function(x0, p, target) if t.relative else v)
            else:
                out.append(sum(b * t.function(x, u, p) for x, u, b in nodes))
        return ca.vertcat(*out)

    def _small_terms(self, X, U, T, p, target) -> dict:
        """The unweighted objective terms apart from the integrals, by kind: the terminal cost
        rows (in :attr:`weight_layout` order), the final time, the smoothness."""
        return {"terminal": self.funcs.terminal_cost(X[:, self.N], p, target), "time": T,
                "smoothness": ca.sumsqr(U[:, 1:] - U[:, :-1])}

    def term_values(self, w, x0, p, target=None, T=None) -> dict[str, float]:
        """Every objective term's unweighted value at the decision vector ``w`` (a solution or
        a guess), by name (:attr:`objective_terms`): ``J = sum_name weights[name] * value``.

        Parameters
        ----------
        w : (nw,) decision vector; x0 : (nx,) initial state; p : (np,) model parameters;
        target : (n_target,), optional; T : float, s (a fixed-time NLP's horizon).
        """
        w = np.asarray(w, float)
        P = self.plan.pack({"x0": x0, "p": p, **({"T": T} if T is not None else {}),
                            **({"target": target} if target is not None else {})})
        L = self.layout
        X, U = L.unpack(w, "X"), L.unpack(w, "U")
        T_ = float(L.unpack(w, "T")[0]) if self.free_time else float(self.plan.unpack(P, "T")[0])
        small = self._small_terms(ca.DM(X), ca.DM(U), T_, self.plan.unpack(P, "p"),
                                  self.plan.unpack(P, "target"))
        Z, pT = self._mesh_inputs(ca.DM(w), ca.DM(P))
        effort = float(ca.sum2(self._interval_functions()["G_ad"].map(self.N)(Z, pT)[1]))
        values = dict(zip(self.weight_layout.terminal_names, np.asarray(small["terminal"]).ravel()))
        values.update(time=T_, effort=effort, smoothness=float(small["smoothness"]))
        if self.extra_terms:
            values.update(zip(self.weight_layout.extra_names,
                              np.asarray(self._extra_fn(w, P)).ravel()))
        return {t.name: float(values[t.name]) for t in self.objective_terms}

    def _mesh_inputs(self, w, P):
        """Per-interval variables Z (nz, N) and the parameters pT of the interval function:
        the model parameters, ``T`` for a fixed final time, and the number of intervals."""
        IDX = self._interval_indices()
        Z = ca.reshape(w[IDX.ravel(order="F").tolist()], IDX.shape[0], self.N)
        p = self.plan.unpack(P, "p")
        return Z, ca.vertcat(p, *([] if self.free_time else [self.plan.unpack(P, "T")]),
                             float(self.N))

    def _build(self):
        """Whole-NLP SX graph; CasADi derives IPOPT's derivatives from it."""
        ws, Ps = ca.SX.sym("w", self.layout.size), ca.SX.sym("P", self.plan.size)
        f_small, head, tail = self._small_parts(ws, Ps)
        z, pT, r, effort = self._local_function()
        Z, pT_s = self._mesh_inputs(ws, Ps)
        R, E = ca.Function("interval", [z, pT], [r, effort]).map(self.N)(Z, pT_s)
        w_eff = self.plan.unpack(Ps, "weights")[self.weight_layout.index("effort")]
        J = f_small + w_eff * ca.sum2(E)
        g = ca.vertcat(*[b for _, b in head], ca.vec(R), *[b for _, b in tail])
        self.g_layout = Layout([(name, (b.shape[0],)) for name, b in head]
                               + [("collocation", (R.numel(),))]
                               + [(name, (b.shape[0],)) for name, b in tail])
        self.solver = ca.nlpsol("strike", "ipopt", {"x": ws, "p": Ps, "f": J, "g": g},
                                self.solver_settings.to_casadi())
        self._eval_g = ca.Function("g", [ws, Ps], [g])
        lf, lg = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.shape[0])
        self._grad_p = ca.Function("nlp_grad_p", [ws, Ps, lf, lg],
                                   [ca.gradient(lf * J + ca.dot(lg, g), Ps)])

    def node_states(self, X: np.ndarray, XC: np.ndarray) -> np.ndarray:
        """States at every node of every interval, shape (nx, N, d + 1)."""
        m = self.n_inner
        out = np.empty((X.shape[0], self.N, self.scheme.degree + 1))
        out[:, :, 0] = X[:, :-1]
        out[:, :, 1:1 + m] = XC.reshape(X.shape[0], self.N, m)
        if self.shared_end:
            out[:, :, -1] = X[:, 1:]
        return out

    def pack_guess(self, X_nodes: np.ndarray, X_end: np.ndarray, U: np.ndarray, T: float):
        """Decision vector from node states (nx, N, d + 1), final state and controls (a lifted
        NLP's algebraic variables at 1: :meth:`solve` sets them from the states and controls)."""
        m = self.n_inner
        X = np.hstack([X_nodes[:, :, 0], X_end[:, None]])
        XC = X_nodes[:, :, 1:1 + m].reshape(X.shape[0], self.N * m)
        extra = {"Z": 1.0} if self.n_alg else {}
        return self.layout.pack({"X": X, "XC": XC, "U": U, **extra,
                                 **({"T": T} if self.free_time else {})})

    # -- times of the collocation grid -----------------------------------
    def node_times(self, T: float) -> np.ndarray:
        """Times of the mesh and collocation points, shape (N, d + 1): row k is
        ``t_k + h tau``; s."""
        h = T / self.N
        return (np.arange(self.N)[:, None] + self.scheme.tau[None, :]) * h

    def control_nodes(self, U: np.ndarray) -> np.ndarray:
        """Each interval's own control at its nodes, shape (nu, N, d + 1) (at a mesh
        point the value of the interval that ends there for its last node)."""
        tau = self.scheme.tau
        if self.control == "constant":
            return np.repeat(U[:, :, None], tau.size, axis=2)
        return (U[:, :-1, None] * (1 - tau)[None, None, :] + U[:, 1:, None] * tau[None, None, :])

    def control_at(self, U: np.ndarray, T: float, t: np.ndarray) -> np.ndarray:
        """Control values at times ``t`` (s), shape (len(t), nu)."""
        h = T / self.N
        k = np.clip(np.floor(np.asarray(t) / h + 1e-12).astype(int), 0, self.N - 1)
        if self.control == "constant":
            return U[:, k].T
        s = np.clip(np.asarray(t) / h - k, 0.0, 1.0)
        return ((1 - s) * U[:, k] + s * U[:, k + 1]).T

    def consistent_algebraic(self, w, p) -> np.ndarray:
        """``w`` (a lifted NLP's decision vector) with its algebraic variables set from its
        states and controls at every collocation point (:attr:`OCPFunctions.algebraic` with the
        model parameters ``p``); ``w`` itself without algebraic variables."""
        w = np.array(w, float)
        if not self.n_alg:
            return w
        L, d = self.layout, self.scheme.degree
        nodes = self.node_states(L.unpack(w, "X"), L.unpack(w, "XC"))
        xs = nodes[:, :, 1:1 + d].reshape(nodes.shape[0], self.N * d)
        U = L.unpack(w, "U")
        us = self.control_nodes(U)[:, :, 1:1 + d].reshape(U.shape[0], self.N * d)
        Z = np.asarray(self.funcs.algebraic.map(self.N * d)(xs, us, np.asarray(p, float)))
        w[L.slices["Z"]] = Z.ravel(order="F")
        return w

    # -- solving ----------------------------------------------------------
    def solve(self, *, x0, p, weights, u_lb, u_ub, T_lb, T_ub, target=None,
              path_lb=None, path_ub=None, terminal_lb=None, terminal_ub=None,
              x_lb=None, x_ub=None, w0=None) -> NLPSolution:
        """Solve the built NLP with new parameters, bounds and initial guess.

        Parameters
        ----------
        x0 : (nx,)         initial state (equality constraint)
        p : (np,)          model parameters
        weights : (n_cost + 3,)  terminal-cost, time, effort, smoothness weights
        u_lb, u_ub : (nu,) control bounds, applied on every interval
        T_lb, T_ub : float horizon bounds, s (equal for a fixed final time)
        target : (n_target,), optional
        path_lb, path_ub : (n_path,), optional; default unbounded
        terminal_lb, terminal_ub : (n_term,), optional; default unbounded
        x_lb, x_ub : (nx,), optional  state bounds at every mesh and collocation point
        w0 : (nw,), optional  initial guess (default zeros, T at the mid bound)
        """
        f, L, G = self.funcs, self.layout, self.g_layout
        if not self.free_time and T_lb != T_ub:
            raise ValueError(f"this NLP has a fixed final time; got horizon bounds "
                             f"[{T_lb}, {T_ub}] s (build it with free_time=True)")
        P = self.plan.pack({"x0": x0, "p": p, "weights": weights,
                            **({"target": target} if f.n_target and target is not None else {}),
                            **({} if self.free_time else {"T": T_lb})})
        def per_column(v, name, default):
            v = np.full(L.shapes[name][0], default) if v is None else np.asarray(v, float)
            return np.repeat(v[:, None], L.shapes[name][1], 1)

        tb = {"T": None} if self.free_time else {}
        zb = {"Z": np.inf} if self.n_alg else {}  # algebraic variables unbounded
        lbx = L.pack({"U": per_column(u_lb, "U", -np.inf), **({"T": T_lb} if tb else {}),
                      "X": per_column(x_lb, "X", -np.inf), "XC": per_column(x_lb, "XC", -np.inf),
                      **{k_: -v for k_, v in zb.items()}})
        ubx = L.pack({"U": per_column(u_ub, "U", np.inf), **({"T": T_ub} if tb else {}),
                      "X": per_column(x_ub, "X", np.inf), "XC": per_column(x_ub, "XC", np.inf),
                      **zb})
        lbg, ubg = G.pack({}, 0.0), G.pack({}, 0.0)
        inf = np.inf
        if "path" in G.slices:
            n_path, rows = f.path.size1_out(0), list(self.path_rows)
            lo = np.full(n_path, -inf) if path_lb is None else np.asarray(path_lb, float)
            hi = np.full(n_path, inf) if path_ub is None else np.asarray(path_ub, float)
            lbg[G.slices["path"]] = np.tile(lo[rows], self.n_path_points)
            ubg[G.slices["path"]] = np.tile(hi[rows], self.n_path_points)
        if "terminal" in G.slices:
            rows = list(self.terminal_rows)
            lbg[G.slices["terminal"]] = -inf if terminal_lb is None else np.asarray(terminal_lb, float)[rows]
            ubg[G.slices["terminal"]] = inf if terminal_ub is None else np.asarray(terminal_ub, float)[rows]
        for name, lo_, hi_, rows_all, n_all in (
                ("path", path_lb, path_ub, self.path_rows, f.path.size1_out(0) if f.path else 0),
                ("terminal", terminal_lb, terminal_ub, self.terminal_rows,
                 f.terminal.size1_out(0) if f.terminal else 0)):
            left_out = sorted(set(range(n_all)) - set(rows_all))
            for b in (lo_, hi_):
                if b is not None and left_out and np.any(np.isfinite(np.asarray(b, float)[left_out])):
                    raise ValueError(f"{name} bounds on rows {left_out} that this NLP was built "
                                     f"without (rows {list(rows_all)}): build it with them")
        if w0 is None:
            w0 = L.pack({"T": 0.5 * (T_lb + T_ub)} if self.free_time else {})
        w0 = np.clip(self.consistent_algebraic(w0, p), lbx, ubx)
        t0 = time.perf_counter()
        sol = casadi_call(self.solver, x0=w0, p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        dt = time.perf_counter() - t0
        st = self.solver.stats()
        w = np.asarray(sol["x"]).ravel()
        lam_g = np.asarray(sol["lam_g"]).ravel()
        # CasADi's convention: lam_p = -d(f + lam_g' g)/dP at the solution
        lam_p = -np.asarray(self._grad_p(w, P, 1.0, lam_g)).ravel()
        return NLPSolution(
            success=bool(st["success"]), status=str(st["return_status"]),
            iterations=int(st.get("iter_count", -1)), solve_time=dt,
            objective=float(sol["f"]), X=L.unpack(w, "X"), XC=L.unpack(w, "XC"),
            U=L.unpack(w, "U"), T=float(L.unpack(w, "T")[0]) if self.free_time else float(T_lb),
            w=w,
            lam_g=lam_g, lam_x=np.asarray(sol["lam_x"]).ravel(), lam_p=lam_p)

    def constraint_violation(self, w, x0, p, weights=None, target=None, T=None) -> np.ndarray:
        """Constraint values ``g(w)`` (for tests and diagnostics); ``T`` for fixed time."""
        P = self.plan.pack({"x0": x0, "p": p, **({"T": T} if T is not None else {}),
                            **({"weights": weights} if weights is not None else {}),
                            **({"target": target} if target is not None else {})})
        return np.asarray(self._eval_g(w, P)).ravel()


def _chosen_terms(funcs: OCPFunctions, names) -> tuple:
    """The records of the optional terms ``names`` of ``funcs`` (a FieldError naming an
    unknown one, and the terms there are)."""
    from ocp.model.terms import check_term_name

    if isinstance(names, str):
        names = (names,)
    table = {t.name: t for t in funcs.extra_terms}
    chosen = tuple(table[check_term_name(nm, tuple(table))] for nm in names)
    if len({t.name for t in chosen}) != len(chosen):
        raise ValueError(f"terms: repeated names in {list(names)}")
    return chosen
