"""The batched simulator: shapes, determinism, the heading embedding, speed, walls, blow-up."""

import dataclasses

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.errors import IntegrationError
from swarmsearch.schema.spec import ArenaSpec, HeadingSpec, RobotGroupSpec, Scenario, SimSpec

SQUARE = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))


def square_scenario(**group):
    g = dict(count=3, oscillator="lorenz", start="random", sensor_radius=0.25)
    g.update(group)
    return Scenario(name="square", arena=ArenaSpec(boundary=SQUARE, obstacles=(((4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)),)),
                    sim=SimSpec(dt=0.01, duration=10.0, cell_size=0.5), robots=(RobotGroupSpec(**g),))


def test_shapes_and_properties():
    sim = ss.Simulator(square_scenario(), n_envs=4, seed=3)
    assert sim.positions.shape == (4, 3, 2)
    assert sim.headings.shape == (4, 3)
    assert sim.coverage.shape == (4,)
    assert sim.found.shape == (4, 0)
    assert sim.known.shape == (4, 3, 0)
    sim.step(10)
    assert sim.time == pytest.approx(0.1)
    assert sim.steps_done == 10


def test_same_seed_same_run_bit_for_bit_and_different_seeds_differ():
    a = ss.Simulator(square_scenario(oscillator="random_walk"), n_envs=3, seed=11)
    b = ss.Simulator(square_scenario(oscillator="random_walk"), n_envs=3, seed=11)
    c = ss.Simulator(square_scenario(oscillator="random_walk"), n_envs=3, seed=12)
    for s in (a, b, c):
        s.step(500)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.headings, b.headings)
    assert np.array_equal(a.covered, b.covered)
    assert not np.array_equal(a.positions, c.positions)


def test_reset_without_seed_replays_and_with_seed_reseeds():
    sim = ss.Simulator(square_scenario(oscillator="random_walk"), n_envs=2, seed=5)
    sim.step(300)
    first = sim.positions.copy()
    sim.reset()
    sim.step(300)
    assert np.array_equal(sim.positions, first)
    sim.reset(seed=6)
    sim.step(300)
    assert not np.array_equal(sim.positions, first)


def test_state_mode_heading_is_the_oscillator_component():
    sim = ss.Simulator(square_scenario(heading=HeadingSpec(mode="state", index=2, gain=0.5, offset=0.3)), seed=0)
    x = sim.oscillator_state(0)
    assert np.allclose(sim.headings, sim.sigma * 0.5 * x[..., 2] + sim.phi)
    assert np.allclose(sim.phi[sim.bounces == 0], 0.3)
    sim.step(2000)
    x = sim.oscillator_state(0)
    assert np.allclose(sim.headings, sim.sigma * 0.5 * x[..., 2] + sim.phi)
    assert set(np.unique(sim.sigma)) <= {-1.0, 1.0}


def test_walls_never_alter_the_oscillator():
    """Mirror mapping acts on (sigma, phi) only: the oscillator runs as if the plane were free."""
    walled = ss.Simulator(square_scenario(start=((1.0, 1.0), (2.0, 8.0), (9.0, 9.0))), seed=0)
    free = ss.Simulator(dataclasses.replace(walled.scenario, arena=ArenaSpec(unbounded=True, extent=((0.0, 0.0), (10.0, 10.0)))), seed=0)
    walled.step(3000)
    free.step(3000)
    assert walled.bounces.sum() > 0 and free.bounces.sum() == 0
    assert np.array_equal(walled.oscillator_state(0), free.oscillator_state(0))


def test_speed_is_preserved_and_robots_stay_in_free_space():
    sim = ss.Simulator(square_scenario(oscillator="billiard", speed=2.0, count=20), n_envs=5, seed=1)
    for _ in range(20):
        sim.step(50)
        assert sim.arena.contains(sim.positions).all()
    assert sim.bounces.sum() > 100
    assert np.allclose(sim.path_length, 2.0 * sim.dt * sim.steps_done, rtol=1e-9)


def test_a_billiard_reflects_off_a_wall_with_equal_angles():
    sc = square_scenario(oscillator="billiard", count=1, start=((5.0, 1.0),), speed=1.0)
    sim = ss.Simulator(sc, seed=0)
    sim.states[0][:] = -np.pi / 4  # heading down-right toward the wall y = 0
    sim.refresh_headings()
    sim.step(200)
    assert sim.bounces.sum() == 1
    assert np.cos(sim.headings[0, 0]) == pytest.approx(np.cos(np.pi / 4))
    assert np.sin(sim.headings[0, 0]) == pytest.approx(np.sin(np.pi / 4))


def test_envs_with_fixed_starts_and_no_noise_are_identical():
    sim = ss.Simulator(square_scenario(start=((1.0, 1.0), (2.0, 8.0), (9.0, 9.0))), n_envs=3, seed=0)
    sim.step(1000)
    assert np.array_equal(sim.positions[0], sim.positions[2])


def test_blow_up_is_a_clear_error():
    sc = square_scenario()
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, dt=0.5))
    sim = ss.Simulator(sc, seed=0)
    with pytest.raises(IntegrationError, match=r"lorenz: .*non-finite.*dt=0.5"):
        sim.step(200)


def test_run_records_samples():
    sim = ss.Simulator(square_scenario(), n_envs=2, seed=0)
    traj = sim.run(100, record_every=10)
    assert traj.t.shape == (11,)
    assert traj.positions.shape == (11, 2, 3, 2)
    assert traj.t[-1] == pytest.approx(1.0)
    assert np.array_equal(traj.positions[-1], sim.positions)
    assert np.all(np.diff(traj.coverage, axis=0) >= 0)


def test_run_steps_exactly_n_steps_when_not_a_multiple_of_the_sampling():
    sim = ss.Simulator(square_scenario(), seed=0)
    traj = sim.run(103, record_every=10)
    assert sim.steps_done == 103
    assert traj.t.shape == (12,) and traj.t[-1] == pytest.approx(1.03) and traj.t[-2] == pytest.approx(1.0)


def test_coverage_equals_the_grid_recomputed_from_the_trajectory():
    sim = ss.Simulator(square_scenario(count=2), n_envs=2, seed=4)
    traj = sim.run(400, record_every=1)
    g = sim.grid
    covered = np.zeros((2, g.n_cells), bool)
    for p in traj.positions:
        d = np.linalg.norm(g.centres[None, None] - p[:, :, None, :], axis=-1)  # (E, N, cells)
        covered |= ((d <= 0.25) & g.free_mask).any(axis=1)
    assert np.array_equal(covered, sim.covered)
