"""Mirror mapping of straight steps off polygon walls: the per-step kernel.

A step from ``p`` by ``r`` is tested against one-sided wall segments (the free space lies on the
left of every segment ``a -> a + s``). The nearest outward crossing at parameter ``t`` is the
contact ``h = p + t r``; the rest of the step, ``(1 - t) r``, is mirrored by the reflection matrix
of the wall's line (eq. 12, written with ``cos 2a`` and ``sin 2a`` so that the vertical case of
eq. 11 needs no special branch), and the test repeats from ``h`` until the step is used up.

Every bounce maps the heading ``theta -> 2a - theta``; over a step this accumulates to
``phi_out = parity * phi + offset`` with ``parity = (-1)**bounces``.

All work is numpy over the robots still moving; the only Python loop runs over the bounce number.
Candidate walls come either from all ``M`` walls (brute force, small arenas) or from a uniform grid
(broad phase): each cell lists its walls (CSR arrays), and a step whose bounding box spans at most
2 x 2 cells is tested only against the walls of those cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

__all__ = [
    "BRUTE_FORCE_MAX_EDGES",
    "MoveResult",
    "WallSet",
    "mirror_move",
    "reflection_matrix",
]

#: Arenas with at most this many walls test every wall (faster than the grid lookup there).
BRUTE_FORCE_MAX_EDGES = 12

#: Tolerances as fractions of the arena scale ``L`` (the diagonal of the walls' bounding box).
REL_TOL = 1e-9
REL_BACK = 1e-7


def reflection_matrix(alpha: np.ndarray | float) -> np.ndarray:
    """Reflection across a line through the origin with direction angle ``alpha``.

    Equal to eq. 12, ``1/(1+m^2) [[1-m^2, 2m], [2m, m^2-1]]`` with ``m = tan(alpha)``, and to
    ``[[-1, 0], [0, 1]]`` for a vertical line.

    Args:
        alpha: direction angle(s) of the line [rad], shape ``(...)``.

    Returns:
        The matrices, shape ``(..., 2, 2)``.
    """
    a2 = 2.0 * np.asarray(alpha, dtype=float)
    c, s = np.cos(a2), np.sin(a2)
    return np.stack([np.stack([c, s], -1), np.stack([s, -c], -1)], -2)


class MoveResult(NamedTuple):
    """Outcome of :func:`mirror_move` for a batch of ``B`` robots.

    Attributes:
        end: final positions, shape ``(B, 2)``.
        parity: ``(-1)**bounces`` as float, shape ``(B,)``.
        offset: heading offset ``c`` in ``phi_out = parity * phi + c``, wrapped to ``[-pi, pi)``, ``(B,)``.
        bounces: reflections performed, ``(B,)`` int.
        travelled: length of the polyline actually travelled, ``(B,)``.
        stopped: the step still crossed a wall after ``max_bounces`` reflections, ``(B,)`` bool.
        repaired: the end point failed the inside test and was replaced, ``(B,)`` bool.
    """

    end: np.ndarray
    parity: np.ndarray
    offset: np.ndarray
    bounces: np.ndarray
    travelled: np.ndarray
    stopped: np.ndarray
    repaired: np.ndarray


@dataclass(frozen=True, eq=False)
class WallSet:
    """One-sided wall segments with their reflection data and an optional grid broad phase.

    Attributes:
        a: segment starts, ``(M, 2)``.
        s: segment vectors ``b - a``, ``(M, 2)``; the free side is on the left.
        cos2, sin2: ``cos 2a``, ``sin 2a`` of each segment's direction angle, ``(M,)``.
        alpha2: ``2a`` [rad], ``(M,)``.
        ext: tolerance as a fraction of each segment's length, ``(M,)``.
        neg_tol: ``-tol * |s|``, ``(M,)``.
        tol: how far beyond a wall's line a point still counts as touching it [m].
        back: how far behind the start of a sub-step a contact may lie [m].
        use_grid: whether :func:`mirror_move` uses the grid.
        origin: lower-left corner of the grid, ``(2,)``.
        cell: grid cell side [m].
        shape: cells along x and y.
        cell_start: ``(nx * ny + 2,)`` int; the walls of cell ``i = iy * nx + ix`` are
            ``cell_walls[cell_start[i]:cell_start[i + 1]]``; cell ``nx * ny`` is empty.
        cell_walls: ``(P,)`` int.
        clear_origin, clear_cell, clear_shape: a second, coarse grid over the walls' bounding box.
        clear: ``(nx * ny,)`` bool, no wall within reach of the cell: a step that starts and ends in
            a clear cell stays in it and hits nothing, so it is not tested at all.
    """

    a: np.ndarray
    s: np.ndarray
    cos2: np.ndarray
    sin2: np.ndarray
    alpha2: np.ndarray
    ext: np.ndarray
    neg_tol: np.ndarray
    tol: float
    back: float
    use_grid: bool
    origin: np.ndarray
    cell: float
    shape: tuple[int, int]
    cell_start: np.ndarray
    cell_walls: np.ndarray
    clear_origin: np.ndarray
    clear_cell: float
    clear_shape: tuple[int, int]
    clear: np.ndarray

    @property
    def n(self) -> int:
        """Number of walls ``M``."""
        return len(self.a)

    @classmethod
    def build(cls, edges: np.ndarray, scale: float, broad_phase: bool | None = None,
              cells_per_edge: float = 4.0) -> "WallSet":
        """Precompute the wall arrays and, for many walls, the grid.

        Args:
            edges: wall segments ``[a, b]``, ``(M, 2, 2)``, free side on the left of ``a -> b``;
                zero-length segments are dropped.
            scale: arena length scale ``L`` [m] for the tolerances.
            broad_phase: force the grid on (``True``) or off (``False``); ``None`` picks the grid
                when ``M > BRUTE_FORCE_MAX_EDGES``.
            cells_per_edge: grid cells per wall (sets the cell size).

        Returns:
            The wall set.
        """
        edges = np.asarray(edges, dtype=float).reshape(-1, 2, 2)
        s = edges[:, 1] - edges[:, 0]
        length = np.hypot(s[:, 0], s[:, 1])
        keep = length > 1e-12 * scale
        edges, s, length = edges[keep], s[keep], length[keep]
        a = edges[:, 0].copy()
        l2 = length**2
        tol = REL_TOL * scale
        back = REL_BACK * scale
        m = len(a)
        use_grid = (m > BRUTE_FORCE_MAX_EDGES) if broad_phase is None else bool(broad_phase and m > 0)
        grid = np.zeros(2), 1.0, (1, 1), np.zeros(3, dtype=np.intp), np.zeros(0, dtype=np.intp)
        if use_grid:
            grid = _build_grid(edges, cells_per_edge, 2.0 * (back + tol))
        origin, cell, shape, cell_start, cell_walls = grid
        clear = _build_clear(edges, 2.0 * (back + tol)) if m else (np.zeros(2), 1.0, (1, 1), np.zeros(1, bool))
        return cls(
            a=a,
            s=s,
            cos2=(s[:, 0] ** 2 - s[:, 1] ** 2) / l2 if m else np.zeros(0),
            sin2=2.0 * s[:, 0] * s[:, 1] / l2 if m else np.zeros(0),
            alpha2=2.0 * np.arctan2(s[:, 1], s[:, 0]),
            ext=tol / length,
            neg_tol=-tol * length,
            tol=tol,
            back=back,
            use_grid=use_grid,
            origin=origin,
            cell=cell,
            shape=shape,
            cell_start=cell_start,
            cell_walls=cell_walls,
            clear_origin=clear[0],
            clear_cell=clear[1],
            clear_shape=clear[2],
            clear=clear[3],
        )


#: Cells of the clear-space grid along its longer side.
CLEAR_CELLS = 128


def _build_clear(edges: np.ndarray, pad: float):
    """The clear-space grid: ``(origin (2,), cell, (nx, ny), clear (nx * ny,) bool)``."""
    import shapely

    lo = edges.reshape(-1, 2).min(axis=0) - 2 * pad
    hi = edges.reshape(-1, 2).max(axis=0) + 2 * pad
    cell = float(np.max(hi - lo)) / CLEAR_CELLS
    nx, ny = (int(v) for v in np.maximum(1, np.ceil((hi - lo) / cell)))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    x0 = lo[0] + ix.ravel() * cell
    y0 = lo[1] + iy.ravel() * cell
    boxes = shapely.box(x0 - pad, y0 - pad, x0 + cell + pad, y0 + cell + pad)
    tree = shapely.STRtree(shapely.linestrings(edges))
    cell_idx, _ = tree.query(boxes, predicate="intersects")
    clear = np.ones(nx * ny, dtype=bool)
    clear[cell_idx] = False
    return lo, cell, (nx, ny), clear


def _needs_test(ws: WallSet, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Indices of the steps that do not stay inside one clear cell, ``(A,)``."""
    nx, ny = ws.clear_shape
    a = np.floor((start - ws.clear_origin) / ws.clear_cell)
    b = np.floor((end - ws.clear_origin) / ws.clear_cell)
    same = (a[:, 0] == b[:, 0]) & (a[:, 1] == b[:, 1]) & (a[:, 0] >= 0) & (a[:, 0] < nx) & (a[:, 1] >= 0) & (a[:, 1] < ny)
    idx = np.where(same, a[:, 1] * nx + a[:, 0], 0).astype(np.intp)
    return np.flatnonzero(~(same & ws.clear[idx]))


