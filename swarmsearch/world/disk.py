"""The disk test, compiled: the one place of the law.

A point lies within ``r`` of another when ``dx * dx + dy * dy <= r * r`` in float64, ``(dx, dy)``
their difference (:func:`within`; the square of the distance is :func:`dist2`). No square root is
taken, so the test is exact on the boundary: two points exactly ``r`` apart are within range.

Its callers: the radio's pairs (:mod:`swarmsearch.team.radio`, :mod:`swarmsearch.team.neighbors`),
the coverage footprint (:mod:`swarmsearch.world.cover`), target detection
(:mod:`swarmsearch.targets.search_kernels`) and the strategy kernels' search radii
(:mod:`swarmsearch.team.strategy_kernels`). The functions are scalar for compiled callers (they inline
there); called from Python they also take numpy arrays, element by element.
"""

from __future__ import annotations

from numba import njit

__all__ = ["dist2", "within"]


@njit(cache=True, error_model="numpy", inline="always")
def dist2(dx, dy):
    """The squared length ``dx * dx + dy * dy`` [m²] of ``(dx, dy)``."""
    return dx * dx + dy * dy


@njit(cache=True, error_model="numpy", inline="always")
def within(dx, dy, r2):
    """Whether ``(dx, dy)`` is no longer than ``sqrt(r2)``: ``dx * dx + dy * dy <= r2``."""
    return dist2(dx, dy) <= r2
