"""The strike problem record: what is asked, validated once, hashable and serialisable.

A :class:`StrikeProblem` holds everything that defines one torque-limited strike
(the arm, the horizon, the torque limits, the objective, the initial state and
the constraints) and nothing about *how* it is solved (mesh, scheme, search,
verification). It is the unit that :meth:`ocp.optimal.strike.StrikeOCP.solve`,
:func:`ocp.optimal.search.multistart` and :mod:`ocp.optimal.continuation` take, and the unit of a
sweep: frozen, hashable, and round-tripped through plain JSON by
:meth:`StrikeProblem.to_dict` / :meth:`StrikeProblem.from_dict`.

Example::

    from ocp import StrikeProblem, paper_arm
    prob = StrikeProblem(paper_arm(), horizon=0.356, tau_max=(30.0, 15.0), rom=(0.0, 2.6))
    harder = prob.replace(tau_max=(30.0, 5.0))
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ocp.model import Chain
from ocp.model import check_real as _real
from ocp.model.conventions import joint_names

__all__ = ["StrikeProblem", "OBJECTIVES", "DEFAULT_RATE_LIMIT"]

#: Objective names: maximise the distal CM's, the hand's or a point mass's final speed
#: (or its component along ``direction``), minimise the final time or the effort.
OBJECTIVES = ("cm_speed", "hand_speed", "point_speed", "min_time", "min_effort")

#: Default bound on every segment's angular velocity, rad/s. A guard against the
#: spurious fast-spinning solutions a coarse mesh admits, far above any verified
#: optimum of the canonical scenarios (the fastest reach about 190 rad/s); a result
#: says in its message when it binds.
DEFAULT_RATE_LIMIT = 400.0

_FIELDS_HELP = ("chain, horizon, tau_max, objective, x0, rom, straight, hand_target, "
                "regularisation, rate_limit, point, direction, final_speed, terminal_bounds, "
                "actuators, a0")


def _vector(value, n: int, name: str, what: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {n} numbers ({what}), got {value!r}") from None
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected {n} values ({what}), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite, got {arr.tolist()}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class StrikeProblem:
    """One torque-limited strike: the arm, the task, the limits (validated at construction).

    Parameters
    ----------
    chain : Chain
        The arm (:func:`ocp.model.paper_arm`, :func:`ocp.model.de_leva_arm`, ...).
    horizon : float or (float, float), s
        Fixed final time, or the bounds ``(lo, hi)`` of a free final time.
    tau_max : sequence of float, N m, optional
        Joint-torque limits of ideal torque sources ``|tau_i| <= tau_max[i]`` (shoulder,
        elbow, ...); 0 keeps a joint free (no torque). Give this or ``actuators``.
    actuators : ocp.actuators.ArmActuators, optional
        The joints' actuators (muscle-like torque generators with activations or
        excitations as controls, or ideal torques); their parameter values are part of
        the problem. Give this or ``tau_max``.
    a0 : sequence of float, optional
        Initial activations of actuators with activation dynamics (default their lower
        bounds, i.e. relaxed).
    objective : {"cm_speed", "hand_speed", "point_speed", "min_time", "min_effort"}
        Maximise the final speed of the distal CM, the hand or the point mass ``point``
        (or its component along ``direction``), or minimise the final time or the
        integral of the squared controls.
    x0 : sequence of float, optional
        Initial state ``(q, q')``, rad and rad/s; default the paper's
        ``(pi/4, 0, ..., 0)`` at rest.
    rom : (float, float) or mapping joint name -> (float, float), optional, rad
        Ranges of motion along the whole path: bounds on joint angles. Two numbers
        bound the distal joint (the elbow of the two-segment arm); a mapping bounds
        any joints by name (:func:`ocp.model.conventions.joint_names`: ``shoulder``,
        ``elbow``, ``wrist``, ...). The joint angle of joint j >= 2 is the relative
        angle ``q_{j-1} - q_j`` (0 = straight, > 0 flexed, ``alpha - beta`` for the
        elbow); the shoulder's is the upper arm's absolute angle ``q_1``.
    straight : bool
        Require a straight distal joint (``alpha = beta``) at the final time.
    hand_target : (float, float), optional, m
        Hand position required at the final time.
    point : str, optional
        Name of a point mass of the chain (for instance a ball in the hand) whose speed
        the objective ``"point_speed"`` maximises, or that ``final_speed`` constrains
        (default: the hand).
    direction : (float, float), optional
        With a speed objective, maximise the velocity component along this direction
        (normalised here; ``(1, 0)`` is the forward horizontal +x) instead of the speed.
    final_speed : float, optional, m/s
        Lower bound on the final speed of ``point`` (hand by default), or on its
        component along ``direction`` when one is given: with ``"min_time"``, the
        minimum time to reach that speed.
    terminal_bounds : mapping name -> (float, float), optional, rad
        Bounds on angles at the final time: segment angles by coordinate name
        (``alpha``, ``beta``, ``q1``...; absolute, from the horizontal) or joint angles
        by joint name (as for ``rom``). For instance ``{"alpha": (-inf, pi)}``: the
        upper arm has not passed the forward horizontal at release.
    regularisation : float, (N m)^-2
        Weight of the squared torque differences between mesh intervals (default 0).
    rate_limit : float, rad/s
        Bound on every segment's angular velocity at every mesh and collocation point
        (default :data:`DEFAULT_RATE_LIMIT`).

    Raises
    ------
    ValueError
        On any bad field, naming it and saying what is allowed.
    """

    chain: Chain
    horizon: float | tuple[float, float]
    tau_max: tuple[float, ...] | None = None
    objective: str = "cm_speed"
    x0: tuple[float, ...] | None = None
    rom: tuple | None = None
    straight: bool = False
    hand_target: tuple[float, float] | None = None
    regularisation: float = 0.0
    rate_limit: float = DEFAULT_RATE_LIMIT
    point: str | None = None
    direction: tuple[float, float] | None = None
    final_speed: float | None = None
    terminal_bounds: tuple | None = None
    actuators: object = None
    a0: tuple | None = None

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        ch = self.chain
        if not isinstance(ch, Chain):
            raise TypeError(f"chain: expected an ocp.model.Chain, got {type(ch).__name__}")
        n = ch.n
        # horizon
        h = self.horizon
        if np.ndim(h) == 0:
            lo = hi = _real(h, "horizon")
        else:
            if len(h) != 2:
                raise ValueError(f"horizon: give a final time (s) or bounds (lo, hi), got {h!r}")
            lo, hi = _real(h[0], "horizon[0]"), _real(h[1], "horizon[1]")
        if lo <= 0:
            raise ValueError(f"horizon must be > 0 s, got {h!r}")
        if hi > 60.0:
            raise ValueError(f"horizon {h!r} exceeds 60 s: the horizon is in seconds (a strike "
                             "lasts a fraction of one); did you give milliseconds?")
        if lo > hi:
            raise ValueError(f"horizon bounds are inconsistent: lo = {lo} s > hi = {hi} s")
        set_("horizon", lo if lo == hi else (lo, hi))
        # actuators: ideal torque limits, or an ArmActuators
        if (self.tau_max is None) == (self.actuators is None):
            raise ValueError("tau_max, actuators: give exactly one: tau_max (ideal joint torques, "
                             "N m) or actuators (an ocp.actuators.ArmActuators)")
        if self.tau_max is not None:
            names = ["tau_s_max", "tau_e_max"] if n == 2 else [f"tau_{i + 1}_max" for i in range(n)]
            tm = _vector(self.tau_max, n, "tau_max", ", ".join(names))
            for nm, v in zip(names, tm):
                if v < 0:
                    raise ValueError(f"tau_max: {nm} must be a torque limit >= 0 N m, got {v}")
            if all(v == 0 for v in tm):
                raise ValueError("tau_max: all torque limits are 0 N m, nothing can move the arm")
            set_("tau_max", tm)
            if self.a0 is not None:
                raise ValueError("a0: initial activations need actuators=...")
        else:
            from ocp.actuators import ArmActuators

            if not isinstance(self.actuators, ArmActuators):
                raise TypeError("actuators: expected an ocp.actuators.ArmActuators, got "
                                f"{type(self.actuators).__name__}")
            self.actuators.check_chain(ch)
            set_("a0", tuple(float(v) for v in self.actuators.initial_state(self.a0)))
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {sorted(OBJECTIVES)}, got {self.objective!r}")
        # initial state
        x0 = (np.pi / 4,) + (0.0,) * (2 * n - 1) if self.x0 is None else self.x0
        x0 = _vector(x0, 2 * n, "x0", f"{n} angles in rad, then {n} rates in rad/s")
        if max(abs(v) for v in x0[:n]) > 4 * np.pi:
            raise ValueError(f"x0: angles {x0[:n]} are beyond two turns: initial angles are in "
                             "radians (absolute, from the horizontal); convert degrees with "
                             "numpy.radians")
        set_("x0", x0)
        rate = _real(self.rate_limit, "rate_limit")
        if rate <= 0:
            raise ValueError(f"rate_limit must be > 0 rad/s, got {rate}")
        set_("rate_limit", rate)
        if max(abs(v) for v in x0[n:]) > rate:
            raise ValueError(f"x0: initial angular velocities exceed rate_limit = {rate} rad/s")
        # ranges of motion, in rad, per joint: stored as ((joint, lo, hi), ...) in joint order
        joints = joint_names(n)
        if self.rom is not None:
            rom = self.rom
            if isinstance(rom, dict):
                items = list(rom.items())
            elif len(rom) == 2 and np.ndim(rom[0]) == 0 and not isinstance(rom[0], str):
                items = [(joints[-1], rom)]
            else:  # canonical form ((joint, lo, hi), ...)
                items = [(r[0], r[1:]) for r in rom]
            out = []
            for name, bounds in items:
                if name not in joints:
                    raise ValueError(f"rom: unknown joint {name!r}; joints of this chain: {list(joints)}")
                lo, hi = _vector(bounds, 2, f"rom[{name!r}]", "lower and upper bound, rad")
                if lo > hi:
                    raise ValueError(f"rom: lower bound {lo} rad exceeds upper bound {hi} rad "
                                     f"({name})")
                if max(abs(lo), abs(hi)) > 2 * np.pi:
                    raise ValueError(
                        f"rom: bounds {(lo, hi)} of the {name} are beyond one turn (2 pi rad): "
                        "ranges of motion are joint angles in radians (0 = straight); did you "
                        "give degrees? convert with numpy.radians")
                j = joints.index(name)
                ang0 = x0[0] if j == 0 else x0[j - 1] - x0[j]
                if not lo <= ang0 <= hi:
                    raise ValueError(f"rom: the initial {name} angle {ang0:.4f} rad lies outside "
                                     f"[{lo}, {hi}] rad; the problem is infeasible")
                out.append((name, lo, hi))
            if len({o[0] for o in out}) != len(out):
                raise ValueError("rom: a joint is given twice")
            set_("rom", tuple(sorted(out, key=lambda o: joints.index(o[0]))) or None)
        if self.terminal_bounds is not None:
            tb = self.terminal_bounds
            items = list(tb.items()) if isinstance(tb, dict) else [(r[0], r[1:]) for r in tb]
            names = list(ch.coordinate_names) + list(joints)
            out = []
            for name, bounds in items:
                if name not in names:
                    raise ValueError(f"terminal_bounds: unknown angle {name!r}; segment angles "
                                     f"{list(ch.coordinate_names)}, joint angles {list(joints)}")
                try:
                    lo, hi = (float(b) for b in bounds)
                except (TypeError, ValueError):
                    raise ValueError(f"terminal_bounds[{name!r}]: expected (lo, hi) in rad, "
                                     f"got {bounds!r}") from None
                if np.isnan(lo) or np.isnan(hi) or lo > hi:
                    raise ValueError(f"terminal_bounds[{name!r}]: expected lo <= hi in rad, "
                                     f"got {(lo, hi)} (use +-inf for no bound)")
                if any(np.isfinite(v) and abs(v) > 4 * np.pi for v in (lo, hi)):
                    raise ValueError(f"terminal_bounds[{name!r}]: bounds {(lo, hi)} are beyond "
                                     "two turns: angles are in radians; convert degrees with "
                                     "numpy.radians")
                out.append((name, lo, hi))
            set_("terminal_bounds", tuple(sorted(out, key=lambda o: names.index(o[0]))) or None)
        pts = {pm.name for pm in getattr(ch, "point_masses", ())}
        if self.point is not None and self.point not in pts:
            raise ValueError(f"point: {self.point!r} is not a point mass of the chain; "
                             f"point masses: {sorted(pts) or 'none'}")
        if self.objective == "point_speed" and self.point is None:
            raise ValueError("point: the objective 'point_speed' needs the name of a point mass")
        if self.direction is not None:
            d = np.asarray(_vector(self.direction, 2, "direction", "x, y"))
            if np.linalg.norm(d) == 0:
                raise ValueError("direction: must be a non-zero vector (x, y)")
            set_("direction", tuple(float(v) for v in d / np.linalg.norm(d)))
        if self.final_speed is not None:
            fs = _real(self.final_speed, "final_speed")
            if fs < 0 and self.direction is None:
                raise ValueError(f"final_speed must be >= 0 m/s, got {fs}")
            set_("final_speed", fs)
        set_("straight", bool(self.straight))
        if self.hand_target is not None:
            tgt = _vector(self.hand_target, 2, "hand_target", "x, y in m")
            reach = float(ch.lengths.sum())
            if math.hypot(*tgt) > reach + 1e-12:
                raise ValueError(f"hand_target at {math.hypot(*tgt):.3f} m from the shoulder is "
                                 f"beyond reach ({reach:.3f} m)")
            set_("hand_target", tgt)
        if self.objective == "min_time":
            if lo == hi:
                raise ValueError(f"objective 'min_time' minimises the final time: give horizon as "
                                 f"bounds (lo, hi) in s, not a fixed {lo} s")
            if (self.final_speed is None and self.hand_target is None and not self.straight
                    and not self.terminal_bounds):
                raise ValueError("objective 'min_time' needs something to reach at the final time "
                                 "(final_speed, hand_target, straight or terminal_bounds); without "
                                 f"it the fastest strike is the horizon's lower bound {lo} s")
        reg = _real(self.regularisation, "regularisation")
        if reg < 0:
            raise ValueError(f"regularisation must be >= 0 (N m)^-2, got {reg}")
        set_("regularisation", reg)

    def __repr__(self) -> str:
        parts = [f"{self.n} segments, {self.chain.total_mass:.3g} kg"
                 if hasattr(self.chain, "total_mass") else f"{self.n} segments"]
        h = self.horizon
        parts.append(f"horizon={h:g} s" if np.ndim(h) == 0 else f"horizon=({h[0]:g}, {h[1]:g}) s")
        parts.append(f"tau_max={self.tau_max}" if self.actuators is None
                     else f"actuators={len(self.actuators.control_names)} controls")
        parts.append(f"objective={self.objective!r}")
        for name in ("point", "direction", "final_speed", "rom", "terminal_bounds", "hand_target"):
            v = getattr(self, name)
            if v is not None:
                parts.append(f"{name}={v!r}")
        if self.straight:
            parts.append("straight=True")
        return f"StrikeProblem({', '.join(parts)})"

    # -- views ------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of segments."""
        return self.chain.n

    @property
    def horizon_bounds(self) -> tuple[float, float]:
        """``(lo, hi)`` of the final time, s (equal for a fixed final time)."""
        h = self.horizon
        return (h, h) if np.ndim(h) == 0 else (float(h[0]), float(h[1]))

    @property
    def free_time(self) -> bool:
        """Whether the final time is a decision variable."""
        lo, hi = self.horizon_bounds
        return lo != hi

    @property
    def nominal_horizon(self) -> float:
        """The fixed final time, or the middle of its bounds, s."""
        lo, hi = self.horizon_bounds
        return 0.5 * (lo + hi)

    @property
    def speed_key(self) -> str:
        """Whose final speed the objective (or ``final_speed``) is about: ``"cm"`` (distal
        CM), ``"hand"`` or a point mass's name."""
        if self.objective == "hand_speed":
            return "hand"
        if self.objective == "point_speed":
            return self.point
        if self.objective == "cm_speed":
            return "cm"
        if self.point is not None:
            return self.point
        return "hand" if self.final_speed is not None else "cm"

    def speed_point(self) -> tuple[int, float]:
        """``(segment index, distance from its proximal joint in m)`` of the point whose
        speed :attr:`speed_key` names (the distal CM is the lumped one)."""
        key, n = self.speed_key, self.n
        if key == "cm":
            return n - 1, float(self.chain.param_vector()[3 * n - 1])
        if key == "hand":
            return n - 1, float(self.chain.lengths[-1])
        pm = next(p for p in self.chain.point_masses if p.name == key)
        return int(pm.segment), float(pm.distance)

    @property
    def has_terminal_constraints(self) -> bool:
        return (self.straight or self.hand_target is not None or self.final_speed is not None
                or self.terminal_bounds is not None)

    def replace(self, **changes) -> "StrikeProblem":
        """A copy with some fields changed (validated again)."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise TypeError(f"unrecognized field(s) {unknown}; fields: {_FIELDS_HELP}")
        return dataclasses.replace(self, **changes)

    # -- serialisation --------------------------------------------------
    def to_dict(self) -> dict:
        """Plain JSON-able description (units in the key names where they matter)."""
        return {
            "chain": self.chain.to_dict(),
            "horizon_s": list(self.horizon_bounds) if self.free_time else self.horizon,
            "tau_max_Nm": None if self.tau_max is None else list(self.tau_max),
            "actuators": None if self.actuators is None else self.actuators.to_dict(),
            "a0": None if self.a0 is None else list(self.a0),
            "objective": self.objective,
            "x0": list(self.x0),
            "rom_rad": None if self.rom is None else {r[0]: [r[1], r[2]] for r in self.rom},
            "straight": self.straight,
            "hand_target_m": None if self.hand_target is None else list(self.hand_target),
            "regularisation": self.regularisation,
            "rate_limit_rad_s": self.rate_limit,
            "point": self.point,
            "direction": None if self.direction is None else list(self.direction),
            "final_speed_m_s": self.final_speed,
            "terminal_bounds_rad": None if self.terminal_bounds is None
            else {r[0]: [r[1], r[2]] for r in self.terminal_bounds},
        }

    @classmethod
    def from_dict(cls, d: dict) -> "StrikeProblem":
        """Inverse of :meth:`to_dict` (``None`` bounds of ``terminal_bounds_rad`` read as
        infinite: strict JSON has no infinity)."""
        h = d["horizon_s"]
        inf = lambda v, s: s * np.inf if v is None else v  # noqa: E731
        tb = d.get("terminal_bounds_rad")
        act = d.get("actuators")
        if act is not None:
            from ocp.actuators import ArmActuators

            act = ArmActuators.from_dict(act)
        return cls(chain=Chain.from_dict(d["chain"]), horizon=tuple(h) if np.ndim(h) else h,
                   tau_max=None if d["tau_max_Nm"] is None else tuple(d["tau_max_Nm"]),
                   actuators=act, a0=None if d.get("a0") is None else tuple(d["a0"]),
                   objective=d["objective"],
                   x0=tuple(d["x0"]), rom=d["rom_rad"], straight=d["straight"],
                   hand_target=None if d["hand_target_m"] is None else tuple(d["hand_target_m"]),
                   regularisation=d["regularisation"], rate_limit=d["rate_limit_rad_s"],
                   point=d.get("point"),
                   direction=None if d.get("direction") is None else tuple(d["direction"]),
                   final_speed=d.get("final_speed_m_s"),
                   terminal_bounds=None if tb is None else
                   {k: (inf(v[0], -1), inf(v[1], 1)) for k, v in tb.items()})

    # -- what the NLP needs ---------------------------------------------
    def joint_bounds(self, which: str) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on the joint angles (n,), rad: ``"path"`` (the ranges of motion) or
        ``"terminal"`` (the terminal bounds on joint angles)."""
        joints = joint_names(self.n)
        lo, hi = np.full(self.n, -np.inf), np.full(self.n, np.inf)
        rows = self.rom if which == "path" else self.terminal_bounds
        for name, a, b in rows or ():
            if name in joints:
                j = joints.index(name)
                lo[j], hi[j] = max(lo[j], a), min(hi[j], b)
        if which == "terminal" and self.straight:
            lo[-1] = hi[-1] = 0.0
        return lo, hi

    def control_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the NLP controls: joint torques ``(-tau_max, tau_max)``
        (N m), or the actuators' controls (activations / excitations in [0, 1], ideal
        torques in N m)."""
        if self.actuators is None:
            tau = np.asarray(self.tau_max)
            return -tau, tau.copy()
        return self.actuators.control_bounds(self.actuators.default_params())

    def model_params(self) -> np.ndarray:
        """NLP model parameters: the chain's (lumped) vector, then the actuators'."""
        p = self.chain.param_vector()
        return p if self.actuators is None else np.concatenate([p, self.actuators.default_params()])

    def initial_state(self) -> np.ndarray:
        """NLP initial state: ``x0`` and the initial activations."""
        return np.concatenate([self.x0, self.a0 or ()])

    def nlp_inputs(self) -> dict:
        """Parameters and bounds of :meth:`ocp.optimal.transcription.DirectCollocation.solve`.

        Terminal constraint rows (see :func:`ocp.optimal.strike.strike_functions`): the joint
        angles (n), the segment angles (n), hand minus target (2), the objective point's
        squared speed and its velocity component along ``direction``.
        """
        n = self.n
        T_lb, T_ub = self.horizon_bounds
        u_lb, u_ub = self.control_bounds()
        rate = self.rate_limit
        a_lb, a_ub = (np.zeros(0), np.zeros(0)) if self.actuators is None else \
            self.actuators.state_bounds()
        seg_lo, seg_hi = np.full(n, -np.inf), np.full(n, np.inf)
        for name, a, b in self.terminal_bounds or ():
            if name in self.chain.coordinate_names:
                i = self.chain.coordinate_names.index(name)
                seg_lo[i], seg_hi[i] = a, b
        j_lo, j_hi = self.joint_bounds("terminal")
        hand_b = 0.0 if self.hand_target is not None else np.inf
        sp2_lo, dir_lo = -np.inf, -np.inf
        if self.final_speed is not None:
            if self.direction is None:
                sp2_lo = self.final_speed ** 2
            else:
                dir_lo = self.final_speed
        p_lo, p_hi = self.joint_bounds("path")
        k, d = self.speed_point()
        return dict(
            x0=self.initial_state(), p=self.model_params(), weights=self.weights,
            u_lb=u_lb, u_ub=u_ub, T_lb=T_lb, T_ub=T_ub,
            target=self.target_vector(),
            path_lb=p_lo, path_ub=p_hi,
            terminal_lb=np.r_[j_lo, seg_lo, -hand_b, -hand_b, sp2_lo, dir_lo],
            terminal_ub=np.r_[j_hi, seg_hi, hand_b, hand_b, np.inf, np.inf],
            x_lb=np.r_[np.full(n, -np.inf), np.full(n, -rate), a_lb],
            x_ub=np.r_[np.full(n, np.inf), np.full(n, rate), a_ub])

    def constraint_rows(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """Rows of the path and terminal functions this problem bounds (the NLP is built
        with these only)."""
        inp = self.nlp_inputs()
        rows = lambda lo, hi: tuple(int(i) for i in np.flatnonzero(  # noqa: E731
            np.isfinite(np.asarray(lo, float)) | np.isfinite(np.asarray(hi, float))))
        return rows(inp["path_lb"], inp["path_ub"]), rows(inp["terminal_lb"], inp["terminal_ub"])

    def target_vector(self) -> np.ndarray:
        """NLP target parameters: hand target (2), the objective point as a one-hot segment
        (n) and a distance (1, m), and the direction (2)."""
        k, d = self.speed_point()
        onehot = np.zeros(self.n)
        onehot[k] = 1.0
        return np.r_[np.zeros(2) if self.hand_target is None else self.hand_target, onehot, d,
                     (0.0, 0.0) if self.direction is None else self.direction]

    @property
    def weights(self) -> np.ndarray:
        """NLP objective weights ``(speed^2, directional speed, time, effort, smoothness)``.

        Squared speeds are scaled by 1/100 and directional speeds by 1/10, so that a
        10 m/s strike costs O(1)."""
        speed = self.objective in ("cm_speed", "hand_speed", "point_speed")
        w = np.zeros(5)
        if speed and self.direction is None:
            w[0] = -1e-2
        elif speed:
            w[1] = -1e-1
        elif self.objective == "min_time":
            w[2] = 1.0
        else:
            w[3] = 1e-2
        w[4] = self.regularisation
        return w
