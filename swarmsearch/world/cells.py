"""Cell arithmetic of a square grid, compiled: the one place of the law.

A grid of square cells of side ``cell`` with its lower-left corner at ``(ox, oy)`` puts a point ``x``
at ``(x - ox) / cell`` cells along x (:func:`grid_coord`), in cell ``ix = floor((x - ox) / cell)``
(:func:`cell_coord`), and likewise along y; a grid of ``nx`` by ``ny`` cells numbers them flat
``iy nx + ix`` (:func:`cell_flat`, :func:`flat_centre`). Cell ``i`` spans ``ox + i cell`` to
``ox + (i + 1) cell`` (:func:`cell_edge`) and has its centre at ``ox + (i + 1/2) cell``
(:func:`cell_centre`).

The grids that use it: the coverage grid (:mod:`swarmsearch.world.coverage`,
:mod:`swarmsearch.world.cover`, the steering and strategy kernels of :mod:`swarmsearch.team`), the
walls' broad-phase and clear-space grids (:mod:`swarmsearch.world.mirror`,
:mod:`swarmsearch.world.reflect`) and the radio's cell list (:mod:`swarmsearch.team.radio`, origin 0).
The functions are scalar for compiled callers (they inline there); called from Python they also take
numpy arrays, element by element.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["cell_centre", "cell_coord", "cell_edge", "cell_flat", "clamped_cell", "flat_centre", "grid_coord"]


@njit(cache=True, error_model="numpy", inline="always")
def grid_coord(x, origin, cell):
    """Where ``x`` [m] lies along one axis of the grid, in cells: ``(x - origin) / cell`` (a float)."""
    return (x - origin) / cell


@njit(cache=True, error_model="numpy", inline="always")
def cell_coord(x, origin, cell):
    """The cell ``floor((x - origin) / cell)`` of ``x`` [m] along one axis, as a float (so that NaN and
    coordinates beyond any integer fail a bounds test instead of wrapping)."""
    return np.floor(grid_coord(x, origin, cell))


@njit(cache=True, error_model="numpy", inline="always")
def clamped_cell(f, n):
    """The cell of grid coordinate ``f`` (:func:`grid_coord`) clamped to ``0 .. n - 1`` (an int; ``f`` is
    clamped to ``[-1, n]`` first, so any float converts)."""
    return int(min(max(math.floor(min(max(f, -1.0), n)), 0), n - 1))


@njit(cache=True, error_model="numpy", inline="always")
def cell_flat(x, y, ox, oy, cell, nx, ny):
    """Flat index ``iy nx + ix`` of the cell of the point ``(x, y)`` [m] in a grid of ``nx`` by ``ny``
    cells, or -1 where the point is off the grid (or NaN)."""
    fx = cell_coord(x, ox, cell)
    fy = cell_coord(y, oy, cell)
    if not (fx >= 0.0 and fx < nx and fy >= 0.0 and fy < ny):
        return -1
    return int(fy) * nx + int(fx)


@njit(cache=True, error_model="numpy", inline="always")
def cell_edge(i, origin, cell):
    """The coordinate ``origin + i cell`` [m] of the lower edge of cell ``i`` along one axis (``i`` may be
    fractional)."""
    return origin + i * cell


@njit(cache=True, error_model="numpy", inline="always")
def cell_centre(i, origin, cell):
    """The coordinate ``origin + (i + 1/2) cell`` [m] of the centre of cell ``i`` along one axis."""
    return cell_edge(i + 0.5, origin, cell)


@njit(cache=True, error_model="numpy", inline="always")
def flat_centre(c, ox, oy, cell, nx):
    """The centre ``(x, y)`` [m] of the cell of flat index ``c`` (``iy nx + ix``)."""
    return cell_centre(c % nx, ox, cell), cell_centre(c // nx, oy, cell)
