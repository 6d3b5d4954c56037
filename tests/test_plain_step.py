"""The compiled step against a plain, literal one-robot simulator (tests/oracles/plain_step.py)."""

from __future__ import annotations

import numpy as np

import swarmsearch as ss
from oracles import plain_step


def _scenario(time_scale: float, speed: float):
    return ss.load_scenario("fig6-lorenz-walls", robots__0__heading__time_scale=time_scale,
                            robots__0__speed=speed)


def test_one_robot_follows_the_plain_simulator():
    """Walls, two obstacles, the Lorenz heading: the same path, bounces and covered cells."""
    scenario = _scenario(time_scale=0.05, speed=1.0)
    g = scenario.robots[0]
    sim = ss.Simulator(scenario, 1, seed=0)
    steps = 3000
    positions = np.empty((steps + 1, 2))
    headings = np.empty(steps + 1)
    positions[0], headings[0] = sim.positions[0, 0], sim.headings[0, 0]
    for k in range(1, steps + 1):
        sim.step()
        positions[k], headings[k] = sim.positions[0, 0], sim.headings[0, 0]
    free = sim.arena.free
    want_pos, want_head, want_bounces = plain_step.run(
        free, g.start[0], g.state, (g.params["sigma"], g.params["rho"], g.params["beta"]), index=g.heading.index,
        gain=g.heading.gain, offset=g.heading.offset, speed=g.speed, dt=scenario.sim.dt,
        time_scale=g.heading.time_scale, steps=steps, max_bounces=scenario.sim.max_bounces)
    assert want_bounces >= 5  # the run exercises the mirror mapping
    assert int(sim.bounces.sum()) == want_bounces
    np.testing.assert_allclose(positions, want_pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.cos(headings), np.cos(want_head), rtol=0, atol=1e-9)
    cells = plain_step.covered_cells(free, sim.arena.bounds, scenario.sim.cell_size, want_pos, g.sensor_radius)
    np.testing.assert_array_equal(np.flatnonzero(sim.covered[0]), cells)
