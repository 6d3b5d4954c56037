"""Imperfect sensing: ``[[robots]] detection_probability``, the probability of a detection within one
second in reach: one seeded trial per step within reach, of probability ``q = 1 - (1 - p) ** dt``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import binomtest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

#: Each binomial test fails by chance with this probability (two-sided); the file has 11 of them (about 1e-5 in all).
ALPHA = 1e-6


def _parked(p: float, seed=None, n_envs: int = 4000, dt: float = 1.0) -> ss.Simulator:
    """A robot parked (speed 0) inside a target's detection radius in every env: every step until it
    detects the target is one Bernoulli trial of probability ``1 - (1 - p) ** dt`` (the first at reset,
    t = 0); at ``dt = 1`` s that is ``p``."""
    sc = load_scenario_dict({
        "name": "parked", "arena": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]]}, "sim": {"dt": dt},
        "robots": [{"count": 1, "oscillator": "billiard", "speed": 0.0, "start": [[2.1, 2.0]],
                    "detection_probability": p}],
        "targets": [{"position": [2.0, 2.0], "radius": 0.5, "field": "none"}],
        "search": {"on_found": "release"}})
    return ss.Simulator(sc, n_envs=n_envs, seed=seed if seed is not None else 11)


@pytest.mark.parametrize("p", [0.3, 0.85])
def test_detections_follow_the_binomial_law(p) -> None:
    sim = _parked(p)
    E = sim.n_envs
    first = int(sim.found[:, 0].sum())  # one trial per env at t = 0
    assert binomtest(first, E, p).pvalue > ALPHA
    sim.step(3)  # four trials in all: P(found) = 1 - (1 - p)^4
    assert binomtest(int(sim.found[:, 0].sum()), E, 1 - (1 - p) ** 4).pvalue > ALPHA
    # every failed trial is counted: an env found at step j missed j times, one never found missed 4
    j = np.where(sim.found[:, 0], np.rint(sim.discovery.found_time[:, 0] / sim.dt), 4)
    assert np.array_equal(sim.discovery.missed[:, 0], j.astype(np.int64))


@pytest.mark.parametrize("p", [0.2, 0.7])
def test_the_find_rate_does_not_depend_on_the_step(p) -> None:
    """``detection_probability`` is per second in reach: at dt = 0.02, 0.01 and 0.005 s the fraction of
    envs found within 1 s (one trial at t = 0, then one per step) is p (binomial, each dt apart), and the
    per-step probability is ``1 - (1 - p) ** dt``."""
    for dt in (0.02, 0.01, 0.005):
        sim = _parked(p, n_envs=3000, dt=dt, seed=int(1000 * dt))
        q = 1.0 - (1.0 - p) ** dt
        assert sim.discovery.step_probability[0] == pytest.approx(q, rel=1e-12)
        sim.step(int(round(1.0 / dt)) - 1)  # trials at t = 0, dt, ..., 1 - dt: 1/dt trials in all
        assert binomtest(int(sim.found[:, 0].sum()), sim.n_envs, p).pvalue > ALPHA


def test_geometric_waiting_time() -> None:
    """The step of the first detection is geometric: its mean 1/p - 1 within the test's bounds."""
    p = 0.2
    sim = _parked(p, n_envs=3000)
    sim.step(60)
    assert sim.found.all()  # (1 - 0.2)^61 * 3000 ~ 4e-3 envs expected left
    wait = np.rint(sim.discovery.found_time[:, 0] / sim.dt)
    # binomial in disguise: the trials up to the first success are sum(wait) + E, with E successes
    assert binomtest(sim.n_envs, int(wait.sum()) + sim.n_envs, p).pvalue > ALPHA


def test_seeded_and_independent_of_the_other_streams() -> None:
    a, b = _parked(0.5, seed=3, n_envs=50), _parked(0.5, seed=3, n_envs=50)
    a.step(5)
    b.step(5)
    assert np.array_equal(a.discovery.missed, b.discovery.missed) and np.array_equal(a.found, b.found)
    c = _parked(0.5, seed=4, n_envs=50)
    c.step(5)
    assert not np.array_equal(a.discovery.missed, c.discovery.missed)
    # per-env seeds: env e runs like a simulator of its own seed
    d = _parked(0.5, seed=[7, 8, 9], n_envs=3)
    d.step(5)
    for e, s in enumerate([7, 8, 9]):
        one = _parked(0.5, seed=s, n_envs=1)
        one.step(5)
        assert d.discovery.missed[e, 0] == one.discovery.missed[0, 0]


def test_certain_detection_draws_nothing() -> None:
    """The default (1) is the paper's sensor: found at t = 0, nothing missed, no stream drawn."""
    sim = _parked(1.0, n_envs=10)
    assert sim.found.all() and sim.discovery.missed.sum() == 0


def test_probability_out_of_range_names_the_field() -> None:
    with pytest.raises(ss.ScenarioError, match=r"robots\[0\]\.detection_probability"):
        load_scenario_dict({"name": "x", "robots": [{"detection_probability": 0.0}]})
