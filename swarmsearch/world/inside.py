"""The free-space test of the mirror mapping's safety rule, compiled.

A point is in the free space when a ray from it toward +x crosses the wall segments an odd number of
times (bounded arena) or an even number (unbounded arena: the walls are the obstacles'). A point
within ``1e-9 L`` of a wall, where floating point could disagree with shapely's exact predicates, is
left undecided (``-1``) for shapely to settle (:meth:`swarmsearch.world.arena.Arena.contains`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["NEAR", "PackedFree", "inside_at", "inside_many"]

#: Undecided: the point lies within the rounding margin of a wall.
NEAR = -1


class PackedFree(NamedTuple):
    """The wall segments of the inside test.

    Attributes:
        edges: ``(M, 5)`` float: start (2), direction (2), ``1 / |direction|²``.
        params: ``(2,)`` float: the squared rounding margin [m²], 1.0 for an unbounded arena else 0.0.
    """

    edges: np.ndarray
    params: np.ndarray


@njit(cache=True, error_model="numpy")
def inside_at(edges, params, px, py):
    """1 where ``(px, py)`` is in the free space, 0 where it is not, :data:`NEAR` where undecided."""
    near2 = params[0]
    odd = False
    for j in range(edges.shape[0]):
        ax, ay, dx, dy = edges[j, 0], edges[j, 1], edges[j, 2], edges[j, 3]
        rx, ry = px - ax, py - ay
        t = min(max((rx * dx + ry * dy) * edges[j, 4], 0.0), 1.0)
        gx, gy = rx - t * dx, ry - t * dy
        if gx * gx + gy * gy <= near2:
            return NEAR
        y2 = ay + dy
        if (ay > py) != (y2 > py):
            ddy = dy if dy != 0.0 else 1.0
            if px < ax + (py - ay) * dx / ddy:
                odd = not odd
    if params[1] != 0.0:
        return 0 if odd else 1
    return 1 if odd else 0


@njit(cache=True, error_model="numpy")
def inside_many(edges, params, points, out):
    """:func:`inside_at` of every point ``(B, 2)`` into ``out`` ``(B,)`` int."""
    for i in range(points.shape[0]):
        out[i] = inside_at(edges, params, points[i, 0], points[i, 1])
