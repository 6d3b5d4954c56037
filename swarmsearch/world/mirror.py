"""Mirror mapping of one straight step off the walls (eqs. 11–12), compiled.

The law, written once: a step from ``p`` by ``r`` is tested against one-sided wall segments (the
free space lies on the left of ``a -> a + s``). The nearest outward crossing at parameter ``t`` is
the contact ``h = p + t r``; the rest of the step, ``(1 - t) r``, is mirrored by the reflection
matrix of the wall's line (eq. 12 written with ``cos 2a``, ``sin 2a``, so the vertical wall of
eq. 11 needs no branch), and the test repeats from ``h`` until the step is used up or
``max_bounces`` reflections are spent (then the robot stops ``min(eta, d/2)`` short of the next
crossing). Every bounce maps the heading ``theta -> 2a - theta``, accumulated over the step as
``phi_out = parity * phi + offset`` (:func:`swarmsearch.world.angles.flip`).

Candidate walls come from all ``M`` walls (few walls) or from a uniform grid (broad phase). A step
that starts and ends in one cell of the clear-space grid (no wall within reach) is not tested.

:func:`bounce` moves one robot; the simulator's step kernel calls it for every robot, and
:func:`move_batch` calls it for a batch (what :meth:`swarmsearch.world.arena.Arena.move` uses), so
the property tests of the mirror mapping exercise the very code of the step. The walls arrive packed
(:class:`PackedWalls`, built once by :meth:`swarmsearch.world.reflect.WallSet.packed`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .angles import flip, wrap
from .cells import cell_coord, cell_flat, clamped_cell, grid_coord

__all__ = ["W_COLS", "PackedWalls", "bounce", "bounce_walls", "clear_step", "free_length", "in_box", "move_batch",
           "take_box"]

#: Columns of the packed wall array: a (2), s (2), cos 2a, sin 2a, 2a, ext, neg_tol.
W_COLS = 9


class PackedWalls(NamedTuple):
    """The walls as flat arrays for compiled code.

    Attributes:
        walls: ``(M, 9)`` float: start ``a`` (2), vector ``s`` (2), ``cos 2a``, ``sin 2a``, ``2a``,
            end tolerance as a fraction of the length, ``-tol |s|``.
        wi: ``(5,)`` int: use the grid, grid cells along x and y, clear-grid cells along x and y.
        wf: ``(7,)`` float: ``eta`` (how far behind a sub-step a contact may lie) [m], grid origin (2),
            grid cell [m], clear-grid origin (2), clear-grid cell [m].
        cell_start: ``(nx ny + 2,)`` int, CSR starts of the walls of each grid cell.
        cell_walls: ``(P,)`` int, the walls of the cells.
        clear: ``(cnx cny,)`` uint8, 1 where no wall is within reach of the clear-grid cell.
        boxes: ``(cnx cny, 4)`` float, ``x0, x1, y0, y1`` [m] of a rectangle of clear cells holding each
            clear cell (empty, ``(inf, -inf, inf, -inf)``, for the others).
        label: ``(M,)`` int, the object each wall belongs to (an index into the arena's
            :attr:`~swarmsearch.world.arena.Arena.wall_names`: the outer wall, each obstacle), which
            :func:`bounce_walls` counts bounces by.
    """

    walls: np.ndarray
    wi: np.ndarray
    wf: np.ndarray
    cell_start: np.ndarray
    cell_walls: np.ndarray
    clear: np.ndarray
    boxes: np.ndarray
    label: np.ndarray


@njit(cache=True, error_model="numpy")
def _cross(walls, j, px, py, rx, ry, back):
    """Contact parameter of ``p -> p + r`` with wall ``j``; ``inf`` where it does not cross outward.

    A wall is hit when the sub-step moves from its free side to the other (``r x s > 0``), crosses
    its line at ``t <= 1``, starts at most ``tol`` beyond the line and ``back`` behind the crossing,
    and crosses within ``tol`` of the segment's ends.
    """
    sx, sy = walls[j, 2], walls[j, 3]
    qx = walls[j, 0] - px
    qy = walls[j, 1] - py
    denom = rx * sy - ry * sx
    tnum = qx * sy - qy * sx
    unum = qx * ry - qy * rx
    ext = walls[j, 7]
    if (denom > 0 and tnum <= denom and tnum >= walls[j, 8] and tnum >= back * denom
            and unum >= -ext * denom and unum <= denom + ext * denom):
        return tnum / denom
    return np.inf


@njit(cache=True, error_model="numpy")
def _brute(walls, px, py, rx, ry, last, back_len):
    """Nearest hit against every wall but ``last``: ``(t, wall)``, ``wall = -1`` where none."""
    back = -back_len / max(math.hypot(rx, ry), 1e-300)
    best, arg = np.inf, -1
    for j in range(walls.shape[0]):
        if j == last:
            continue
        t = _cross(walls, j, px, py, rx, ry, back)
        if t < best:
            best, arg = t, j
    return best, arg


@njit(cache=True, error_model="numpy")
def _hits(walls, wi, wf, cell_start, cell_walls, px, py, rx, ry, last):
    """Nearest outward wall crossing of the sub-step ``p -> p + r``: ``(t >= 0, wall)``."""
    if wi[0] == 0:
        t, w = _brute(walls, px, py, rx, ry, last, wf[0])
        return max(t, 0.0), w
    nx, ny = wi[1], wi[2]
    ox, oy, cell = wf[1], wf[2], wf[3]
    qx, qy = px + rx, py + ry
    lox, hix = grid_coord(min(px, qx), ox, cell), grid_coord(max(px, qx), ox, cell)
    loy, hiy = grid_coord(min(py, qy), oy, cell), grid_coord(max(py, qy), oy, cell)
    if not (hix >= 0 and lox < nx and hiy >= 0 and loy < ny):
        return np.inf, -1
    ilox, iloy = clamped_cell(lox, nx), clamped_cell(loy, ny)
    ihix, ihiy = clamped_cell(hix, nx), clamped_cell(hiy, ny)
    spx, spy = ihix - ilox, ihiy - iloy
    if spx > 1 or spy > 1:
        t, w = _brute(walls, px, py, rx, ry, last, wf[0])
        return max(t, 0.0), w
    back = -wf[0] / max(math.hypot(rx, ry), 1e-300)
    best, arg = np.inf, -1
    for slot in range(4):
        dx, dy = slot % 2, slot // 2
        if dx > spx or dy > spy:
            continue
        c = (iloy + dy) * nx + ilox + dx
        for q in range(cell_start[c], cell_start[c + 1]):
            j = cell_walls[q]
            if j == last:
                continue
            t = _cross(walls, j, px, py, rx, ry, back)
            if t < best:
                best, arg = t, j
    return max(best, 0.0), arg


@njit(cache=True, error_model="numpy", inline="always")
def free_length(rx, ry):
    """The length [m] of a step ``(rx, ry)`` that hits nothing (``sqrt``: glibc's ``hypot`` costs as
    much as the rest of a clear step)."""
    return math.sqrt(rx * rx + ry * ry)


@njit(cache=True, error_model="numpy", inline="always")
def clear_step(wi, wf, clear, sx, sy, ex, ey):
    """Whether the step ``(sx, sy) -> (ex, ey)`` lies in clear cells (no wall within reach), so that it
    cannot hit anything and :func:`bounce_walls` need not run.

    The step starts and ends in one cell, or in two neighbouring cells along x or y, or in two
    diagonal neighbours: the block of those cells (1, 2 or 4) is a rectangle, which holds the whole
    segment, so the step is clear when every cell of the block is."""
    cnx, cny = wi[3], wi[4]
    ax, ay = int(cell_coord(sx, wf[4], wf[6])), int(cell_coord(sy, wf[5], wf[6]))
    bx, by = int(cell_coord(ex, wf[4], wf[6])), int(cell_coord(ey, wf[5], wf[6]))
    x0, x1, y0, y1 = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
    if x0 < 0 or y0 < 0 or x1 >= cnx or y1 >= cny or x1 - x0 > 1 or y1 - y0 > 1:
        return False
    i0, j0, i1, j1 = int(x0), int(y0), int(x1), int(y1)
    return (clear[j0 * cnx + i0] != 0 and clear[j0 * cnx + i1] != 0 and clear[j1 * cnx + i0] != 0
            and clear[j1 * cnx + i1] != 0)


@njit(cache=True, error_model="numpy", inline="always")
def in_box(box, e, n, sx, sy, ex, ey):
    """Whether the step ``(sx, sy) -> (ex, ey)`` lies in robot ``(e, n)``'s clear rectangle ``box[e, n]``
    (``box`` ``(E, N, 4)``: ``x0, x1, y0, y1`` [m], a row of :attr:`PackedWalls.boxes`), so that it hits
    nothing: four comparisons where :func:`clear_step` divides and looks cells up. The rectangle is a
    cache of the robot's last clear rectangle (:func:`take_box`); any rectangle of clear cells is right,
    so the step's result does not depend on which one the robot holds."""
    return (min(sx, ex) >= box[e, n, 0] and max(sx, ex) <= box[e, n, 1] and min(sy, ey) >= box[e, n, 2]
            and max(sy, ey) <= box[e, n, 3])


