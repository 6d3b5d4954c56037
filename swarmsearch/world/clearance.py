"""The compiled first pass of the wall-clearance test used when robots are placed at random.

:meth:`Arena.sample_free_each <swarmsearch.world.arena.Arena.sample_free_each>` keeps a candidate point
only when it is farther than a margin from every wall (``shapely.dwithin``). Building a shapely point
per candidate costs more than the test itself, so the distances are first computed here, and only the
points whose distance lies within a hair of the margin — where rounding could decide — go to shapely;
the answer is shapely's for every point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["CLEAR", "NEAR", "UNSURE", "classify_clearance"]

#: Codes of :func:`classify_clearance`.
CLEAR, NEAR, UNSURE = 0, 1, 2


@njit(cache=True, error_model="numpy")
def classify_clearance(pts, edges, margin, tol, out):
    """Sort points by their distance to a set of segments.

    Args:
        pts: ``(B, 2)`` points.
        edges: ``(M, 2, 2)`` segments ``[a, b]``.
        margin: the clearance [m].
        tol: the band around ``margin`` left to an exact test [m].
        out: ``(B,)`` int8 output: ``CLEAR`` (distance > margin + tol), ``NEAR`` (< margin - tol),
            else ``UNSURE``.
    """
    for p in range(pts.shape[0]):
        px, py = pts[p, 0], pts[p, 1]
        best = math.inf
        for m in range(edges.shape[0]):
            ax, ay = edges[m, 0, 0], edges[m, 0, 1]
            dx, dy = edges[m, 1, 0] - ax, edges[m, 1, 1] - ay
            wx, wy = px - ax, py - ay
            den = dx * dx + dy * dy
            t = 0.0 if den <= 0.0 else min(max((wx * dx + wy * dy) / den, 0.0), 1.0)
            ex, ey = wx - t * dx, wy - t * dy
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
        d = math.sqrt(best)
        out[p] = CLEAR if d > margin + tol else (NEAR if d < margin - tol else UNSURE)


def clearance_codes(pts: np.ndarray, edges: np.ndarray, margin: float, tol: float) -> np.ndarray:
    """``(B,)`` int8 codes of :func:`classify_clearance` for ``pts`` ``(B, 2)``."""
    out = np.empty(len(pts), dtype=np.int8)
    classify_clearance(np.ascontiguousarray(pts, dtype=np.float64), np.ascontiguousarray(edges, dtype=np.float64),
                       float(margin), float(tol), out)
    return out
