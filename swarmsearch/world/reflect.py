"""Mirror mapping of straight steps off polygon walls: the walls, built once, and the batch move.

A step from ``p`` by ``r`` is tested against one-sided wall segments (the free space lies on the
left of every segment ``a -> a + s``). The nearest outward crossing at parameter ``t`` is the
contact ``h = p + t r``; the rest of the step, ``(1 - t) r``, is mirrored by the reflection matrix
of the wall's line (eq. 12, written with ``cos 2a`` and ``sin 2a`` so that the vertical case of
eq. 11 needs no special branch), and the test repeats from ``h`` until the step is used up.

Every bounce maps the heading ``theta -> 2a - theta``; over a step this accumulates to
``phi_out = parity * phi + offset`` with ``parity = (-1)**bounces``.

The law itself is compiled once in :mod:`swarmsearch.world.mirror` (one robot per call, the same
code the simulator's step runs); this module builds the walls at setup (shapely for the grids) and
applies the safety rule. Candidate walls come either from all ``M`` walls (brute force, small arenas)
or from a uniform grid (broad phase): each cell lists its walls (CSR arrays), and a step whose
bounding box spans at most 2 x 2 cells is tested only against the walls of those cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from .cells import cell_edge
from .mirror import W_COLS, PackedWalls, move_batch

__all__ = [
    "BRUTE_FORCE_MAX_EDGES",
    "MoveResult",
    "WallSet",
    "mirror_move",
    "reflection_matrix",
    "repair",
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
        boxes: ``(nx * ny, 4)`` float, a rectangle of clear cells holding each clear cell
            (:func:`clear_boxes`), which the step kernel keeps per robot.
        label: ``(M,)`` int, the object each wall belongs to (bounces are counted per object).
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
    boxes: np.ndarray
    label: np.ndarray

    @property
    def n(self) -> int:
        """Number of walls ``M``."""
        return len(self.a)

    def packed(self) -> PackedWalls:
        """The walls as the flat arrays of the compiled mirror mapping (built on first use, then kept)."""
        cached = self.__dict__.get("_packed")
        if cached is None:
            walls = np.column_stack([self.a, self.s, self.cos2, self.sin2, self.alpha2, self.ext, self.neg_tol])
            cached = PackedWalls(
                walls=np.ascontiguousarray(walls.reshape(-1, W_COLS), dtype=float),
                wi=np.array([int(self.use_grid), self.shape[0], self.shape[1], self.clear_shape[0], self.clear_shape[1]],
                            dtype=np.int64),
                wf=np.array([self.back, self.origin[0], self.origin[1], self.cell, self.clear_origin[0],
                             self.clear_origin[1], self.clear_cell], dtype=float),
                cell_start=np.ascontiguousarray(self.cell_start, dtype=np.int64),
                cell_walls=np.ascontiguousarray(self.cell_walls, dtype=np.int64),
                clear=np.ascontiguousarray(self.clear, dtype=np.uint8),
                boxes=np.ascontiguousarray(self.boxes, dtype=float),
                label=np.ascontiguousarray(self.label, dtype=np.int64))
            object.__setattr__(self, "_packed", cached)
        return cached

    @classmethod
    def build(cls, edges: np.ndarray, scale: float, broad_phase: bool | None = None,
              cells_per_edge: float = 4.0, labels: np.ndarray | None = None) -> "WallSet":
        """Precompute the wall arrays and, for many walls, the grid.

        Args:
            edges: wall segments ``[a, b]``, ``(M, 2, 2)``, free side on the left of ``a -> b``;
                zero-length segments are dropped.
            scale: arena length scale ``L`` [m] for the tolerances.
            broad_phase: force the grid on (``True``) or off (``False``); ``None`` picks the grid
                when ``M > BRUTE_FORCE_MAX_EDGES``.
            cells_per_edge: grid cells per wall (sets the cell size).
            labels: ``(M,)`` int, the object each segment belongs to (``None``: all 0).

        Returns:
            The wall set: the same object for the same walls and arguments, built once per process (its
            grids take shapely some 0.1-0.2 s, paid by every simulator and env of the same arena
            otherwise); its arrays are read by the step and never written.
        """
        edges = np.ascontiguousarray(edges, dtype=float).reshape(-1, 2, 2)
        labels = None if labels is None else np.ascontiguousarray(labels, dtype=np.int64)
        key = (edges.tobytes(), float(scale), broad_phase, float(cells_per_edge),
               None if labels is None else labels.tobytes())
        built = _BUILT.get(key)
        if built is None:
            built = _BUILT[key] = cls._build(edges, scale, broad_phase, cells_per_edge, labels)
            while len(_BUILT) > _BUILT_MAX:  # the oldest first
                del _BUILT[next(iter(_BUILT))]
        return built

    @classmethod
    def _build(cls, edges: np.ndarray, scale: float, broad_phase: bool | None, cells_per_edge: float,
               labels: np.ndarray | None) -> "WallSet":
        s = edges[:, 1] - edges[:, 0]
        length = np.hypot(s[:, 0], s[:, 1])
        keep = length > 1e-12 * scale
        labels = np.zeros(len(edges), dtype=np.int64) if labels is None else np.asarray(labels, dtype=np.int64)
        edges, s, length, labels = edges[keep], s[keep], length[keep], labels[keep]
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
            boxes=clear_boxes(clear[3], clear[2][0], clear[2][1], clear[0], clear[1]),
            label=labels,
        )


#: Cells of the clear-space grid along its longer side.
CLEAR_CELLS = 128

#: The wall sets built in this process, by walls and arguments (:meth:`WallSet.build`), at most
#: ``_BUILT_MAX``: a sweep builds the same few arenas again and again.
_BUILT: dict = {}
_BUILT_MAX = 32


def _build_clear(edges: np.ndarray, pad: float):
    """The clear-space grid: ``(origin (2,), cell, (nx, ny), clear (nx * ny,) bool)``."""
    lo = edges.reshape(-1, 2).min(axis=0) - 2 * pad
    hi = edges.reshape(-1, 2).max(axis=0) + 2 * pad
    cell = float(np.max(hi - lo)) / CLEAR_CELLS
    nx, ny = (int(v) for v in np.maximum(1, np.ceil((hi - lo) / cell)))
    cell_idx, _ = _cells_near_walls(edges, lo, cell, nx, ny, pad)
    clear = np.ones(nx * ny, dtype=bool)
    clear[cell_idx] = False
    return lo, cell, (nx, ny), clear


def clear_boxes(clear: np.ndarray, nx: int, ny: int, origin: np.ndarray, cell: float) -> np.ndarray:
    """For every cell of the clear-space grid, a large rectangle of clear cells that holds it.

    Each clear cell's rectangle grows from the cell one row or column at a time, on each of its four
    sides in turn, while the added strip is all clear (a summed-area table answers each test at once
    for every cell). A step whose start and end both lie in one such rectangle hits nothing: the
    rectangle is convex, and every point of it is farther than the walls' reach from any wall.

    Args:
        clear: ``(nx ny,)`` bool, flat index ``iy nx + ix``.
        nx, ny: cells along x and y; origin: ``(2,)`` [m]; cell: side [m].

    Returns:
        ``(nx ny, 4)`` float: ``x0, x1, y0, y1`` [m]; the empty box ``(inf, -inf, inf, -inf)`` for a
        cell that is not clear.
    """
    grid = clear.reshape(ny, nx)
    blocked = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    blocked[1:, 1:] = np.cumsum(np.cumsum(~grid, axis=0), axis=1)

    def all_clear(i0, i1, j0, j1):
        # cells i0..i1 (x) by j0..j1 (y), inclusive, all in the grid
        return (blocked[j1 + 1, i1 + 1] - blocked[j0, i1 + 1] - blocked[j1 + 1, i0] + blocked[j0, i0]) == 0

    j, i = np.divmod(np.arange(nx * ny), nx)
    i0, i1, j0, j1 = i.copy(), i.copy(), j.copy(), j.copy()
    live = clear.copy()
    grow = np.ones((4, nx * ny), dtype=bool) & live
    while grow.any():
        for side in range(4):
            k = np.flatnonzero(grow[side])
            if side == 0:    # left
                ok = i0[k] > 0
                k, ok = k[ok], ok[ok]
                ok &= all_clear(i0[k] - 1, i0[k] - 1, j0[k], j1[k])
                i0[k[ok]] -= 1
            elif side == 1:  # right
                ok = i1[k] < nx - 1
                k = k[ok]
                ok = all_clear(i1[k] + 1, i1[k] + 1, j0[k], j1[k])
                i1[k[ok]] += 1
            elif side == 2:  # down
                ok = j0[k] > 0
                k = k[ok]
                ok = all_clear(i0[k], i1[k], j0[k] - 1, j0[k] - 1)
                j0[k[ok]] -= 1
            else:            # up
                ok = j1[k] < ny - 1
                k = k[ok]
                ok = all_clear(i0[k], i1[k], j1[k] + 1, j1[k] + 1)
                j1[k[ok]] += 1
            stop = np.ones(nx * ny, dtype=bool)
            stop[k[ok]] = False
            grow[side] &= ~stop
    out = np.empty((nx * ny, 4))
    out[:, 0] = cell_edge(i0, origin[0], cell)
    out[:, 1] = cell_edge(i1 + 1, origin[0], cell)
    out[:, 2] = cell_edge(j0, origin[1], cell)
    out[:, 3] = cell_edge(j1 + 1, origin[1], cell)
    out[~live] = (np.inf, -np.inf, np.inf, -np.inf)
    return out


def _cells_near_walls(edges: np.ndarray, lo: np.ndarray, cell: float, nx: int, ny: int, pad: float):
    """``(cell (P,), wall (P,))``: the pairs of a grid cell (origin ``lo``, side ``cell``, flat index
    ``iy * nx + ix``) and a wall segment within ``pad`` of it (shapely STRtree)."""
    import shapely

    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    x0 = cell_edge(ix.ravel(), lo[0], cell)
    y0 = cell_edge(iy.ravel(), lo[1], cell)
    boxes = shapely.box(x0 - pad, y0 - pad, x0 + cell + pad, y0 + cell + pad)
    tree = shapely.STRtree(shapely.linestrings(edges))
    return tree.query(boxes, predicate="intersects")


def _build_grid(edges: np.ndarray, cells_per_edge: float, pad: float):
    """Uniform grid over the walls' bounding box; each cell lists the walls within ``pad`` of it.

    Returns:
        ``(origin (2,), cell, (nx, ny), start (nx*ny + 2,), walls (P,))``: the walls of cell ``i``
        are ``walls[start[i]:start[i + 1]]`` (cell ``nx*ny`` is an empty sentinel).
    """
    lo = edges.reshape(-1, 2).min(axis=0) - 2 * pad
    hi = edges.reshape(-1, 2).max(axis=0) + 2 * pad
    span = np.maximum(hi - lo, 1e-9)
    length = np.hypot(*(edges[:, 1] - edges[:, 0]).T)
    cell = float(np.sqrt(span[0] * span[1] / max(1.0, cells_per_edge * len(edges))))
    cell = min(cell, float(np.median(length)))
    cell = max(cell, float(span.max()) / 1024.0)
    nx, ny = (int(v) for v in np.maximum(1, np.ceil(span / cell)))
    cell_idx, edge_idx = _cells_near_walls(edges, lo, cell, nx, ny, pad)
    order = np.lexsort((edge_idx, cell_idx))
    counts = np.bincount(cell_idx, minlength=nx * ny + 1)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.intp)
    return lo, cell, (nx, ny), start, edge_idx[order].astype(np.intp)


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
    start = np.ascontiguousarray(start, dtype=float)
    delta = np.ascontiguousarray(delta, dtype=float)
    if ws.n == 0 or b == 0:
        return MoveResult(start + delta, np.ones(b), np.zeros(b), np.zeros(b, dtype=np.int64),
                          np.hypot(delta[:, 0], delta[:, 1]), np.zeros(b, dtype=bool), np.zeros(b, dtype=bool))
    end, contact, before = np.empty((b, 2)), np.empty((b, 2)), np.empty((b, 2))
    travelled, parity, offset = np.empty(b), np.empty(b), np.empty(b)
    bounces, stopped = np.empty(b, dtype=np.int64), np.empty(b, dtype=bool)
    pw = ws.packed()
    move_batch(pw.walls, pw.wi, pw.wf, pw.cell_start, pw.cell_walls, pw.clear, start, delta, int(max_bounces),
               end, travelled, parity, offset, bounces, stopped, contact, before)
    repaired = np.zeros(b, dtype=bool)
    chk = np.flatnonzero(bounces > 0)
    if len(chk):
        bad = chk[~inside(end[chk])]
        if len(bad):
            repair(end, travelled, bad, contact, before, start, ws.back, inside)
            repaired[bad] = True
    return MoveResult(end, parity, offset, bounces, travelled, stopped, repaired)


def repair(end, travelled, bad, contact, before, start, eta, inside) -> None:
    """Apply the safety rule to robots ``bad`` (in place).

    Args:
        end, contact, before, start: ``(B, 2)``; travelled: ``(B,)``; bad: ``(R,)`` int indices;
        eta: the step-back length [m]; inside: ``(n, 2) -> (n,)`` bool free-space test.
    """
    seg = contact[bad] - before[bad]
    length = np.hypot(seg[:, 0], seg[:, 1])
    back = np.minimum(eta, 0.5 * length) / np.maximum(length, 1e-300)
    cand = contact[bad] - back[:, None] * seg
    ok = inside(cand) & (length > 0)
    end[bad] = np.where(ok[:, None], cand, start[bad])
    travelled[bad] = np.where(ok, np.hypot(*(end[bad] - start[bad]).T), 0.0)
