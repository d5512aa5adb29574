"""The pitch NLP's derivatives: one interval differentiated (and compiled), then mapped.

As for the planar strike (:mod:`ocp.optimal.assembly`): CasADi differentiates *one*
interval's scaled collocation equations (residuals, their Jacobian, the Hessian of
``lam . r``); the NLP's constraint Jacobian and Lagrangian Hessian are these functions
mapped over the ``N`` intervals and scattered into the global sparsity. The per-interval
functions depend on the chain's structure, the Radau degree and the torque model only
(the chain's parameters, the number of intervals and the scales are their inputs), are
built once per process and compiled to C once per machine (:mod:`ocp.codegen`; with
``OCP_COMPILE=0`` or no compiler they stay interpreted, the same expression graphs).

Scaled variables and equations. The NLP's variables are ``w = S w~`` with ``S`` the
variable scales (release time, controls, angles, rates) and IPOPT sees ``w~``; each
residual row is divided by its scale (kinematic rows by the rate scale, rad/s; dynamic
rows by the torque scale, N m). Interval ``k``'s variables ``z~ = (x~_kd .. x~_kd+d,
u~_k, T~)`` (the node states of the interval, columns ``tau_0..tau_d``, its controls, the
release time); its parameters ``pT = (chain params, N, s_x (nx), s_u (nu), s_T, s_r
(nx), torque params)``. A node's state is ``(q, q')`` (``nx = 2 nq``) or, for a torque model
with ``na`` actuator states, ``(q, q', a)`` (``nx = 2 nq + na``).
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ocp import codegen
from ocp.optimal.collocation import scheme
from ocp.spatial.rnea import rnea

__all__ = ["interval_functions", "assemble", "interior_rows", "interior_points", "lagrange_basis",
           "bernstein_rows"]

_CACHE: dict = {}

#: Compiler flags: no optimisation (gcc -O2 needs many minutes for the ~300,000 operations
#: of the pitcher's interval Hessian; -O0 compiles in seconds and still runs several times
#: faster than CasADi's interpreter), no floating-point contraction (the same numbers as
#: the interpreter).
CFLAGS = ("-O0", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")


def _local(structure, degree, torque):
    """One interval's scaled residuals ``r~(z~, pT)`` ((2 nq + na) d,): root-major, per root the
    kinematic rows, the dynamic ones, then (when the torque model has ``na`` actuator states)
    the actuator-state rows ``(a' - state_rate(u, a)) / s_r``."""
    inverse = rnea(tuple(structure))
    sc = scheme("radau", int(degree))
    nq, d = inverse.size1_in(0), sc.degree
    nu, ntp, npar = torque.n_controls(nq), torque.n_params(nq), inverse.size1_in(3)
    na = torque.n_states(nq)
    nx = 2 * nq + na
    tau_fn = torque.function(nq) if na == 0 else torque.state_function(nq)
    nz = nx * (d + 1) + nu + 1
    z = ca.SX.sym("z", nz)
    pT = ca.SX.sym("pT", npar + 1 + nx + nu + 1 + nx + ntp)
    o = np.cumsum([0, npar, 1, nx, nu, 1, nx, ntp])
    p, n_int, sx, su, sT, sr, ptau = (pT[o[i]:o[i + 1]] for i in range(7))
    X = ca.reshape(z[:nx * (d + 1)], nx, d + 1) * ca.repmat(sx, 1, d + 1)
    u = z[nx * (d + 1):nx * (d + 1) + nu] * su
    h = z[-1] * sT / n_int
    Xdot = (X @ ca.DM(sc.C)) / h
    res = []
    for j in range(d):
        q, qd = X[:nq, j + 1], X[nq:2 * nq, j + 1]
        if na == 0:
            tau = tau_fn(u, q, qd, ptau)
        else:
            tau, a_dot = tau_fn(u, X[2 * nq:, j + 1], q, qd, ptau)
        res.append((Xdot[:nq, j] - qd) / sr[:nq])
        res.append((inverse(q, qd, Xdot[nq:2 * nq, j], p) - tau) / sr[nq:2 * nq])
        if na:
            res.append((Xdot[2 * nq:, j] - a_dot) / sr[2 * nq:])
    return z, pT, ca.vertcat(*res)


def interval_functions(structure: tuple, degree: int, torque, compiled: bool = True) -> dict:
    """The per-interval functions, built once per (structure, degree, torque model, compiled);
    compiled ones are loaded, without differentiating again, from a library keyed on
    :func:`_structure_digest` once built on this machine.

    Returns a dict: ``G`` ``(z~, pT) -> r~``; ``Jf`` ``(z~, pT) -> (r~, nonzeros of dr~/dz~)``;
    ``Hf`` ``(z~, pT, lam) -> nonzeros of the upper triangle (in the NLP's variable order)
    of d^2(lam . r~)/dz~^2``; their sparsity triplets ``jr, jc, hr, hc`` (Hessian entries
    kept); ``nr, nz``; ``compiled`` (whether C code is used).
    """
    key = (tuple(structure), int(degree), torque.key, bool(compiled))
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    target = None
    if compiled and codegen.compilation_enabled():
        target = codegen.cache_dir() / f"ocp_pitch_interval_{_structure_digest(structure, degree, torque)}.so"
        out = _load_structure_cache(target)
        if out is not None:
            _CACHE[key] = out
            return out
    z, pT, r = _local(structure, degree, torque)
    nr, nz = r.shape[0], z.shape[0]
    lam = ca.SX.sym("lam", nr)
    Jl = ca.jacobian(r, z)
    Hl = ca.hessian(ca.dot(lam, r), z)[0]
    jr, jc = Jl.sparsity().get_triplet()
    hr, hc = Hl.sparsity().get_triplet()
    order = _global_order(structure, degree, torque)
    keep = [e for e in range(len(hr)) if order[hr[e]] <= order[hc[e]]]
    Hnz = Hl.nonzeros()
    G = ca.Function("pitch_interval", [z, pT], [r])
    Jf = ca.Function("pitch_interval_jac", [z, pT], [r, ca.cse(ca.vertcat(*Jl.nonzeros()))])
    Hf = ca.Function("pitch_interval_hess", [z, pT, lam], [ca.cse(ca.vertcat(*[Hnz[e] for e in keep]))])
    out = dict(G=G, Jf=Jf, Hf=Hf, nr=nr, nz=nz, jr=np.asarray(jr), jc=np.asarray(jc),
               hr=np.asarray(hr)[keep], hc=np.asarray(hc)[keep], compiled=False)
    if target is not None:
        ext = _build_structure_cache(target, (G, Jf, Hf), out)
        if ext is not None:
            out.update(zip(("G", "Jf", "Hf"), ext), compiled=True)
    _CACHE[key] = out
    return out


_META = ("jr", "jc", "hr", "hc", "nr", "nz")


def _structure_digest(structure, degree, torque) -> str:
    """The compiled library's key from what determines its code, without differentiating:
    the structure, the degree, the torque model's key, the compiler and its flags, CasADi's
    version, and the source files of the modules that build the expressions (this one, the
    Newton-Euler recursion, the collocation scheme, the torque model's module), so that an
    edit to any of them builds a new library."""
    import ocp.optimal.collocation as col
    import ocp.spatial.rnea as rn

    files = sorted({__file__, rn.__file__, col.__file__, sys.modules[type(torque).__module__].__file__,
                    codegen.__file__})
    h = hashlib.sha256("\0".join([repr(tuple(int(v) for v in structure)), str(int(degree)), repr(torque.key),
                                  codegen.compiler() or "", " ".join(CFLAGS), ca.__version__,
                                  sys.platform]).encode())
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:20]


