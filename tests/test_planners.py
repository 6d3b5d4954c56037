"""Planners: lawnmower sweep efficiency, Lévy run lengths, random-walk heading diffusion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from swarmsearch import Simulator
from swarmsearch.world.coverage import koopman, sweep_limit
from swarmsearch.errors import ScenarioError
from swarmsearch.team.planners import Levy, RandomWalk, make_controller, planner_names
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.dynamics import integrate


def square(side: float, count: int, planner: str = "lawnmower", obstacles=(), r: float = 0.5):
    return load_scenario_dict({
        "name": "sq",
        "arena": {"boundary": [[0, 0], [side, 0], [side, side], [0, side]], "obstacles": list(obstacles)},
        "sim": {"dt": 0.05, "duration": 100.0, "cell_size": 0.25},
        "robots": [{"count": count, "oscillator": planner, "speed": 1.0, "sensor_radius": r, "start": "random"}],
    })


def test_lawnmower_is_listed_and_needs_the_arena():
    assert "lawnmower" in planner_names()
    sc = square(10, 1)
    with pytest.raises(ScenarioError, match="arena"):
        make_controller(sc.robots[0], integrate.get_tableau("rk4"))


@pytest.mark.parametrize("count, side", [(1, 10.0), (4, 20.0)])
def test_lawnmower_covers_an_open_square_close_to_the_sweep_limit(count, side):
    sc = square(side, count)
    sim = Simulator(sc, seed=5)
    area = sim.arena.area
    t_sweep90 = 0.9 * area / (count * 2 * 0.5 * 1.0)          # sweep limit reaches 90 % here
    sim.step(int(round(t_sweep90 / sim.dt)))
    c = float(sim.coverage[0])
    assert sweep_limit(sim.time, count, 0.5, 1.0, area) == pytest.approx(0.9)
    # travel to the first waypoint and turns cost a little; random search would be at 59 %
    assert c >= 0.75, c
    assert c > koopman(sim.time, count, 0.5, 1.0, area) + 0.15
    assert not sim.controllers[0].mirror


def test_lawnmower_sweeps_around_an_obstacle():
    sc = square(10, 2, obstacles=[[[3, 3], [7, 3], [7, 6], [3, 6]]])
    sim = Simulator(sc, seed=2)
    t_sweep = sim.arena.area / (2 * 2 * 0.5)
    sim.step(int(round(2.0 * t_sweep / sim.dt)))
    assert np.isfinite(sim.positions).all()
    assert sim.arena.contains(sim.positions.reshape(-1, 2)).all()
    assert sim.coverage[0] >= 0.9


def test_lawnmower_rows_are_split_between_robots():
    sc = square(10, 3)
    sim = Simulator(sc, seed=0)
    ctrl = sim.controllers[0]
    ys = [set(np.round(ctrl.waypoints(j, 3)[:, 1], 6)) for j in range(3)]
    assert all(ys) and not (ys[0] & ys[1]) and not (ys[1] & ys[2])
    all_rows = sorted(set().union(*ys))
    assert np.diff(all_rows).max() <= 2 * 0.5 + 1e-9          # rows at most 2 r apart


def test_levy_run_lengths_follow_the_pareto_law():
    alpha, t_min, dt = 1.5, 1.0, 0.01
    ctrl = Levy(alpha=alpha, t_min=t_min)
    rng = np.random.default_rng(7)
    x = ctrl.initial_state(rng, 1, 2000)
    draws = [x[..., 1].ravel()]
    for _ in range(1500):
        new = ctrl.advance(x, dt, rng)
        turned = new[..., 1] > x[..., 1] - dt + 1e-12           # a new run was drawn
        draws.append(new[..., 1][turned])
        x = new
    runs = np.concatenate(draws)
    assert runs.size > 8000
    ks = stats.kstest(runs, stats.pareto(b=alpha, scale=t_min).cdf)
    assert ks.pvalue > 0.01, ks
    # log-log slope of the survival function is -alpha
    grid = np.geomspace(1.2, 12, 10)
    surv = np.array([(runs > g).mean() for g in grid])
    slope = np.polyfit(np.log(grid), np.log(surv), 1)[0]
    assert slope == pytest.approx(-alpha, abs=0.12)


def test_random_walk_heading_variance_grows_as_2_d_t():
    d, dt = 0.7, 0.05
    ctrl = RandomWalk(diffusion=d)
    rng = np.random.default_rng(3)
    x = np.zeros((1, 20000, 1))
    for k in range(1, 201):
        x = ctrl.advance(x, dt, rng)
        if k in (40, 200):
            var = x[..., 0].var()
            assert var == pytest.approx(2 * d * k * dt, rel=0.05)


def test_baseline_in_simulator_uses_positions_without_nan():
    sc = dataclasses.replace(square(8, 2, planner="levy"))
    sim = Simulator(sc, seed=1)
    sim.step(200)
    assert np.isfinite(sim.positions).all()
