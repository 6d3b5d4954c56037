"""The coverage-bias turn rule, compiled, one robot at a time (see :mod:`swarmsearch.team.steering`).

A robot at ``p`` with heading ``theta`` probes its own coverage map at ``p + lookahead (cos t, sin t)``
for ``t = theta + angle`` (left), ``theta`` (ahead) and ``theta - angle`` (right). A probe is
*uncovered* (1) when it falls in a cell of the grid whose centre is free space and the robot does not
know it covered; walls, obstacles and points off the grid are covered (0). The turn rate is
``gain (u_left - u_right) (1 - u_ahead)`` (the three-probe turn, :mod:`swarmsearch.team.probes`).

:func:`coverage_bias_one` can be called from other compiled code (it reads robot ``n`` of env ``e``
of the ``(E, N, n_cells)`` maps in place); :func:`coverage_bias_batch` loops it over ``(E, N)`` robots,
skipping robots whose gain is 0.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..world.cells import cell_flat
from .probes import probe_point, probe_turn

__all__ = ["coverage_bias_batch", "coverage_bias_one", "probe_uncovered"]


@njit(cache=True, error_model="numpy", inline="always")
def probe_uncovered(qx: float, qy: float, maps: np.ndarray, e: int, n: int, free_mask: np.ndarray, ox: float,
                    oy: float, cell_size: float, nx: int, ny: int) -> float:
    """1.0 where the point ``(qx, qy)`` lies in a free grid cell not in robot ``n``'s map, else 0.0.

    Args:
        qx, qy: the probe [m].
        maps: ``(E, N, n_cells)`` bool, the cells each robot knows are covered.
        e, n: the env and the robot.
        free_mask: ``(n_cells,)`` bool, cells whose centre is free space.
        ox, oy: the grid's origin [m].
        cell_size: side of a cell [m].
        nx, ny: cells along x and y (flat index ``iy * nx + ix``).
    """
    flat = cell_flat(qx, qy, ox, oy, cell_size, nx, ny)
    if flat >= 0 and free_mask[flat] and not maps[e, n, flat]:
        return 1.0
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def coverage_bias_one(px: float, py: float, heading: float, gain: float, lookahead: float, angle: float,
                      maps: np.ndarray, e: int, n: int, free_mask: np.ndarray, ox: float, oy: float,
                      cell_size: float, nx: int, ny: int) -> float:
    """Turn rate [rad/s] of one robot toward uncovered ground.

    Args:
        px, py: the robot's position [m].
        heading: its heading theta [rad].
        gain: turn rate [rad/s]; 0 turns the bias off (nothing is probed).
        lookahead: probe distance [m].
        angle: probe half-angle [rad].
        maps: ``(E, N, n_cells)`` bool, the robots' coverage maps.
        e, n: the env and the robot whose map ``maps[e, n]`` is read.
        free_mask, ox, oy, cell_size, nx, ny: the grid (see :func:`probe_uncovered`).

    Returns:
        ``gain (u_left - u_right) (1 - u_ahead)``.
    """
    if gain == 0.0:
        return 0.0
    qx, qy = probe_point(px, py, heading, lookahead, angle, 0)
    left = probe_uncovered(qx, qy, maps, e, n, free_mask, ox, oy, cell_size, nx, ny)
    qx, qy = probe_point(px, py, heading, lookahead, angle, 1)
    ahead = probe_uncovered(qx, qy, maps, e, n, free_mask, ox, oy, cell_size, nx, ny)
    qx, qy = probe_point(px, py, heading, lookahead, angle, 2)
    right = probe_uncovered(qx, qy, maps, e, n, free_mask, ox, oy, cell_size, nx, ny)
    return probe_turn(gain, left, ahead, right)


@njit(cache=True, error_model="numpy")
def coverage_bias_batch(robot_map: np.ndarray, positions: np.ndarray, headings: np.ndarray, gain: np.ndarray,
                        lookahead: np.ndarray, angle: np.ndarray, free_mask: np.ndarray, ox: float, oy: float,
                        cell_size: float, nx: int, ny: int) -> np.ndarray:
    """:func:`coverage_bias_one` for every robot.

    Args:
        robot_map: ``(E, N, n_cells)`` bool, each robot's coverage map.
        positions: ``(E, N, 2)``.
        headings: ``(E, N)`` [rad].
        gain, lookahead, angle: ``(N,)``.
        free_mask, ox, oy, cell_size, nx, ny: the grid (see :func:`probe_uncovered`).

    Returns:
        ``(E, N)`` turn rates [rad/s].
    """
    n_env, n_rob = headings.shape
    out = np.empty((n_env, n_rob))
    for e in range(n_env):
        for n in range(n_rob):
            if gain[n] == 0.0:
                out[e, n] = 0.0
                continue
            out[e, n] = coverage_bias_one(positions[e, n, 0], positions[e, n, 1], headings[e, n], gain[n],
                                          lookahead[n], angle[n], robot_map, e, n, free_mask, ox, oy,
                                          cell_size, nx, ny)
    return out