@njit(cache=True, error_model="numpy", inline="always")
def take_box(wi, wf, boxes, box, e, n, x, y):
    """Give robot ``(e, n)`` the clear rectangle of the clear-grid cell of ``(x, y)`` (empty off the grid)."""
    c = cell_flat(x, y, wf[4], wf[5], wf[6], wi[3], wi[4])
    if c >= 0:
        box[e, n, 0], box[e, n, 1], box[e, n, 2], box[e, n, 3] = boxes[c, 0], boxes[c, 1], boxes[c, 2], boxes[c, 3]
    else:
        box[e, n, 0], box[e, n, 1], box[e, n, 2], box[e, n, 3] = math.inf, -math.inf, math.inf, -math.inf


@njit(cache=True, error_model="numpy")
def bounce(walls, wi, wf, cell_start, cell_walls, clear, sx, sy, rx, ry, max_bounces, trace):
    """Mirror-map one step ``(sx, sy) -> (sx, sy) + (rx, ry)`` off the walls.

    Compiled callers with a loop over robots call :func:`clear_step` and, where it fails,
    :func:`bounce_walls` themselves (so that the common clear step costs no call).

    Args:
        walls, wi, wf, cell_start, cell_walls, clear: the fields of :class:`PackedWalls`.
        sx, sy: start, inside the free space [m]; rx, ry: the unconstrained step [m].
        max_bounces: reflections resolved within the step (``>= 0``).
        trace: ``(5 + K,)`` float, written: the last contact point (2) and the start of the sub-step
            that ended there (2) — the start where there was no bounce — and 1.0 where the step still
            crossed a wall after ``max_bounces`` reflections (0.0 otherwise); then the indices of the
            first ``K`` walls reflected off (``K >= 0``).

    Returns:
        ``(ex, ey, travelled, parity, offset, bounces)``: the end point, the length of the polyline
        travelled, ``(-1)**bounces``, the heading offset wrapped to ``[-pi, pi)``.
    """
    if walls.shape[0] == 0 or clear_step(wi, wf, clear, sx, sy, sx + rx, sy + ry):
        trace[0], trace[1], trace[2], trace[3], trace[4] = sx, sy, sx, sy, 0.0
        return sx + rx, sy + ry, free_length(rx, ry), 1.0, 0.0, 0
    return bounce_walls(walls, wi, wf, cell_start, cell_walls, sx, sy, rx, ry, max_bounces, trace)


