"""The trajectory record shared by simulation and optimisation results."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ocp.model import Chain
from ocp.model.conventions import joint_matrix, torque_names
from ocp.model.dynamics import dynamics_for, point_kinematics, point_selector

__all__ = ["Trajectory", "CONTRACT_COLUMNS"]

#: Columns of the output contract (two-segment arm), in order.
CONTRACT_COLUMNS = [
    "t", "alpha", "beta", "alpha_dot", "beta_dot", "alpha_ddot", "beta_ddot",
    "joint_angle_deg", "cm_speed", "hand_speed", "tau_s", "tau_e",
    "kinetic", "potential", "work",
]


@dataclass(repr=False)
class Trajectory:
    """States, torques and energies of the chain on a time grid.

    Attributes
    ----------
    chain : Chain
    t : ndarray, shape (n_t,), s
    q, qd, qdd : ndarray, shape (n_t, n), rad, rad/s, rad/s^2
        Absolute segment angles and their derivatives.
    tau : ndarray, shape (n_t, n), N m
        Joint torques (shoulder, elbow, ...), whatever the input convention.
    Q : ndarray, shape (n_t, n), N m
        Generalised forces (the paper's segment moments).
    kinetic, potential : ndarray, shape (n_t,), J
    work : ndarray, shape (n_t,), J
        Work of the applied moments since ``t[0]``, ``int Q . q' dt``.
    convention : str
        The convention the torques were specified in (``"joint"`` or ``"segment"``).
    extra : dict of str -> ndarray (n_t,)
        Further columns appended by :meth:`to_dataframe`, for instance the actuators'
        controls and activations (``<joint>.<direction>.u`` / ``.a``, 0..1).
    """

    chain: Chain
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    Q: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    work: np.ndarray
    convention: str = "joint"
    kin: dict = field(default_factory=dict, repr=False)
    extra: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_states(cls, chain: Chain, t, q, qd, tau_joint, work=None,
                    convention: str = "joint", extra: dict | None = None,
                    compiled: bool | None = None) -> "Trajectory":
        """Complete a trajectory from states and joint torques.

        Accelerations come from the forward dynamics, energies from the
        energy function, all in one batched evaluation (compiled when available, see
        :class:`~ocp.model.dynamics.Dynamics`; ``compiled=False`` forces the interpreter).
        ``work`` defaults to the cumulative trapezoidal integral of the power
        ``Q . q'`` (pass an exact one when known).
        """
        dyn = dynamics_for(chain, compiled)
        t = np.asarray(t, dtype=float)
        q, qd = np.atleast_2d(q).astype(float), np.atleast_2d(qd).astype(float)
        tau = np.atleast_2d(tau_joint).astype(float)
        Q = tau @ joint_matrix(chain.n).T
        ev = dyn.evaluate(q, qd, Q)
        qdd, T, U = ev["qdd"], ev["T"], ev["U"]
        if work is None:
            power = np.sum(Q * qd, axis=1)
            work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
        return cls(chain, t, q, qd, qdd, tau, Q, np.asarray(T), np.asarray(U),
                   np.asarray(work, dtype=float), convention, ev["kin"],
                   {k: np.asarray(v, float) for k, v in (extra or {}).items()})

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(n_t={self.t.size}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, "
                f"segments={self.chain.n}, convention={self.convention!r})")

    # -- derived quantities ---------------------------------------------
    @property
    def relative_angle(self) -> np.ndarray:
        """``q_{n-1} - q_n`` (alpha - beta for the arm), rad; 0 when straight."""
        return self.q[:, -2] - self.q[:, -1]

    @property
    def joint_angle_deg(self) -> np.ndarray:
        """Distal joint (elbow) angle ``180 - degrees(alpha - beta)``, deg; 180 = straight."""
        return 180.0 - np.degrees(self.relative_angle)

    @property
    def cm_speed(self) -> np.ndarray:
        """Speed of the distal segment's CM, m/s (the paper's Fig. 3b)."""
        return np.linalg.norm(self.kin["cm_vel"][:, -1, :], axis=1)

    @property
    def hand_speed(self) -> np.ndarray:
        """Speed of the distal endpoint (hand), m/s."""
        return np.linalg.norm(self.kin["hand_vel"], axis=1)

    def point_velocity(self, name: str) -> np.ndarray:
        """Velocity ``(v_x, v_y)`` of a named point, (n_t, 2), m/s: ``"cm"`` (the distal
        segment's CM, whose speed is :attr:`cm_speed`), ``"hand"`` (the distal endpoint) or a
        point mass of the chain (a ball in the hand...), the latter from
        :func:`ocp.model.dynamics.point_kinematics`. ``+x`` is forward, ``+y`` up."""
        if name == "cm":
            return np.asarray(self.kin["cm_vel"][:, -1, :], float)
        if name == "hand":
            return np.asarray(self.kin["hand_vel"], float)
        pms = {pm.name: pm for pm in self.chain.point_masses}
        if name not in pms:
            raise ValueError(f"point: {name!r} is not 'cm', 'hand' or a point mass of the chain; "
                             f"its point masses: {sorted(pms)}")
        pm, n = pms[name], self.chain.n
        f = point_kinematics(n).map(len(self.t))
        _, vel = f(self.q.T, self.qd.T, self.chain.param_vector(), point_selector(n, pm.segment),
                   pm.distance)
        return np.asarray(vel).T

    def point_speed(self, name: str) -> np.ndarray:
        """Speed of the chain's point mass ``name`` (a ball in the hand...), m/s, from
        :func:`ocp.model.dynamics.point_kinematics`."""
        pms = {pm.name for pm in self.chain.point_masses}
        if name not in pms:
            raise ValueError(f"point: {name!r} is not a point mass of the chain; its point masses: "
                             f"{sorted(pms)}")
        return np.linalg.norm(self.point_velocity(name), axis=1)

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy ``T + U``, J."""
        return self.kinetic + self.potential

    @property
    def work_energy_residual(self) -> np.ndarray:
        """``E(t) - E(0) - W(t)``, J: zero for an exact solution."""
        return self.energy - self.energy[0] - self.work

    def to_dataframe(self) -> pd.DataFrame:
        """The trajectory as a frame with the contract's columns (SI units, rad).

        Columns: :data:`CONTRACT_COLUMNS` (named after the chain's coordinates and joints),
        ``<point>_speed`` per point mass, the :attr:`extra` columns (controls,
        activations), then the velocity components (m/s, ``+x`` forward, ``+y`` up)
        ``cm_vx, cm_vy`` (distal CM), ``hand_vx, hand_vy`` and ``<point>_vx, <point>_vy``
        per point mass: the objective point of any strike is among them.
        """
        names = list(self.chain.coordinate_names)
        cols = {"t": self.t}
        for i, nm in enumerate(names):
            cols[nm] = self.q[:, i]
        for i, nm in enumerate(names):
            cols[f"{nm}_dot"] = self.qd[:, i]
        for i, nm in enumerate(names):
            cols[f"{nm}_ddot"] = self.qdd[:, i]
        cols["joint_angle_deg"] = self.joint_angle_deg
        cols["cm_speed"] = self.cm_speed
        cols["hand_speed"] = self.hand_speed
        for i, nm in enumerate(torque_names(self.chain.n)):
            cols[nm] = self.tau[:, i]
        cols["kinetic"] = self.kinetic
        cols["potential"] = self.potential
        cols["work"] = self.work
        for pm in self.chain.point_masses:  # after the contract's columns: e.g. ball_speed
            key = f"{pm.name}_speed"
            cols[key if key not in cols else f"point_{key}"] = self.point_speed(pm.name)
        cols.update(self.extra)
        # appended last (the columns above keep their order): the velocity components of
        # every point an objective can be about -- the distal CM, the hand, each point mass
        for key in ("cm", "hand", *(pm.name for pm in self.chain.point_masses)):
            v = self.point_velocity(key)
            for ax, comp in (("vx", v[:, 0]), ("vy", v[:, 1])):
                col = f"{key}_{ax}"
                cols[col if col not in cols else f"point_{col}"] = comp
        return pd.DataFrame(cols)
