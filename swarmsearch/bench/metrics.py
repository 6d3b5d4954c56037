"""Metrics of one benchmark run.

Definitions (M free coverage cells, ``v_c`` the visit count of free cell c, ``C(t)`` the covered
fraction):

* ``t50``, ``t90``, ``t99``: the first sampled time with ``C(t) >= 0.5, 0.9, 0.99`` (NaN if never);
* ``redundancy``: mean visits per covered cell ``Σ v_c / #{c: covered}``; ``redundancy_90`` (a column of
  the job, :func:`swarmsearch.bench.jobs.measure`) is the same at the first step with ``C(t) >= 0.9``,
  so that teams are compared at equal coverage (Koopman's random search: ``ln 10 / 0.9 = 2.56``);
* ``uniformity``: ``1 − G`` with ``G`` the Gini coefficient of the visit counts over all free cells
  (unvisited cells count as 0): 1 when every cell is visited equally often, 0 when one cell takes
  every visit;
* ``entropy_rate``: the robots' positions are coarse-grained on a square grid of coarse cells
  (side 4 × sensor radius, two footprint widths). Each robot's cell sequence is reduced to its
  *distinct* successive cells ``s_0, s_1, ...`` (repeats dropped). With transitions counted over
  every robot, the entropy rate is the conditional entropy of the next cell given the current cell
  and the one before, ``h = −Σ p(a, b, c) log2 p(c | a, b)`` bits per transition (a second-order
  Markov estimate: it is 0 for a path that always leaves a cell the same way it was entered, small
  for straight tracks and high for a diffusive random walk);
* reference times: with the rate ``R = Σ_n 2 r_n v_n`` (W = 2 r), Koopman's random search
  ``1 − exp(−R t / A)`` reaches 90 % at ``t = A ln 10 / R`` and the sweep ``min(1, R t / A)`` at
  ``t = 0.9 A / R``; A is the free area.
"""

from __future__ import annotations

import numpy as np

__all__ = ["threshold_time", "uniformity", "redundancy", "coarse_cells", "entropy_rate",
           "reference_rate", "koopman_time", "sweep_time"]


def threshold_time(t: np.ndarray, curve: np.ndarray, level: float) -> float:
    """First time at which ``curve >= level``.

    Args:
        t: ``(T,)`` sample times.
        curve: ``(T,)`` values (non-decreasing for coverage).
        level: threshold.

    Returns:
        The time, or NaN when the level is never reached.
    """
    hit = np.nonzero(np.asarray(curve) >= level - 1e-12)[0]
    return float(np.asarray(t)[hit[0]]) if hit.size else float("nan")


def uniformity(visits: np.ndarray) -> float:
    """``1 − Gini`` of visit counts ``(M,)`` over the free cells (1: perfectly even)."""
    v = np.sort(np.asarray(visits, dtype=float).ravel())
    n, total = v.size, v.sum()
    if n == 0 or total <= 0:
        return 0.0
    gini = (2.0 * np.sum(np.arange(1, n + 1) * v) / (n * total)) - (n + 1.0) / n
    return float(1.0 - gini)


def redundancy(visits: np.ndarray, covered: np.ndarray) -> float:
    """Mean visits per covered cell; ``visits`` and ``covered`` ``(M,)`` over the free cells."""
    c = np.asarray(covered, dtype=bool)
    return float(np.asarray(visits)[c].sum() / c.sum()) if c.any() else 0.0


def coarse_cells(positions: np.ndarray, bounds: tuple[float, float, float, float], size: float) -> np.ndarray:
    """Coarse cell index of each position.

    Args:
        positions: ``(..., 2)``.
        bounds: window ``(xmin, ymin, xmax, ymax)``.
        size: coarse cell side [m].

    Returns:
        ``(...)`` int64 flat cell indices (cells beyond the window clipped to its edge).
    """
    x0, y0, x1, y1 = bounds
    nx = max(1, int(np.ceil((x1 - x0) / size - 1e-9)))
    ny = max(1, int(np.ceil((y1 - y0) / size - 1e-9)))
    ix = np.clip(np.floor((positions[..., 0] - x0) / size), 0, nx - 1).astype(np.int64)
    iy = np.clip(np.floor((positions[..., 1] - y0) / size), 0, ny - 1).astype(np.int64)
    return iy * nx + ix


def entropy_rate(cells: np.ndarray) -> float:
    """Second-order conditional entropy of the distinct-cell sequences, bits per transition.

    Args:
        cells: ``(T, N)`` coarse cell index of each of N robots at T successive steps.

    Returns:
        ``H(s_{k+1} | s_{k-1}, s_k)`` pooled over the robots; NaN when no robot made two moves.
    """
    cells = np.asarray(cells, dtype=np.int64)
    triples = []
    for n in range(cells.shape[1]):  # N sequences of different lengths once repeats are dropped
        s = cells[:, n]
        s = s[np.concatenate([[True], s[1:] != s[:-1]])]
        if s.size >= 3:
            triples.append(np.stack([s[:-2], s[1:-1], s[2:]], axis=1))
    if not triples:
        return float("nan")
    tri = np.concatenate(triples)
    _, ctx_idx = np.unique(tri[:, :2], axis=0, return_inverse=True)
    _, tri_idx = np.unique(tri, axis=0, return_inverse=True)
    ctx_idx, tri_idx = ctx_idx.ravel(), tri_idx.ravel()
    n_tri = np.bincount(tri_idx)
    n_ctx = np.bincount(ctx_idx)
    # context of each distinct triple
    first = np.zeros(n_tri.size, dtype=np.int64)
    first[tri_idx] = ctx_idx
    p = n_tri / n_tri.sum()
    return float(max(0.0, -np.sum(p * np.log2(n_tri / n_ctx[first]))))


def reference_rate(sensor_radius: np.ndarray, speed: np.ndarray) -> float:
    """Search rate ``R = Σ_n 2 r_n v_n`` [m²/s] of a team; ``(N,)`` arrays."""
    return float(np.sum(2.0 * np.asarray(sensor_radius) * np.asarray(speed)))


def koopman_time(level: float, rate: float, area: float) -> float:
    """Time for Koopman's curve ``1 − exp(−R t / A)`` to reach ``level`` (``inf`` for a team that
    does not move, ``R = 0``)."""
    return float(-np.log1p(-level) * area / rate) if rate > 0 else float("inf")


def sweep_time(level: float, rate: float, area: float) -> float:
    """Time for the sweep ``min(1, R t / A)`` to reach ``level`` (``inf`` when ``R = 0``)."""
    return float(level * area / rate) if rate > 0 else float("inf")
