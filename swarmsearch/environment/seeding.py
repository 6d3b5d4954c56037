"""Episode seeds: how an env's one seed becomes a new episode at every ``reset()``.

Gymnasium's convention, which RL clients rely on: ``reset(seed=s)`` reproduces, ``reset()`` continues
(a new episode each time). Here an env keeps a *root* seed and an episode counter:

- episode 0 after ``reset(seed=s)`` (or construction with ``seed=s``) runs the simulator with seed ``s``
  itself, so ``parallel_env(scenario, seed=s)`` starts exactly like ``Simulator(scenario, seed=s)``;
- episode ``k >= 1`` runs with :func:`episode_seed` ``(s, k)``, a 63-bit integer drawn from
  ``numpy.random.SeedSequence([s, k])``;
- ``seed=None`` takes the root from fresh OS entropy, so two envs built alike run different episodes.

A batch of E envs seeded with one integer ``s`` gives sub-env ``i`` the root ``s + i`` (Gymnasium's
vector-env rule), see :func:`sub_env_roots`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["EpisodeSeeds", "episode_seed", "fresh_root", "sub_env_roots"]


def fresh_root() -> int:
    """A root seed from OS entropy (a 128-bit integer)."""
    return int(np.random.SeedSequence().entropy)


def episode_seed(root: int, episode: int) -> int:
    """The simulator seed of episode ``episode`` (0, 1, …) of an env whose root seed is ``root``."""
    if episode == 0:
        return int(root)
    return int(np.random.SeedSequence([int(root), int(episode)]).generate_state(1, np.uint64)[0] >> np.uint64(1))


def sub_env_roots(seed: int | Sequence[int] | None, n_envs: int) -> list[int]:
    """The root seeds of ``n_envs`` sub-envs: ``seed + i`` for an int, the list itself for a list of
    ``n_envs`` ints, fresh entropy for each when ``None``."""
    if seed is None:
        return [fresh_root() for _ in range(n_envs)]
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n_envs)]
    roots = [int(s) for s in seed]
    if len(roots) != n_envs:
        raise ValueError(f"seed: {len(roots)} seeds given for {n_envs} envs")
    return roots


class EpisodeSeeds:
    """The seed stream of one env: ``next(seed)`` gives the simulator seed of the next episode.

    ``next(None)`` continues (episode k + 1 of the same root); ``next(s)`` restarts at root ``s``;
    :attr:`last` is the seed of the episode now running, which replays it.
    """

    def __init__(self, seed: int | None = None):
        self.root = fresh_root() if seed is None else int(seed)
        self.episode = -1
        self.last: int | None = None

    def next(self, seed: int | None = None) -> int:
        if seed is not None:
            self.root, self.episode = int(seed), -1
        self.episode += 1
        self.last = episode_seed(self.root, self.episode)
        return self.last
