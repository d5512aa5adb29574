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
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields

import casadi as ca
import numpy as np

from ocp.optimal.collocation import scheme

__all__ = ["OCPFunctions", "Layout", "DirectCollocation", "SolverSettings", "NLPSolution"]

#: per-interval functions by problem structure (see DirectCollocation._interval_functions)
_INTERVAL_CACHE: dict = {}


@dataclass(frozen=True)
class OCPFunctions:
    """The continuous problem as CasADi functions.

    Attributes
    ----------
    residual : casadi.Function
        ``(x, xdot, u, p) -> r`` (nx): implicit dynamics, ``r = 0`` on a solution.
    terminal_cost : casadi.Function
        ``(xN, p, target) -> c`` (n_cost): terminal cost terms, weighted by parameters.
    path : casadi.Function or None
        ``(x, p) -> g`` (n_path): path constraints, bounded at solve time.
    terminal : casadi.Function or None
        ``(xN, p, target) -> g`` (n_term): terminal constraints.
    n_target : int
        Size of the terminal target parameter.
    point : casadi.Function or None
        ``(x, p, target) -> (position, velocity)`` of the problem's point of interest
        (for analyses and verification; not used by the NLP).
    joint_torque : casadi.Function or None
        ``(x, u, p) -> tau``: the joint torques of a state and control (for results).
    """

    residual: ca.Function
    terminal_cost: ca.Function
    path: ca.Function | None = None
    terminal: ca.Function | None = None
    n_target: int = 0
    point: ca.Function | None = None
    joint_torque: ca.Function | None = None

    @property
    def nx(self) -> int:
        return self.residual.size1_in(0)

    @property
    def nu(self) -> int:
        return self.residual.size1_in(2)

    @property
    def np(self) -> int:
        return self.residual.size1_in(3)

    @property
    def n_cost(self) -> int:
        return self.terminal_cost.size1_out(0)


@dataclass(frozen=True)
class SolverSettings:
    """IPOPT settings (exact Hessian). Unknown names raise a TypeError.

    Attributes
    ----------
    max_iter : int
    tol : float
        IPOPT's convergence tolerance.
    acceptable_tol : float
    print_level : int
        0 (silent) to 12.
    mu_strategy : {"adaptive", "monotone"}
    linear_solver : str
        IPOPT linear solver (``"mumps"`` ships with CasADi).
    """

    max_iter: int = 500
    tol: float = 1e-8
    acceptable_tol: float = 1e-6
    print_level: int = 0
    mu_strategy: str = "adaptive"
    linear_solver: str = "mumps"

    @classmethod
    def from_options(cls, options: dict | None) -> "SolverSettings":
        """Build from a dict; unknown names raise ``TypeError`` listing the valid ones."""
        options = dict(options or {})
        valid = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - valid)
        if unknown:
            raise TypeError(f"unrecognized solver option(s) {unknown}; valid: {sorted(valid)}")
        return cls(**options)

    def to_casadi(self) -> dict:
        """CasADi ``nlpsol`` options. CasADi's own post-solve evaluation of the Lagrangian
        gradient (``nlp_grad``, for ``lam_p``) is off: it needs derivatives of the problem
        functions, which compiled functions do not have; :class:`DirectCollocation` computes
        ``lam_p`` itself (:attr:`NLPSolution.lam_p`). ``lam_x`` is IPOPT's own."""
        return {
            "print_time": False,
            "no_nlp_grad": True, "calc_lam_p": False, "calc_lam_x": False, "calc_f": False,
            "calc_g": False,
            "ipopt.print_level": self.print_level,
            "ipopt.sb": "yes",
            "ipopt.max_iter": self.max_iter,
            "ipopt.tol": self.tol,
            "ipopt.acceptable_tol": self.acceptable_tol,
            "ipopt.mu_strategy": self.mu_strategy,
            "ipopt.linear_solver": self.linear_solver,
            "ipopt.hessian_approximation": "exact",
        }

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class Layout:
    """Named blocks of a flat vector: the one place that packs and unpacks it.

    Parameters
    ----------
    blocks : list of (name, shape)
        Blocks in order; each stored column-major (CasADi's order).
    """

    def __init__(self, blocks):
        self.shapes, self.slices = {}, {}
        k = 0
        for name, shape in blocks:
            size = int(np.prod(shape))
            self.shapes[name], self.slices[name] = tuple(shape), slice(k, k + size)
            k += size
        self.size = k

    def unpack(self, w, name):
        """Block ``name`` of ``w`` (numpy or CasADi) in its shape."""
        v = w[self.slices[name]]
        shape = self.shapes[name]
        if isinstance(v, (ca.SX, ca.MX, ca.DM)):
            return ca.reshape(v, *shape) if len(shape) == 2 else v
        return np.asarray(v).reshape(shape, order="F")

    def pack(self, values: dict, fill: float = 0.0) -> np.ndarray:
        """Flat vector from ``{name: array}``; missing blocks take ``fill``."""
        w = np.full(self.size, fill, dtype=float)
        for name, v in values.items():
            w[self.slices[name]] = np.broadcast_to(np.asarray(v, float),
                                                   self.shapes[name]).ravel(order="F")
        return w


