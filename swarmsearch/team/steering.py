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

The rule is compiled (:func:`swarmsearch.team.steering_kernels.coverage_bias_one`, robot by robot);
:func:`coverage_bias_turn` runs it over a batch.
"""

from __future__ import annotations

import numpy as np

from ..world.coverage import CoverageGrid
from .steering_kernels import coverage_bias_batch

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

    Raises:
        ValueError: ``robot_map`` is not ``(E, N, grid.n_cells)``.
    """
    headings = np.ascontiguousarray(headings, dtype=float)
    E, N = headings.shape
    if robot_map.shape != (E, N, grid.n_cells):
        raise ValueError(f"robot_map: shape {robot_map.shape}, expected {(E, N, grid.n_cells)}")
    per_robot = [np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (N,))) for v in (gain, lookahead, angle)]
    return coverage_bias_batch(np.ascontiguousarray(robot_map, dtype=bool),
                               np.ascontiguousarray(np.broadcast_to(positions, (E, N, 2)), dtype=float), headings,
                               *per_robot, np.ascontiguousarray(grid.free_mask, dtype=bool), float(grid.origin[0]),
                               float(grid.origin[1]), float(grid.cell_size), int(grid.nx), int(grid.ny))