@njit(cache=True, error_model="numpy")
def bounce_walls(walls, wi, wf, cell_start, cell_walls, sx, sy, rx, ry, max_bounces, trace):
    """:func:`bounce` for a step that may reach a wall: the test against the walls, sub-step by sub-step.

    A ``trace`` longer than 5 also records the walls reflected off, in order: ``trace[5 + i]`` is the
    index of the wall of reflection ``i`` (as a float; as many as fit), which the step kernel counts
    per reflecting object."""
    keep = trace.shape[0] - 5
    trace[0], trace[1], trace[2], trace[3], trace[4] = sx, sy, sx, sy, 0.0
    ex, ey = sx + rx, sy + ry
    trav = free_length(rx, ry)
    par, off, nb = 1.0, 0.0, 0
    eta = wf[0]
    ppx, ppy = sx, sy
    last = np.int64(-1)  # not the literal -1: a literal argument compiles _hits twice
    done = 0.0
    for kk in range(max_bounces + 1):
        t, wall = _hits(walls, wi, wf, cell_start, cell_walls, ppx, ppy, rx, ry, last)
        if wall < 0:
            if kk > 0:
                ex, ey = ppx + rx, ppy + ry
                trav = done + math.hypot(rx, ry)
            break
        rlen = math.hypot(rx, ry)
        if kk == max_bounces:
            ts = t - min(eta / max(rlen, 1e-300), 0.5 * t)
            ex, ey = ppx + ts * rx, ppy + ts * ry
            trav = done + ts * rlen
            trace[4] = 1.0
            break
        hx, hy = ppx + t * rx, ppy + t * ry
        restx, resty = (1.0 - t) * rx, (1.0 - t) * ry
        c2, s2 = walls[wall, 4], walls[wall, 5]
        rx, ry = c2 * restx + s2 * resty, s2 * restx - c2 * resty
        done = done + t * rlen
        trace[2], trace[3] = ppx, ppy
        trace[0], trace[1] = hx, hy
        ppx, ppy = hx, hy
        last = wall
        if nb < keep:
            trace[5 + nb] = wall
        par, off = flip(par, off, walls[wall, 6])
        nb += 1
    return ex, ey, trav, par, wrap(off), nb


@njit(cache=True, error_model="numpy")
def move_batch(walls, wi, wf, cell_start, cell_walls, clear, start, delta, max_bounces,
               end, travelled, parity, offset, bounces, stopped, contact, before):
    """:func:`bounce` for a batch of ``B`` robots, outputs written in place.

    Args:
        start, delta: ``(B, 2)``.
        end, contact, before: ``(B, 2)`` out; travelled, parity, offset: ``(B,)`` float out;
            bounces: ``(B,)`` int out; stopped: ``(B,)`` bool out.
    """
    trace = np.empty(5)
    for i in range(start.shape[0]):
        ex, ey, trav, par, off, nb = bounce(walls, wi, wf, cell_start, cell_walls, clear, start[i, 0], start[i, 1],
                                            delta[i, 0], delta[i, 1], max_bounces, trace)
        end[i, 0], end[i, 1] = ex, ey
        travelled[i], parity[i], offset[i], bounces[i] = trav, par, off, nb
        stopped[i] = trace[4] != 0.0
        contact[i, 0], contact[i, 1], before[i, 0], before[i, 1] = trace[0], trace[1], trace[2], trace[3]
