"""Team strategy: bias the chaotic heading away from ground the robot knows is covered.

The oscillator still drives the heading; this adds a turn rate to the heading offset phi (the same
channel the environment's actions use). Each robot probes its own coverage map — its footprints,
merged over its communication component when ``[comms] share_coverage`` is on — at three points a
``lookahead`` ahead: straight on and ``± angle``. When the cell straight ahead is already covered and
one side is not, the robot turns toward the uncovered side at ``gain`` rad/s::

    turn = gain · (u_left − u_right) · (1 − u_ahead),     u = 1 for an uncovered free cell

Walls, obstacles and cells outside the grid count as covered, so the bias also turns robots along
walls instead of into them. When everything around is covered (or nothing is), the chaotic heading
alone decides.
"""

from __future__ import annotations

import numpy as np

from ..world.coverage import CoverageGrid

__all__ = ["coverage_bias_turn"]


def coverage_bias_turn(grid: CoverageGrid, robot_map: np.ndarray, positions: np.ndarray, headings: np.ndarray,
                       gain: np.ndarray, lookahead: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Turn rates toward uncovered ground.

    Args:
        grid: the coverage grid.
        robot_map: ``(E, N, n_cells)`` bool, what each robot knows is covered.
        positions: ``(E, N, 2)``.
        headings: ``(E, N)`` current headings [rad].
        gain: ``(N,)`` turn rate [rad/s] (0: no bias for that robot).
        lookahead: ``(N,)`` probe distance [m].
        angle: ``(N,)`` probe half-angle [rad].

    Returns:
        ``(E, N)`` turn rates [rad/s].
    """
    E, N = headings.shape
    env = np.arange(E)[:, None]
    robot = np.arange(N)[None, :]
    uncovered = []
    for side in (1.0, 0.0, -1.0):
        th = headings + side * angle
        probe = positions + lookahead[:, None] * np.stack([np.cos(th), np.sin(th)], axis=-1)
        ij = np.floor((probe - grid.origin) / grid.cell_size).astype(np.int64)
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < grid.nx) & (ij[..., 1] >= 0) & (ij[..., 1] < grid.ny)
        flat = np.where(inside, ij[..., 1] * grid.nx + ij[..., 0], 0)
        uncovered.append(inside & grid.free_mask[flat] & ~robot_map[env, robot, flat])
    left, ahead, right = (u.astype(float) for u in uncovered)
    return gain * (left - right) * (1.0 - ahead)
