"""The whip share as an NLP objective: a collocation NLP extended by the share.

:class:`ShareNLP` takes a built :class:`~ocp.optimal.transcription.DirectCollocation` (its
decision vector ``w``, parameters ``P``, constraints ``g`` and IPOPT's derivative functions
of ``g``) and builds a second IPOPT problem on the same variables:

* objective ``sigma (gain - W) / gain``, the share itself (``sigma = +1``: the least
  share, ``-1``: the greatest; a parameter, so one built NLP serves both). The ratio's
  Hessian stays sparse: ``gain`` depends on the first and last mesh states only, so its
  outer products with ``W``'s gradient fill a few columns;
* constraints: every row of the collocation NLP (dynamics, limits, terminal rows -- among
  them the problem's final-speed floor), then ``gain >= gain_floor`` (keeps the
  denominator away from 0).

(Lifting the share into a variable ``s`` with the row ``s gain = gain - W`` was tried and
abandoned: IPOPT's first multiplier estimates at the warm start were unusable and it did not
converge; the direct ratio converged in 12-45 iterations on the paper's arm.)

``gain`` is the energy gain of the sub-chain distal to joint ``j`` (segments ``j..n``:
kinetic plus potential energy at the final minus the initial mesh state, from the chain's
kinematics, :func:`ocp.model.dynamics.symbolic_dynamics`), ``W`` the work of the actuators'
torques that the split counts as *control*, integrated on each interval's collocation
polynomial (the interpolatory quadrature over the interval's ``d + 1`` nodes,
:attr:`~ocp.optimal.collocation.CollocationScheme.A`, with the interval's own controls):

* ``"segment_power"`` (:func:`ocp.analysis.energy.whip_share`): the power of every torque on
  the sub-chain, ``tau_j q_j' + sum_{k>j} tau_k (q_k' - q_{k-1}')``; the rest of the gain is
  the work of joint ``j``'s joint force (the whip);
* ``"joint_power"`` (joint-power analysis): the power generated at the joints of the
  sub-chain, ``sum_{k>=j} tau_k (q_k' - q_{k-1}')`` (``q_0' = 0``); for the distal joint
  ``tau_n (q_n' - q_{n-1}')``, the joint's torque times its relative angular velocity.

The share is ``(gain - W) / gain`` in both. The collocation rows' Jacobian and Hessian are
the collocation NLP's own functions (assembled or symbolic, compiled or not); only the share
and the gain row are differentiated here.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.model.dynamics import symbolic_dynamics
from ocp.model.layout import ChainLayout
from ocp.simulation.interrupt import casadi_call

__all__ = ["SPLITS", "ShareNLP", "share_expression", "WARM_START", "FAST_WARM_START"]

#: IPOPT options of a start at a converged optimum: a small initial barrier and small pushes
#: off the bounds, so that the first iterates stay near the (feasible) optimum instead of
#: being pushed into the interior (torques at their limits) and losing feasibility.
WARM_START = {"ipopt.mu_init": 1e-3, "ipopt.bound_push": 1e-5, "ipopt.bound_frac": 1e-5}
#: A closer start (IPOPT's warm-start initialisation, a barrier of 1e-5, pushes of 1e-8). On the
#: paper's arm (ideal torques) the same bounds as :data:`WARM_START` (42 of 44 within 2e-3, one
#: more converged) with 70 % of its CPU: studies/free_vs_optimal.py uses it. On the quick
#: two-segment human optima half the CPU, but the NLPs are not convex and 9 of 16 bounds end at
#: other local extremes; on three segments 45 % less CPU on the calls measured, but the calls are
#: dominated by mesh refinement (docs/whip_share_bounds.md, "Cost").
#: Opt-in: ``share_bounds(..., solver_options=FAST_WARM_START)``.
FAST_WARM_START = {"ipopt.mu_init": 1e-5, "ipopt.bound_push": 1e-8, "ipopt.bound_frac": 1e-8,
                   "ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-8,
                   "ipopt.warm_start_bound_frac": 1e-8, "ipopt.warm_start_mult_bound_push": 1e-8}

#: The energy splits whose share can be bounded (see the module docstring).
SPLITS = ("segment_power", "joint_power")


def _split_power(split: str, tau, qd, j: int, n: int):
    """Power the split counts as control for the sub-chain distal to joint ``j`` (1-based),
    from joint torques ``tau`` and segment angular velocities ``qd`` (sequences of n), W."""
    rel = lambda k: qd[k] - (qd[k - 1] if k > 0 else 0)  # noqa: E731 - joint k+1's rate
    i = j - 1
    if split == "segment_power":
        return tau[i] * qd[i] + sum((tau[k] * rel(k) for k in range(i + 1, n)), 0)
    return sum((tau[k] * rel(k) for k in range(i, n)), 0)


def _subchain_energy(q, qd, pc, j: int, n: int):
    """Kinetic plus potential energy of segments ``j..n`` (1-based ``j``), J."""
    lay = ChainLayout(n)
    _, cm, cm_vel, _, _ = symbolic_dynamics(n).kinematics(q, qd, pc)
    m, inertia, g = pc[lay.masses], pc[lay.inertias], pc[lay.g]
    E = 0
    for k in range(j - 1, n):
        v = cm_vel[:, k]
        E += 0.5 * inertia[k] * qd[k] ** 2 + 0.5 * m[k] * ca.dot(v, v) + m[k] * g * cm[1, k]
    return E


def share_expression(nlp, ws, Ps, split: str, joint: int):
    """The sub-chain's energy gain and the split's control work on the collocation variables.

    Parameters
    ----------
    nlp : DirectCollocation
        A strike NLP (states ``(q, q', activations)``, ``funcs.joint_torque``).
    ws, Ps : casadi.SX
        Symbols of its decision vector and parameters.
    split : {"segment_power", "joint_power"}
    joint : int
        Joint ``j`` (1-based, 2..n) whose distal sub-chain is meant.

    Returns
    -------
    gain, work : casadi.SX
        J; the share is ``(gain - work) / gain``.
    """
    f, L, sc = nlp.funcs, nlp.layout, nlp.scheme
    N, d, m = nlp.N, sc.degree, nlp.n_inner
    X, XC, U = (L.unpack(ws, k) for k in ("X", "XC", "U"))
    T = L.unpack(ws, "T") if nlp.free_time else nlp.plan.unpack(Ps, "T")
    p = nlp.plan.unpack(Ps, "p")
    n = f.joint_torque.size1_out(0)
    lay = ChainLayout(n)
    pc = p[lay.chain_params]
    h = T / N
    w_end = sc.A[:, -1]  # integral over the interval of each node's Lagrange basis (/h)
    work = 0
    for k in range(N):
        nodes = [X[:, k]] + [XC[:, k * m + i] for i in range(m)]
        if nlp.shared_end:
            nodes.append(X[:, k + 1])
        for r in range(d + 1):
            u = U[:, k] if nlp.control == "constant" else \
                (1 - sc.tau[r]) * U[:, k] + sc.tau[r] * U[:, k + 1]
            x = nodes[r]
            tau = f.joint_torque(x, u, p)
            qd = x[n:2 * n]
            pw = _split_power(split, [tau[i] for i in range(n)], [qd[i] for i in range(n)],
                              joint, n)
            work += h * w_end[r] * pw
    E = lambda x: _subchain_energy(x[:n], x[n:2 * n], pc, joint, n)  # noqa: E731
    return E(X[:, N]) - E(X[:, 0]), work


class ShareNLP:
    """A collocation NLP whose objective is the whip share (least or greatest).

    Built once per collocation NLP, split and joint; solved for any parameters and bounds of
    that NLP (see the module docstring for the problem).

    Parameters
    ----------
    nlp : DirectCollocation
        The built collocation NLP (its rows and derivative functions are reused).
    split : {"segment_power", "joint_power"}
    joint : int
        Joint ``j`` (1-based, 2..n) whose distal sub-chain's share is meant.
    options : dict, optional
        IPOPT start options added to the collocation NLP's (default :data:`WARM_START`).
    """

    def __init__(self, nlp, split: str, joint: int, options: dict | None = None):
        self.nlp, self.split, self.joint = nlp, split, int(joint)
        nw, nP = nlp.layout.size, nlp.plan.size
        ws, Ps, sigma_s = ca.SX.sym("w", nw), ca.SX.sym("P", nP), ca.SX.sym("sigma")
        gain, work = share_expression(nlp, ws, Ps, split, self.joint)
        self.share_parts = ca.Function("share_parts", [ws, Ps], [gain, work])
        f_s = sigma_s * (gain - work) / gain
        lf_s, lgain_s = ca.SX.sym("lam_f"), ca.SX.sym("lam_gain")
        new = ca.Function("share_rows", [ws, Ps, sigma_s],
                          [f_s, ca.gradient(f_s, ws), gain, ca.jacobian(gain, ws)])
        new_h = ca.Function("share_hess", [ws, Ps, sigma_s, lf_s, lgain_s],
                            [ca.triu(ca.hessian(lf_s * f_s + lgain_s * gain, ws)[0])])
        jac_old = nlp.solver.get_function("nlp_jac_g")
        hess_old = nlp.solver.get_function("nlp_hess_l")
        self.n_old = ng = jac_old.size1_out(0)
        w, pp = ca.MX.sym("x", nw), ca.MX.sym("p", nP + 1)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng + 1)
        P, sigma = pp[:nP], pp[nP]
        g_old, J_old = jac_old(w, P)
        f, grad, g_gain, J_gain = new(w, P, sigma)
        g = ca.vertcat(g_old, g_gain)
        J = ca.vertcat(J_old, J_gain)
        # the collocation rows' Hessian without their objective (lam_f = 0)
        H = hess_old(w, P, 0.0, lam_g[:ng]) + new_h(w, P, sigma, lam_f, lam_g[ng])
        opts = dict(nlp.solver_settings.to_casadi(), **(WARM_START if options is None else options))
        opts["grad_f"] = ca.Function("nlp_grad_f", [w, pp], [f, grad], ["x", "p"], ["f", "grad_f_x"])
        opts["jac_g"] = ca.Function("nlp_jac_g", [w, pp], [g, J], ["x", "p"], ["g", "jac_g_x"])
        opts["hess_lag"] = ca.Function("nlp_hess_l", [w, pp, lam_f, lam_g], [ca.triu(H)],
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.solver = ca.nlpsol("share_bounds", "ipopt", {"x": w, "p": pp, "f": f, "g": g}, opts)

    def share(self, w, P) -> tuple[float, float, float]:
        """``(share, gain J, work J)`` of the collocation variables ``w`` with parameters ``P``."""
        gain, work = (float(v) for v in self.share_parts(w, P))
        return ((gain - work) / gain if gain else float("nan")), gain, work

    def solve(self, args: dict, sense: str, gain_floor: float, w0=None):
        """Least (``sense="low"``) or greatest (``"high"``) share.

        Parameters
        ----------
        args : dict
            The collocation NLP's solver arguments (``x0, p, lbx, ubx, lbg, ubg``; see
            :func:`ocp.optimal.share_bounds.solver_arguments`).
        sense : {"low", "high"}
        gain_floor : float
            Least energy gain of the sub-chain allowed, J (> 0).
        w0 : ndarray, optional
            Initial decision vector (default ``args["x0"]``).

        Returns
        -------
        dict
            ``w`` (the collocation variables), ``share``, ``success``, ``status``,
            ``iterations``, ``solve_time`` (s), ``lam_g`` (of the collocation rows).
        """
        import time

        w0 = np.asarray(args["x0"] if w0 is None else w0, float)
        sigma = {"low": 1.0, "high": -1.0}[sense]
        t0 = time.perf_counter()
        sol = casadi_call(self.solver, x0=w0, p=np.r_[args["p"], sigma], lbx=args["lbx"],
                          ubx=args["ubx"], lbg=np.r_[args["lbg"], gain_floor], ubg=np.r_[args["ubg"], np.inf])
        dt = time.perf_counter() - t0
        st = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        return dict(w=x, share=self.share(x, args["p"])[0], success=bool(st["success"]),
                    status=str(st["return_status"]), iterations=int(st.get("iter_count", -1)),
                    solve_time=dt, lam_g=np.asarray(sol["lam_g"]).ravel()[:self.n_old])
