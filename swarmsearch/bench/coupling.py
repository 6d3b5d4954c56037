"""What coupling across robots does to a team's search: synchronisation, heading alignment, coverage.

A team of hyperchaos robots (one n-double-scroll cell per robot, :class:`~swarmsearch.dynamics.oscillators.Hyperchaos`)
is run in E envs at once, and for the robot pairs joined by the coupling graph (the pairs a graph of
that name would couple also when the team is uncoupled, so that every condition is measured on the
same pairs) the run measures, after a transient:

* ``sync_error``: the mean over time, envs and coupled pairs ``(i, j)`` of ``|x_i - x_j|``, the
  Euclidean distance of the two cells' states (0: complete synchronisation);
* ``escaped``: the fraction of envs in which some cell has left the attractor (``|x| > 10``, the double
  scroll stays within ``|x| < 3``); such an env's cells run off to infinity, and it is left out of
  ``sync_error`` and ``heading_alignment``;
* ``heading_alignment``: the mean of ``cos(theta_i - theta_j)`` over the same pairs (1: parallel
  headings, 0: independent; mirror mapping flips each robot's heading map on its own, so even
  synchronised cells need not give parallel headings);
* ``t90_ratio``: the median over envs of the time to 90 % coverage over Koopman's time for the same
  team (:func:`swarmsearch.bench.metrics.koopman_time`), NaN for envs that never reach 90 %;
* ``redundancy90``: the median over envs of visits per covered cell when 90 % is first reached;
* ``entropy_rate``: the mean over envs of :func:`swarmsearch.bench.metrics.entropy_rate` (bits).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..config.scenario import derive
from ..schema.spec import Scenario
from . import metrics as mx
from .jobs import COARSE_RADII

__all__ = ["CONDITIONS", "ESCAPE", "coupled_team", "measure_coupling"]

#: ``|x|`` beyond which a cell counts as escaped from the double scroll (on it, ``|x| < 3``).
ESCAPE = 10.0

#: The study's coupling conditions: ``(label, law, component)``; ``uncoupled`` runs at strength 0.
CONDITIONS = (("uncoupled", "diffusive", "y"), ("x-diffusive", "diffusive", "x"),
              ("y-diffusive", "diffusive", "y"), ("y-repulsive", "repulsive", "y"))


def coupled_team(base: Scenario, robots: int, *, law: str = "diffusive", component: str = "y",
                 strength: float = 0.01, graph: Any = "path", width: float = 0.1,
                 heading: dict | None = None, state_jitter: float = 0.05) -> Scenario:
    """``base`` with one group of ``robots`` hyperchaos robots (the paper's alpha = 9, beta = 12.787) coupled by
    ``[coupling]`` ``law``, ``component``, ``strength``, ``graph`` and ``width``.

    Args:
        base: the world (arena, ``[sim]``, sensor and speed of its first group are kept).
        robots: team size N.
        heading: the embedding (default: state mode on x, gain 0.307, time scale 0.1758, the
            ``chua-search`` preset's heading).
        state_jitter: half-width of the seeded perturbation of each cell's start.
    """
    g = base.robots[0]
    group = {"count": int(robots), "oscillator": "hyperchaos", "params": {"alpha": 9.0, "beta": 12.787},
             "state": [0.1, -0.1, 0.1], "state_jitter": float(state_jitter),
             "heading": heading or {"mode": "state", "index": 0, "gain": 0.307, "time_scale": 0.1758},
             "speed": g.speed, "sensor_radius": g.sensor_radius, "start": "random"}
    coupling = {"graph": graph, "component": component, "strength": float(strength), "law": law,
                "width": float(width)}
    return derive(base, robots=[group], coupling=coupling)


def _pairs(sim) -> np.ndarray:
    """The robot pairs ``(M, 2)`` of the coupling graph (a live graph: every pair)."""
    from ..dynamics.oscillators.coupled import graph_edges

    graph = sim.scenario.coupling.graph
    n = sim.n_robots
    if graph == "comms":
        graph = "complete"
    elif not isinstance(graph, str):
        graph = [tuple(e) for e in graph]
    return graph_edges(graph, n)


def measure_coupling(scenario: Scenario, *, n_envs: int, seed: int, duration: float,
                     transient: float = 50.0) -> dict:
    """Run ``n_envs`` envs of a one-group hyperchaos ``scenario`` for ``duration`` s and measure
    the quantities of the module docstring.

    Returns:
        A dict: ``sync_error``, ``heading_alignment`` (means after ``transient`` s), ``escaped``,
        ``t90_ratio`` and its quartiles over the envs ``t90_ratio_iqr``,
        ``redundancy90`` (medians over the envs that reach 90 %), ``reached`` (their fraction),
        ``entropy_rate``, ``koopman_t90`` [s], ``coverage`` (mean final coverage).
    """
    from ..sim.simulator import Simulator

    sim = Simulator(scenario, n_envs=n_envs, seed=seed)
    E, N = sim.n_envs, sim.n_robots
    steps = int(round(duration / sim.dt))
    skip = int(round(transient / sim.dt))
    pairs = _pairs(sim)
    i, j = pairs[:, 0], pairs[:, 1]
    free = sim.grid.free_mask
    coarse = COARSE_RADII * float(np.mean(sim.sensor_radius))
    cells = np.empty((steps + 1, E, N), dtype=np.int64)
    cells[0] = mx.coarse_cells(sim.positions, sim.arena.bounds, coarse)
    t90 = np.full(E, np.nan)
    red90 = np.full(E, np.nan)
    sync, align, count = np.zeros(E), np.zeros(E), 0
    for k in range(1, steps + 1):
        sim.step()
        cells[k] = mx.coarse_cells(sim.positions, sim.arena.bounds, coarse)
        cov = sim.coverage
        new = np.isnan(t90) & (cov >= 0.9 - 1e-12)
        if new.any():
            t90[new] = k * sim.dt
            red90[new] = sim.visits[new][:, free].sum(axis=1) / np.maximum(sim.covered[new][:, free].sum(axis=1), 1)
        if k > skip and len(pairs):
            x = sim.oscillator_state(0)
            d = x[:, i] - x[:, j]
            with np.errstate(over="ignore", invalid="ignore"):
                sync += np.sqrt((d * d).sum(axis=-1)).mean(axis=1)
            th = sim.headings
            align += np.cos(th[:, i] - th[:, j]).mean(axis=1)
            count += 1
    rate = mx.reference_rate(sim.sensor_radius, sim.speed)
    koop = mx.koopman_time(0.9, rate, sim.arena.area)
    ok = ~np.isnan(t90)
    shape, closed = mx.coarse_shape(sim.arena.bounds, coarse), mx.coarse_closed(sim.grid.centres, free, sim.arena.bounds,
                                                                                 coarse)
    entropy = [mx.entropy_rate(cells[:, e], shape, closed) for e in range(E)]
    kept = (np.abs(sim.oscillator_state(0)) <= ESCAPE).all(axis=(1, 2))
    return {
        "sync_error": float(sync[kept].mean() / count) if count and kept.any() else math.nan,
        "heading_alignment": float(align[kept].mean() / count) if count and kept.any() else math.nan,
        "escaped": float(1.0 - kept.mean()),
        "t90_ratio": float(np.median(t90[ok]) / koop) if ok.any() else math.nan,
        "t90_ratio_iqr": [float(q / koop) for q in np.percentile(t90[ok], [25, 75])] if ok.any() else [math.nan] * 2,
        "redundancy90": float(np.median(red90[ok])) if ok.any() else math.nan,
        "reached": float(ok.mean()),
        "entropy_rate": float(np.nanmean(entropy)),
        "koopman_t90": koop,
        "coverage": float(sim.coverage.mean()),
    }
