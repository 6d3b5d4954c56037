"""One random stream per env of a batch, behind the few ``numpy.random.Generator`` calls the team makes.

A simulator seeded with one seed per env (``Simulator(scenario, n_envs=E, seed=[s0, …])``) gives env
``e`` its own generators, so that env ``e`` of the batch runs exactly like a one-env simulator seeded
``s_e``. :class:`EnvStreams` holds the E generators of one purpose (controller noise, radio drops) and
draws an array whose first axis is the env axis row by row, each row from its env's generator — the
same numbers, in the same order, as the one-env simulator draws. Code that draws from "the rng" works
unchanged with either a plain generator (one stream for the batch) or an :class:`EnvStreams`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["EnvStreams"]


class EnvStreams:
    """E generators, one per env, drawing batch arrays row by row.

    Args:
        generators: the E generators, env order.

    The draws take a ``size`` whose first entry is E (the env axis): row ``e`` is drawn from
    ``generators[e]`` with the size of one row, ``(1, *size[1:])``.
    """

    def __init__(self, generators: Sequence[np.random.Generator]):
        self.generators = list(generators)

    def __len__(self) -> int:
        return len(self.generators)

    def _rows(self, draw, size) -> np.ndarray:
        size = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        if not size or size[0] != len(self.generators):
            raise ValueError(f"per-env draws need a size whose first entry is the {len(self.generators)} envs, "
                             f"got {size}")
        row = (1,) + size[1:]
        return np.concatenate([draw(g, row) for g in self.generators], axis=0)

    def _fill(self, method: str, size) -> np.ndarray:
        """Draws written row by row into one array (``random``, ``standard_normal``: they take ``out``)."""
        size = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        if not size or size[0] != len(self.generators):
            raise ValueError(f"per-env draws need a size whose first entry is the {len(self.generators)} envs, "
                             f"got {size}")
        out = np.empty(size)
        rows = out.reshape(len(self.generators), -1)
        for g, row in zip(self.generators, rows):
            getattr(g, method)(out=row)
        return out

    def random(self, size) -> np.ndarray:
        """Uniform [0, 1) floats of shape ``size`` (``size[0] = E``)."""
        return self._fill("random", size)

    def standard_normal(self, size) -> np.ndarray:
        """Standard normal floats of shape ``size`` (``size[0] = E``)."""
        return self._fill("standard_normal", size)

    def uniform(self, low=0.0, high=1.0, size=None) -> np.ndarray:
        """Uniform floats in ``[low, high)`` of shape ``size`` (``size[0] = E``; scalar bounds)."""
        return self._rows(lambda g, s: g.uniform(low, high, s), size)

    def normal(self, loc=0.0, scale=1.0, size=None) -> np.ndarray:
        """Normal floats of shape ``size`` (``size[0] = E``; scalar ``loc`` and ``scale``)."""
        return self._rows(lambda g, s: g.normal(loc, scale, s), size)

    def random_by_env(self, env: np.ndarray) -> np.ndarray:
        """One uniform per entry of ``env`` ``(P,)``, sorted by env: env ``e``'s entries from its generator.

        Returns:
            ``(P,)`` floats; the draws of env ``e`` are ``generators[e].random(count of e)``.
        """
        env = np.asarray(env)
        if len(env) and np.any(env[1:] < env[:-1]):
            raise ValueError("random_by_env needs the entries sorted by env")
        counts = np.bincount(env, minlength=len(self.generators)) if len(env) else \
            np.zeros(len(self.generators), dtype=np.int64)
        parts = [g.random(int(c)) for g, c in zip(self.generators, counts) if c]
        return np.concatenate(parts) if parts else np.zeros(0)