def _build_grid(edges: np.ndarray, cells_per_edge: float, pad: float):
    """Uniform grid over the walls' bounding box; each cell lists the walls within ``pad`` of it.

    Returns:
        ``(origin (2,), cell, (nx, ny), start (nx*ny + 2,), walls (P,))``: the walls of cell ``i``
        are ``walls[start[i]:start[i + 1]]`` (cell ``nx*ny`` is an empty sentinel).
    """
    import shapely

    lo = edges.reshape(-1, 2).min(axis=0) - 2 * pad
    hi = edges.reshape(-1, 2).max(axis=0) + 2 * pad
    span = np.maximum(hi - lo, 1e-9)
    length = np.hypot(*(edges[:, 1] - edges[:, 0]).T)
    cell = float(np.sqrt(span[0] * span[1] / max(1.0, cells_per_edge * len(edges))))
    cell = min(cell, float(np.median(length)))
    cell = max(cell, float(span.max()) / 1024.0)
    nx, ny = (int(v) for v in np.maximum(1, np.ceil(span / cell)))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    x0 = lo[0] + ix.ravel() * cell
    y0 = lo[1] + iy.ravel() * cell
    boxes = shapely.box(x0 - pad, y0 - pad, x0 + cell + pad, y0 + cell + pad)
    tree = shapely.STRtree(shapely.linestrings(edges))
    cell_idx, edge_idx = tree.query(boxes, predicate="intersects")
    order = np.lexsort((edge_idx, cell_idx))
    counts = np.bincount(cell_idx, minlength=nx * ny + 1)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.intp)
    return lo, cell, (nx, ny), start, edge_idx[order].astype(np.intp)


