"""Probe: the drive form of activation dynamics against today's smoothed form, side by side.

Today's excitation-driven generators (``activation="dynamics"``) have
``a' = (u - a)(s/tau_act + (1 - s)/tau_deact)``, ``s = (1 + tanh((u - a)/b))/2``, b = 0.05; the
drive form (``activation="drive"``) has ``a' = v (a_max - a)/tau_act - (1 - v)(a - a_min)/tau_deact``
with the drive v in [0, 1] as the control: the sharp first-order model's rates exactly, affine in
the control (docs/activation_drive.md).

Cases, each in both forms, in one process:

* ``2seg`` and ``3seg``: the excitation-driven strikes of ``benchmarks/actuated.py`` (its
  ``cases()``, read from that file: de Leva male arm, hand speed at the fixed time 0.25 s, N = 50,
  Radau degree 3, IPOPT exact Hessian, max_iter 3000);
* ``human``: the human study's male two-segment hand strike with a free release time
  (``ocp.tasks.human.make_case("male", 2, "hand").problems["muscle"]``), N = ``--human-N``.

Starts: the default guess (the forward simulation of the first control at its upper bound, the
others at their lower bound: u = 1 and v = 1 are the same input) and ``--seeds`` seeded profiles
of :func:`ocp.optimal.guesses.torque_profiles` (bang-bang and random levels, seed 19), the same
arrays for both forms (bang-bang profiles are the same inputs in both; random levels are random
levels of each form's own control). Each solve is unverified (IPOPT iterations, CPU time of the
solve, optimum); the best optimum of each form is then verified (re-simulation with CVODES).

Then, for the drive form's best optimum:

* ``resim smoothed``: the equivalent excitation ``u(t)`` (:func:`ocp.actuators.equivalent_excitation`,
  linear between the collocation nodes, jumping at the mesh points as the drive does) re-simulated
  with today's smoothed model (b = 0.05), and with smoothing b = 0.005 (which tends to the sharp
  model the drive form is): the objective, against the drive optimum's;
* ``warm today``: today's NLP started from the drive optimum (its states, and per interval the mean
  of the equivalent excitation over the nodes): iterations and optimum, against today's best;
* ``warm drive``: the drive NLP started from today's best optimum (its states, and per interval
  the mean over the nodes of the drive giving today's excitation's sharp rate).

Run: ``.venv/bin/python benchmarks/drive_probe.py [--seeds 3] [--human-N 40]``
"""

import argparse
import importlib.util
import os
import sys
import time
from pathlib import Path

_here = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _here]

import numpy as np  # noqa: E402

from ocp.actuators import equivalent_excitation, excitation_drive  # noqa: E402
from ocp.actuators.activation_modes import state_generators  # noqa: E402
from ocp.optimal.guesses import torque_profiles  # noqa: E402
from ocp.optimal.strike import StrikeOCP  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402
from ocp.simulation.inputs import Piecewise  # noqa: E402
from ocp.tasks.human import make_case  # noqa: E402

MAX_ITER = 3000
SEED = 19


