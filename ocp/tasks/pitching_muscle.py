"""The muscle-driven pitch of the pitching study: solved by the torque-driven pitch's recipe, seeded starts.

One concept: solving and verifying the spatial pitch driven by
:class:`~ocp.spatial.muscle_torque.MuscleTorque` (two Hill-type generators per rotation;
activations as controls, or with ``activation="drive_smoothed"`` activation states and drives
as controls) as :func:`ocp.tasks.pitching_study.solve_pitch` solves the torque-driven one,
with its own degree and weight (:data:`MUSCLE_DEGREE`, :data:`MUSCLE_SMOOTHING`): the
controls' jumps penalised, two stages on one mesh (the ranges of motion and the rate guard at
the nodes, IPOPT :data:`MUSCLE_FIRST_IPOPT`; then, warm-started, on the whole of every state
polynomial, ``interior="bernstein"``, IPOPT :data:`~ocp.tasks.pitching_study.REFINE_IPOPT`),
verified by :func:`~ocp.tasks.pitching_study.pitch_status` (the same tolerances).

:func:`solve_muscle_pitch` runs ``starts`` starts on one built pair of NLPs: start 0 from the
default guess, start ``k >= 1`` from the default guess of a perturbed release posture (the
tracked proximal-to-distal guess of :func:`ocp.spatial.pitch_guess.tracked_guess` towards
``release_guess + sigma z``, ``z`` standard normal from the ``k``-th independent stream of
``numpy.random.SeedSequence(seed).spawn``), and returns the best verified optimum (the
largest collocated release velocity among the verified ones; when none verifies, the largest
overall, reported unverified) with every start's outcome (:class:`MuscleStart`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ocp.errors import FieldError
from ocp.spatial.muscle_torque import ACTIVATIONS, MuscleTorque
from ocp.spatial.pitch import SpatialPitch
from ocp.spatial.pitch_problem import PitchProblem
from ocp.tasks.pitching_study import DEFAULT_N, REFINE_IPOPT, pitch_status, solve_stages

__all__ = ["MUSCLE_DEGREE", "MUSCLE_SMOOTHING", "MUSCLE_FIRST_IPOPT", "MUSCLE_SEED", "RELEASE_SIGMA",
           "MuscleStart", "MuscleRun", "MusclePitch", "best_start", "perturbed_guess",
           "solve_muscle_pitch"]

#: Radau degree of the muscle-driven pitch: 3, where the torque-driven pitch needs 4 (measured,
#: docs/pitching_validation.md, "The muscle-driven pitch": at N = 40 degree 3 verifies, its
#: re-simulation 0.2 % apart and the bounds kept, in 183 iterations and 22 s of CPU against 212
#: and 41 s for degree 4 on the same loaded machine; the generators' torque falls with speed, so
#: the motion is smoother than the ideal torques').
MUSCLE_DEGREE = 3
#: Weight of the control smoothing of the muscle-driven pitch (units of 10 m/s on the squared
#: jumps of the activations, or the drives, between consecutive intervals): 3e-3 (measured: 1e-3
#: verifies with 229 iterations, 1e-2 with 138 but 5 % slower, the penalty trading speed for
#: smoothness).
MUSCLE_SMOOTHING = 3e-3
#: IPOPT settings of the first stage (its optimum only warm-starts the second).
MUSCLE_FIRST_IPOPT = {"tol": 1e-4}
#: Seed of the starts' streams (start k >= 1 draws from the k-th spawned stream).
MUSCLE_SEED = 20
#: Standard deviation of a perturbed start's release posture, rad (about 9 deg per coordinate).
RELEASE_SIGMA = 0.15


@dataclass(frozen=True)
class MuscleStart:
    """One start's outcome: ``start`` (0: the default guess), ``seed`` (its stream's spawn key,
    None for start 0), the two stages' IPOPT status and iterations, the start's wall and CPU
    time (guess, both stages and the re-simulation, s), the collocated and re-simulated
    release velocities (m/s), ``verified`` and ``why`` (:func:`pitch_status`)."""

    start: int
    seed: tuple | None
    first_status: str
    first_iterations: int
    status: str
    iterations: int
    wall_s: float
    cpu_s: float
    release_velocity: float
    resimulated_velocity: float
    verified: bool
    why: str

    def as_dict(self) -> dict:
        """The record as a dict (for summary.json)."""
        d = dict(self.__dict__)
        d["seed"] = None if self.seed is None else list(self.seed)
        return d


@dataclass(frozen=True)
class MuscleRun:
    """The muscle-driven pitch's best start (``result``, verified by ``result.check``), its
    first stage, the problem, mesh, activation form, the NLPs' build time (s) and size,
    every start's :class:`MuscleStart` (``best``: the index of the one returned), the Radau
    degree and the smoothing weight."""

    result: object
    first_stage: object
    problem: PitchProblem
    N: int
    activation: str | None
    build_time: float
    n_variables: int
    n_constraints: int
    starts: tuple
    best: int
    degree: int = 0
    smoothing: float = 0.0

    @property
    def verified(self) -> bool:
        """The returned start's verification."""
        return self.starts[self.best].verified