@dataclass
class NLPSolution:
    """Raw NLP result: unpacked primal blocks plus IPOPT's verdict."""

    success: bool
    status: str
    iterations: int
    solve_time: float
    objective: float
    X: np.ndarray
    XC: np.ndarray
    U: np.ndarray
    T: float
    w: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    #: multipliers of the variable bounds (IPOPT's, (nw,)) and of the parameters (P, packed)
    lam_x: np.ndarray | None = field(default=None, repr=False)
    lam_p: np.ndarray | None = field(default=None, repr=False)


class DirectCollocation:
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
                 path_rows=None, terminal_rows=None, compiled: bool | None = None):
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
        blocks = [("X", (nx, self.N + 1)), ("XC", (nx, self.N * self.n_inner)), ("U", (nu, nU))]
        self.layout = Layout(blocks + ([("T", (1,))] if self.free_time else []))
        self.n_weights = funcs.n_cost + 3  # terminal terms, time, effort, smoothness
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
        dU = U[:, 1:] - U[:, :-1]
        f_small = (ca.dot(wts[:f.n_cost], f.terminal_cost(X[:, N], p, target)) + wts[f.n_cost] * T
                   + wts[f.n_cost + 2] * ca.sumsqr(dU))
        return f_small, head, tail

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
        w_eff = self.plan.unpack(Ps, "weights")[self.funcs.n_cost + 1]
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

    # -- assembled derivatives -------------------------------------------------
    def _interval_indices(self) -> np.ndarray:
        """Indices into ``w`` of each interval's variables, shape (nz, N).

        Rows: ``x_k`` (nx), inner collocation states (nx m), ``x_{k+1}`` (nx), the
        interval's controls (nu, or 2 nu for linear controls), and ``T`` if free.
        """
        L, nx, N, m = self.layout, self.funcs.nx, self.N, self.n_inner
        nu = self.funcs.nu
        sX, sXC, sU = L.slices["X"].start, L.slices["XC"].start, L.slices["U"].start
        k = np.arange(N)
        rows = [sX + k[None, :] * nx + np.arange(nx)[:, None]]
        for j in range(m):
            rows.append(sXC + (k[None, :] * m + j) * nx + np.arange(nx)[:, None])
        rows.append(sX + (k[None, :] + 1) * nx + np.arange(nx)[:, None])
        rows.append(sU + k[None, :] * nu + np.arange(nu)[:, None])
        if self.control == "linear":
            rows.append(sU + (k[None, :] + 1) * nu + np.arange(nu)[:, None])
        if self.free_time:
            rows.append(np.full((1, N), L.slices["T"].start))
        return np.vstack(rows)

    def _local_function(self):
        """One interval's equations ``(z, pT) -> (r, effort)``; r = collocation residuals
        and, without a shared end, the continuity defect. ``pT`` = (model parameters,
        ``T`` for a fixed final time, number of intervals ``N``): the function does not
        depend on the mesh, so one (compiled) function serves every ``N``."""
        f, sc = self.funcs, self.scheme
        nx, nu, d, m = f.nx, f.nu, sc.degree, self.n_inner
        nu_k = nu if self.control == "constant" else 2 * nu
        nz = nx * (m + 2) + nu_k + (1 if self.free_time else 0)
        z = ca.SX.sym("z", nz)
        pT = ca.SX.sym("pT", f.np + (1 if self.free_time else 2))
        p = pT[:f.np]
        T = z[-1] if self.free_time else pT[f.np]
        xk = [z[r * nx:(r + 1) * nx] for r in range(m + 2)]  # x_k, inner..., x_{k+1}
        uk = z[nx * (m + 2):nx * (m + 2) + nu_k]
        nodes = xk if self.shared_end else xk[:-1]
        h = T / pT[-1]
        res, effort = [], 0
        for j in range(d):
            xd = sum(sc.C[r, j] * nodes[r] for r in range(d + 1)) / h
            tj = sc.tau[j + 1]
            u = uk if self.control == "constant" else (1 - tj) * uk[:nu] + tj * uk[nu:]
            res.append(f.residual(nodes[j + 1], xd, u, p))
            effort += sc.B[j] * h * ca.sumsqr(u)
        if not self.shared_end:
            res.append(xk[-1] - sum(sc.D[r] * nodes[r] for r in range(d + 1)))
        return z, pT, ca.vertcat(*res), effort

    def _interval_functions(self) -> dict:
        """The per-interval functions and their derivatives' sparsity, built once per
        problem structure (functions, scheme, controls, free or fixed time) and shared by
        every mesh; compiled when wanted and possible."""
        key = (id(self.funcs), self.scheme.roots, self.scheme.degree, self.control,
               self.free_time, self._want_compiled)
        hit = _INTERVAL_CACHE.get(key)
        if hit is not None and hit["funcs"] is self.funcs:
            return hit
        z, pT, r, effort = self._local_function()
        nr, nz = r.shape[0], z.shape[0]
        lam_r, lam_e = ca.SX.sym("lam_r", nr), ca.SX.sym("lam_e")
        Jl = ca.jacobian(r, z)
        Hl = ca.hessian(ca.dot(lam_r, r) + lam_e * effort, z)[0]
        jr, jc = Jl.sparsity().get_triplet()
        hr, hc = Hl.sparsity().get_triplet()
        # upper triangle in the global order; the order of an interval's variables in w is
        # the same for every interval and mesh (X block, then XC, then U, then T)
        IDX0 = self._interval_indices()[:, 0]
        keep = [e for e in range(len(hr)) if IDX0[hr[e]] <= IDX0[hc[e]]]
        G = ca.Function("interval", [z, pT], [r, effort])
        # residuals and their Jacobian's nonzeros in one function: one map call gives both
        Jf = ca.Function("interval_jac", [z, pT], [r, ca.cse(ca.vertcat(*Jl.nonzeros()))])
        Hnz = Hl.nonzeros()
        Hf = ca.Function("interval_hess", [z, pT, lam_r, lam_e],
                         [ca.cse(ca.vertcat(*[Hnz[e] for e in keep]))])
        Eg = ca.Function("effort_grad", [z, pT], [ca.gradient(effort, z)])
        # the parameters' multipliers need the derivatives with respect to pT: from the
        # interpreted (differentiable) functions, evaluated once per solve
        Gp = ca.Function("interval_grad_p", [z, pT, lam_r, lam_e],
                         [ca.gradient(ca.dot(lam_r, r) + lam_e * effort, pT)])
        out = dict(funcs=self.funcs, G_ad=G, G=G, Jf=Jf, Hf=Hf, Eg=Eg, Gp=Gp, nr=nr, nz=nz,
                   jr=jr, jc=jc, hr=np.asarray(hr), hc=np.asarray(hc), keep=keep,
                   compiled=False)
        if self._want_compiled:
            from ocp.codegen import compile_functions

            ext = compile_functions([G, Jf, Hf, Eg], "ocp_interval")
            if ext is not None:
                out.update(zip(("G", "Jf", "Hf", "Eg"), ext), compiled=True)
        _INTERVAL_CACHE[key] = out
        return out

    def _build_assembled(self):
        f, L = self.funcs, self.layout
        N, nw = self.N, L.size
        IDX = self._interval_indices()
        fn = self._interval_functions()
        self.compiled = fn["compiled"]
        G, Jf, Hf, Eg, Gp, G_ad = (fn[k] for k in ("G", "Jf", "Hf", "Eg", "Gp", "G_ad"))
        nr, nz, jr, jc, keep = fn["nr"], fn["nz"], fn["jr"], fn["jc"], fn["keep"]

        def scatter(nrow, rows, cols):
            """Global sparsity of triplets and the 0/1 matrix summing them into its nonzeros."""
            sp, mapping = ca.Sparsity.triplet(nrow, nw, list(map(int, rows)), list(map(int, cols)),
                                              True)
            S = ca.DM(ca.Sparsity.triplet(sp.nnz(), len(mapping), list(mapping),
                                          list(range(len(mapping)))), 1.0)
            return sp, S

        k = np.repeat(np.arange(N), len(jr))
        Jsp, SJ = scatter(nr * N, k * nr + np.tile(jr, N), IDX[np.tile(jc, N), k])
        hk, hrr, hcc = np.repeat(np.arange(N), len(keep)), fn["hr"][keep], fn["hc"][keep]
        gr, gc = IDX[np.tile(hrr, N), hk], IDX[np.tile(hcc, N), hk]
        Hsp, SH = scatter(nw, np.minimum(gr, gc), np.maximum(gr, gc))

        # the rest of the NLP is small: differentiate it as SX over the whole w
        ws, Ps = ca.SX.sym("w", nw), ca.SX.sym("P", self.plan.size)
        f_small, head, tail = self._small_parts(ws, Ps)
        g_head = ca.vertcat(*[b for _, b in head])
        g_tail = ca.vertcat(*[b for _, b in tail]) if tail else ca.SX(0, 1)
        lf_s, lt_s = ca.SX.sym("lam_f"), ca.SX.sym("lam_tail", g_tail.shape[0])
        lh_s = ca.SX.sym("lam_head", g_head.shape[0])
        small = ca.Function("small", [ws, Ps],
                            [f_small, g_head, g_tail, ca.gradient(f_small, ws),
                             ca.jacobian(g_head, ws), ca.jacobian(g_tail, ws)])
        lag_small = lf_s * f_small + ca.dot(lh_s, g_head) + ca.dot(lt_s, g_tail)
        small_h = ca.Function("small_hess", [ws, Ps, lf_s, lh_s, lt_s],
                              [ca.triu(ca.hessian(lag_small, ws)[0])])
        small_p = ca.Function("small_grad_p", [ws, Ps, lf_s, lh_s, lt_s],
                              [ca.gradient(lag_small, Ps)])
        self.g_layout = Layout([(name, (b.shape[0],)) for name, b in head]
                               + [("collocation", (nr * N,))]
                               + [(name, (b.shape[0],)) for name, b in tail])

        # the NLP and its derivatives as MX graphs over mapped interval functions
        w, P = ca.MX.sym("w", nw), ca.MX.sym("P", self.plan.size)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.g_layout.size)
        Z, pT_mx = self._mesh_inputs(w, P)
        gl = self.g_layout
        lam_h, lam_t = lam_g[gl.slices["initial"]], lam_g[gl.size - g_tail.shape[0]:]
        fs, gh, gt, gfs, jh, jt = small(w, P)
        hs = small_h(w, P, lam_f, lam_h, lam_t)
        R, E = G.map(N)(Z, pT_mx)
        w_eff = self.plan.unpack(P, "weights")[f.n_cost + 1]
        J = fs + w_eff * ca.sum2(E)
        g = ca.vertcat(gh, ca.vec(R), gt)
        # gradient of the effort term: scattered like a one-row Jacobian
        e_grad = Eg.map(N)(Z, pT_mx)
        Sg = ca.DM(ca.Sparsity.triplet(nw, nz * N, IDX.ravel(order="F").tolist(),
                                       list(range(nz * N))), 1.0)
        grad = gfs + w_eff * ca.mtimes(Sg, ca.vec(e_grad))
        R_j, Jnz = Jf.map(N)(Z, pT_mx)
        Jc = ca.MX(Jsp, ca.mtimes(SJ, ca.vec(Jnz)))
        Lam = ca.reshape(lam_g[gl.slices["collocation"]], nr, N)
        Hc = ca.MX(Hsp, ca.mtimes(SH, ca.vec(Hf.map(N)(Z, pT_mx, Lam, lam_f * w_eff))))
        opts = dict(self.solver_settings.to_casadi())
        opts["grad_f"] = ca.Function("nlp_grad_f", [w, P], [J, grad], ["x", "p"], ["f", "grad_f_x"])
        opts["jac_g"] = ca.Function("nlp_jac_g", [w, P], [ca.vertcat(gh, ca.vec(R_j), gt),
                                                          ca.vertcat(jh, Jc, jt)],
                                    ["x", "p"], ["g", "jac_g_x"])
        opts["hess_lag"] = ca.Function("nlp_hess_l", [w, P, lam_f, lam_g], [ca.triu(hs + Hc)],
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.solver = ca.nlpsol("strike", "ipopt", {"x": w, "p": P, "f": J, "g": g}, opts)
        self._eval_g = ca.Function("g", [w, P], [g])
        # gradient of the Lagrangian with respect to the parameters P (for lam_p): the small
        # part's, plus each interval's with respect to its pT scattered into P's p (and T)
        # slots, plus the effort sum for the effort weight
        pl = self.plan
        idx_pT = list(range(pl.slices["p"].start, pl.slices["p"].stop)) + (
            [] if self.free_time else [pl.slices["T"].start])
        S_pT = ca.DM(ca.Sparsity.triplet(pl.size, len(idx_pT) + 1, idx_pT, list(range(len(idx_pT)))),
                     1.0)  # the last entry of pT, N, is no parameter of the NLP
        _, E_ad = G_ad.map(N)(Z, pT_mx)
        gp = (small_p(w, P, lam_f, lam_h, lam_t)
              + ca.mtimes(S_pT, ca.sum2(Gp.map(N)(Z, pT_mx, Lam, lam_f * w_eff))))
        e_w = np.zeros(pl.size)
        e_w[pl.slices["weights"].start + f.n_cost + 1] = 1.0
        gp = gp + ca.DM(e_w) * (lam_f * ca.sum2(E_ad))
        self._grad_p = ca.Function("nlp_grad_p", [w, P, lam_f, lam_g], [gp])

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
        """Decision vector from node states (nx, N, d + 1), final state and controls."""
        m = self.n_inner
        X = np.hstack([X_nodes[:, :, 0], X_end[:, None]])
        XC = X_nodes[:, :, 1:1 + m].reshape(X.shape[0], self.N * m)
        return self.layout.pack({"X": X, "XC": XC, "U": U,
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
        lbx = L.pack({"U": per_column(u_lb, "U", -np.inf), **({"T": T_lb} if tb else {}),
                      "X": per_column(x_lb, "X", -np.inf), "XC": per_column(x_lb, "XC", -np.inf)})
        ubx = L.pack({"U": per_column(u_ub, "U", np.inf), **({"T": T_ub} if tb else {}),
                      "X": per_column(x_ub, "X", np.inf), "XC": per_column(x_ub, "XC", np.inf)})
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
        w0 = np.clip(w0, lbx, ubx)
        t0 = time.perf_counter()
        sol = self.solver(x0=w0, p=P, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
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
