"""The team strategies' turn rules, compiled (see :mod:`swarmsearch.team.strategies`).

Each kernel adds a turn rate [rad/s] to ``out`` ``(E, N)`` for the robots whose gain is not 0; the
caller adds ``out`` to the heading offset phi of the step, as it does with the coverage bias. Nothing
here touches an oscillator.

* :func:`dispersion_add` — away from the robots in radio range, over the radio's pairs (no N x N work);
* :func:`territory_add` — into the robot's Voronoi cell among the team positions it knows, which it
  updates first from the robots of its radio component;
* :func:`frontier_add` — toward the nearest uncovered free cell of its coverage map within a radius and
  in sight, when its coverage probes see none (the target cell is kept until it is covered);
* :func:`sweep_add` — the coverage-bias rule on *unsearched* ground first: a probe counts only where no
  covered cell lies within a search radius of it (:func:`probe_unsearched`), so that sweeps lie a search
  radius apart; where none of its probes sees such ground, the rule on uncovered cells fills the gaps.

Turning toward a bearing ``b`` from a heading ``theta`` uses :func:`toward`: ``sin(b - theta)`` while
the bearing is ahead, the full rate (``+-1``) while it is behind. The probes and the turn of the territory
and sweep rules are the three-probe turn (:mod:`swarmsearch.team.probes`); grid cells, centres and search
radii are :mod:`swarmsearch.world.cells` and :mod:`swarmsearch.world.disk`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..world.cells import cell_centre, cell_coord, cell_flat, flat_centre
from ..world.disk import dist2, within
from ..world.mirror import _hits
from .probes import PROBES, probe_point, probe_turn
from .steering_kernels import coverage_bias_one, probe_uncovered

__all__ = ["dispersion_add", "frontier_add", "probe_unsearched", "sweep_add", "territory_add", "toward"]


@njit(cache=True, error_model="numpy", inline="always")
def toward(bearing: float, heading: float) -> float:
    """Turn factor in [-1, 1] from ``heading`` toward ``bearing`` [rad]: ``sin(d)`` for ``|d| <= pi/2``,
    ``sign(sin d)`` beyond (``+1`` exactly behind), ``d = bearing - heading``."""
    d = bearing - heading
    s, c = math.sin(d), math.cos(d)
    if c >= 0.0:
        return s
    return 1.0 if s >= 0.0 else -1.0


@njit(cache=True, error_model="numpy", inline="always")
def _push_one(push: np.ndarray, e: int, n: int, dx: float, dy: float, comm_range: float) -> None:
    """Add ``(1 - d / range)_+ (dx, dy) / d`` to ``push[e, n]``, ``d = |(dx, dy)|`` (nothing for ``d = 0``)."""
    d = math.hypot(dx, dy)
    if d > 0.0:
        w = max(0.0, 1.0 - d / comm_range) / d
        push[e, n, 0] += w * dx
        push[e, n, 1] += w * dy


@njit(cache=True, error_model="numpy")
def dispersion_add(env: np.ndarray, i: np.ndarray, j: np.ndarray, positions: np.ndarray, reported: np.ndarray,
                   headings: np.ndarray, gain: np.ndarray, comm_range: float, push: np.ndarray, out: np.ndarray) -> None:
    """Add the dispersion turn to ``out``.

    Robot ``n`` sums the unit vectors from each neighbour's *reported* position to its own true one,
    weighted ``1 - d / range`` (``d`` the distance between the two), into ``R``; its turn is
    ``gain min(1, |R|) toward(atan2 R, theta)``. With ``reported`` the positions themselves (no report
    noise) each pair is worked out once, for both robots.

    Args:
        env, i, j: ``(P,)`` the radio's pairs (robots within range, after drops), ``i != j``.
        positions: ``(E, N, 2)`` the true positions; reported: ``(E, N, 2)`` the positions the robots
            report (:mod:`swarmsearch.team.reports`; may be ``positions`` itself); headings: ``(E, N)`` [rad].
        gain: ``(N,)`` [rad/s]; comm_range: the radio's range [m] (> 0).
        push: ``(E, N, 2)`` work array (overwritten).
        out: ``(E, N)`` turn rates, added to.
    """
    push[:] = 0.0
    noisy = reported is not positions
    for p in range(env.shape[0]):
        e, a, b = env[p], i[p], j[p]
        if gain[a] == 0.0 and gain[b] == 0.0:
            continue
        if not noisy:
            dx = positions[e, a, 0] - positions[e, b, 0]
            dy = positions[e, a, 1] - positions[e, b, 1]
            d = math.hypot(dx, dy)
            if not d > 0.0:
                continue
            w = max(0.0, 1.0 - d / comm_range) / d
            push[e, a, 0] += w * dx
            push[e, a, 1] += w * dy
            push[e, b, 0] -= w * dx
            push[e, b, 1] -= w * dy
            continue
        if gain[a] != 0.0:  # a's own true position against b's report
            _push_one(push, e, a, positions[e, a, 0] - reported[e, b, 0], positions[e, a, 1] - reported[e, b, 1],
                      comm_range)
        if gain[b] != 0.0:
            _push_one(push, e, b, positions[e, b, 0] - reported[e, a, 0], positions[e, b, 1] - reported[e, a, 1],
                      comm_range)
    for e in range(out.shape[0]):
        for n in range(out.shape[1]):
            if gain[n] == 0.0:
                continue
            rx, ry = push[e, n, 0], push[e, n, 1]
            m = math.hypot(rx, ry)
            if m > 0.0:
                out[e, n] += gain[n] * min(1.0, m) * toward(math.atan2(ry, rx), headings[e, n])


@njit(cache=True, error_model="numpy", inline="always")
def _mine(qx: float, qy: float, known: np.ndarray, e: int, n: int, px: float, py: float) -> bool:
    """Whether ``(qx, qy)`` is strictly closer to robot ``n`` (at ``(px, py)``) than to every other
    position it knows of (``known[e, n, m]``; NaN rows are unknown)."""
    d0 = dist2(qx - px, qy - py)
    for m in range(known.shape[2]):
        if m == n:
            continue
        d = dist2(qx - known[e, n, m, 0], qy - known[e, n, m, 1])
        if d <= d0:  # False for NaN
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _probe_mine(qx: float, qy: float, px: float, py: float, known: np.ndarray, e: int, n: int, free_mask: np.ndarray,
                ox: float, oy: float, cell_size: float, nx: int, ny: int) -> float:
    """1.0 where the probe ``(qx, qy)`` of robot ``n`` at ``(px, py)`` is in a free grid cell and in the
    robot's Voronoi cell."""
    flat = cell_flat(qx, qy, ox, oy, cell_size, nx, ny)
    if flat >= 0 and free_mask[flat] and _mine(qx, qy, known, e, n, px, py):
        return 1.0
    return 0.0


