"""Collocation schemes: roots, differentiation and quadrature coefficients as data.

On the unit interval with nodes ``tau_0 = 0`` and the ``d`` collocation roots
``tau_1..tau_d``, the state is the Lagrange polynomial through the node values
``x_0..x_d``. Then

* ``C[r, j]``: derivative of basis ``r`` at root ``j`` (``x'(tau_j) = sum_r C[r, j] x_r / h``);
* ``D[r]``: basis ``r`` at ``tau = 1`` (continuity: ``x_next = sum_r D[r] x_r``);
* ``B[j]``: quadrature weights of the roots (``int_0^1 f = sum_j B[j] f(tau_j)``);
* ``A[r, j]``: integral of basis ``r`` from 0 to node ``j`` (``j = 0..d``) and, in the
  last column, to 1 (``int_0^{tau_j} f = sum_r A[r, j] f(tau_r)``, exact for degree <= d).

Radau (right end included, order 2d - 1) and Legendre (Gauss, order 2d)
roots come from CasADi's ``collocation_points``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["CollocationScheme", "scheme"]

ROOTS = ("radau", "legendre")


@dataclass(frozen=True)
class CollocationScheme:
    """Coefficients of one collocation scheme.

    Attributes
    ----------
    roots : str
        ``"radau"`` or ``"legendre"``.
    degree : int
        Number of collocation points per interval.
    tau : ndarray, shape (d + 1,)
        Nodes on [0, 1], ``tau[0] = 0`` then the roots.
    C : ndarray, shape (d + 1, d)
    D : ndarray, shape (d + 1,)
    B : ndarray, shape (d,)
    A : ndarray, shape (d + 1, d + 2)
        Integration matrix over the nodes: column ``j`` integrates to ``tau_j``,
        the last column to 1.
    order : int
        Order of accuracy at the mesh points (superconvergence): 2d - 1 for
        Radau, 2d for Legendre.
    """

    roots: str
    degree: int
    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B: np.ndarray
    order: int
    A: np.ndarray


@lru_cache(maxsize=32)
def scheme(roots: str = "radau", degree: int = 3) -> CollocationScheme:
    """Build (and cache) the collocation coefficients.

    Parameters
    ----------
    roots : {"radau", "legendre"}
    degree : int, 1..9
    """
    if roots not in ROOTS:
        raise ValueError(f"roots must be one of {ROOTS}, got {roots!r}")
    if not (isinstance(degree, (int, np.integer)) and 1 <= degree <= 9):
        raise ValueError(f"degree must be an integer in 1..9, got {degree!r}")
    d = int(degree)
    tau = np.array([0.0] + list(ca.collocation_points(d, roots)))
    C = np.zeros((d + 1, d))
    D = np.zeros(d + 1)
    B = np.zeros(d)
    A = np.zeros((d + 1, d + 2))
    ends = np.concatenate([tau, [1.0]])
    for r in range(d + 1):
        basis = np.poly1d([1.0])
        for s in range(d + 1):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        D[r] = basis(1.0)
        A[r] = np.polyint(basis)(ends)
        dbasis = np.polyder(basis)
        C[r] = dbasis(tau[1:])
    roots_only = tau[1:]
    for j in range(d):  # interpolatory quadrature on the roots alone
        basis = np.poly1d([1.0])
        for s in range(d):
            if s != j:
                basis *= np.poly1d([1.0, -roots_only[s]]) / (roots_only[j] - roots_only[s])
        B[j] = np.polyint(basis)(1.0)
    order = 2 * d - 1 if roots == "radau" else 2 * d
    return CollocationScheme(roots, d, tau, C, D, B, order, A)
