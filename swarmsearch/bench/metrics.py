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
  *distinct* successive cells ``s_0, s_1, ...`` (repeats dropped), and so to its moves
  ``m_k = s_k − s_{k−1}`` (a step ``(dx, dy)`` in coarse cells). The entropy rate is the conditional
  entropy of the next move given the last move and the walls around the robot,
  ``h = H(m_{k+1} | m_k, w(s_k))`` bits per transition, ``w(c)`` the 4-bit pattern of which of cell c's
  four neighbours are closed (beyond the window or without free ground). It is the entropy of the
  next cell given the last two, ``H(s_{k+1} | s_{k−1}, s_k)`` (a second-order Markov estimate: 0 for
  a path that always leaves a cell the same way it was entered, small for straight tracks, 2 bits
  for a 4-neighbour random walk), *pooled over the positions*: the rule is taken to depend on where
  the robot is only through the walls at hand. Counted over every robot's transitions, with the
  Miller–Madow correction ``+ (m_joint − m_context) / (2 n ln 2)`` (``m``: the observed bins, n the
  transitions). Why pooled: a bench run has 2,000–6,000 transitions and the position-aware estimate
  :func:`positional_entropy_rate` needs one context per (cell, entry) — 1,600 in the open square —
  so most contexts are seen once or twice and its plug-in value is biased far low (on second-order
  Markov chains of known rate it returns 40–70 % of the true rate at those sample sizes; the pooled
  estimate is within 0.03 bits, ``tests/test_metrics_entropy.py``). For a rule that does depend on
  position the pooled value is an upper bound of the position-aware one (conditioning on less);
  measured on 10–40 pooled runs of the open square, the gap is 0.01–0.17 bits; among obstacles smaller
  than a coarse cell it grows for a rule tied to the place (a lawnmower in the cluttered yard: 1.09
  pooled against 0.32 position-aware);
* reference times: with the rate ``R = Σ_n 2 r_n v_n`` (W = 2 r), Koopman's random search
  ``1 − exp(−R t / A)`` reaches 90 % at ``t = A ln 10 / R`` and the sweep ``min(1, R t / A)`` at
  ``t = 0.9 A / R``; A is the free area.
"""

from __future__ import annotations

import numpy as np

__all__ = ["threshold_time", "uniformity", "redundancy", "coarse_shape", "coarse_cells", "coarse_closed",
           "entropy_rate", "positional_entropy_rate", "reference_rate", "koopman_time", "sweep_time",
           "moving_reference_rate", "mean_relative_speed", "koopman_find_time"]

_LN2 = float(np.log(2.0))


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


def coarse_shape(bounds: tuple[float, float, float, float], size: float) -> tuple[int, int]:
    """``(ny, nx)`` of the coarse grid of side ``size`` over the window ``bounds`` (see :func:`coarse_cells`)."""
    x0, y0, x1, y1 = bounds
    return (max(1, int(np.ceil((y1 - y0) / size - 1e-9))), max(1, int(np.ceil((x1 - x0) / size - 1e-9))))


def coarse_cells(positions: np.ndarray, bounds: tuple[float, float, float, float], size: float) -> np.ndarray:
    """Coarse cell index of each position.

    Args:
        positions: ``(..., 2)``.
        bounds: window ``(xmin, ymin, xmax, ymax)``.
        size: coarse cell side [m].

    Returns:
        ``(...)`` int64 flat cell indices ``iy * nx + ix`` (cells beyond the window clipped to its edge).
    """
    x0, y0, _, _ = bounds
    ny, nx = coarse_shape(bounds, size)
    ix = np.clip(np.floor((positions[..., 0] - x0) / size), 0, nx - 1).astype(np.int64)
    iy = np.clip(np.floor((positions[..., 1] - y0) / size), 0, ny - 1).astype(np.int64)
    return iy * nx + ix


def coarse_closed(centres: np.ndarray, free_mask: np.ndarray, bounds: tuple[float, float, float, float],
                  size: float) -> np.ndarray:
    """Which coarse cells have no free ground: ``(ny * nx,)`` bool, True where no free fine cell's centre
    lies in the coarse cell.

    Args:
        centres: ``(M, 2)`` the fine (coverage) cells' centres; free_mask: ``(M,)`` bool.
        bounds, size: the coarse grid (:func:`coarse_cells`).
    """
    ny, nx = coarse_shape(bounds, size)
    c = coarse_cells(np.asarray(centres, dtype=float)[np.asarray(free_mask, dtype=bool)], bounds, size)
    return np.bincount(c, minlength=ny * nx) == 0


def _distinct(cells: np.ndarray) -> list[np.ndarray]:
    """Each robot's sequence of distinct successive cells (repeats dropped); ``cells`` ``(T, N)``."""
    out = []
    for n in range(cells.shape[1]):  # N sequences of different lengths once repeats are dropped
        s = cells[:, n]
        out.append(s[np.concatenate([[True], s[1:] != s[:-1]])])
    return out


def _conditional_entropy(ctx: np.ndarray, nxt: np.ndarray, miller_madow: bool) -> float:
    """``H(next | context)`` [bits] of paired rows ``(n, a)`` and ``(n, b)`` (plug-in, optionally Miller–Madow)."""
    joint = np.concatenate([ctx, nxt], axis=1)
    _, n_joint = np.unique(joint, axis=0, return_counts=True)
    _, n_ctx = np.unique(ctx, axis=0, return_counts=True)
    n = float(joint.shape[0])

    def h(c: np.ndarray) -> float:
        p = c / n
        return float(-np.sum(p * np.log2(p)))

    value = h(n_joint) - h(n_ctx)
    if miller_madow:
        value += (n_joint.size - n_ctx.size) / (2.0 * n * _LN2)
    return max(0.0, value)


