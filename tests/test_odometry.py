"""Odometry drift: position-using planners steer by a drifting estimate; the others run bit for bit the same."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch import Simulator
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.team.odometry import Odometry


def scenario(planner: str, noise: float, count: int = 2):
    return load_scenario_dict({
        "name": "drift",
        "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]], "obstacles": [[[3, 3], [7, 3], [7, 7], [3, 7]]]},
        "sim": {"dt": 0.05, "duration": 100.0, "cell_size": 0.5},
        "robots": [{"count": count, "oscillator": planner, "speed": 1.0, "start": "random", "odometry_noise": noise}],
        "patrol": {"points": [[1, 1], [9, 1], [9, 9], [1, 9]]},
    })


def run(planner: str, noise: float, seed=3, steps: int = 600, n_envs: int = 1) -> Simulator:
    sim = Simulator(scenario(planner, noise), n_envs=n_envs, seed=seed)
    sim.step(steps)
    return sim


@pytest.mark.parametrize("planner", ["lorenz", "arnold", "random_walk", "levy", "billiard"])
def test_planners_that_read_no_position_run_bit_for_bit_the_same_with_drift(planner):
    a, b = run(planner, 0.0), run(planner, 0.3)
    assert b.odometry.on and np.abs(b.odometry.error).max() > 0
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.headings, b.headings)
    assert np.array_equal(a.states[0], b.states[0])


@pytest.mark.parametrize("planner", ["lawnmower", "cyclic", "chaotic_tour"])
def test_position_using_planners_steer_by_the_drifting_estimate(planner):
    a, b = run(planner, 0.0), run(planner, 0.3)
    assert not np.array_equal(a.positions, b.positions)
    assert b.arena.contains(b.positions.reshape(-1, 2)).all()        # the robot still moves in free space
    c = run(planner, 0.3)
    assert np.array_equal(b.positions, c.positions) and np.array_equal(b.odometry.error, c.odometry.error)
    d = run(planner, 0.3, seed=4)
    assert not np.array_equal(b.odometry.error, d.odometry.error)


def test_no_drift_draws_nothing_and_the_estimate_is_the_position():
    sim = run("lawnmower", 0.0, steps=10)
    assert not sim.odometry.on and sim.odometry.rng is None
    assert sim.odometry.estimate(sim.positions) is sim.positions


def test_the_error_random_walks_with_the_distance_travelled():
    noise, n = 0.2, 4000
    rng = np.random.default_rng(0)
    odo = Odometry(np.full(n, noise), np.random.default_rng(1), 1)
    travelled = np.zeros((1, n))
    for _ in range(50):
        travelled = travelled + rng.uniform(0.0, 0.2, (1, n))          # uneven steps
        odo.update(travelled)
    var = odo.error.var(axis=1)[0]                                      # (2,) per axis
    assert var == pytest.approx(noise ** 2 * travelled.mean() * np.ones(2), rel=0.08)
    assert abs(odo.error.mean()) < 0.02


def test_a_batch_seeded_per_env_drifts_like_one_env_runs_and_reset_envs_restarts_it():
    batch = run("cyclic", 0.3, seed=[5, 6], n_envs=2)
    alone = run("cyclic", 0.3, seed=6)
    assert np.array_equal(batch.positions[1], alone.positions[0])
    assert np.array_equal(batch.odometry.error[1], alone.odometry.error[0])
    batch.reset_envs([1])
    assert np.all(batch.odometry.error[1] == 0) and np.abs(batch.odometry.error[0]).max() > 0
    batch.step(600)
    assert np.array_equal(batch.positions[1], alone.positions[0])
