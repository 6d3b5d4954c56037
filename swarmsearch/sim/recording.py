"""Recording a run: samples of a simulator's state at chosen steps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arguments import fits_in_memory

__all__ = ["Trajectory", "record"]


@dataclass(frozen=True)
class Trajectory:
    """Recorded samples of a run.

    Attributes:
        t: ``(T,)`` times [s].
        positions: ``(T, E, N, 2)``.
        headings: ``(T, E, N)`` radians.
        coverage: ``(T, E)`` covered fraction.
        found: ``(T, E, K)`` bool.
        known: ``(T, E, N, K)`` bool, robot n knows that target k has been found (``None`` in a
            trajectory built without it).
        target_positions: ``(T, E, K, 2)`` where the targets were [m] (``None`` in a trajectory built
            without it).
    """

    t: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    coverage: np.ndarray
    found: np.ndarray
    known: np.ndarray | None = None
    target_positions: np.ndarray | None = None


def record(sim, n_steps: int, record_every: int = 1, progress: bool = False) -> Trajectory:
    """Step ``sim`` exactly ``n_steps`` times, sampling the start, every ``record_every`` steps, and the
    last step (also when ``n_steps`` is not a multiple of ``record_every``).

    Returns:
        The :class:`Trajectory` of the samples.
    """
    n_steps, record_every = int(n_steps), max(1, int(record_every))
    E, N, K = sim.n_envs, sim.n_robots, sim.discovery.n_targets
    n_samples = -(-n_steps // record_every) + 1
    fits_in_memory("n_steps", n_steps, n_samples * (16.0 + E * (32.0 + 24.0 * N + 17.0 * K + N * K)))  # before allocating
    chunks = [record_every] * (n_steps // record_every)
    if n_steps % record_every:
        chunks.append(n_steps % record_every)
    samples = len(chunks) + 1
    t = np.empty(samples)
    pos = np.empty((samples, E, N, 2))
    head = np.empty((samples, E, N))
    cov = np.empty((samples, E))
    found = np.empty((samples, E, K), dtype=bool)
    known = np.empty((samples, E, N, K), dtype=bool)
    targets = np.empty((samples, E, K, 2))
    bar = _progress(samples - 1) if progress else None

    def record(s: int) -> None:
        t[s], pos[s], head[s], cov[s], found[s] = sim.time, sim.positions, sim.headings, sim.coverage, sim.discovery.found
        known[s] = sim.discovery.known
        targets[s] = sim.discovery.positions[:, :K]

    record(0)
    for s, chunk in enumerate(chunks, start=1):
        sim.step(chunk)
        record(s)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return Trajectory(t, pos, head, cov, found, known, targets)


def _progress(total: int):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the dev extra
        return None
    return tqdm(total=total, unit="sample", leave=False, mininterval=0.5)