def _grid_pairs(ws: WallSet, p: np.ndarray, r: np.ndarray):
    """(robot, wall) candidate pairs from the cells a sub-step's bounding box touches.

    Returns:
        ``(robot (P,), wall (P,), long (A,) bool)``, pairs grouped by robot; ``long`` marks
        sub-steps spanning more than 2 cells along an axis, which must be tested against every wall.
    """
    nx, ny = ws.shape
    n = np.array([nx, ny])
    q = p + r
    lo = (np.minimum(p, q) - ws.origin) / ws.cell
    hi = (np.maximum(p, q) - ws.origin) / ws.cell
    overlap = np.all((hi >= 0) & (lo < n), axis=1)
    ilo = np.clip(np.floor(np.clip(lo, -1, n)), 0, n - 1).astype(np.intp)
    ihi = np.clip(np.floor(np.clip(hi, -1, n)), 0, n - 1).astype(np.intp)
    span = ihi - ilo
    long = overlap & np.any(span > 1, axis=1)
    short = overlap & ~long
    cells = np.full((len(p), 4), nx * ny, dtype=np.intp)
    for j, (dx, dy) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
        ok = short & (dx <= span[:, 0]) & (dy <= span[:, 1])
        cells[ok, j] = (ilo[ok, 1] + dy) * nx + ilo[ok, 0] + dx
    cells = cells.ravel()
    first = ws.cell_start[cells]
    count = ws.cell_start[cells + 1] - first
    slot = np.repeat(np.arange(len(cells)), count)
    rank = np.arange(len(slot)) - np.repeat(np.cumsum(count) - count, count)
    return slot // 4, ws.cell_walls[first[slot] + rank], long