@njit(cache=True, error_model="numpy")
def territory_add(labels: np.ndarray, positions: np.ndarray, reported: np.ndarray, headings: np.ndarray, gain: np.ndarray,
                  lookahead: np.ndarray, angle: np.ndarray, known: np.ndarray, free_mask: np.ndarray, ox: float,
                  oy: float, cell_size: float, nx: int, ny: int, out: np.ndarray) -> None:
    """Update the known team positions and add the territory turn to ``out``.

    First each robot of a territory group learns the present *reported* position of every other robot of
    its radio component (``labels``; ``(0, 0)``: none) and its own true position. Then it probes its Voronoi cell at
    ``p + lookahead (cos t, sin t)``, ``t = theta + angle, theta, theta - angle``: a probe is *mine* (1)
    in a free grid cell closer to the robot than to any other position it knows; the turn is
    ``gain (u_left - u_right) (1 - u_ahead)``.

    Args:
        labels: ``(E, N)`` component labels of the last radio update, or ``(0, 0)`` for none.
        positions: ``(E, N, 2)`` the true positions; reported: ``(E, N, 2)`` the reported ones (may be
            ``positions`` itself); headings: ``(E, N)``.
        gain, lookahead, angle: ``(N,)``.
        known: ``(E, N, N, 2)`` robot ``n``'s last known position of robot ``m`` (updated in place).
        free_mask, ox, oy, cell_size, nx, ny: the coverage grid.
        out: ``(E, N)`` turn rates, added to.
    """
    E, N = headings.shape
    have = labels.shape[0] == E
    for e in range(E):
        for n in range(N):
            g = gain[n]
            if g == 0.0:
                continue
            known[e, n, n, 0] = positions[e, n, 0]
            known[e, n, n, 1] = positions[e, n, 1]
            if have:  # robot n's own row of ``known`` is all its probes read
                for m in range(N):
                    if m != n and labels[e, m] == labels[e, n]:
                        known[e, n, m, 0] = reported[e, m, 0]
                        known[e, n, m, 1] = reported[e, m, 1]
            px, py, th, L, a = positions[e, n, 0], positions[e, n, 1], headings[e, n], lookahead[n], angle[n]
            qx, qy = probe_point(px, py, th, L, a, 0)
            left = _probe_mine(qx, qy, px, py, known, e, n, free_mask, ox, oy, cell_size, nx, ny)
            qx, qy = probe_point(px, py, th, L, a, 1)
            ahead = _probe_mine(qx, qy, px, py, known, e, n, free_mask, ox, oy, cell_size, nx, ny)
            qx, qy = probe_point(px, py, th, L, a, 2)
            right = _probe_mine(qx, qy, px, py, known, e, n, free_mask, ox, oy, cell_size, nx, ny)
            out[e, n] += probe_turn(g, left, ahead, right)


