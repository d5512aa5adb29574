"""Continuation order of a sweep: neighbours one after the other, cut into fixed chunks.

The points of a grid are traversed in a snake (the last axis fastest), explicit points in
the order given; that order is cut into chunks of ``chunk_size`` points (the units of
distribution), and each point is warm-started by up to ``max_warm`` of its neighbours
solved before it in its chunk. None of this depends on the executor or the number of
workers (docs/sweeps.md).
"""

from __future__ import annotations

import numpy as np


def _snake(shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Multi-indices of a grid in an order where consecutive ones are neighbours."""
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    sub = _snake(shape[1:])
    out = []
    for i in range(shape[0]):
        out += [(i,) + s for s in (sub if i % 2 == 0 else sub[::-1])]
    return out


def plan(n_points: int, shape: tuple[int, ...] | None, chunk_size: int, max_warm: int):
    """Continuation order, chunks and warm-start neighbours of a sweep's points.

    Parameters
    ----------
    n_points : int
        Number of points (numbered in C order for a grid).
    shape : tuple of int or None
        Grid shape (points per axis), or None for explicit points (neighbours: consecutive
        indices).
    chunk_size : int
        Points per chunk.
    max_warm : int
        Most neighbours warm-starting a point.

    Returns
    -------
    order : tuple of int
        Point indices in continuation order.
    chunks : tuple of tuple of int
        The order cut into chunks.
    warm_from : dict int -> tuple of int
        For each point, its neighbours solved before it in its chunk (nearest first).
    """
    P = n_points
    if shape is not None:
        multi = _snake(shape)
        order = [int(np.ravel_multi_index(m, shape)) for m in multi]
        pos = {i: m for i, m in zip(order, multi)}
        adjacent = lambda a, b: sum(abs(x - y) for x, y in zip(pos[a], pos[b])) == 1  # noqa: E731
    else:
        order = list(range(P))
        adjacent = lambda a, b: abs(a - b) == 1  # noqa: E731
    n_chunks = -(-P // chunk_size)
    chunks = [tuple(int(i) for i in c) for c in np.array_split(np.array(order), n_chunks)]
    warm_from = {}
    for chunk in chunks:
        for k, i in enumerate(chunk):
            earlier = [j for j in reversed(chunk[:k]) if adjacent(i, j)]
            warm_from[i] = tuple(earlier[:max_warm])
    return tuple(order), tuple(chunks), warm_from


def neighbours(n_points: int, shape: tuple[int, ...] | None) -> dict[int, tuple[int, ...]]:
    """Every point's neighbours on both sides (grid points one step away along one axis;
    explicit points the previous and the next), whatever chunk they are in, in point order."""
    if shape is None:
        return {i: tuple(j for j in (i - 1, i + 1) if 0 <= j < n_points) for i in range(n_points)}
    out = {}
    for i in range(n_points):
        m = np.unravel_index(i, shape)
        near = []
        for ax in range(len(shape)):
            for step in (-1, 1):
                k = list(m)
                k[ax] += step
                if 0 <= k[ax] < shape[ax]:
                    near.append(int(np.ravel_multi_index(tuple(k), shape)))
        out[i] = tuple(sorted(near))
    return out


def audit_points(order: tuple[int, ...], every: int) -> tuple[int, ...]:
    """The audited points: the ends of the continuation order and every ``every``-th point
    along it (none when ``every`` is 0), in point order."""
    if every <= 0 or not order:
        return ()
    picked = set(order[::every]) | {order[0], order[-1]}
    return tuple(sorted(int(i) for i in picked))
