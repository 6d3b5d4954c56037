"""Fixed-radius pair search by a cell list, over every environment at once (compiled).

Every point is put in a square cell of side (at least) the search radius, so two points within
the radius lie in the same cell or in one of its eight neighbours; each point is compared only
with the later points of those nine cells. When the occupied cells of an environment span a
box of at most about 4 N cells they are a dense grid (a neighbour cell is found by its index);
otherwise they are kept in a hash table keyed by their integer coordinates, so coordinates may be
anywhere (negative, unbounded, far apart) and empty space costs nothing. Time and memory are O(M + C), with M the number of points
and C the candidates examined, a bounded multiple of the pairs actually within range; there is no
M x M array. Teams of up to :data:`~swarmsearch.team.radio.BRUTE_FORCE_MAX_ROBOTS` robots are
paired by the direct test of every pair, which is cheaper there (same test, same order).

The kernel is :func:`swarmsearch.team.radio.pairs_kernel`.
"""

from __future__ import annotations

import numpy as np

from ..errors import SwarmsearchError
from ..world.disk import within
from .radio import BRUTE_FORCE_MAX_ROBOTS, pairs_kernel

__all__ = ["neighbor_pairs", "neighbor_counts", "disk_pairs", "brute_force_pairs", "BRUTE_FORCE_MAX_ROBOTS"]


def _check_positions(positions: np.ndarray) -> np.ndarray:
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 2:
        raise SwarmsearchError(f"positions must have shape (E, N, 2), got {pos.shape}")
    return pos


def _check_range(comm_range: float) -> float:
    r = float(comm_range)
    if np.isnan(r):
        raise SwarmsearchError("comm_range is NaN")
    return r


def _empty() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = np.zeros(0, dtype=np.int64)
    return z, z.copy(), z.copy()


def pair_capacity(n_envs: int, n_robots: int) -> int:
    """A first size for the pair buffer: every pair for small teams, else 8 per robot."""
    if n_robots <= BRUTE_FORCE_MAX_ROBOTS:
        return max(1, n_envs * n_robots * (n_robots - 1) // 2)
    return 8 * n_envs * n_robots


def disk_pairs(pos: np.ndarray, r: float, counts: np.ndarray, capacity: int) -> tuple[np.ndarray, int]:
    """Run the pair kernel into a fresh buffer, growing it until every pair fits.

    Args:
        pos: (E, N, 2) float64 C-contiguous positions.
        r: the range, > 0.
        counts: (E, N) int64 output, robots within range of each robot.
        capacity: first buffer size to try.

    Returns:
        ``(pairs, P)``: a (3, >= P) int64 array whose first P columns are env, i, j sorted by
        (env, i, j) with i < j.

    Raises:
        SwarmsearchError: a coordinate is NaN or infinite.
    """
    pairs = np.empty((3, max(int(capacity), 1)), dtype=np.int64)
    n = pairs_kernel(pos, r, pairs, counts)
    if n > pairs.shape[1]:
        pairs = np.empty((3, n + n // 4), dtype=np.int64)
        n = pairs_kernel(pos, r, pairs, counts)
    if n < 0:
        raise SwarmsearchError("positions contain NaN or infinite coordinates")
    return pairs, n


def neighbor_pairs(positions: np.ndarray, comm_range: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All unordered pairs of robots within range of each other, in every environment.

    A pair (i, j) of environment e is returned when ``dx**2 + dy**2 <= comm_range**2`` with
    ``(dx, dy) = positions[e, i] - positions[e, j]``; robots of different environments are never
    paired. The result is sorted by (env, i, j).

    Args:
        positions: (E, N, 2) float robot positions, any finite coordinates.
        comm_range: the disk radius (metres). ``<= 0`` gives no pairs; ``inf`` pairs everyone.

    Returns:
        (env, i, j): three (P,) int64 arrays with ``i < j``.

    Raises:
        SwarmsearchError: wrong shape, non-finite positions or a NaN range.
    """
    pos = _check_positions(positions)
    r = _check_range(comm_range)
    n_envs, n_robots, _ = pos.shape
    if not np.all(np.isfinite(pos)):
        raise SwarmsearchError("positions contain NaN or infinite coordinates")
    if r <= 0.0 or n_robots < 2 or n_envs == 0:
        return _empty()
    counts = np.empty((n_envs, n_robots), dtype=np.int64)
    pairs, n = disk_pairs(pos, r, counts, pair_capacity(n_envs, n_robots))
    return pairs[0, :n].copy(), pairs[1, :n].copy(), pairs[2, :n].copy()


def neighbor_counts(positions: np.ndarray, comm_range: float) -> np.ndarray:
    """How many robots of its environment are within range of each robot.

    Args:
        positions: (E, N, 2) float robot positions, finite.
        comm_range: the disk radius; ``<= 0`` gives zeros.

    Returns:
        (E, N) int64 counts (the degree of each robot in the disk graph).
    """
    pos = _check_positions(positions)
    r = _check_range(comm_range)
    n_envs, n_robots, _ = pos.shape
    counts = np.zeros((n_envs, n_robots), dtype=np.int64)
    if r <= 0.0 or n_robots < 2 or n_envs == 0:
        return counts
    disk_pairs(pos, r, counts, pair_capacity(n_envs, n_robots))
    return counts


def brute_force_pairs(positions: np.ndarray, comm_range: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slow O(E N^2) numpy version of :func:`neighbor_pairs` (same test, same order).

    Kept for users who check the cell list on their own data; the test suite checks against its
    own plain reference.

    Args:
        positions: (E, N, 2) float positions.
        comm_range: the disk radius.

    Returns:
        (env, i, j): three (P,) int64 arrays, sorted by (env, i, j), ``i < j``.
    """
    pos = _check_positions(positions)
    if not np.all(np.isfinite(pos)):
        raise SwarmsearchError("positions contain NaN or infinite coordinates")
    r = float(comm_range)
    if not r > 0.0:
        return _empty()
    d = pos[:, :, None, :] - pos[:, None, :, :]
    near = within(d[..., 0], d[..., 1], r * r)
    near &= np.triu(np.ones(near.shape[1:], dtype=bool), k=1)
    e, i, j = np.nonzero(near)
    return e.astype(np.int64), i.astype(np.int64), j.astype(np.int64)
