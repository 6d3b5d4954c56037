"""What a robot reports of its position to the team: its true position plus noise.

A robot group with ``[[robots]] report_noise = s`` (standard deviation [m], default 0) reports, every
step, ``p + s z`` with ``z`` two standard normals drawn anew (one per axis), from a stream of its own
(child 4 of each env's seed sequence, beside the initial-condition, noise, radio and sensing streams),
so that a run stays deterministic and no other stream moves. The reports are what the team knows of
its members' positions (:attr:`swarmsearch.sim.simulator.Simulator.reported_positions`): the dispersion
and territory strategies (:mod:`swarmsearch.team.strategies`) read their teammates' positions from them;
a robot knows its own position, and the radio links robots by their true distance. With every ``report_noise`` at 0 nothing is drawn and
the reports are the positions themselves (the same array).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PositionReports"]


class PositionReports:
    """The position reports of a team (batch axis E).

    Args:
        noise: ``(N,)`` each robot's ``report_noise`` [m].
        rng: the report stream: a ``numpy.random.Generator`` (one for the batch) or an
            :class:`~swarmsearch.team.streams.EnvStreams` (one per env); drawn only where some noise > 0.

    Attributes:
        noise: ``(N,)`` [m]; on: whether some robot's reports are noisy.
    """

    def __init__(self, noise: np.ndarray, rng) -> None:
        self.noise = np.asarray(noise, dtype=float)
        self.on = bool((self.noise > 0.0).any())
        self.rng = rng
        self._scale = self.noise[None, :, None]

    def report(self, positions: np.ndarray) -> np.ndarray:
        """The reports of ``positions`` ``(E, N, 2)``: a new ``(E, N, 2)`` array ``positions + noise z``
        (``z`` standard normal, drawn now: ``E * N * 2`` draws, env by env, robot by robot, x then y), or
        ``positions`` itself when no robot's reports are noisy."""
        if not self.on:
            return positions
        z = self.rng.standard_normal(positions.shape)
        z *= self._scale
        z += positions
        return z
