"""Coverage footprints and visit marks of one robot, compiled.

The law, written once: a free cell is *covered* once its centre lies within a robot's sensor radius
``r``; a *visit* is a cell entering the robot's footprint. A footprint is the list of the ``S = W²``
stencil slots around the robot's cell (``-1`` where the slot is off the free space or beyond ``r``);
a padded copy of the grid makes the lookup free of bounds tests.

:func:`cover_robot` is what the simulator's step kernel calls per robot: it skips the work while the
robot stays within the *slack* of its last footprint (the distance it can move before a cell centre
can cross its sensor circle), so a step costs little more than the move;
:func:`footprints` and :func:`mark_batch` are the batch forms behind
:class:`swarmsearch.world.coverage.CoverageGrid`. The grid arrives packed (:class:`PackedGrid`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .cells import grid_coord
from .disk import dist2

__all__ = ["PackedGrid", "SLACK_MARGIN", "cover_robot", "footprint_into", "footprints", "mark_batch", "mark_new",
           "refresh", "unchanged"]

#: Rounding margin on a footprint's slack, as a fraction of the cell size.
SLACK_MARGIN = 1e-9


class PackedGrid(NamedTuple):
    """The coverage grid as flat arrays for compiled code.

    Attributes:
        gf: ``(3,)`` float: origin (2) [m], cell size [m].
        gi: ``(5,)`` int: cells along x and y, padded cells along x, pad, stencil reach.
        padded: ``((ny + 2 pad) (nx + 2 pad),)`` int, flat free-cell index or -1.
        offsets: ``(W,)`` int, stencil offsets ``-reach .. reach``.
    """

    gf: np.ndarray
    gi: np.ndarray
    padded: np.ndarray
    offsets: np.ndarray


@njit(cache=True, error_model="numpy", inline="always")
def footprint_into(px, py, r2, gf, gi, padded, offsets, prev, e, n, out):
    """Footprint of a robot at ``(px, py)`` with squared radius ``r2`` into ``out`` ``(S,)``.

    Returns:
        ``(changed, slack)``: whether it differs from ``prev[e, n]`` (``prev`` ``(E, N, S)``) slot by
        slot, and how far [m] the robot can move before its footprint can change as a set of cells (the
        distance to the nearest circle ``|p - centre| = r`` of a stencil cell, or to the nearest circle
        of a cell off the stencil, which is at least the distance to the edge of the robot's cell plus
        ``(reach + 1/2) cs - r``; 0 where the robot is clipped to the grid's edge).
    """
    ox, oy, cs = gf[0], gf[1], gf[2]
    nx, ny, pnx, pad, reach = gi[0], gi[1], gi[2], gi[3], gi[4]
    w = offsets.shape[0]
    relx, rely = grid_coord(px, ox, cs), grid_coord(py, oy, cs)
    bx0, by0 = math.floor(relx), math.floor(rely)
    lo = -(reach + 1)
    cbx, cby = min(max(bx0, lo), nx - 1 - lo), min(max(by0, lo), ny - 1 - lo)
    bx = int(cbx) + pad
    by = int(cby) + pad
    origin = by * pnx + bx
    changed = False
    r = math.sqrt(r2)
    # a cell off the stencil is at least (reach + 1/2) cells from the robot's cell, so its circle is at
    # least that less r farther than the robot's cell edge; the stencil's own circles are tested below
    # (the slots are relative to the robot's cell, but the footprint is compared and marked as a set)
    gap = max((reach + 0.5) * cs - r, 0.0)
    slack = min(relx - bx0, bx0 + 1.0 - relx, rely - by0, by0 + 1.0 - rely) * cs + gap
    if cbx != bx0 or cby != by0:
        slack = 0.0
    # |d - r| is least at the farthest centre inside the circle and at the nearest one outside it, so
    # two square roots give the slack of the whole stencil (sqrt is monotone: the same value as nine)
    far_in, near_out = -1.0, math.inf
    for iy in range(w):
        dy = ((by0 + offsets[iy]) + 0.5 - rely) * cs
        for ix in range(w):
            dx = ((bx0 + offsets[ix]) + 0.5 - relx) * cs
            a = iy * w + ix
            c = -1
            d2 = dist2(dx, dy)
            if d2 <= r2:
                c = padded[origin + offsets[iy] * pnx + offsets[ix]]
                far_in = max(far_in, d2)
            else:
                near_out = min(near_out, d2)
            out[a] = c
            if c != prev[e, n, a]:
                changed = True
    if far_in >= 0.0:
        slack = min(slack, r - math.sqrt(far_in))
    if near_out < math.inf:
        slack = min(slack, math.sqrt(near_out) - r)
    return changed, slack


@njit(cache=True, error_model="numpy", inline="always")
def mark_new(now, prev, e, n, covered, visits, counts):
    """Mark the cells of footprint ``now`` ``(S,)`` that are not in ``prev[e, n]`` (``prev``
    ``(E, N, S)``): covered, one visit each, and ``counts[e]`` up by the cells covered for the first
    time (``covered``, ``visits`` ``(E, C)``, ``counts`` ``(E,)``, in place)."""
    size = now.shape[0]
    for a in range(size):
        c = now[a]
        if c < 0:
            continue
        seen = False
        for q in range(size):
            if prev[e, n, q] == c:
                seen = True
                break
        if not seen:
            if not covered[e, c]:
                covered[e, c] = True
                counts[e] += 1
            visits[e, c] += 1


@njit(cache=True, error_model="numpy", inline="always")
def unchanged(anchor, e, n, px, py):
    """Whether robot ``(e, n)`` at ``(px, py)`` is still within the slack of its last footprint
    (``anchor`` ``(E, N, 3)``: where it was computed, and the square of the slack less a rounding
    margin, ``-1`` for none): then its footprint cannot have changed."""
    dx, dy = px - anchor[e, n, 0], py - anchor[e, n, 1]
    return dx * dx + dy * dy < anchor[e, n, 2]


@njit(cache=True, error_model="numpy", inline="always")
def refresh(px, py, r2, grid, footprint, anchor, e, n, scratch, covered, visits, counts, maps, use_maps):
    """Recompute robot ``(e, n)``'s footprint at ``(px, py)`` in ``footprint`` ``(E, N, S)``, mark its new
    cells on ``covered``, ``visits`` ``(E, C)`` and ``counts`` ``(E,)``, and on its own coverage map
    ``maps[e, n]`` (``(E, N, C)`` bool) where ``use_maps``; set its ``anchor`` (``grid``: a
    :class:`PackedGrid`; ``scratch`` ``(S,)``: work space)."""
    changed, slack = footprint_into(px, py, r2, grid.gf, grid.gi, grid.padded, grid.offsets, footprint, e, n,
                                    scratch)
    if changed:
        mark_new(scratch, footprint, e, n, covered, visits, counts)
        for a in range(footprint.shape[2]):
            c = scratch[a]
            footprint[e, n, a] = c
            if use_maps and c >= 0:
                maps[e, n, c] = True
    slack -= SLACK_MARGIN * grid.gf[2]
    anchor[e, n, 0], anchor[e, n, 1], anchor[e, n, 2] = px, py, slack * slack if slack > 0.0 else -1.0


@njit(cache=True, error_model="numpy")
def cover_robot(px, py, r2, grid, footprint, anchor, e, n, scratch, covered, visits, counts, maps, use_maps):
    """The coverage of robot ``(e, n)`` after its step: nothing while :func:`unchanged`, else
    :func:`refresh`. Compiled callers with a loop over robots test :func:`unchanged` themselves."""
    if not unchanged(anchor, e, n, px, py):
        refresh(px, py, r2, grid, footprint, anchor, e, n, scratch, covered, visits, counts, maps, use_maps)


@njit(cache=True, error_model="numpy")
def footprints(positions, r2, gf, gi, padded, offsets, out):
    """Footprints of all robots: ``positions`` ``(E, N, 2)``, ``r2`` ``(N,)`` into ``out`` ``(E, N, S)``."""
    none = np.full((1, 1, out.shape[2]), -2, dtype=np.int64)
    for e in range(positions.shape[0]):
        for n in range(positions.shape[1]):
            footprint_into(positions[e, n, 0], positions[e, n, 1], r2[n], gf, gi, padded, offsets, none, 0, 0,
                           out[e, n])


@njit(cache=True, error_model="numpy")
def mark_batch(covered, visits, counts, now, prev):
    """Mark footprints ``now`` ``(E, N, S)`` against ``prev`` (same shape; all ``-1`` at the start)."""
    for e in range(now.shape[0]):
        for n in range(now.shape[1]):
            mark_new(now[e, n], prev, e, n, covered, visits, counts)
