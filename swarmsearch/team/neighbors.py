"""Fixed-radius pair search by a cell list, vectorised over environments.

Every point is put in a square cell of side (at least) the search radius, so two points within
the radius lie in the same cell or in adjacent ones. Each point is then compared only with the
points of its own cell and of four of its eight neighbour cells (a half stencil, so that every
unordered pair is produced once). Time and memory are O(M log M + C), with M the number of points
and C the number of candidate pairs examined, which is a bounded multiple of the pairs actually
within range; there is no M x M array.

Cells are addressed by sorting, not by a dense grid, so coordinates may be anywhere (negative,
unbounded, far apart) and empty space costs nothing.
"""

from __future__ import annotations

import numpy as np

from ..errors import SwarmsearchError

__all__ = ["neighbor_pairs", "brute_force_pairs"]

# Largest number of candidate pairs examined at once; bounds the scratch memory of one chunk.
_CHUNK = 1 << 21

# Half stencil of neighbour cells (dx, dy); (0, 0) is the point's own cell.
_STENCIL = ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1))


def _check_positions(positions: np.ndarray) -> np.ndarray:
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 2:
        raise SwarmsearchError(f"positions must have shape (E, N, 2), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise SwarmsearchError("positions contain NaN or infinite coordinates")
    return pos


def _empty() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = np.zeros(0, dtype=np.int64)
    return z, z.copy(), z.copy()


def _rank(values: np.ndarray, table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of each value in the sorted unique ``table`` and whether it is there at all."""
    idx = np.searchsorted(table, values)
    safe = np.minimum(idx, max(len(table) - 1, 0))
    found = (idx < len(table)) & (table[safe] == values)
    return safe, found


def _cell_side(pos: np.ndarray, comm_range: float) -> float:
    """A cell side >= range with a margin that covers the rounding of ``x / side``.

    Rounding can move ``x / side`` by a few ulps of its magnitude, so two points exactly ``range``
    apart could land two cells apart. A relative margin proportional to ``max|x| / range`` ulps
    rules that out; the cell is also never finer than ``max|x| * 2**-50`` so that integer cell
    indices stay far inside int64. A larger cell is always correct (only less selective).
    """
    maxabs = float(np.max(np.abs(pos))) if pos.size else 0.0
    if not np.isfinite(comm_range):
        return np.inf
    rel = maxabs / comm_range
    side = comm_range * (1.0 + 1e-9 + 32.0 * np.finfo(np.float64).eps * rel)
    return max(side, maxabs * 2.0**-50)


#: Teams up to this size are paired by the dense O(E N^2) test, which is faster there.
BRUTE_FORCE_MAX_ROBOTS = 48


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
    r = float(comm_range)
    if np.isnan(r):
        raise SwarmsearchError("comm_range is NaN")
    n_envs, n_robots, _ = pos.shape
    if r <= 0.0 or n_robots < 2 or n_envs == 0:
        return _empty()
    if n_robots <= BRUTE_FORCE_MAX_ROBOTS:
        # small teams: the dense test is cheaper than building cells (same test, same order)
        return brute_force_pairs(pos, r)
    pts = pos.reshape(-1, 2)
    m = pts.shape[0]
    env = np.repeat(np.arange(n_envs, dtype=np.int64), n_robots)

    side = _cell_side(pos, r)
    if np.isinf(side):
        cx = np.zeros(m, dtype=np.int64)
        cy = np.zeros(m, dtype=np.int64)
    else:
        cx = np.floor(pts[:, 0] / side).astype(np.int64)
        cy = np.floor(pts[:, 1] / side).astype(np.int64)

    # Compress cell coordinates: x columns per env, then y rows, to small dense ranks.
    ux = np.unique(cx)
    uy = np.unique(cy)
    rx, _ = _rank(cx, ux)
    n_ux = len(ux)
    colkey = env * n_ux + rx
    ucol = np.unique(colkey)
    ry, _ = _rank(cy, uy)
    n_uy = len(uy)
    col, _ = _rank(colkey, ucol)
    key = col * n_uy + ry

    order = np.argsort(key, kind="stable")
    skey = key[order]
    ucell, cell_start, cell_count = np.unique(skey, return_index=True, return_counts=True)
    cell_start = cell_start.astype(np.int64)
    cell_count = cell_count.astype(np.int64)

    scx, scy, senv = cx[order], cy[order], env[order]
    starts = np.empty((len(_STENCIL), m), dtype=np.int64)
    counts = np.empty((len(_STENCIL), m), dtype=np.int64)
    own, _ = _rank(skey, ucell)
    arange_m = np.arange(m, dtype=np.int64)
    for s, (dx, dy) in enumerate(_STENCIL):
        if dx == 0 and dy == 0:
            starts[s] = arange_m + 1
            counts[s] = cell_start[own] + cell_count[own] - starts[s]
            continue
        rxn, okx = _rank(scx + dx, ux)
        ryn, oky = _rank(scy + dy, uy)
        coln, okc = _rank(senv * n_ux + rxn, ucol)
        celln, okk = _rank(coln * n_uy + ryn, ucell)
        ok = okx & oky & okc & okk
        starts[s] = np.where(ok, cell_start[celln], 0)
        counts[s] = np.where(ok, cell_count[celln], 0)

    starts = starts.ravel()
    counts = counts.ravel()
    src_all = np.tile(arange_m, len(_STENCIL))
    nz = counts > 0
    starts, counts, src_all = starts[nz], counts[nz], src_all[nz]

    r2 = r * r
    spts = pts[order]
    out_a: list[np.ndarray] = []
    out_b: list[np.ndarray] = []
    csum = np.cumsum(counts)
    lo = 0
    while lo < len(counts):
        base = csum[lo - 1] if lo > 0 else 0
        hi = int(np.searchsorted(csum, base + _CHUNK, side="right"))
        hi = max(hi, lo + 1)
        cnt = counts[lo:hi]
        total = int(cnt.sum())
        a = np.repeat(src_all[lo:hi], cnt)
        first = np.cumsum(cnt) - cnt
        b = np.repeat(starts[lo:hi] - first, cnt) + np.arange(total, dtype=np.int64)
        d = spts[a] - spts[b]
        keep = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= r2
        out_a.append(order[a[keep]])
        out_b.append(order[b[keep]])
        lo = hi
    if not out_a:
        return _empty()
    fa = np.concatenate(out_a)
    fb = np.concatenate(out_b)
    e = fa // n_robots
    ia = fa - e * n_robots
    ib = fb - e * n_robots
    i = np.minimum(ia, ib)
    j = np.maximum(ia, ib)
    srt = np.lexsort((j, i, e))
    return e[srt], i[srt], j[srt]


def brute_force_pairs(positions: np.ndarray, comm_range: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slow O(E N^2) reference of :func:`neighbor_pairs` (same test, same order); for checks only.

    Args:
        positions: (E, N, 2) float positions.
        comm_range: the disk radius.

    Returns:
        (env, i, j): three (P,) int64 arrays, sorted by (env, i, j), ``i < j``.
    """
    pos = _check_positions(positions)
    r = float(comm_range)
    if not r > 0.0:
        return _empty()
    d = pos[:, :, None, :] - pos[:, None, :, :]
    near = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] <= r * r
    near &= np.triu(np.ones(near.shape[1:], dtype=bool), k=1)
    e, i, j = np.nonzero(near)
    return e.astype(np.int64), i.astype(np.int64), j.astype(np.int64)
