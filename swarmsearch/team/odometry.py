"""Odometry drift: the position estimate that position-using planners steer by.

A robot group with ``[[robots]] odometry_noise = s`` (m per metre travelled, default 0) knows its
position only by dead reckoning: its estimate is its true position plus an error ``e`` that random-walks
with the distance travelled,

    e_0 = 0,    e_{k+1} = e_k + s * sqrt(delta_k) * z_k,

``delta_k`` the distance the robot moved in step ``k`` [m] and ``z_k`` two standard normals (one per axis),
so that after ``L`` metres each axis of the error is normal with standard deviation ``s * sqrt(L)``
(whatever the step). The draws come from a stream of their own (child 7 of each env's seed sequence,
:func:`swarmsearch.sim.seeds.odometry_streams`): ``E * N * 2`` per step (env by env, robot by robot, x
then y), drawn only when some robot's ``odometry_noise`` is above 0, so that no other stream moves and
a run without drift draws nothing.

The planners that read a position (``lawnmower``, ``cyclic``, ``chaotic_tour``) and the team strategies
(``[[robots]] strategy``) get the estimate; the robot moves on its true path, and coverage, detection,
walls and the radio use the true position. A planner that reads no position (a chaotic oscillator,
``random_walk``, ``levy``, ``billiard``) runs bit for bit the same with or without drift.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Odometry"]


class Odometry:
    """The odometry errors of a team (batch axis E).

    Args:
        noise: ``(N,)`` each robot's ``odometry_noise`` [m per m].
        rng: the odometry stream: a ``numpy.random.Generator`` (one for the batch) or an
            :class:`~swarmsearch.team.streams.EnvStreams` (one per env); drawn only where some noise > 0.
        n_envs: E.

    Attributes:
        noise: ``(N,)``; on: whether some robot drifts; error: ``(E, N, 2)`` the estimates' errors [m].
    """

    def __init__(self, noise: np.ndarray, rng, n_envs: int) -> None:
        self.noise = np.asarray(noise, dtype=float)
        self.on = bool((self.noise > 0.0).any())
        self.rng = rng
        self.error = np.zeros((n_envs, len(self.noise), 2))
        self._travelled = np.zeros((n_envs, len(self.noise)))

    def update(self, path_length: np.ndarray) -> None:
        """Grow the errors by the distance travelled since the last update (``path_length`` ``(E, N)``
        the total distances [m]); nothing is drawn when no robot drifts."""
        if not self.on:
            return
        delta = np.maximum(path_length - self._travelled, 0.0)
        self._travelled = np.array(path_length, dtype=float)
        z = self.rng.standard_normal(self.error.shape)
        z *= (self.noise[None, :] * np.sqrt(delta))[..., None]
        self.error += z

    def estimate(self, positions: np.ndarray) -> np.ndarray:
        """The estimates of ``positions`` ``(E, N, 2)``: a new array ``positions + error``, or ``positions``
        itself when no robot drifts."""
        if not self.on:
            return positions
        return positions + self.error

    def take_rows(self, idx: np.ndarray, other: "Odometry") -> None:
        """Make envs ``idx`` of this team's errors, distances and streams those of ``other`` (same order)."""
        self.error[idx] = other.error
        self._travelled[idx] = other._travelled
        if self.on and hasattr(self.rng, "items"):
            for j, e in enumerate(idx):
                self.rng.items[e] = other.rng.items[j]