@njit(cache=True, error_model="numpy", inline="always")
def probe_unsearched(qx: float, qy: float, radius: float, maps: np.ndarray, e: int, n: int, free_mask: np.ndarray,
                     ox: float, oy: float, cell_size: float, nx: int, ny: int) -> float:
    """1.0 where the point ``(qx, qy)`` lies in a free grid cell and no free cell whose centre is within
    ``radius`` of it is in robot ``n``'s map, else 0.0 (walls, obstacles and points off the grid: 0).

    Args:
        qx, qy: the probe [m]; radius: the search radius [m] (>= 0; 0: the probe's own cell only).
        maps: ``(E, N, n_cells)`` bool, the cells each robot knows are covered; e, n: the env and the robot.
        free_mask, ox, oy, cell_size, nx, ny: the grid (see
            :func:`~swarmsearch.team.steering_kernels.probe_uncovered`).
    """
    if probe_uncovered(qx, qy, maps, e, n, free_mask, ox, oy, cell_size, nx, ny) == 0.0:
        return 0.0
    x0 = max(0, int(cell_coord(qx - radius, ox, cell_size)))
    x1 = min(nx - 1, int(cell_coord(qx + radius, ox, cell_size)))
    y0 = max(0, int(cell_coord(qy - radius, oy, cell_size)))
    y1 = min(ny - 1, int(cell_coord(qy + radius, oy, cell_size)))
    r2 = radius * radius
    for iy in range(y0, y1 + 1):
        dy = cell_centre(iy, oy, cell_size) - qy
        for ix in range(x0, x1 + 1):
            dx = cell_centre(ix, ox, cell_size) - qx
            if within(dx, dy, r2):
                flat = iy * nx + ix
                if free_mask[flat] and maps[e, n, flat]:
                    return 0.0
    return 1.0


@njit(cache=True, error_model="numpy", inline="always")
def _visible(walls, px: float, py: float, qx: float, qy: float) -> bool:
    """Whether the segment ``p -> q`` crosses no wall (``walls``: the fields of
    :class:`~swarmsearch.world.mirror.PackedWalls` ``walls, wi, wf, cell_start, cell_walls``)."""
    if walls[0].shape[0] == 0:
        return True
    t, _ = _hits(walls[0], walls[1], walls[2], walls[3], walls[4], px, py, qx - px, qy - py, np.int64(-1))  # a literal -1 would compile _hits twice
    return not t <= 1.0


