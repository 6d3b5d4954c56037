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
from dataclasses import dataclass

import numpy as np

__all__ = ["Child", "EnvStreams"]


@dataclass(frozen=True)
class Child:
    """Child ``index`` of ``numpy.random.SeedSequence(seed)``, the one ``spawn`` makes in that place
    (``SeedSequence(seed, spawn_key=(index,))``), built only when needed."""

    seed: int
    index: int

    def sequence(self) -> np.random.SeedSequence:
        return np.random.SeedSequence(self.seed, spawn_key=(self.index,))


class EnvStreams:
    """E generators, one per env, drawing batch arrays row by row.

    Args:
        generators: the E generators, env order; a ``numpy.random.SeedSequence`` (or a :class:`Child`) in
            their place is turned into its ``Generator(PCG64(seq))`` when that env first draws (streams that are
            never drawn from cost nothing; the draws are the same either way).

    The draws take a ``size`` whose first entry is E (the env axis): row ``e`` is drawn from
    generator ``e`` with the size of one row, ``(1, *size[1:])``.

    Attributes:
        items: the E generators or seed sequences as they are now (assign ``items[e]`` to replace one).
    """

    def __init__(self, generators: Sequence[np.random.Generator | np.random.SeedSequence | Child]):
        self.items = list(generators)

    def __len__(self) -> int:
        return len(self.items)

    def generator(self, e: int) -> np.random.Generator:
        """The generator of env ``e`` (made from its seed sequence on first use)."""
        g = self.items[e]
        if isinstance(g, Child):
            g = g.sequence()
        if isinstance(g, np.random.SeedSequence):
            g = self.items[e] = np.random.Generator(np.random.PCG64(g))
        return g

    @property
    def generators(self) -> list[np.random.Generator]:
        """The E generators (all made)."""
        return [self.generator(e) for e in range(len(self.items))]

    def _rows(self, draw, size) -> np.ndarray:
        size = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        if not size or size[0] != len(self.items):
            raise ValueError(f"per-env draws need a size whose first entry is the {len(self.items)} envs, "
                             f"got {size}")
        row = (1,) + size[1:]
        return np.concatenate([draw(self.generator(e), row) for e in range(len(self.items))], axis=0)

    def _fill(self, method: str, size) -> np.ndarray:
        """Draws written row by row into one array (``random``, ``standard_normal``: they take ``out``)."""
        size = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        if not size or size[0] != len(self.items):
            raise ValueError(f"per-env draws need a size whose first entry is the {len(self.items)} envs, "
                             f"got {size}")
        out = np.empty(size)
        rows = out.reshape(len(self.items), -1)
        for e, row in enumerate(rows):
            getattr(self.generator(e), method)(out=row)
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
        counts = np.bincount(env, minlength=len(self.items)) if len(env) else np.zeros(len(self.items), dtype=np.int64)
        parts = [self.generator(e).random(int(c)) for e, c in enumerate(counts) if c]
        return np.concatenate(parts) if parts else np.zeros(0)
