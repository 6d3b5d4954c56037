"""Slow, obviously correct mirror mapping of one robot, with shapely (for tests only).

Each sub-step is a ``LineString``; its intersection with the walls gives the contact points, the
nearest one beyond the sub-step's start is the bounce, the wall segment through it gives the slope
``m`` and the unconstrained end point is mirrored across that wall's line by eq. 12
(eq. 11 for a vertical wall). No tolerances beyond "is the point on this segment".
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString

__all__ = ["line_reflection", "reference_move"]


def line_reflection(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Reflection matrix of the line through ``a`` and ``b`` (eq. 12, eq. 11 when vertical).

    Args:
        a, b: two points of the line, ``(2,)``.

    Returns:
        ``(2, 2)``.
    """
    dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
    if dx == 0.0:
        return np.array([[-1.0, 0.0], [0.0, 1.0]])
    if abs(dy) <= abs(dx):
        m = dy / dx
        return np.array([[1.0 - m * m, 2.0 * m], [2.0 * m, m * m - 1.0]]) / (1.0 + m * m)
    k = dx / dy  # steep line: eq. 12 with numerator and denominator divided by m^2, k = 1/m
    return np.array([[k * k - 1.0, 2.0 * k], [2.0 * k, 1.0 - k * k]]) / (k * k + 1.0)


def _segments(walls) -> np.ndarray:
    """All wall segments ``(M, 2, 2)`` of a lineal (or polygonal) shapely geometry."""
    if walls.geom_type in ("Polygon", "MultiPolygon"):
        walls = walls.boundary
    segs = []
    for line in shapely.get_parts(walls):
        xy = shapely.get_coordinates(line)
        segs.extend(zip(xy[:-1], xy[1:]))
    segs = np.array(segs, dtype=float).reshape(-1, 2, 2)
    return segs[np.any(segs[:, 0] != segs[:, 1], axis=1)]


def _point_segment_distance(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(a + u[:, None] * ab - p, axis=1)


def reference_move(free_geometry, start, delta, max_bounces: int = 8, walls=None, return_path: bool = False):
    """Mirror-map one robot's step, one shapely intersection at a time.

    Args:
        free_geometry: the free space polygon(s); its boundary reflects unless ``walls`` is given.
        start: ``(2,)`` inside the free space.
        delta: ``(2,)`` the unconstrained step.
        max_bounces: reflections allowed; a further contact stops the robot there.
        walls: reflecting walls (lineal or polygonal geometry), e.g. the obstacles of an
            unbounded arena.
        return_path: also return the polyline travelled.

    Returns:
        ``(end (2,), parity, offset, bounces, stopped)`` with ``phi_out = parity * phi + offset``
        (``offset`` in ``[-pi, pi)``), plus the path ``(K, 2)`` when ``return_path``.
    """
    walls = free_geometry.boundary if walls is None else walls
    segs = _segments(walls)
    scale = max(1.0, math.dist(*np.reshape(shapely.bounds(walls), (2, 2)))) if len(segs) else 1.0
    p = np.asarray(start, dtype=float).copy()
    target = p + np.asarray(delta, dtype=float)
    parity, offset, bounces, stopped = 1.0, 0.0, 0, False
    path = [p.copy()]
    while True:
        if np.allclose(p, target, rtol=0.0, atol=0.0) or not len(segs):
            break
        inter = LineString([p, target]).intersection(walls)
        pts = shapely.get_coordinates(inter)
        if len(pts):
            dist = np.linalg.norm(pts - p, axis=1)
            pts, dist = pts[dist > 1e-12 * scale], dist[dist > 1e-12 * scale]
        if not len(pts):
            break
        h = pts[np.argmin(dist)]
        if bounces == max_bounces:
            p, stopped = h, True
            break
        seg = segs[np.argmin(_point_segment_distance(h, segs))]
        A = line_reflection(seg[0], seg[1])
        target = seg[0] + A @ (target - seg[0])
        dx, dy = seg[1] - seg[0]
        alpha = math.pi / 2 if dx == 0.0 else math.atan(dy / dx)
        parity, offset = -parity, 2.0 * alpha - offset
        bounces += 1
        p = h
        path.append(p.copy())
    end = target if not stopped else p
    path.append(np.asarray(end, dtype=float).copy())
    offset = (offset + math.pi) % (2 * math.pi) - math.pi
    out = (np.asarray(end, dtype=float), parity, offset, bounces, stopped)
    return (*out, np.array(path)) if return_path else out
