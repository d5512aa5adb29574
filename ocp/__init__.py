"""ocp: optimal-control studies of striking with a planar multi-segment arm.

The main API, from model to result::

    from ocp import paper_arm, simulate, StrikeProblem, StrikeOCP, multistart
    arm = paper_arm()
    free = simulate(arm, t, torque=[30.0, 0.0], q0=[pi / 4, 0.0], convention="segment")
    problem = StrikeProblem(arm, horizon=0.356, tau_max=(30.0, 15.0), rom=(0.0, 2.6))
    best = multistart(StrikeOCP(N=50), problem, n_starts=24, seed=0)
    best.success, best.status, best.message      # verified? why not?

Subpackages follow the pipeline (docs/index.md)::

    model/       segments, chains, presets, joint conventions, the Lagrangian dynamics
    actuators/   per-joint actuator types behind one protocol (ideal, muscle-like, passive)
    simulation/  torque inputs, the adaptive forward integrator, trajectories
    optimal/     strike problems, direct collocation, verification, search, sensitivities
    analysis/    induced accelerations, energy flow, whip share, timing
    strategies/  forward strategies of the human strike (free whip, delay, ...)
    tasks/       the paper's case and scenarios, the human strike, Alexander (1991)
    sweep/       parameter sweeps (local processes, Dask)
    studyfile/   TOML study files: schema, validation, building
    run/         the one pipeline of studies and study files, the ``ocp`` command
    figures/     plots and animations
"""

from importlib import metadata as _metadata

import ocp.threads  # noqa: F401  (first: one BLAS thread, so the numbers do not depend on the cores)
from ocp.analysis import energy_budget, energy_flow, induced_accelerations, strike_metrics
from ocp.model import Chain, Segment, de_leva_arm, paper_arm
from ocp.optimal.continuation import solve_family
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.results import SearchSummary, StrikeResult, Verification
from ocp.optimal.search import WorkerPool, multistart
from ocp.optimal.strike import StrikeOCP, VerifyOptions
from ocp.simulation.forward import simulate
from ocp.simulation.trajectory import Trajectory

__all__ = [
    "Chain", "Segment", "paper_arm", "de_leva_arm", "simulate", "Trajectory",
    "StrikeProblem", "StrikeOCP", "VerifyOptions", "StrikeResult", "Verification",
    "SearchSummary", "multistart", "WorkerPool", "solve_family",
    "induced_accelerations", "energy_flow", "energy_budget", "strike_metrics",
]

try:
    __version__ = _metadata.version("ocp")
except _metadata.PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"