class MusclePitch:
    """The two NLPs of the muscle-driven pitch on one mesh, built once, solved from any guess.

    Parameters
    ----------
    chain : SpatialChain, optional
        Default ``PitchProblem().chain``.
    N : int
        Control intervals (>= 2).
    activation : {None, "drive_smoothed"}
        :class:`~ocp.spatial.muscle_torque.MuscleTorque`'s activation form.
    degree : int
        Radau degree (default :data:`MUSCLE_DEGREE`).
    smoothing : float
        Control-smoothing weight (>= 0), both stages.
    first_ipopt, refine_ipopt : dict, optional
        IPOPT options of the two stages (default :data:`MUSCLE_FIRST_IPOPT`,
        :data:`~ocp.tasks.pitching_study.REFINE_IPOPT`).
    """

    def __init__(self, chain=None, N: int = DEFAULT_N, activation: str | None = None,
                 degree: int = MUSCLE_DEGREE, smoothing: float = MUSCLE_SMOOTHING,
                 first_ipopt: dict | None = None, refine_ipopt: dict | None = None):
        if activation not in ACTIVATIONS:
            raise FieldError("activation", f"activation must be one of {list(ACTIVATIONS)}, got {activation!r}")
        chain = PitchProblem().chain if chain is None else chain
        t0 = time.perf_counter()
        self.torque, self.activation = MuscleTorque(activation=activation), activation
        self.first = SpatialPitch(chain, N=N, degree=degree, smoothing=smoothing, torque=self.torque,
                                  ipopt=MUSCLE_FIRST_IPOPT if first_ipopt is None else first_ipopt)
        self.nlp = SpatialPitch(chain, N=N, degree=degree, smoothing=smoothing, torque=self.torque,
                                interior="bernstein",
                                ipopt=REFINE_IPOPT if refine_ipopt is None else refine_ipopt)
        self.build_time = time.perf_counter() - t0
        self.N = self.nlp.N

    def solve(self, prob: PitchProblem, guess=None, per_interval: int = 20):
        """Both stages from ``guess`` (default: the second NLP's default guess for ``prob``), as
        the torque-driven pitch (:func:`~ocp.tasks.pitching_study.solve_stages`: the second from
        the first's variables and multipliers), the second's optimum verified. Returns ``(first,
        result, wall_s, cpu_s)``."""
        c0, t0 = time.process_time(), time.perf_counter()
        w0 = self.nlp.default_guess(prob) if guess is None else guess
        first, res = solve_stages(self.first, self.nlp, prob, guess=w0, per_interval=per_interval)
        return first, res, time.perf_counter() - t0, time.process_time() - c0


