"""Actuation conventions: joint torques versus the paper's segment moments.

Physical actuators are **joint torques**: joint ``i`` acts on segment ``i``
from segment ``i-1`` (the ground for the shoulder), with the reaction on
segment ``i-1``. With absolute segment angles the generalised forces are::

    Q_i = tau_i - tau_{i+1}        (tau_{n+1} = 0)

For the arm, ``Q_alpha = tau_s - tau_e`` and ``Q_beta = tau_e``. The paper
applies moments ``tau_1, tau_2`` directly to the segments, i.e. it gives
``Q`` itself: that is the ``"segment"`` convention. With ``tau_e = 0`` the two
coincide, which is exactly the paper's free-elbow case.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONVENTIONS", "joint_names", "joint_matrix", "to_generalised", "to_joint", "torque_names",
           "check_convention"]

#: Named conventions for torque inputs.
CONVENTIONS = {
    "joint": "joint torques (shoulder on upper arm, elbow on forearm with reaction on upper arm)",
    "segment": "moments applied to each segment, the paper's tau_1, tau_2 (= generalised forces)",
}


def check_convention(convention: str) -> str:
    """Return ``convention`` if known, else raise naming the valid ones."""
    if convention not in CONVENTIONS:
        raise ValueError(
            f"convention must be one of {sorted(CONVENTIONS)}, got {convention!r}"
        )
    return convention


def joint_matrix(n: int) -> np.ndarray:
    """Matrix ``A`` with ``Q = A tau_joint``, shape (n, n): 1 on the diagonal, -1 above."""
    return np.eye(n) - np.eye(n, k=1)


def to_generalised(tau, convention: str) -> np.ndarray:
    """Generalised forces from torques given in ``convention``.

    Parameters
    ----------
    tau : array_like, shape (..., n), N m
    convention : {"joint", "segment"}

    Returns
    -------
    ndarray, shape (..., n), N m
    """
    tau = np.asarray(tau, dtype=float)
    if check_convention(convention) == "segment":
        return tau.copy()
    return tau @ joint_matrix(tau.shape[-1]).T


def to_joint(tau, convention: str) -> np.ndarray:
    """Joint torques from torques given in ``convention``, shape (..., n), N m.

    For ``"segment"`` input, ``tau_i = sum_{j >= i} Q_j``.
    """
    tau = np.asarray(tau, dtype=float)
    if check_convention(convention) == "joint":
        return tau.copy()
    return np.cumsum(tau[..., ::-1], axis=-1)[..., ::-1]


def joint_names(n: int) -> tuple[str, ...]:
    """Names of the joints, proximal first: ``shoulder, elbow`` (n = 2), ``shoulder, elbow,
    wrist`` (n = 3), else ``joint1..jointn``. Joint j connects segment j - 1 to segment j
    (joint 1, the shoulder, connects the ground to the upper arm)."""
    if n == 2:
        return ("shoulder", "elbow")
    if n == 3:
        return ("shoulder", "elbow", "wrist")
    return tuple(f"joint{i + 1}" for i in range(n))


def torque_names(n: int) -> list[str]:
    """Column names of joint torques: ``tau_s, tau_e`` for the arm, else ``tau_1..tau_n``."""
    return ["tau_s", "tau_e"] if n == 2 else [f"tau_{i + 1}" for i in range(n)]
