"""Lagrange dynamics of the chain, derived by CasADi from T and U.

Only the kinematics, the kinetic energy ``T`` and the potential energy ``U``
are written by hand. Everything else is obtained by CasADi's algorithmic
differentiation of ``L = T - U``:

* mass matrix        ``M(q)      = d^2 T / dq' dq'``
* velocity term      ``c(q, q')  = (d^2 L / dq' dq) q' - dT/dq``
* gravity term       ``G(q)      = dU/dq``
* forward dynamics   ``q'' = M^-1 (Q - c - G)``
* inverse dynamics   ``Q   = M q'' + c + G``
* Lagrange residual  ``r = d/dt(dL/dq') - dL/dq - Q``, the time derivative
  taken by the chain rule ``d/dt = q' . d/dq + q'' . d/dq'``.

Every quantity is a :class:`casadi.Function` of ``(q, q', ..., p)`` where
``p`` is the packed parameter vector of :meth:`ocp.model.Chain.param_vector`,
so one set of functions serves any chain with the same number of segments;
they are built once per segment count and cached.

:func:`point_kinematics` gives the position and velocity of any point fixed on
a segment (a point mass, a marker): a :class:`casadi.Function` that accepts
numbers or CasADi symbols, so the same function serves numerical evaluation and
constraints or objectives of an NLP; :meth:`Dynamics.point` evaluates it for a
batch of states.

Numerical evaluation (:class:`Dynamics`) runs the same functions compiled to C when a
compiler is available (:mod:`ocp.codegen`, :func:`compiled_dynamics`); the symbolic
functions are unchanged and remain the single source of the equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.codegen import Evaluator, compilation_enabled, compile_functions
from ocp.model import Chain
from ocp.model.layout import ChainLayout

__all__ = ["Dynamics", "dynamics_for", "symbolic_dynamics", "point_kinematics", "point_selector",
           "compiled_dynamics"]


@dataclass(frozen=True)
class SymbolicDynamics:
    """The CasADi functions of an ``n``-segment chain (parameters symbolic).

    Attributes
    ----------
    n : int
        Number of segments.
    kinematics : casadi.Function
        ``(q, qd, p) -> (joints[2 x n+1], cm[2 x n], cm_vel[2 x n],
        hand[2], hand_vel[2])`` in m and m/s; column ``i`` of ``joints`` is the
        proximal joint of segment ``i`` and the last column the hand.
    energy : casadi.Function
        ``(q, qd, p) -> (T, U)`` in J.
    mass_matrix : casadi.Function
        ``(q, p) -> M`` in kg m^2, shape (n, n).
    bias : casadi.Function
        ``(q, qd, p) -> (c, G)`` in N m, each shape (n,).
    forward : casadi.Function
        ``(q, qd, Q, p) -> qdd`` in rad/s^2.
    inverse : casadi.Function
        ``(q, qd, qdd, p) -> Q`` in N m.
    residual : casadi.Function
        ``(q, qd, qdd, Q, p) -> r`` in N m, the Lagrange residual.
    state : casadi.Function
        ``(q, qd, Q, p) -> (qdd, T, U, joints, cm, cm_vel, hand, hand_vel)``:
        everything a trajectory record needs, in one evaluation.
    """

    n: int
    kinematics: ca.Function
    energy: ca.Function
    mass_matrix: ca.Function
    bias: ca.Function
    forward: ca.Function
    inverse: ca.Function
    residual: ca.Function
    state: ca.Function


def _direction(q):
    """Unit vector of a segment at absolute angle q, paper convention (-cos, sin)."""
    return ca.vertcat(-ca.cos(q), ca.sin(q))


@lru_cache(maxsize=8)
def symbolic_dynamics(n: int) -> SymbolicDynamics:
    """Derive the dynamics of an ``n``-segment chain symbolically (cached).

    Parameters
    ----------
    n : int
        Number of segments, >= 2.
    """
    if n < 2:
        raise ValueError(f"n must be >= 2 segments, got {n}")
    q = ca.SX.sym("q", n)
    qd = ca.SX.sym("qd", n)
    qdd = ca.SX.sym("qdd", n)
    Q = ca.SX.sym("Q", n)
    lay = ChainLayout(n)
    p = ca.SX.sym("p", lay.n_chain_params)
    L, m, c, inertia, g = p[lay.lengths], p[lay.masses], p[lay.coms], p[lay.inertias], p[lay.g]

    # -- kinematics (positions by hand, velocities by differentiation) ----
    joints = [ca.SX.zeros(2, 1)]
    cms = []
    for i in range(n):
        e = _direction(q[i])
        cms.append(joints[-1] + c[i] * e)
        joints.append(joints[-1] + L[i] * e)
    joints_m = ca.horzcat(*joints)
    cm_m = ca.horzcat(*cms)
    cm_vel = ca.horzcat(*[ca.jtimes(cm, q, qd) for cm in cms])
    hand = joints[-1]
    hand_vel = ca.jtimes(hand, q, qd)

    # -- energies ----------------------------------------------------------
    T = 0
    U = 0
    for i in range(n):
        v = cm_vel[:, i]
        T += 0.5 * inertia[i] * qd[i] ** 2 + 0.5 * m[i] * ca.dot(v, v)
        U += m[i] * g * cms[i][1]
    Lag = T - U

    # -- Lagrange's equation by differentiation --------------------------
    dL_dqd = ca.gradient(Lag, qd)
    dL_dq = ca.gradient(Lag, q)
    M = ca.jacobian(dL_dqd, qd)
    M = 0.5 * (M + M.T)  # exact symmetry of the SX graph (it is symmetric already)
    cvec = ca.jtimes(dL_dqd, q, qd) - ca.gradient(T, q)
    G = ca.gradient(U, q)
    ddt_dL_dqd = ca.jtimes(dL_dqd, q, qd) + ca.jtimes(dL_dqd, qd, qdd)
    residual = ddt_dL_dqd - dL_dq - Q
    acc = ca.solve(M, Q - cvec - G)

    kin = ca.Function("kinematics", [q, qd, p], [joints_m, cm_m, cm_vel, hand, hand_vel],
                      ["q", "qd", "p"], ["joints", "cm", "cm_vel", "hand", "hand_vel"])
    energy = ca.Function("energy", [q, qd, p], [T, U], ["q", "qd", "p"], ["T", "U"])
    mass = ca.Function("mass_matrix", [q, p], [M], ["q", "p"], ["M"])
    bias = ca.Function("bias", [q, qd, p], [cvec, G], ["q", "qd", "p"], ["c", "G"])
    fwd = ca.Function("forward", [q, qd, Q, p], [acc], ["q", "qd", "Q", "p"], ["qdd"])
    inv = ca.Function("inverse", [q, qd, qdd, p], [M @ qdd + cvec + G],
                      ["q", "qd", "qdd", "p"], ["Q"])
    res = ca.Function("residual", [q, qd, qdd, Q, p], [residual],
                      ["q", "qd", "qdd", "Q", "p"], ["r"])
    state = ca.Function("state", [q, qd, Q, p],
                        [acc, T, U, joints_m, cm_m, cm_vel, hand, hand_vel],
                        ["q", "qd", "Q", "p"],
                        ["qdd", "T", "U", "joints", "cm", "cm_vel", "hand", "hand_vel"])
    return SymbolicDynamics(n, kin, energy, mass, bias, fwd, inv, res, state)


@lru_cache(maxsize=8)
def point_kinematics(n: int) -> ca.Function:
    """Position and velocity of a point fixed on a segment of an ``n``-segment chain (cached).

    The point lies on segment ``k`` (0-based, proximal first) at distance ``d`` from
    its proximal joint, along the segment's axis::

        r = sum_{i<k} L_i e(q_i) + d e(q_k),    e(q) = (-cos q, sin q)
        v = (dr/dq) q'                           (CasADi's jtimes)

    Parameters
    ----------
    n : int
        Number of segments, >= 2.

    Returns
    -------
    casadi.Function
        ``point_kinematics(q, qd, p, segment, d) -> (pos, vel)``, with ``q``, ``qd``
        (n,) in rad and rad/s, ``p`` the (4 n + 1,) parameter vector of
        :meth:`ocp.model.Chain.param_vector` (only the lengths are used),
        ``segment`` the (n,) one-hot selector of the segment
        (:func:`point_selector`) and ``d`` the distance in m; ``pos`` (2,) in m and
        ``vel`` (2,) in m/s. Every input may be numeric or symbolic (SX/MX): in an
        NLP call it with the symbolic states and parameters and a numeric selector,
        e.g. ``point_kinematics(n)(q, qd, p, point_selector(n, k), d)``. The
        selector must be a unit basis vector (anything else gives a weighted sum of
        points, not a point of the chain); :func:`point_selector` validates it.
    """
    if n < 2:
        raise ValueError(f"n must be >= 2 segments, got {n}")
    q = ca.SX.sym("q", n)
    qd = ca.SX.sym("qd", n)
    lay = ChainLayout(n)
    p = ca.SX.sym("p", lay.n_chain_params)
    sel = ca.SX.sym("segment", n)
    d = ca.SX.sym("d")
    L = p[lay.lengths]
    joint = ca.SX.zeros(2, 1)
    pos = ca.SX.zeros(2, 1)
    for k in range(n):
        e = _direction(q[k])
        pos += sel[k] * (joint + d * e)
        joint = joint + L[k] * e
    vel = ca.jtimes(pos, q, qd)
    return ca.Function("point_kinematics", [q, qd, p, sel, d], [pos, vel],
                       ["q", "qd", "p", "segment", "d"], ["pos", "vel"])


_FUNCTION_FIELDS = ("kinematics", "energy", "mass_matrix", "bias", "forward", "inverse",
                    "residual", "state")


_COMPILED: dict = {}  # n -> compiled functions (failures are not kept: they may be retried)


def compiled_dynamics(n: int) -> dict | None:
    """The functions of :func:`symbolic_dynamics` and :func:`point_kinematics` compiled to C.

    Parameters
    ----------
    n : int
        Number of segments, >= 2.

    Returns
    -------
    dict of str -> casadi.Function, or None
        Function name -> compiled equivalent (same inputs, outputs and numbers), for
        ``kinematics``, ``energy``, ``mass_matrix``, ``bias``, ``forward``, ``inverse``,
        ``residual``, ``state`` and ``point_kinematics``; None when compilation is
        unavailable (see :mod:`ocp.codegen`). Built once per segment count and cached
        on disk; for numerical evaluation only (symbolic use takes the SX functions).
    """
    if n not in _COMPILED:
        sym = symbolic_dynamics(n)
        funs = [getattr(sym, f) for f in _FUNCTION_FIELDS] + [point_kinematics(n)]
        out = compile_functions(funs, stem=f"ocp_dynamics_n{n}")
        if out is None:
            return None
        _COMPILED[n] = {f.name(): g for f, g in zip(funs, out)}
    return _COMPILED[n]


def point_selector(n: int, segment: int) -> np.ndarray:
    """The one-hot segment selector of :func:`point_kinematics`: shape (n,), 1 at ``segment``.

    Raises
    ------
    ValueError
        If ``segment`` is not an integer index in ``0 .. n-1``.
    """
    if isinstance(segment, bool) or not isinstance(segment, (int, np.integer)):
        raise ValueError(f"segment must be a segment index (int, 0-based, proximal first), "
                         f"got {segment!r}")
    if not 0 <= segment < n:
        raise ValueError(f"segment = {segment} is out of range: the chain has {n} segments, "
                         f"indices 0..{n - 1} (0-based, proximal first)")
    out = np.zeros(n)
    out[int(segment)] = 1.0
    return out


class Dynamics:
    """The dynamics of one chain: its CasADi functions with numeric parameters.

    Parameters
    ----------
    chain : Chain
    compiled : bool, optional
        Evaluate the compiled functions of :func:`compiled_dynamics` (default, None:
        when compilation is available) or, with False, CasADi's interpreter. Both give
        the same numbers to rounding.

    Notes
    -----
    Methods accept either one state (``q`` shape (n,)) or a batch of states
    (``q`` shape (n_t, n)) and always return arrays with a leading time axis
    for batches, so return shapes depend only on input shapes.
    """

    def __init__(self, chain: Chain, compiled: bool | None = None):
        self.chain = chain
        self.sym = symbolic_dynamics(chain.n)
        self.p = chain.param_vector()
        self._maps: dict = {}
        want = compilation_enabled() if compiled is None else bool(compiled)
        self._num = compiled_dynamics(chain.n) if want else None

    @property
    def compiled(self) -> bool:
        """Whether numerical evaluation runs compiled code."""
        return self._num is not None

    def _numeric(self, fun: ca.Function) -> ca.Function:
        """The function to evaluate numerically: its compiled twin when available."""
        return fun if self._num is None else self._num.get(fun.name(), fun)

    @property
    def n(self) -> int:
        return self.chain.n

    # -- helpers ---------------------------------------------------------
    def _call(self, fun: ca.Function, *args):
        """Evaluate ``fun`` on a batch; args are (n_t, k) arrays (or (k,) for all samples),
        the parameters ``p`` are the last input. Returns the outputs, each (rows, cols n_t)."""
        arrs = [np.atleast_2d(np.asarray(a, dtype=float)) for a in args]
        n_t = max(a.shape[0] for a in arrs)
        fun = self._numeric(fun)
        key = (fun.name(), n_t)
        mapped = self._maps.get(key)
        if mapped is None:  # p is shared by all samples (not repeated n_t times)
            mapped = self._maps[key] = Evaluator(fun.map(f"{fun.name()}_map{n_t}", "serial", n_t,
                                                         [len(arrs)], []))
        # one C-ordered row per sample is CasADi's column-major (k, n_t) input
        cols = {i: (a if a.shape[0] == n_t else np.repeat(a, n_t, axis=0)) for i, a in enumerate(arrs)}
        cols[len(arrs)] = self.p
        return mapped(cols), n_t

    def _single(self, *args):
        return all(np.ndim(a) == 1 for a in args)

    def mass_matrix(self, q):
        """Mass matrix ``M(q)``, kg m^2: shape (n, n), or (n_t, n, n) for a batch."""
        if np.ndim(q) == 1:
            return np.asarray(self.sym.mass_matrix(q, self.p))
        return np.stack([np.asarray(self.sym.mass_matrix(qi, self.p)) for qi in np.asarray(q)])

    def bias(self, q, qd):
        """Velocity and gravity terms ``(c, G)``, N m, each shaped like ``q``."""
        (c, G), _ = self._call(self.sym.bias, q, qd)
        if self._single(q, qd):
            return c[:, 0], G[:, 0]
        return c.T, G.T

    def forward(self, q, qd, Q):
        """Accelerations ``q'' = M^-1 (Q - c - G)``, rad/s^2, shaped like ``q``."""
        (a,), _ = self._call(self.sym.forward, q, qd, Q)
        return a[:, 0] if self._single(q, qd, Q) else a.T

    def inverse(self, q, qd, qdd):
        """Generalised forces ``Q = M q'' + c + G``, N m, shaped like ``q``."""
        (Q,), _ = self._call(self.sym.inverse, q, qd, qdd)
        return Q[:, 0] if self._single(q, qd, qdd) else Q.T

    def residual(self, q, qd, qdd, Q):
        """Lagrange residual ``d/dt(dL/dq') - dL/dq - Q``, N m, shaped like ``q``."""
        (r,), _ = self._call(self.sym.residual, q, qd, qdd, Q)
        return r[:, 0] if self._single(q, qd, qdd, Q) else r.T

    def energy(self, q, qd):
        """Kinetic and potential energy ``(T, U)``, J: floats, or (n_t,) arrays."""
        (T, U), _ = self._call(self.sym.energy, q, qd)
        if self._single(q, qd):
            return float(T[0, 0]), float(U[0, 0])
        return T[0], U[0]

    def kinematics(self, q, qd):
        """Positions and velocities for a batch of states.

        Parameters
        ----------
        q, qd : ndarray, shape (n_t, n), rad and rad/s

        Returns
        -------
        dict of ndarray
            ``joints`` (n_t, n+1, 2) m, ``cm`` (n_t, n, 2) m, ``cm_vel``
            (n_t, n, 2) m/s, ``hand`` (n_t, 2) m, ``hand_vel`` (n_t, 2) m/s.
        """
        q2 = np.atleast_2d(q)
        return self.evaluate(q2, np.atleast_2d(qd), np.zeros_like(q2, dtype=float))["kin"]

    def evaluate(self, q, qd, Q):
        """Accelerations, energies and kinematics of a batch of states in one call.

        Parameters
        ----------
        q, qd, Q : ndarray, shape (n_t, n), rad, rad/s, N m

        Returns
        -------
        dict
            ``qdd`` (n_t, n) rad/s^2, ``T`` and ``U`` (n_t,) J, and ``kin`` as
            returned by :meth:`kinematics`.
        """
        q2 = np.atleast_2d(q)
        n_t, n = q2.shape[0], self.n
        out, _ = self._call(self.sym.state, q2, np.atleast_2d(qd), np.atleast_2d(Q))
        qdd, T, U, joints, cm, cmv, hand, handv = out
        kin = {
            "joints": joints.reshape(2, n_t, n + 1, order="C").transpose(1, 2, 0),
            "cm": cm.reshape(2, n_t, n, order="C").transpose(1, 2, 0),
            "cm_vel": cmv.reshape(2, n_t, n, order="C").transpose(1, 2, 0),
            "hand": hand.T,
            "hand_vel": handv.T,
        }
        return {"qdd": qdd.T, "T": T[0], "U": U[0], "kin": kin}

    def point(self, q, qd, segment: int, distance: float):
        """Position and velocity of a point fixed on a segment, for one state or a batch.

        Parameters
        ----------
        q, qd : ndarray, shape (n,) or (n_t, n), rad and rad/s
        segment : int
            Segment index, 0-based, proximal first.
        distance : float, m
            From the segment's proximal joint along its axis, ``0 <= distance <= L``.

        Returns
        -------
        pos, vel : ndarray
            m and m/s, shape (2,) for one state, (n_t, 2) for a batch.

        See :func:`point_kinematics` for the CasADi function behind it (usable
        with symbolic states in an NLP).
        """
        sel = point_selector(self.n, segment)
        d = float(distance)
        L = float(self.chain.lengths[int(segment)])
        if not (np.isfinite(d) and 0.0 <= d <= L):
            raise ValueError(f"distance = {distance} m must lie on segment {segment} "
                             f"({self.chain.segments[int(segment)].name}), "
                             f"0 <= distance <= {L} m")
        single = np.ndim(q) == 1 and np.ndim(qd) == 1
        q2 = np.atleast_2d(np.asarray(q, dtype=float))
        qd2 = np.atleast_2d(np.asarray(qd, dtype=float))
        n_t = max(q2.shape[0], qd2.shape[0])
        key = ("point_kinematics", n_t)
        mapped = self._maps.get(key)
        if mapped is None:
            mapped = self._maps[key] = point_kinematics(self.n).map(n_t)
        cols = [a.T if a.shape[0] == n_t else np.repeat(a.T, n_t, axis=1) for a in (q2, qd2)]
        pos, vel = mapped(*cols, np.repeat(self.p[:, None], n_t, axis=1),
                          np.repeat(sel[:, None], n_t, axis=1), np.full((1, n_t), d))
        pos, vel = np.asarray(pos), np.asarray(vel)
        if single:
            return pos[:, 0], vel[:, 0]
        return pos.T, vel.T

    def point_mass(self, q, qd, name: str):
        """Position and velocity of the chain's point mass ``name`` (see :meth:`point`)."""
        pm = self.chain.point(name)
        return self.point(q, qd, pm.segment, pm.distance)


@lru_cache(maxsize=32)
def dynamics_for(chain: Chain, compiled: bool | None = None) -> Dynamics:
    """The (cached) :class:`Dynamics` of a chain (``compiled`` as in :class:`Dynamics`)."""
    return Dynamics(chain, compiled)
