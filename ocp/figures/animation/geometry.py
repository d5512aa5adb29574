"""What an animation draws: a :class:`Strike`, the chain's positions and its hand speed.

The package's convention: segment i points along ``(-cos q_i, sin q_i)`` from its proximal
joint, the shoulder at the origin. :func:`fit_lengths` recovers the segment lengths from a
trajectory's hand speed when no chain is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Relative agreement (against the peak hand speed) required between a chain's hand speed
#: and the CSV's ``hand_speed`` column. The CSV holds full-precision floats, so a correct
#: chain agrees to round-off (~1e-12); a length off by 1 mm in 1 m disagrees by ~1e-3.
HAND_SPEED_RTOL = 1e-6


@dataclass(frozen=True)
class Strike:
    """What an animation needs of a trajectory.

    Attributes
    ----------
    name : str
        Used for the file name and the title.
    t : ndarray, shape (n_t,), s
        Strictly increasing.
    q : ndarray, shape (n_t, n), rad
        Absolute segment angles from the horizontal, proximal first.
    hand_speed : ndarray, shape (n_t,), m/s
    lengths : ndarray, shape (n,), m
    points : tuple of (str, int, float)
        Point masses (name, segment index 0-based, distance from its proximal joint in m).
    chain_source : str
        Where the lengths came from, in words.
    """

    name: str
    t: np.ndarray
    q: np.ndarray
    hand_speed: np.ndarray
    lengths: np.ndarray
    points: tuple = ()
    chain_source: str = ""

    @property
    def n(self) -> int:
        """Number of segments."""
        return self.q.shape[1]

    def at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Angles (rad, shape (len(times), n)) and hand speed (m/s) interpolated to ``times`` (s)."""
        times = np.asarray(times, dtype=float)
        q = np.column_stack([np.interp(times, self.t, self.q[:, i]) for i in range(self.n)])
        return q, np.interp(times, self.t, self.hand_speed)


def joint_positions(q, lengths) -> np.ndarray:
    """Positions of the shoulder, every joint and the hand, m.

    The package's convention: segment i points along ``(-cos q_i, sin q_i)`` from its
    proximal joint, the shoulder at the origin, so the hand is at
    ``x = -sum L_i cos q_i, y = sum L_i sin q_i``.

    Parameters
    ----------
    q : array_like, shape (n_t, n) or (n,), rad
    lengths : array_like, shape (n,), m

    Returns
    -------
    ndarray, shape (n_t, n + 1, 2) (or (n + 1, 2) for one state), m
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q2 = np.atleast_2d(q)
    L = np.asarray(lengths, dtype=float)
    if q2.shape[1] != L.size:
        raise ValueError(f"lengths: expected {q2.shape[1]} values, one per angle column, got {L.size}")
    steps = np.stack([-L * np.cos(q2), L * np.sin(q2)], axis=-1)
    out = np.concatenate([np.zeros((q2.shape[0], 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    return out[0] if single else out


def _point_positions(q, lengths, points) -> np.ndarray:
    """Positions of the point masses, shape (n_t, n_points, 2), m."""
    q = np.atleast_2d(q)
    joints = joint_positions(q, lengths)
    if not points:
        return np.zeros((q.shape[0], 0, 2))
    cols = []
    for _, seg, dist in points:
        u = np.stack([-np.cos(q[:, seg]), np.sin(q[:, seg])], axis=-1)
        cols.append(joints[:, seg] + dist * u)
    return np.stack(cols, axis=1)


def _hand_speed(q, qd, lengths) -> np.ndarray:
    """|d/dt hand| = |sum L_i qd_i (sin q_i, cos q_i)|, m/s."""
    L = np.asarray(lengths, float)
    vx = np.sum(L * qd * np.sin(q), axis=1)
    vy = np.sum(L * qd * np.cos(q), axis=1)
    return np.hypot(vx, vy)


def fit_lengths(q, qd, hand_speed) -> np.ndarray:
    """Segment lengths that reproduce a trajectory's hand speed, m.

    The hand velocity is ``sum_i L_i q_i' (sin q_i, cos q_i)``, so its square is
    ``sum_ij L_i L_j q_i' q_j' cos(q_i - q_j)``: linear in the entries of ``P = L L^T``.
    ``P`` is solved by least squares over all samples and ``L`` is its leading
    eigenvector scaled by the square root of its eigenvalue.

    Parameters
    ----------
    q, qd : array_like, shape (n_t, n), rad and rad/s
    hand_speed : array_like, shape (n_t,), m/s

    Returns
    -------
    ndarray, shape (n,), m

    Raises
    ------
    ValueError
        When the motion cannot tell the lengths apart (for instance the segments stay
        aligned, or the arm does not move), or no positive lengths reproduce the speed
        to :data:`HAND_SPEED_RTOL`.
    """
    q, qd = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qd, float))
    v = np.asarray(hand_speed, float)
    n = q.shape[1]
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    A = np.column_stack([(1.0 if i == j else 2.0) * qd[:, i] * qd[:, j] * np.cos(q[:, i] - q[:, j])
                         for i, j in pairs])
    why = ("the trajectory's motion cannot tell the segment lengths apart from its hand_speed "
           "column; give the chain (chain=, or a summary.json with the chain beside the CSV)")
    if not np.all(np.isfinite(A)) or not np.all(np.isfinite(v)) or np.max(np.abs(v), initial=0.0) == 0:
        raise ValueError(why)
    s = np.linalg.svd(A, compute_uv=False)
    if s[-1] <= 1e-10 * s[0]:
        raise ValueError(why)
    p = np.linalg.lstsq(A, v * v, rcond=None)[0]
    P = np.zeros((n, n))
    for (i, j), val in zip(pairs, p):
        P[i, j] = P[j, i] = val
    w, V = np.linalg.eigh(P)
    e = V[:, -1] * np.sign(V[:, -1].sum())
    L = math.sqrt(max(w[-1], 0.0)) * e
    if np.any(L <= 0) or not _speed_matches(_hand_speed(q, qd, L), v):
        raise ValueError("no positive segment lengths reproduce the CSV's hand_speed column; give "
                         "the chain (chain=, or a summary.json with the chain beside the CSV)")
    return L


def _speed_matches(computed, column) -> bool:
    scale = max(float(np.max(np.abs(column))), 1e-300)
    return float(np.max(np.abs(computed - column))) <= HAND_SPEED_RTOL * scale