@njit(cache=True, error_model="numpy", inline="always")
def _nearest_uncovered(px: float, py: float, radius: float, clear: float, maps: np.ndarray, e: int, n: int,
                       free_mask: np.ndarray, ox: float, oy: float, cell_size: float, nx: int, ny: int, walls) -> int:
    """Flat index of the free cell not in robot ``n``'s map whose centre is nearest ``(px, py)``, within
    ``radius`` and in sight (no wall between), or -1; searched ring by ring (Chebyshev) outward from the
    robot's cell. With ``clear > 0`` only cells whose centre is unsearched (:func:`probe_unsearched`: no
    covered cell within ``clear``) count."""
    cx = int(cell_coord(px, ox, cell_size))
    cy = int(cell_coord(py, oy, cell_size))
    rings = int(math.ceil(radius / cell_size)) + 1
    best, best_d2 = -1, radius * radius
    for k in range(rings + 1):
        lo = (k - 1.0) * cell_size  # every centre of ring k is at least this far from the robot
        if lo > 0.0 and lo * lo > best_d2:
            break
        for iy in range(cy - k, cy + k + 1):
            if iy < 0 or iy >= ny:
                continue
            edge = iy == cy - k or iy == cy + k
            step = 1 if edge else 2 * k
            ix = cx - k
            while ix <= cx + k:
                if 0 <= ix < nx:
                    flat = iy * nx + ix
                    if free_mask[flat] and not maps[e, n, flat]:
                        qx = cell_centre(ix, ox, cell_size)
                        qy = cell_centre(iy, oy, cell_size)
                        d2 = dist2(qx - px, qy - py)
                        if d2 <= best_d2 and (clear <= 0.0 or probe_unsearched(
                                qx, qy, clear, maps, e, n, free_mask, ox, oy, cell_size, nx, ny) > 0.0) and \
                                _visible(walls, px, py, qx, qy):
                            best, best_d2 = flat, d2
                ix += step
    return best


@njit(cache=True, error_model="numpy")
def frontier_add(positions: np.ndarray, headings: np.ndarray, gain: np.ndarray, radius: np.ndarray,
                 lookahead: np.ndarray, angle: np.ndarray, retry: np.ndarray, maps: np.ndarray,
                 free_mask: np.ndarray, ox: float, oy: float, cell_size: float, nx: int, ny: int,
                 walls, target: np.ndarray, wait: np.ndarray, out: np.ndarray) -> None:
    """Add the frontier turn to ``out``.

    A robot whose three coverage probes (those of :func:`~swarmsearch.team.steering_kernels.coverage_bias_one`)
    all see covered ground heads for ``target[e, n]``, the nearest uncovered free cell of its map within
    ``radius`` and in sight (found again once that cell is covered, out of reach or out of sight): its turn is
    ``gain toward(bearing of the cell's centre, theta)``. A search that finds nothing is not repeated for
    ``retry[n]`` steps.

    Args:
        positions: ``(E, N, 2)``; headings: ``(E, N)``.
        gain, radius, lookahead, angle: ``(N,)``; retry: ``(N,)`` int steps.
        maps: ``(E, N, n_cells)`` bool, the robots' coverage maps.
        free_mask, ox, oy, cell_size, nx, ny: the grid.
        walls: ``(walls, wi, wf, cell_start, cell_walls)`` of :class:`~swarmsearch.world.mirror.PackedWalls`.
        target: ``(E, N)`` int64, the cell headed for (-1: none), updated in place.
        wait: ``(E, N)`` int64, steps left before a failed search is tried again, updated in place.
        out: ``(E, N)`` turn rates, added to.
    """
    E, N = headings.shape
    for e in range(E):
        for n in range(N):
            g = gain[n]
            if g == 0.0:
                continue
            px, py, th = positions[e, n, 0], positions[e, n, 1], headings[e, n]
            seen = 0.0
            for k in range(PROBES):
                qx, qy = probe_point(px, py, th, lookahead[n], angle[n], k)
                seen += probe_uncovered(qx, qy, maps, e, n, free_mask, ox, oy, cell_size, nx, ny)
            if seen > 0.0:  # the coverage bias (or the chaotic heading) has uncovered ground at hand
                target[e, n] = -1
                continue
            c = target[e, n]
            r = radius[n]
            if c >= 0:
                qx, qy = flat_centre(c, ox, oy, cell_size, nx)
                if maps[e, n, c] or dist2(qx - px, qy - py) > r * r or not _visible(walls, px, py, qx, qy):
                    c = -1
            if c < 0:
                if wait[e, n] > 0:
                    wait[e, n] -= 1
                    target[e, n] = -1
                    continue
                c = _nearest_uncovered(px, py, r, 0.0, maps, e, n, free_mask, ox, oy, cell_size, nx, ny, walls)
                if c < 0:
                    wait[e, n] = retry[n]
            target[e, n] = c
            if c < 0:
                continue
            qx, qy = flat_centre(c, ox, oy, cell_size, nx)
            out[e, n] += g * toward(math.atan2(qy - py, qx - px), th)


