"""The simulator's seeds: one seed for the batch, or one per env, and the random streams spawned from it.

Every simulator has one seed sequence per purpose — initial conditions (child 0), controller noise
(child 1), radio drops (child 2), imperfect sensing (child 3), position reports (child 4) and the targets'
motion (child 5, :func:`motion_keys`), and odometry drift (child 7, :func:`odometry_streams`) — so that
drawing more from one shifts none of the others. Seeded per env (a sequence of E ints), env ``e`` has its own five, the children of
``SeedSequence(seed[e])``, and runs exactly like a one-env simulator seeded ``seed[e]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SwarmsearchError
from ..team.streams import Child, EnvStreams
from .arguments import seed_value

__all__ = ["Seeds", "check_seed", "make_seeds", "env_children", "generator", "motion_keys", "odometry_streams", "report_streams",
           "sense_streams"]


def generator(seq: np.random.SeedSequence) -> np.random.Generator:
    """The generator of a seed sequence (PCG64, as ``numpy.random.default_rng`` makes it)."""
    return np.random.Generator(np.random.PCG64(seq))


def check_seed(seed, n_envs: int) -> None:
    """``None``, a seed, or ``n_envs`` seeds (:func:`~swarmsearch.sim.arguments.seed_value`).

    Raises:
        SwarmsearchError: anything else.
    """
    if seed is None or isinstance(seed, (int, np.integer)):
        if seed is not None:
            seed_value("seed", seed)
        return
    if isinstance(seed, (str, bytes, float, complex)) or not hasattr(seed, "__len__"):
        from .arguments import generator_hint

        raise SwarmsearchError(f"seed must be a whole number >= 0, a list of {n_envs} of them, or None; got {seed!r}"
                               f"{generator_hint(seed)}")
    for s in seed:
        seed_value("seed", s)


def env_children(seed: int) -> tuple[Child, Child, Child]:
    """The initial-condition, noise and radio streams of an env seeded ``seed``: the children
    ``SeedSequence(seed).spawn(3)`` would make, built only when drawn from."""
    return Child(seed, 0), Child(seed, 1), Child(seed, 2)


def _child_streams(children, seed_seq: np.random.SeedSequence | None, index: int):
    """Child ``index`` of each env's seed sequence (``children`` a list of :func:`env_children`), or of the
    batch's ``seed_seq``; built when first drawn from."""
    if isinstance(children, list):
        return EnvStreams([Child(c[0].seed, index) for c in children])
    return generator(np.random.SeedSequence(seed_seq.entropy, spawn_key=tuple(seed_seq.spawn_key) + (index,)))


def sense_streams(children, seed_seq: np.random.SeedSequence | None):
    """The sensing stream (imperfect detection): child 3 of each env's seed sequence (``children`` a
    list of :func:`env_children`), or of the batch's ``seed_seq``; built when first drawn from."""
    return _child_streams(children, seed_seq, 3)


def report_streams(children, seed_seq: np.random.SeedSequence | None):
    """The position-report stream (``report_noise``): child 4, as :func:`sense_streams` makes child 3."""
    return _child_streams(children, seed_seq, 4)


def odometry_streams(children, seed_seq: np.random.SeedSequence | None):
    """The odometry-drift stream (``odometry_noise``, :mod:`swarmsearch.team.odometry`): child 7, as
    :func:`sense_streams` makes child 3."""
    return _child_streams(children, seed_seq, 7)


def motion_keys(children, seed_seq: np.random.SeedSequence | None, n_envs: int) -> np.ndarray:
    """``(E,)`` uint64, the keys of the targets' counter-based draws (:mod:`swarmsearch.targets.motion`):
    from child 5 of each env's seed sequence (``children`` a list of :func:`env_children`), or E keys of
    the batch's ``seed_seq``'s child 5."""
    if isinstance(children, list):
        return np.array([np.random.SeedSequence(c[0].seed, spawn_key=(5,)).generate_state(1, np.uint64)[0]
                         for c in children], dtype=np.uint64)
    seq = np.random.SeedSequence(seed_seq.entropy, spawn_key=tuple(seed_seq.spawn_key) + (5,))
    return seq.generate_state(n_envs, np.uint64)


@dataclass(eq=False)
class Seeds:
    """The roots of a batch's random streams.

    Attributes:
        seed: the batch's seed (its entropy when none was given), or the list of E per-env seeds.
        seq: the batch's ``SeedSequence``, or (seeded per env) the list of each env's :func:`env_children`.
        children: the batch's three children ``seq.spawn(3)``, or the same list as ``seq``.
    """

    seed: object
    seq: object
    children: object

    @property
    def per_env(self) -> bool:
        """Seeded per env (a list of E seeds): envs can be reset apart."""
        return isinstance(self.children, list)

    def take_rows(self, idx: np.ndarray, other: "Seeds") -> None:
        """Make envs ``idx`` ``(k,)`` the k envs of ``other`` (both seeded per env)."""
        for j, e in enumerate(idx):
            self.seed[e] = other.seed[j]
            self.children[e] = other.children[j]


def make_seeds(seed, n_envs: int) -> Seeds:
    """The :class:`Seeds` of a checked ``seed`` (:func:`check_seed`): ``None`` (fresh entropy), one seed,
    or ``n_envs`` seeds, env ``e``'s streams then the children of ``SeedSequence(seed[e])``.

    Raises:
        SwarmsearchError: a list of another length than ``n_envs``.
    """
    if seed is not None and not isinstance(seed, (int, np.integer)):
        seeds = [int(s) for s in seed]
        if len(seeds) != n_envs:
            raise SwarmsearchError(f"seed: {len(seeds)} seeds given for {n_envs} envs")
        children = [env_children(s) for s in seeds]
        return Seeds(seed=seeds, seq=children, children=children)
    seq = np.random.SeedSequence(seed)
    return Seeds(seed=seq.entropy if seed is None else seed, seq=seq, children=tuple(seq.spawn(3)))