def _load_structure_cache(target: Path) -> dict | None:
    """The per-interval functions from a library built before for the same key, with the
    sparsity triplets kept beside it (``.npz``), or None (not built, or unreadable)."""
    meta = target.with_suffix(".npz")
    if not (target.is_file() and meta.is_file()):
        return None
    try:
        with np.load(meta) as m:
            out = {k: np.asarray(m[k]) for k in _META}
        lib = ca.Importer(str(target), "dll")
        G, Jf, Hf = (ca.external(n, lib)
                     for n in ("pitch_interval", "pitch_interval_jac", "pitch_interval_hess"))
    except (OSError, RuntimeError, KeyError, ValueError):
        return None
    nr, nz = int(out["nr"]), int(out["nz"])
    if (G.size1_in(0) != nz or G.size1_out(0) != nr or Jf.size1_out(1) != len(out["jr"])
            or Hf.size1_out(0) != len(out["hr"])):
        return None
    out.update(G=G, Jf=Jf, Hf=Hf, nr=nr, nz=nz, compiled=True)
    return out


def _build_structure_cache(target: Path, functions, out: dict):
    """Compile ``functions`` into ``target`` and write its sparsity triplets beside it
    (both atomically); returns the loaded functions, or None when compiling fails."""
    try:
        cc = codegen.compiler()
        codegen._build(codegen._source(functions, "ocp_pitch_interval"), target, cc, CFLAGS)
        ext = codegen._load(target, functions)
        fd, tmp = tempfile.mkstemp(suffix=".npz", dir=target.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **{k: np.asarray(out[k]) for k in _META})
        os.replace(tmp, target.with_suffix(".npz"))
        return ext
    except Exception:  # no compiler, a failed compile, an unwritable cache: stay interpreted
        return None


