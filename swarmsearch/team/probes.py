"""The three-probe turn, compiled: the one place of the law.

A robot at ``p`` with heading ``theta`` probes :data:`PROBES` points at a distance ``L``,
``p + L (cos t, sin t)`` for ``t = theta + (1 - k) angle``: ``k = 0`` left (``theta + angle``),
1 ahead (``theta``), 2 right (``theta - angle``) (:func:`probe_point`). Each probe reads 1 where it
sees what the rule looks for and 0 elsewhere; the robot turns at ``gain (u_left - u_right) (1 - u_ahead)``
(:func:`probe_turn`): toward the side that sees it, and not while it lies ahead.

The coverage bias (uncovered ground, :mod:`swarmsearch.team.steering_kernels`), the territory rule
(the robot's Voronoi cell) and the sweep (unsearched ground, :mod:`swarmsearch.team.strategy_kernels`)
turn by it; the frontier rule asks the coverage bias's three probes whether any sees uncovered ground.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["PROBES", "probe_point", "probe_turn"]

#: Probes of the rule: left, ahead, right.
PROBES = 3


@njit(cache=True, error_model="numpy", inline="always")
def probe_point(px: float, py: float, heading: float, distance: float, angle: float, k: int):
    """Probe ``k`` (0 left, 1 ahead, 2 right) of a robot at ``(px, py)`` [m] with heading ``heading``
    [rad]: ``p + distance (cos t, sin t)`` [m], ``t = heading + (1 - k) angle``."""
    t = heading + (1.0 - k) * angle
    return px + distance * math.cos(t), py + distance * math.sin(t)


@njit(cache=True, error_model="numpy", inline="always")
def probe_turn(gain: float, left: float, ahead: float, right: float) -> float:
    """Turn rate ``gain (left - right) (1 - ahead)`` [rad/s] from the three probes' readings (0 or 1)."""
    return gain * (left - right) * (1.0 - ahead)
