"""Robots with bodies: the free space of the centres, placement and the errors of a body that does not fit."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.world.arena import BODY_GROW

#: A concave room (an L) with a square pillar and a disk: corners both ways.
ROOM = {
    "name": "bodies",
    "arena": {"boundary": [[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]],
              "obstacles": [[[1.5, 1.5], [2.5, 1.5], [2.5, 2.5], [1.5, 2.5]]],
              "circles": [[7.0, 2.0, 0.6]]},
    "sim": {"dt": 0.05, "cell_size": 0.25},
    "robots": [{"count": 6, "radius": 0.3, "sensor_radius": 0.4}],
}


def _scenario(**changes) -> ss.Scenario:
    d = {**ROOM, **changes}
    return load_scenario_dict(d)


def test_centres_stay_a_radius_from_every_wall() -> None:
    """Over 14,400 robot-steps in a concave room the body never touches a wall or obstacle: every centre
    is at least the radius from the scenario's walls (and within the shrink's rounding above it at the
    closest), never outside the free space; coverage is marked up to the walls by the sensor."""
    sim = ss.Simulator(_scenario(), n_envs=4, seed=3)
    walls = sim.arena.space.boundary
    closest = np.inf
    for _ in range(600):
        sim.step()
        pts = shapely.points(sim.positions.reshape(-1, 2))
        closest = min(closest, float(shapely.distance(walls, pts).min()))
        assert shapely.contains_xy(sim.arena.space, sim.positions[..., 0], sim.positions[..., 1]).all()
    assert sim.state.bounces.sum() > 50  # the bodies did reach the walls
    assert 0.3 <= closest <= 0.3 * BODY_GROW + 0.02  # touching, never overlapping
    # the sensor (0.4 m) reaches past the body (0.3 m): cells whose centres lie closer to a wall than
    # the body's centre can come are covered, and counted in the free cells
    centres = sim.grid.centres
    near = shapely.distance(walls, shapely.points(centres)) < 0.25
    assert (sim.grid.free_mask & near).sum() > 100
    assert sim.state.covered[:, near & sim.grid.free_mask].sum() > 20
    assert sim.arena.area == pytest.approx(shapely.area(sim.arena.space))
    assert sim.arena.free.area < sim.arena.area


def test_random_starts_clear_of_the_walls_by_the_body() -> None:
    sim = ss.Simulator(_scenario(robots=[{"count": 200, "radius": 0.5}]), n_envs=2, seed=0)
    d = shapely.distance(sim.arena.space.boundary, shapely.points(sim.positions.reshape(-1, 2)))
    assert d.min() >= 0.5


def test_zero_radius_is_the_point_robot_bit_for_bit() -> None:
    """``radius = 0`` leaves the arena, its walls and the run exactly as without the field (and out of
    the scenario hash)."""
    plain = {**ROOM, "robots": [{"count": 6, "sensor_radius": 0.4}]}
    zero = {**ROOM, "robots": [{"count": 6, "sensor_radius": 0.4, "radius": 0.0}]}
    a, b = load_scenario_dict(plain), load_scenario_dict(zero)
    assert a.hash == b.hash
    sa, sb = ss.Simulator(a, n_envs=2, seed=5), ss.Simulator(b, n_envs=2, seed=5)
    assert sa.arena.free is sa.arena.space
    sa.step(100)
    sb.step(100)
    assert np.array_equal(sa.positions, sb.positions) and np.array_equal(sa.state.covered, sb.state.covered)
    assert load_scenario_dict({**ROOM}).hash != _scenario(robots=[{"count": 6, "radius": 0.1}]).hash


def test_unbounded_obstacles_grow_by_the_body() -> None:
    sc = load_scenario_dict({"name": "plane", "arena": {"unbounded": True, "extent": [[-5, -5], [5, 5]],
                                                           "circles": [[0, 0, 1.0]]},
                                "robots": [{"count": 8, "radius": 0.25, "start": "random"}]})
    sim = ss.Simulator(sc, n_envs=2, seed=1)
    for _ in range(300):
        sim.step()
        r = np.hypot(sim.positions[..., 0], sim.positions[..., 1])
        assert r.min() >= 1.25


@pytest.mark.parametrize("robots, field, words", [
    ([{"count": 1, "radius": 3.5}], "robots[0].radius", "does not fit in the arena"),
    ([{"count": 1, "radius": 0.3, "start": [[0.2, 5.0]]}], "robots[0].start[0]", "closer than the body radius"),
    ([{"count": 1, "radius": 0.3, "start": [[2.7, 2.0]]}], "robots[0].start[0]", "closer than the body radius"),
    ([{"count": 1, "radius": 0.3}, {"count": 1, "radius": 0.2}], "robots[1].radius", "differs from robots[0]"),
    ([{"count": 1, "radius": -0.1}], "robots[0].radius", ">= 0"),
])
def test_bad_bodies_name_the_field(robots, field, words) -> None:
    with pytest.raises(ScenarioError) as err:
        _scenario(robots=robots)
    assert field in str(err.value) and words in str(err.value)


def test_cli_exit_code_2_for_a_body_that_does_not_fit(tmp_path) -> None:
    import subprocess
    import sys

    path = tmp_path / "big.toml"
    path.write_text('name = "big"\n[arena]\nboundary = [[0, 0], [2, 0], [2, 2], [0, 2]]\n'
                    '[sim]\ncell_size = 0.25\n[[robots]]\nradius = 1.5\n')
    res = subprocess.run([sys.executable, "-m", "swarmsearch.cli", "validate", str(path)], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 2
    assert "robots[0].radius: a body of radius 1.5 m does not fit in the arena" in res.stderr + res.stdout
    assert "Traceback" not in res.stderr