def _crossing(p, r, a, s, neg_tol, ext):
    """Contact parameter of sub-steps ``p -> p + r`` with one-sided walls ``a -> a + s`` (broadcast).

    A wall is hit when the sub-step moves from its free (left) side to the other side
    (``r x s > 0``), crosses its line at ``t <= 1``, starts at most ``tol`` beyond the line and
    ``back`` behind the crossing, and crosses within ``tol`` of the segment's ends.

    Returns:
        ``t`` (broadcast shape), ``inf`` where there is no hit.
    """
    rx, ry, sx, sy = r[..., 0], r[..., 1], s[..., 0], s[..., 1]
    qx = a[..., 0] - p[..., 0]
    qy = a[..., 1] - p[..., 1]
    denom = rx * sy - ry * sx
    tnum = qx * sy - qy * sx  # = |s| * (distance of p on the free side of the wall's line)
    unum = qx * ry - qy * rx
    ok = (denom > 0) & (tnum <= denom) & (tnum >= neg_tol[0]) & (tnum >= neg_tol[1] * denom)
    ok &= (unum >= -ext * denom) & (unum <= denom + ext * denom)
    return np.where(ok, tnum, np.inf) / np.where(ok, denom, 1.0)


def _brute(ws: WallSet, p: np.ndarray, r: np.ndarray, last: np.ndarray):
    """Nearest hit against every wall: ``(t (A,), wall (A,))``, ``wall = -1`` where none."""
    back = -ws.back / np.maximum(np.hypot(r[:, 0], r[:, 1]), 1e-300)
    t = _crossing(p[:, None], r[:, None], ws.a[None], ws.s[None], (ws.neg_tol[None], back[:, None]), ws.ext[None])
    rows = np.flatnonzero(last >= 0)
    t[rows, last[rows]] = np.inf
    j = np.argmin(t, axis=1)
    tmin = t[np.arange(len(p)), j]
    return tmin, np.where(np.isfinite(tmin), j, -1)


def _hits(ws: WallSet, p: np.ndarray, r: np.ndarray, last: np.ndarray):
    """Nearest outward wall crossing of sub-steps ``p -> p + r``.

    Args:
        ws: the walls.
        p, r: sub-step starts and vectors, ``(A, 2)``.
        last: wall just reflected from, excluded, ``(A,)`` (``-1``: none).

    Returns:
        ``(t (A,), wall (A,))``: contact parameter in ``[0, 1]`` and wall index; ``wall = -1``
        (and ``t = inf``) where nothing is hit.
    """
    if not ws.use_grid:
        t, wall = _brute(ws, p, r, last)
        return np.maximum(t, 0.0), wall
    t = np.full(len(p), np.inf)
    wall = np.full(len(p), -1, dtype=np.intp)
    robot, cand, long = _grid_pairs(ws, p, r)
    keep = cand != last[robot]
    robot, cand = robot[keep], cand[keep]
    if len(robot):
        back = -ws.back / np.maximum(np.hypot(r[robot, 0], r[robot, 1]), 1e-300)
        tp = _crossing(p[robot], r[robot], ws.a[cand], ws.s[cand], (ws.neg_tol[cand], back), ws.ext[cand])
        fin = np.isfinite(tp)
        robot, cand, tp = robot[fin], cand[fin], tp[fin]
        order = np.lexsort((tp, robot))
        robot, cand, tp = robot[order], cand[order], tp[order]
        first = np.ones(len(robot), dtype=bool)
        first[1:] = robot[1:] != robot[:-1]
        t[robot[first]], wall[robot[first]] = tp[first], cand[first]
    if long.any():
        t[long], wall[long] = _brute(ws, p[long], r[long], last[long])
    return np.maximum(t, 0.0), wall