def _actuated_cases():
    spec = importlib.util.spec_from_file_location("_actuated", _here / "actuated.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return {name: (kw, prob) for name, kw, prob in mod.cases()}


def cases(human_N: int):
    """(name, n_segments, N, problem in today's form) of the probe."""
    ac = _actuated_cases()
    human = make_case("male", 2, "hand").problems["muscle"]
    return [("2seg", 2, 50, ac["2seg dynamics"][1]), ("3seg", 3, 50, ac["3seg dynamics"][1]),
            ("human", 2, human_N, human)]


def _forms(prob):
    return {"today": prob, "drive": prob.replace(actuators=prob.actuators.with_activation("drive")),
            "dsmooth": prob.replace(actuators=prob.actuators.with_activation("drive_smoothed"))}


def _solve(ocp, prob, guess):
    c0 = time.process_time()
    r = ocp.solve(prob, guess=guess, verify=False)
    return r, time.process_time() - c0


def _nodes(ocp, prob, res):
    """The collocation solution of ``res``: node times (N, d + 1), node states (nx, N, d + 1),
    node controls (nu, N, d + 1), the NLP."""
    nlp = ocp._problem_nlp(prob, res.N)[0]
    X, XC, U = (nlp.layout.unpack(res.w, b) for b in ("X", "XC", "U"))
    return nlp.node_times(res.horizon), nlp.node_states(X, XC), nlp.control_nodes(U), nlp


def excitation_nodes(ocp, prob, res):
    """The drive optimum's equivalent excitation at every node, (n_states, N, d + 1)."""
    tn, xn, un, _ = _nodes(ocp, prob, res)
    lay, act = ocp.chain_layout, prob.actuation
    nx_a, (N, nd) = act.n_states, tn.shape
    x_a = xn[lay.activations].reshape(nx_a, -1).T
    u = un.reshape(un.shape[0], -1).T
    return tn, equivalent_excitation(act, x_a, u, prob.actuators.pack()).T.reshape(nx_a, N, nd)


def resimulate(ocp_today, prob_today, ocp_drive, prob_drive, res_drive):
    """The objective (m/s) of today's model driven by the drive optimum's equivalent excitation."""
    tn, ue = excitation_nodes(ocp_drive, prob_drive, res_drive)
    T = res_drive.horizon
    t = tn.copy()
    t[:-1, -1] -= 1e-9 * T  # the end of interval k just before the start of k + 1: the jump
    inp = Piecewise(t.ravel(), ue.reshape(ue.shape[0], -1).T, "linear")
    x0 = np.asarray(prob_today.x0, float)
    lay = ocp_today.chain_layout
    sim = simulate(prob_today.chain, np.array([0.0, T]), inp, x0[lay.q], x0[lay.qd], events=(),
                   actuators=prob_today.actuation, a0=prob_today.a0)
    x = np.zeros(lay.nx)
    x[lay.q], x[lay.qd] = sim.q[-1], sim.qd[-1]
    return ocp_today._objective_speed(prob_today, x)


def warm_guess(ocp_today, prob_today, ocp_drive, prob_drive, res_drive):
    """Today's decision vector from the drive optimum: its node states, and per interval the
    mean of the equivalent excitation over the nodes."""
    tn, xn, _, _ = _nodes(ocp_drive, prob_drive, res_drive)
    _, ue = excitation_nodes(ocp_drive, prob_drive, res_drive)
    nlp = ocp_today._problem_nlp(prob_today, res_drive.N)[0]
    X = nlp.layout.unpack(res_drive.w, "X")
    return nlp.pack_guess(xn, X[:, -1], ue.mean(axis=2), res_drive.horizon)


def drive_guess(ocp_today, prob_today, ocp_drive, prob_drive, res_today):
    """The drive NLP's decision vector from today's optimum: its node states, and per interval
    the mean over the nodes of the drive whose sharp-model rate is that of today's excitation
    (:func:`ocp.actuators.excitation_drive`)."""
    tn, xn, un, _ = _nodes(ocp_today, prob_today, res_today)
    act, lay = prob_today.actuation, ocp_today.chain_layout
    vals = act.unpack(act.pack())
    V = np.empty_like(un)
    for i, (nm, g) in enumerate(state_generators(act)):
        base = nm[:-2]
        V[i] = excitation_drive(un[i], xn[lay.activations][i], vals[f"{base}.tau_act"],
                                vals[f"{base}.tau_deact"], g.a_min, g.a_max)
    nlp = ocp_drive._problem_nlp(prob_drive, res_today.N)[0]
    X = nlp.layout.unpack(res_today.w, "X")
    return nlp.pack_guess(xn, X[:, -1], np.clip(V.mean(axis=2), 0.0, 1.0), res_today.horizon)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeded starts besides the default guess")
    ap.add_argument("--human-N", type=int, default=40, help="mesh of the human case")
    ap.add_argument("--only", nargs="*", default=None, help="case names to run (default all)")
    args = ap.parse_args()
    print(f"drive probe: Radau degree 3, IPOPT exact Hessian, max_iter {MAX_ITER}; default guess + "
          f"{args.seeds} seeded starts (seed {SEED}); load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} CPUs", flush=True)
    summary = []
    for name, n, N, prob in cases(args.human_N):
        if args.only and name not in args.only:
            continue
        forms = _forms(prob)
        ocps = {k: StrikeOCP(n_segments=n, N=N, roots="radau", degree=3, actuators=p.actuators,
                             solver_options={"max_iter": MAX_ITER}) for k, p in forms.items()}
        lb, ub = forms["today"].control_bounds()
        profiles = [None] + [U for _, U in torque_profiles(args.seeds + 1, N, None, SEED, N,
                                                           bounds=(lb, ub))[1:]]
        kinds = ["default"] + [k for k, _ in torque_profiles(args.seeds + 1, N, None, SEED, N,
                                                             bounds=(lb, ub))[1:]]
        best = {}
        for form, p in forms.items():
            for i, (kind, U) in enumerate(zip(kinds, profiles)):
                r, cpu = _solve(ocps[form], p, U)
                print(f"{name:<6} N={N:<3} {form:<7} start {i} ({kind:<7}): {r.iterations:>5} it, "
                      f"{cpu:7.2f} s CPU, {r.solver_status:<22} speed {r.speed_final:.4f} m/s"
                      + (f", T {r.horizon:.4f} s" if p.free_time else ""), flush=True)
                summary.append((name, form, i, kind, r.iterations, cpu, r.solver_status, r.speed_final))
                if r.converged and (form not in best or r.speed_final > best[form].speed_final):
                    best[form] = r
        for form, r in best.items():
            v = ocps[form].verify(r)
            print(f"{name:<6} {form:<6} best {r.speed_final:.4f} m/s: verification "
                  f"{'passed' if v.passed else 'FAILED'} (re-simulation error {v.resim_rel_error:.1e}, "
                  f"state deviation {v.state_rel_dev:.1e})", flush=True)
        if "drive" not in best:
            continue
        rd = best["drive"]
        s_today = resimulate(ocps["today"], forms["today"], ocps["drive"], forms["drive"], rd)
        sharpish = forms["today"].replace(actuators=forms["today"].actuators.with_params(
            {nm: 0.005 for nm in forms["today"].actuators.param_names if nm.endswith(".act_smoothing")}))
        s_sharp = resimulate(ocps["today"], sharpish, ocps["drive"], forms["drive"], rd)
        print(f"{name:<6} drive optimum {rd.speed_final:.4f} m/s re-simulated with its equivalent "
              f"excitation: today's model (b = 0.05) {s_today:.4f} m/s "
              f"({100 * (s_today / rd.speed_final - 1):+.2f} %), b = 0.005 {s_sharp:.4f} m/s "
              f"({100 * (s_sharp / rd.speed_final - 1):+.3f} %)", flush=True)
        w0 = warm_guess(ocps["today"], forms["today"], ocps["drive"], forms["drive"], rd)
        rw, cpu = _solve(ocps["today"], forms["today"], w0)
        ref = best.get("today")
        print(f"{name:<6} today's NLP warm-started from the drive optimum: {rw.iterations} it, "
              f"{cpu:.2f} s CPU, {rw.solver_status}, speed {rw.speed_final:.4f} m/s (today's best "
              f"from its own starts {ref.speed_final if ref else float('nan'):.4f} m/s)", flush=True)
        if rw.converged:
            v = ocps["today"].verify(rw)
            print(f"{name:<6} warm-started optimum verification {'passed' if v.passed else 'FAILED'} "
                  f"(re-simulation error {v.resim_rel_error:.1e})", flush=True)
        if ref is not None:
            w0 = drive_guess(ocps["today"], forms["today"], ocps["drive"], forms["drive"], ref)
            rv, cpu = _solve(ocps["drive"], forms["drive"], w0)
            print(f"{name:<6} the drive NLP warm-started from today's best: {rv.iterations} it, "
                  f"{cpu:.2f} s CPU, {rv.solver_status}, speed {rv.speed_final:.4f} m/s"
                  + (f", T {rv.horizon:.4f} s" if forms["drive"].free_time else "")
                  + f" (the drive's best from its own starts {rd.speed_final:.4f} m/s)", flush=True)
    print("summary (case, form, iterations of each start; median):")
    for name in dict.fromkeys(s[0] for s in summary):
        for form in ("today", "drive", "dsmooth"):
            its = [s[4] for s in summary if s[0] == name and s[1] == form]
            cpus = [s[5] for s in summary if s[0] == name and s[1] == form]
            conv = sum(s[6] == "Solve_Succeeded" for s in summary if s[0] == name and s[1] == form)
            if its:
                print(f"  {name:<6} {form:<6} iterations {its} median {int(np.median(its))}; CPU s "
                      f"median {np.median(cpus):.2f}; converged {conv}/{len(its)}")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
