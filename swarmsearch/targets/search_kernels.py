"""Compiled detection and concentric-search mirror (paper section 5), robot by robot.

Each law is a scalar numba function that a compiled simulator step can call for one robot; the
``*_many`` loops run it over flat arrays and back :func:`swarmsearch.targets.search.detect` and
:func:`swarmsearch.targets.search.reflect_in_disk`.

This module imports numba; :mod:`swarmsearch.targets.search` imports it on first use.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..world.angles import flip, wrap
from ..world.disk import within

__all__ = ["INSIDE_TOL", "detect_at", "detect_many", "reflect_in_disk_at", "reflect_in_disk_many"]

#: Relative tolerance on "inside the disk" (a start on the circle counts as inside).
INSIDE_TOL = 1e-9
_INSIDE2 = (1.0 + INSIDE_TOL) ** 2
#: A last-resort end point is pulled this far (relative) inside the circle.
_PULL = 1.0 - 1e-12


@njit(cache=True, error_model="numpy", inline="always")
def detect_at(px, py, cx, cy, radius):
    """True when the robot at ``(px, py)`` is within ``radius`` of ``(cx, cy)`` (distance <= radius)."""
    return within(px - cx, py - cy, radius * radius)


@njit(cache=True, error_model="numpy")
def detect_many(positions, centres, radii):
    """:func:`detect_at` for every robot (B, 2) and target (K, 2), radii (K,); returns (B, K) bool."""
    out = np.empty((positions.shape[0], centres.shape[0]), dtype=np.bool_)
    for i in range(positions.shape[0]):
        for k in range(centres.shape[0]):
            out[i, k] = detect_at(positions[i, 0], positions[i, 1], centres[k, 0], centres[k, 1], radii[k])
    return out


@njit(cache=True, error_model="numpy", inline="always")
def reflect_in_disk_at(sx, sy, ex, ey, cx, cy, radius, max_bounces):
    """Mirror-map one straight step ``start -> end`` off the inside of a circle.

    At each crossing the direction ``u`` becomes ``u − 2 (u·n) n`` (``n`` the outward normal) and the
    rest of the step continues from the crossing point, up to ``max_bounces`` crossings. A step that
    starts outside the disk (beyond the relative tolerance :data:`INSIDE_TOL`), or that does not
    cross the circle, keeps its end point; an end point still outside is pulled radially onto the
    circle.

    Args:
        sx, sy: step start [m].
        ex, ey: unconstrained step end [m].
        cx, cy: disk centre [m].
        radius: disk radius (> 0) [m].
        max_bounces: most reflections.

    Returns:
        ``(ex, ey, parity, offset)``: the mirrored end point; parity ±1 (−1 after an odd number of
        reflections) and offset in [−π, π), the heading map ``θ_out = parity·θ_in + offset``.
    """
    dx = ex - sx
    dy = ey - sy
    remaining = math.hypot(dx, dy)
    scale = remaining if remaining > 0 else 1.0
    ux = dx / scale
    uy = dy / scale
    qx = sx - cx
    qy = sy - cy
    parity = 1
    offset = 0.0
    r2 = radius * radius
    inside = (qx * qx + qy * qy) <= r2 * _INSIDE2
    todo = inside and remaining > 0
    bounced = False
    for _ in range(max_bounces):
        if not todo:
            break
        qu = qx * ux + qy * uy
        c = (qx * qx + qy * qy) - r2
        disc = qu * qu - c
        t_exit = -qu + math.sqrt(disc if disc > 0.0 else 0.0)  # forward root of |q + t u| = r
        if t_exit < remaining:
            hx = qx + t_exit * ux
            hy = qy + t_exit * uy
            rho = math.hypot(hx, hy)
            nx = hx / rho
            ny = hy / rho
            un = ux * nx + uy * ny
            ux = ux - 2.0 * un * nx
            uy = uy - 2.0 * un * ny
            alpha = math.atan2(ny, nx) + 0.5 * math.pi  # tangent direction
            parity, offset = flip(parity, offset, 2.0 * alpha)
            offset = wrap(offset)
            bounced = True
            remaining = remaining - t_exit
            qx = nx * radius  # exactly on the circle
            qy = ny * radius
        else:
            qx = qx + remaining * ux
            qy = qy + remaining * uy
            remaining = 0.0
            todo = False
    if todo:  # bounded count exhausted: finish the step straight, the radial pull keeps it inside
        qx = qx + remaining * ux
        qy = qy + remaining * uy
    if inside and bounced:
        rx = qx + cx
        ry = qy + cy
    else:  # untouched steps keep their end point exactly
        rx = ex
        ry = ey
    relx = rx - cx
    rely = ry - cy
    rho = math.hypot(relx, rely)
    if rho > radius:
        f = radius * _PULL / rho
        rx = cx + relx * f
        ry = cy + rely * f
    return rx, ry, parity, offset


@njit(cache=True, error_model="numpy")
def reflect_in_disk_many(start, end, centre, radius, max_bounces):
    """:func:`reflect_in_disk_at` for every step.

    Args:
        start, end, centre: shape (B, 2).
        radius: shape (B,).
        max_bounces: most reflections per step.

    Returns:
        ``(end (B, 2), parity (B,) int64, offset (B,))``.
    """
    b = start.shape[0]
    out = np.empty((b, 2))
    parity = np.empty(b, dtype=np.int64)
    offset = np.empty(b)
    for i in range(b):
        out[i, 0], out[i, 1], parity[i], offset[i] = reflect_in_disk_at(
            start[i, 0], start[i, 1], end[i, 0], end[i, 1], centre[i, 0], centre[i, 1], radius[i], max_bounces)
    return out, parity, offset
