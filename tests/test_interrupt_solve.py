"""A Ctrl-C while IPOPT iterates ends the run (``ocp.simulation.interrupt.casadi_call``).

CasADi catches the ``KeyboardInterrupt`` raised by Python's SIGINT handler during an
``nlpsol`` call and returns a solve with status ``User_Requested_Stop``: called plainly,
the interrupted solve looks like a failed start and a study goes on computing.
"""

from __future__ import annotations

import re
import signal
from pathlib import Path

import casadi as ca
import pytest

from ocp.simulation.interrupt import casadi_call


class _SignalAt(ca.Callback):
    """IPOPT's iteration callback: raises SIGINT in this process at iteration ``at``."""

    def __init__(self, nx: int, at: int):
        ca.Callback.__init__(self)
        self.nx, self.at, self.k = nx, at, 0
        self.construct("signal_at", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        return ca.Sparsity(0, 0) if n in ("g", "lam_g", "p", "lam_p") else ca.Sparsity.dense(1)

    def eval(self, arg):
        self.k += 1
        if self.k == self.at:
            signal.raise_signal(signal.SIGINT)
        return [0]


def _rosenbrock(cb):
    x = ca.SX.sym("x", 2)
    f = (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2
    return ca.nlpsol("rosenbrock", "ipopt", {"x": x, "f": f},
                     {"iteration_callback": cb, "ipopt.print_level": 0, "print_time": False,
                      "ipopt.sb": "yes"})


@pytest.fixture(autouse=True)
def sigint_raises():
    """SIGINT raises KeyboardInterrupt in this process for each test (Python's own handler),
    whatever the suite was started with (a suite started in the background has SIGINT
    ignored, and then no signal would reach CasADi at all); restored after the test."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_plain_call_swallows_the_interrupt():
    """The behaviour the wrapper exists for (if CasADi ever raises by itself, this test
    says so and the wrapper can go)."""
    cb = _SignalAt(2, at=3)
    solver = _rosenbrock(cb)
    solver(x0=[-1.2, 1.0])
    assert not solver.stats()["success"] and cb.k >= 3


def test_ctrl_c_during_ipopt_raises():
    """Through casadi_call the same interrupt raises KeyboardInterrupt; without a signal
    the call returns the converged solve. Catches: the interrupt swallowed (a study goes
    on), a wrapper that raises when no signal came, the handler not restored."""
    before = signal.getsignal(signal.SIGINT)
    cb = _SignalAt(2, at=3)
    solver = _rosenbrock(cb)
    with pytest.raises(KeyboardInterrupt):
        casadi_call(solver, x0=[-1.2, 1.0])
    assert signal.getsignal(signal.SIGINT) is before
    cb.at = -1  # no signal this time
    sol = casadi_call(solver, x0=[-1.2, 1.0])
    assert solver.stats()["success"]
    assert abs(float(sol["x"][0]) - 1.0) < 1e-6  # Rosenbrock's minimum (1, 1), IPOPT's tol 1e-8


def test_every_ipopt_call_is_wrapped():
    """Every call of a built nlpsol in the package goes through casadi_call. Catches: a new
    solver call site (a new NLP) that a Ctrl-C would not stop."""
    root = Path(__file__).resolve().parents[1] / "ocp"
    plain = [f"{p.relative_to(root)}:{i}" for p in root.rglob("*.py")
             for i, line in enumerate(p.read_text().splitlines(), 1)
             if re.search(r"\bsolver\((x0|\*\*)", line)]
    assert plain == [], f"IPOPT called without casadi_call at {plain}"
