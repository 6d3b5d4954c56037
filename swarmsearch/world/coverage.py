"""Coverage grid over an arena's free space, and the reference search curves.

A square grid of side ``cell_size`` covers the arena's bounding window. A cell counts when its centre
lies in the free space; it is *covered* once its centre has been within a robot's sensor radius.
Coverage C(t) = (1/M) Σ I(cell) over the M free cells (Volos et al.). A *visit* is one robot's
footprint entering a cell: the number of visits per covered cell is the redundancy.

Reference curves (W = 2 × sensor radius, A = free area, N robots at speed v):
random search (Koopman) ``1 − exp(−N W v t / A)`` and the sweep limit ``min(1, N W v t / A)``.
"""

from __future__ import annotations

import numpy as np
import shapely

from .cells import cell_centre
from .cover import PackedGrid, footprints, mark_batch

__all__ = ["CoverageGrid", "koopman", "sweep_limit"]


class CoverageGrid:
    """The grid, its free-cell mask, and the footprint marker (compiled, :mod:`swarmsearch.world.cover`).

    Args:
        free: shapely geometry of the free space.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the window.
        cell_size: side of a cell [m].
        max_radius: the largest sensor radius that will be marked [m].

    Attributes:
        nx, ny: cells along x and y; ``n_cells = nx * ny``; flat index ``iy * nx + ix``.
        free_mask: ``(n_cells,)`` bool, centre in free space.
        n_free: number of free cells (M).
        centres: ``(n_cells, 2)`` cell centres.
    """

    def __init__(self, free, bounds: tuple[float, float, float, float], cell_size: float, max_radius: float):
        x0, y0, x1, y1 = bounds
        self.origin = np.array([x0, y0], dtype=float)
        self.cell_size = float(cell_size)
        self.nx = max(1, int(np.ceil((x1 - x0) / cell_size - 1e-9)))
        self.ny = max(1, int(np.ceil((y1 - y0) / cell_size - 1e-9)))
        self.n_cells = self.nx * self.ny
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        self.centres = np.stack([cell_centre(ix.ravel(), self.origin[0], self.cell_size),
                                 cell_centre(iy.ravel(), self.origin[1], self.cell_size)], axis=1)
        self.free_mask = shapely.contains_xy(free, self.centres[:, 0], self.centres[:, 1])
        self.n_free = int(self.free_mask.sum())
        # a cell centre within r of a point of cell (0, 0) is at most floor(r / cell + 1/2) cells away
        # (the 1e-6 keeps the slots at exactly that distance: rounding can never drop a cell)
        reach = int(np.floor(max_radius / cell_size + 0.5 + 1e-6))
        ox, oy = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
        self.stencil = np.stack([ox.ravel(), oy.ravel()], axis=1)  # (S, 2)
        self._reach = reach
        self._offsets = np.arange(-reach, reach + 1)
        # a padded copy of the grid (2 reach + 1 cells each side) mapping to flat free-cell
        # indices, -1 outside the grid or off the free space: no bounds tests per step
        self._pad = pad = 2 * reach + 1
        self._pnx = self.nx + 2 * pad
        padded = np.full((self.ny + 2 * pad, self._pnx), -1, dtype=np.int64)
        padded[pad:pad + self.ny, pad:pad + self.nx] = np.where(
            self.free_mask, np.arange(self.n_cells), -1).reshape(self.ny, self.nx)
        self._padded = padded.ravel()
        self._packed: PackedGrid | None = None

    def packed(self) -> PackedGrid:
        """The grid as the flat arrays of the compiled footprint law (built once, then kept)."""
        if self._packed is None:
            self._packed = PackedGrid(
                gf=np.array([self.origin[0], self.origin[1], self.cell_size], dtype=float),
                gi=np.array([self.nx, self.ny, self._pnx, self._pad, self._reach], dtype=np.int64),
                padded=np.ascontiguousarray(self._padded, dtype=np.int64),
                offsets=np.ascontiguousarray(self._offsets, dtype=np.int64))
        return self._packed

    @property
    def slots(self) -> int:
        """Stencil slots ``S`` of a footprint."""
        return len(self._offsets) ** 2

    def footprint(self, positions: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Flat indices of the free cells whose centres lie within each robot's radius.

        Args:
            positions: ``(E, N, 2)``.
            radius: ``(N,)`` sensor radii.

        Returns:
            ``(E, N, S)`` int64, ``-1`` where the stencil slot is not a covered free cell.
        """
        pos = np.ascontiguousarray(positions, dtype=float)
        r2 = np.ascontiguousarray(np.broadcast_to(np.asarray(radius, dtype=float) ** 2, pos.shape[1:2]))
        out = np.empty(pos.shape[:2] + (self.slots,), dtype=np.int64)
        pg = self.packed()
        footprints(pos, r2, pg.gf, pg.gi, pg.padded, pg.offsets, out)
        return out

    def mark(self, covered: np.ndarray, visits: np.ndarray, footprint: np.ndarray,
             previous: np.ndarray | None) -> None:
        """Mark a footprint in place.

        Args:
            covered: ``(E, n_cells)`` bool, updated in place.
            visits: ``(E, n_cells)`` int64 visit counts, updated in place.
            footprint: ``(E, N, S)`` from :meth:`footprint`.
            previous: the footprint of the previous step (``None`` at the start): a visit counts when a
                cell is in a robot's footprint now and was not the step before.
        """
        prev = np.full_like(footprint, -1) if previous is None else previous
        mark_batch(covered, visits, np.zeros(covered.shape[0], dtype=np.int64),
                   np.ascontiguousarray(footprint, dtype=np.int64), np.ascontiguousarray(prev, dtype=np.int64))

    def fraction(self, covered: np.ndarray) -> np.ndarray:
        """Covered fraction of the free cells, ``(E,)``."""
        return covered[:, self.free_mask].sum(axis=1) / max(self.n_free, 1)


def koopman(t: np.ndarray, n_robots: int, sensor_radius: float, speed: float, area: float) -> np.ndarray:
    """Koopman's random-search coverage ``1 − exp(−N W v t / A)`` with W = 2 r."""
    return 1.0 - np.exp(-n_robots * 2.0 * sensor_radius * speed * np.asarray(t, dtype=float) / area)


def sweep_limit(t: np.ndarray, n_robots: int, sensor_radius: float, speed: float, area: float) -> np.ndarray:
    """The perfect sweep ``min(1, N W v t / A)`` with W = 2 r."""
    return np.minimum(1.0, n_robots * 2.0 * sensor_radius * speed * np.asarray(t, dtype=float) / area)