def _global_order(structure, degree, torque) -> np.ndarray:
    """A rank of each local variable in the NLP's order (``T`` first, then the controls,
    then the node states): the Hessian keeps the entries whose row ranks <= column."""
    nq = sum(structure)
    nx = (2 * nq + torque.n_states(nq)) * (int(degree) + 1)
    nu = torque.n_controls(nq)
    return np.concatenate([2 + nu + np.arange(nx), 1 + np.arange(nu), [0]])


def interval_indices(N: int, nq: int, nu: int, degree: int, nx: int | None = None) -> np.ndarray:
    """Indices into ``w`` of each interval's ``z``, shape (nz, N): node states
    ``kd..kd+d`` (column-major, ``nx`` each; default ``2 nq``), the controls, ``T`` (index 0)."""
    nx = 2 * nq if nx is None else int(nx)
    k = np.arange(N)
    x0 = 1 + nu * N
    rows = [x0 + (k[None, :] * degree + r) * nx + np.arange(nx)[:, None]
            for r in range(degree + 1)]
    rows.append(1 + k[None, :] * nu + np.arange(nu)[:, None])
    rows.append(np.zeros((1, N), dtype=int))
    return np.vstack(rows)


def _scatter(nrow, ncol, rows, cols):
    """Global sparsity of triplets (duplicates summed) and the 0/1 matrix that sums them."""
    sp, mapping = ca.Sparsity.triplet(nrow, ncol, list(map(int, rows)), list(map(int, cols)), True)
    S = ca.DM(ca.Sparsity.triplet(sp.nnz(), len(mapping), list(mapping), list(range(len(mapping)))), 1.0)
    return sp, S