def mirror_move(ws: WallSet, start: np.ndarray, delta: np.ndarray, max_bounces: int,
                inside: Callable[[np.ndarray], np.ndarray]) -> MoveResult:
    """Mirror-map straight steps off the walls.

    Safety rule: a robot whose step still crosses a wall after ``max_bounces`` reflections stops on
    its last sub-step, ``min(eta, d/2)`` short of that crossing (``d`` the distance to it,
    ``eta = 1e-7 L``). Every robot that bounced is checked with ``inside``; one that fails is put
    back ``min(eta, l/2)`` along its last completed sub-step (of length ``l``) before its last
    contact, and if that still fails, at its start.

    Args:
        ws: the walls.
        start: positions inside the free space, ``(B, 2)``.
        delta: unconstrained steps, ``(B, 2)``.
        max_bounces: reflections allowed in the step (``>= 0``).
        inside: ``(n, 2) -> (n,)`` bool free-space test (points on a wall count as inside).

    Returns:
        A :class:`MoveResult`.
    """
    b = len(start)
    end = start + delta
    parity = np.ones(b)
    offset = np.zeros(b)
    bounces = np.zeros(b, dtype=np.int64)
    travelled = np.hypot(delta[:, 0], delta[:, 1])
    stopped = np.zeros(b, dtype=bool)
    repaired = np.zeros(b, dtype=bool)
    if ws.n == 0 or b == 0:
        return MoveResult(end, parity, offset, bounces, travelled, stopped, repaired)
    eta = ws.back
    contact = start.copy()  # last contact point (start where none)
    before = start.copy()  # start of the sub-step that ended at ``contact``
    act = _needs_test(ws, start, end)
    p, r = start[act], delta[act]
    last = np.full(len(act), -1, dtype=np.intp)
    done_len = np.zeros(len(act))
    for k in range(max_bounces + 1):
        if not len(p):
            break
        t, wall = _hits(ws, p, r, last)
        hit = wall >= 0
        if k > 0 and not hit.all():
            free = ~hit
            end[act[free]] = p[free] + r[free]
            travelled[act[free]] = done_len[free] + np.hypot(r[free, 0], r[free, 1])
        if not hit.any():
            break
        act, p, r, t, wall, done_len = act[hit], p[hit], r[hit], t[hit], wall[hit], done_len[hit]
        rlen = np.hypot(r[:, 0], r[:, 1])
        if k == max_bounces:
            ts = t - np.minimum(eta / np.maximum(rlen, 1e-300), 0.5 * t)
            end[act] = p + ts[:, None] * r
            travelled[act] = done_len + ts * rlen
            stopped[act] = True
            break
        h = p + t[:, None] * r
        rest = (1.0 - t)[:, None] * r
        c2, s2 = ws.cos2[wall], ws.sin2[wall]
        r = np.stack([c2 * rest[:, 0] + s2 * rest[:, 1], s2 * rest[:, 0] - c2 * rest[:, 1]], axis=1)
        done_len = done_len + t * rlen
        before[act], contact[act] = p, h
        p, last = h, wall
        parity[act] = -parity[act]
        offset[act] = ws.alpha2[wall] - offset[act]
        bounces[act] += 1
    chk = np.flatnonzero(bounces > 0)
    if len(chk):
        bad = chk[~inside(end[chk])]
        if len(bad):
            _repair(end, travelled, bad, contact, before, start, eta, inside)
            repaired[bad] = True
    offset = (offset + np.pi) % (2.0 * np.pi) - np.pi
    return MoveResult(end, parity, offset, bounces, travelled, stopped, repaired)


def _repair(end, travelled, bad, contact, before, start, eta, inside) -> None:
    """Apply the safety rule to robots ``bad`` (in place)."""
    seg = contact[bad] - before[bad]
    length = np.hypot(seg[:, 0], seg[:, 1])
    back = np.minimum(eta, 0.5 * length) / np.maximum(length, 1e-300)
    cand = contact[bad] - back[:, None] * seg
    ok = inside(cand) & (length > 0)
    end[bad] = np.where(ok[:, None], cand, start[bad])
    travelled[bad] = np.where(ok, np.hypot(*(end[bad] - start[bad]).T), 0.0)