def best_start(records) -> int:
    """The index of the best start: the largest collocated release velocity among the verified
    :class:`MuscleStart` records, or among all of them when none is verified."""
    if not records:
        raise FieldError("records", "records: no start to choose from")
    ranked = [k for k, r in enumerate(records) if r.verified] or list(range(len(records)))
    return max(ranked, key=lambda k: records[k].release_velocity)


def perturbed_guess(pitch: SpatialPitch, prob: PitchProblem, rng, sigma: float = RELEASE_SIGMA) -> np.ndarray:
    """The default guess of ``pitch`` towards a perturbed release posture: ``prob``'s
    ``release_guess + sigma z`` (rad, ``z`` standard normal from ``rng``, clipped to the
    ranges of motion by :class:`PitchProblem`), tracked under the problem's bounds."""
    if not (np.isfinite(sigma) and sigma >= 0):
        raise FieldError("sigma", f"sigma must be >= 0 (rad), got {sigma!r}")
    posture = prob.release_guess + sigma * rng.standard_normal(prob.chain.nq)
    return pitch.default_guess(prob.replace(release_guess=posture))


def solve_muscle_pitch(N: int = DEFAULT_N, problem: PitchProblem | None = None, activation: str | None = None,
                       starts: int = 1, seed: int = MUSCLE_SEED, sigma: float = RELEASE_SIGMA,
                       per_interval: int = 20, log=None, **options) -> MuscleRun:
    """Solve the muscle-driven pitch from ``starts`` seeded starts and return the best verified
    one; when no start verifies, the fastest, with ``verified`` False (check it: the result's
    ``success`` is IPOPT's convergence only).

    Parameters
    ----------
    N : int
        Control intervals.
    problem : PitchProblem, optional
        Default ``PitchProblem()``: the generators' strengths from its ``tau_bounds``.
    activation : {None, "drive_smoothed"}
        The activation form (:class:`~ocp.spatial.muscle_torque.MuscleTorque`).
    starts : int
        Number of starts (>= 1): the default guess, then ``starts - 1`` perturbed ones
        (:func:`perturbed_guess`, streams ``SeedSequence(seed).spawn(starts - 1)``).
    seed : int
        The streams' seed.
    sigma : float, rad
        The perturbed starts' release-posture standard deviation.
    per_interval : int
        Output points per interval of the re-simulation.
    log : callable, optional
        Called with one line per start.
    **options
        :class:`MusclePitch`'s ``degree``, ``smoothing``, ``first_ipopt``, ``refine_ipopt``.

    Returns
    -------
    MuscleRun
    """
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise FieldError("starts", f"starts must be an integer >= 1, got {starts!r}")
    prob = PitchProblem() if problem is None else problem
    mp = MusclePitch(prob.chain, N=N, activation=activation, **options)
    streams = np.random.SeedSequence(seed).spawn(int(starts) - 1)
    records, solved = [], []
    for k in range(int(starts)):
        guess = None if k == 0 else perturbed_guess(mp.nlp, prob, np.random.default_rng(streams[k - 1]), sigma)
        first, res, wall, cpu = mp.solve(prob, guess, per_interval)
        ok, why = pitch_status(res)
        key = None if k == 0 else tuple(streams[k - 1].spawn_key)
        rec = MuscleStart(k, key, first.status, first.iterations, res.status, res.iterations, wall, cpu,
                          res.release_velocity, res.check.release_velocity, ok, why)
        records.append(rec)
        solved.append((first, res))
        if log is not None:
            log(f"muscle-driven pitch ({activation or 'activations as controls'}), start {k}: "
                f"{first.iterations} + {res.iterations} iterations, {wall:.1f} s wall / {cpu:.1f} s CPU, "
                f"{res.release_velocity:.3f} m/s collocated, {res.check.release_velocity:.3f} re-simulated: "
                f"{why}")
    best = best_start(records)
    nlp = mp.nlp
    return MuscleRun(solved[best][1], solved[best][0], prob, mp.N, activation, mp.build_time, nlp.n_w,
                     nlp.n_g + nlp.n_interior, tuple(records), best, nlp.degree, nlp.smoothing)