def assemble(fn: dict, IDX: np.ndarray, n_w: int, w: ca.MX, pT: ca.MX, lam: ca.MX):
    """The mesh-wide ``g~`` (interval-major), its Jacobian and the upper triangle of
    ``sum_k lam_k . d^2 r~_k`` as MX over the scaled variables ``w`` (n_w,), from the
    per-interval functions ``fn`` mapped over the ``N = IDX.shape[1]`` intervals."""
    N, nr = IDX.shape[1], fn["nr"]
    Z = ca.reshape(w[IDX.ravel(order="F").tolist()], IDX.shape[0], N)
    R = fn["G"].map(N)(Z, pT)
    R_j, Jnz = fn["Jf"].map(N)(Z, pT)
    jr, jc, hr, hc = fn["jr"], fn["jc"], fn["hr"], fn["hc"]
    k = np.repeat(np.arange(N), len(jr))
    Jsp, SJ = _scatter(nr * N, n_w, k * nr + np.tile(jr, N), IDX[np.tile(jc, N), k])
    J = ca.MX(Jsp, ca.mtimes(SJ, ca.vec(Jnz)))
    hk = np.repeat(np.arange(N), len(hr))
    gr, gc = IDX[np.tile(hr, N), hk], IDX[np.tile(hc, N), hk]
    Hsp, SH = _scatter(n_w, n_w, np.minimum(gr, gc), np.maximum(gr, gc))
    H = ca.MX(Hsp, ca.mtimes(SH, ca.vec(fn["Hf"].map(N)(Z, pT, ca.reshape(lam, nr, N)))))
    return ca.vec(R), ca.vec(R_j), J, H


def lagrange_basis(nodes, points) -> np.ndarray:
    """``L[m, r]``: the Lagrange basis polynomial of node ``r`` at ``points[m]`` (all on
    the unit interval), so that ``x(points[m]) = sum_r L[m, r] x_r``."""
    nodes, points = np.asarray(nodes, float), np.asarray(points, float)
    L = np.ones((len(points), len(nodes)))
    for r in range(len(nodes)):
        for s in range(len(nodes)):
            if s != r:
                L[:, r] *= (points - nodes[s]) / (nodes[r] - nodes[s])
    return L


def interior_points(nodes) -> np.ndarray:
    """The midpoints between consecutive nodes of an interval (``d`` points for Radau
    degree ``d``): where the state polynomial is bounded besides its nodes."""
    nodes = np.asarray(nodes, float)
    return 0.5 * (nodes[:-1] + nodes[1:])


def bernstein_rows(nodes) -> np.ndarray:
    """``(d - 1, d + 1)``: the inner Bernstein coefficients ``c_1..c_(d-1)`` of the degree-``d``
    polynomial through its values at ``nodes`` (on [0, 1], first 0, last 1). With ``c_0``
    and ``c_d`` the values at 0 and 1, the polynomial lies within ``[min c, max c]`` on the
    whole interval (the convex-hull property), so bounding the coefficients bounds the
    polynomial everywhere; the ``d + 1`` coefficients are an invertible map of the ``d + 1``
    node values (no redundant rows)."""
    from math import comb

    nodes = np.asarray(nodes, float)
    d = len(nodes) - 1
    B = np.array([[comb(d, i) * t ** i * (1 - t) ** (d - i) for i in range(d + 1)] for t in nodes])
    return np.linalg.inv(B)[1:d]


def interior_rows(N: int, nq: int, nu: int, degree: int, L, nx: int | None = None) -> ca.DM:
    """The linear map from the NLP's variables ``w`` (n_w,) to ``L @ x`` of every interval's
    node values ``x`` ((d + 1), per state): e.g. ``L = lagrange_basis(nodes, points)``, the
    state polynomials at ``points``, or :func:`bernstein_rows`. Rows interval-major, per row
    of ``L`` the ``nx`` states (default ``2 nq``). Scale-free: applied to the scaled ``w~`` it
    gives the scaled quantities (each row involves one state's nodes only), so its bounds are
    the state bounds divided by the state scales."""
    L = np.atleast_2d(np.asarray(L, float))
    points = L
    nx, x0 = (2 * nq if nx is None else int(nx)), 1 + nu * N
    rows, cols, vals = [], [], []
    for k in range(N):
        for m in range(len(points)):
            for r in range(degree + 1):
                if L[m, r] == 0.0:
                    continue
                base = (k * len(points) + m) * nx
                rows.extend(base + np.arange(nx))
                cols.extend(x0 + (k * degree + r) * nx + np.arange(nx))
                vals.extend([L[m, r]] * nx)
    n_w = x0 + nx * (N * degree + 1)
    return ca.DM.triplet([int(v) for v in rows], [int(v) for v in cols], ca.DM(vals),
                         N * len(points) * nx, n_w)