def entropy_rate(cells: np.ndarray, shape: tuple[int, int], closed: np.ndarray | None = None) -> float:
    """Entropy rate of the robots' coarse moves, bits per transition (the module docstring's ``entropy_rate``).

    Args:
        cells: ``(T, N)`` coarse cell index (:func:`coarse_cells`) of each of N robots at T successive steps.
        shape: ``(ny, nx)`` of the coarse grid (:func:`coarse_shape`).
        closed: ``(ny * nx,)`` bool, the coarse cells without free ground (:func:`coarse_closed`); ``None``:
            only the window's edge closes.

    Returns:
        ``H(m_{k+1} | m_k, w(s_k))`` pooled over the robots and positions, Miller–Madow corrected; NaN
        when no robot made two moves.
    """
    ny, nx = int(shape[0]), int(shape[1])
    cells = np.asarray(cells, dtype=np.int64)
    shut = np.zeros(ny * nx, dtype=bool) if closed is None else np.asarray(closed, dtype=bool)
    if shut.shape != (ny * nx,):
        raise ValueError(f"closed: expected {ny * nx} coarse cells, got {shut.shape}")
    # the walls pattern of each cell: bit 0..3 for the neighbour at -x, +x, -y, +y closed
    iy, ix = np.divmod(np.arange(ny * nx), nx)
    pad = np.ones((ny + 2, nx + 2), dtype=bool)
    pad[1:-1, 1:-1] = shut.reshape(ny, nx)
    walls = (pad[iy + 1, ix].astype(np.int64) | (pad[iy + 1, ix + 2] << 1) | (pad[iy, ix + 1] << 2)
             | (pad[iy + 2, ix + 1] << 3))
    ctx, nxt = [], []
    for s in _distinct(cells):
        if s.size < 3:
            continue
        y, x = np.divmod(s, nx)
        dx, dy = np.diff(x), np.diff(y)
        ctx.append(np.stack([dx[:-1], dy[:-1], walls[s[1:-1]]], axis=1))
        nxt.append(np.stack([dx[1:], dy[1:]], axis=1))
    if not ctx:
        return float("nan")
    return _conditional_entropy(np.concatenate(ctx), np.concatenate(nxt), miller_madow=True)


def positional_entropy_rate(cells: np.ndarray) -> float:
    """The position-aware plug-in estimate ``H(s_{k+1} | s_{k-1}, s_k)`` of the distinct-cell sequences, bits
    per transition, with one context per pair of cells (no pooling, no correction).

    Kept to show its bias: it needs many transitions per (cell, entry) context and returns far less than
    the true rate on the few thousand transitions of a bench run (see :func:`entropy_rate`).

    Args:
        cells: ``(T, N)`` coarse cell index of each of N robots at T successive steps.

    Returns:
        The estimate pooled over the robots; NaN when no robot made two moves.
    """
    triples = [np.stack([s[:-2], s[1:-1], s[2:]], axis=1) for s in _distinct(np.asarray(cells, dtype=np.int64))
               if s.size >= 3]
    if not triples:
        return float("nan")
    tri = np.concatenate(triples)
    return _conditional_entropy(tri[:, :2], tri[:, 2:], miller_madow=False)


def reference_rate(sensor_radius: np.ndarray, speed: np.ndarray) -> float:
    """Search rate ``R = Σ_n 2 r_n v_n`` [m²/s] of a team; ``(N,)`` arrays."""
    return float(np.sum(2.0 * np.asarray(sensor_radius) * np.asarray(speed)))


def moving_reference_rate(sensor_radius: np.ndarray, relative_speed: np.ndarray) -> float:
    """Koopman's random-search rate for a moving target, ``R = Σ_n 2 r_n E|v_n − v_t|`` [m²/s]: the
    sweep width of each robot times its mean speed relative to the target; ``(N,)`` arrays. For a static
    target ``E|v_n − v_t| = v_n`` and this is :func:`reference_rate`."""
    return float(np.sum(2.0 * np.asarray(sensor_radius) * np.asarray(relative_speed)))


def mean_relative_speed(v: float, u: float) -> float:
    """``E|v_r − v_t|`` of a robot at speed ``v`` and a target at speed ``u`` whose headings are
    independent and uniform: ``(2 / π) (v + u) E(m)``, ``m = 4 u v / (u + v)²``, with ``E`` the complete
    elliptic integral of the second kind (``scipy.special.ellipe``, parameter ``m``)."""
    from scipy.special import ellipe

    if v + u == 0:
        return 0.0
    return float(2.0 / np.pi * (v + u) * ellipe(4.0 * u * v / (u + v) ** 2))


def koopman_find_time(rate: float, area: float) -> float:
    """Mean time to the first detection of one target under Koopman's random search, ``A / R``
    (the detections a Poisson process of rate ``R / A``; ``inf`` when ``R = 0``)."""
    return float(area / rate) if rate > 0 else float("inf")


def koopman_time(level: float, rate: float, area: float) -> float:
    """Time for Koopman's curve ``1 − exp(−R t / A)`` to reach ``level`` (``inf`` for a team that
    does not move, ``R = 0``)."""
    return float(-np.log1p(-level) * area / rate) if rate > 0 else float("inf")


def sweep_time(level: float, rate: float, area: float) -> float:
    """Time for the sweep ``min(1, R t / A)`` to reach ``level`` (``inf`` when ``R = 0``)."""
    return float(level * area / rate) if rate > 0 else float("inf")