@njit(cache=True, error_model="numpy")
def sweep_add(positions: np.ndarray, headings: np.ndarray, gain: np.ndarray, radius: np.ndarray, reach: np.ndarray,
              lookahead: np.ndarray, angle: np.ndarray, far: np.ndarray, retry: np.ndarray, maps: np.ndarray,
              free_mask: np.ndarray, ox: float, oy: float, cell_size: float, nx: int, ny: int, walls,
              target: np.ndarray, wait: np.ndarray, out: np.ndarray) -> None:
    """Add the sweep turn to ``out``.

    Robot ``n`` probes its coverage map at ``p + reach (cos t, sin t)``, ``t = theta + angle, theta,
    theta - angle``. Where any of these probes is *unsearched* (:func:`probe_unsearched` with ``radius[n]``:
    no covered cell within the radius) the turn is ``gain (u_left - u_right) (1 - u_ahead)`` on those values.
    Where none is, the robot heads for ``target[e, n]``, the nearest cell of its map within ``far`` and in
    sight whose centre is unsearched (found again once it is searched, out of reach or out of sight; a
    search that finds nothing waits ``retry[n]`` steps), at ``gain toward(bearing)``. Where there is none
    either, the first rule on *uncovered* cells at ``lookahead``, the coverage bias's probes
    (:func:`~swarmsearch.team.steering_kernels.probe_uncovered`), fills the gaps between the sweeps.
    ``reach`` must exceed ``radius`` by more than half a cell's diagonal, else the robot's own trail counts
    as searched ground ahead.

    Args:
        positions: ``(E, N, 2)``; headings: ``(E, N)`` [rad].
        gain: ``(N,)`` [rad/s] (0: off); radius: ``(N,)`` the search radius [m]; reach: ``(N,)`` the distance
            of the unsearched probes [m]; lookahead, angle: ``(N,)`` the coverage probes' ``bias_lookahead``
            [m] and the half-angle of both sets of probes, ``bias_angle`` [rad]; far: ``(N,)`` how far
            unsearched ground is looked for [m]; retry: ``(N,)`` int steps.
        maps: ``(E, N, n_cells)`` bool, the robots' coverage maps.
        free_mask, ox, oy, cell_size, nx, ny: the grid.
        walls: ``(walls, wi, wf, cell_start, cell_walls)`` of :class:`~swarmsearch.world.mirror.PackedWalls`.
        target: ``(E, N)`` int64, the unsearched cell headed for (-1: none), updated in place.
        wait: ``(E, N)`` int64, steps left before a failed search is tried again, updated in place.
        out: ``(E, N)`` turn rates, added to.
    """
    E, N = headings.shape
    u = np.empty(PROBES)
    for e in range(E):
        for n in range(N):
            g = gain[n]
            if g == 0.0:
                continue
            px, py, th, a, r = positions[e, n, 0], positions[e, n, 1], headings[e, n], angle[n], radius[n]
            for k in range(PROBES):
                qx, qy = probe_point(px, py, th, reach[n], a, k)
                u[k] = probe_unsearched(qx, qy, r, maps, e, n, free_mask, ox, oy, cell_size, nx, ny)
            if u[0] + u[1] + u[2] > 0.0:
                target[e, n] = -1
                out[e, n] += probe_turn(g, u[0], u[1], u[2])
                continue
            c = target[e, n]
            if c >= 0:
                qx, qy = flat_centre(c, ox, oy, cell_size, nx)
                if dist2(qx - px, qy - py) > far[n] * far[n] or \
                        probe_unsearched(qx, qy, r, maps, e, n, free_mask, ox, oy, cell_size, nx, ny) == 0.0 or \
                        not _visible(walls, px, py, qx, qy):
                    c = -1
            if c < 0 and wait[e, n] > 0:
                wait[e, n] -= 1
            elif c < 0:
                c = _nearest_uncovered(px, py, far[n], r, maps, e, n, free_mask, ox, oy, cell_size, nx, ny, walls)
                if c < 0:
                    wait[e, n] = retry[n]
            target[e, n] = c
            if c >= 0:
                qx, qy = flat_centre(c, ox, oy, cell_size, nx)
                out[e, n] += g * toward(math.atan2(qy - py, qx - px), th)
                continue
            # no unsearched ground in view or in reach: fill the gaps cell by cell (the coverage bias)
            out[e, n] += coverage_bias_one(px, py, th, g, lookahead[n], a, maps, e, n, free_mask, ox, oy, cell_size,
                                           nx, ny)
