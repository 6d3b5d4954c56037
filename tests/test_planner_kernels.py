"""The compiled baseline planners, coverage-bias rule and heading maps against the plain numpy reference."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from numba import njit
from oracles import team_reference as ref
from shapely.geometry import Point, box

from swarmsearch import Simulator
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.team import planner_kernels as pk
from swarmsearch.dynamics.heading import MODE_CODES, HeadingMap, embed, raw_angle
from swarmsearch.team.planners import Billiard, Levy, RandomWalk
from swarmsearch.team.steering import coverage_bias_turn
from swarmsearch.team.steering_kernels import coverage_bias_one
from swarmsearch.world.coverage import CoverageGrid

TOL = 1e-12


def test_importing_the_team_compiles_nothing():
    code = ("import swarmsearch.team.planners as p, swarmsearch.team.steering as s, swarmsearch.dynamics.heading as h\n"
            "import swarmsearch.team.planner_kernels as pk, swarmsearch.team.steering_kernels as sk\n"
            "fs = [getattr(m, n) for m in (pk, sk, h) for n in m.__all__ if hasattr(getattr(m, n), 'signatures')]\n"
            "assert len(fs) >= 10 and not any(f.signatures for f in fs), [f for f in fs if f.signatures]\n")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("shape", [(3, 5, 1), (2, 1, 1), (7, 1)])
def test_random_walk_equals_the_reference_for_the_same_seed(shape):
    ctrl = RandomWalk(diffusion=0.7)
    a, b = np.random.default_rng(12), np.random.default_rng(12)
    x = y = a.uniform(-3, 3, shape)
    b.uniform(-3, 3, shape)
    for _ in range(50):
        x, y = ctrl.advance(x, 0.05, a), ref.random_walk_advance(y, 0.05, b, 0.7)
        assert x.shape == y.shape
        np.testing.assert_allclose(x, y, rtol=0, atol=TOL)
    assert a.random() == b.random()                      # the same draws were consumed


def test_billiard_keeps_its_heading():
    x = Billiard().initial_state(np.random.default_rng(0), 2, 3)
    assert np.array_equal(Billiard().advance(x, 0.1, np.random.default_rng(1)), x)
    assert np.array_equal(Billiard().raw_heading(x), x[..., 0])


def test_levy_equals_the_reference_for_the_same_seed():
    alpha, t_min, dt = 1.3, 0.4, 0.05
    ctrl = Levy(alpha=alpha, t_min=t_min)
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    x, y = ctrl.initial_state(a, 4, 16), ref.levy_initial_state(b, 4, 16, alpha, t_min)
    np.testing.assert_allclose(x, y, rtol=TOL, atol=0)
    turns = 0
    for _ in range(400):
        nx, ny = ctrl.advance(x, dt, a), ref.levy_advance(y, dt, b, alpha, t_min)
        turns += int((nx[..., 1] > x[..., 1]).sum())
        x, y = nx, ny
        np.testing.assert_allclose(x, y, rtol=TOL, atol=TOL)
    assert turns > 100
    assert a.random() == b.random()


def test_levy_scalar_laws():
    assert pk.levy_run_length(0.0, 1.5, 2.0) == 2.0
    assert pk.levy_run_length(0.75, 2.0, 1.0) == pytest.approx(2.0, rel=TOL)
    assert pk.levy_advance(0.3, 1.0, 0.25, -2.0, 0.75, 2.0, 1.0) == (0.3, 0.75)
    h, run = pk.levy_advance(0.3, 0.25, 0.25, -2.0, 0.75, 2.0, 1.0)    # the run ends at exactly 0
    assert h == -2.0 and run == pytest.approx(2.0, rel=TOL)
    assert pk.advance_one(2, 2.0, 1.0, 0.0, 0.3, 0.25, 0.0, 0.25, -2.0, 0.75, 0.0, 0.0, np.zeros((1, 1, 2)), 0, 1) \
        == (h, run, 0.0)
    assert pk.advance_one(1, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.25, 9.0, 9.0, 0.0, 0.0, np.zeros((1, 1, 2)), 0, 1) \
        == (0.3, 0.0, 0.0)
    assert pk.random_walk_advance(1.0, 0.5, 2.0, -0.5) == 1.0 - 0.5 * np.sqrt(2.0)
    assert pk.advance_one(0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, -0.5, 0.0, 0.0, 0.0, np.zeros((1, 1, 2)), 0, 1)[0] \
        == 1.0 - 0.5 * np.sqrt(2.0)


def lawnmower_sim(count=3, seed=3):
    sc = load_scenario_dict({
        "name": "sq",
        "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]], "obstacles": [[[3, 3], [7, 3], [7, 6], [3, 6]]]},
        "sim": {"dt": 0.05, "duration": 100.0, "cell_size": 0.25},
        "robots": [{"count": count, "oscillator": "lawnmower", "speed": 1.0, "sensor_radius": 0.5,
                    "start": "random", "planner_params": {"patience": 1.5, "slack": 2.0}}],
    })
    return Simulator(sc, n_envs=2, seed=seed)


def test_lawnmower_equals_the_reference_along_a_run():
    sim = lawnmower_sim()
    ctrl = sim.controllers[0]
    plan, count = ctrl.plans, ctrl.counts
    switches = 0
    for _ in range(600):
        x, pos = sim.states[0].copy(), sim.positions.copy()
        np.testing.assert_allclose(ctrl.raw_heading(x, pos), ref.lawnmower_raw_heading(plan, x, pos), atol=TOL, rtol=0)
        sim.step()
        got = ctrl.advance(x, sim.dt, sim.noise_rng, positions=sim.positions)
        want = ref.lawnmower_advance(plan, count, ctrl.speed, ctrl.patience, ctrl.slack, x, sim.dt, sim.positions)
        assert np.array_equal(got, want)
        switches += int((want[..., 0] != x[..., 0]).sum())
    assert switches > 10
    assert np.array_equal(ctrl.raw_heading(x), np.zeros((2, 3)))


def test_lawnmower_switches_on_arrival_and_on_timeout_from_random_states():
    sim = lawnmower_sim(count=2)
    ctrl = sim.controllers[0]
    rng = np.random.default_rng(0)
    plan, count = ctrl.plans, ctrl.counts
    x = np.stack([rng.integers(0, count.min(), (50, 2)).astype(float), rng.uniform(0, 10, (50, 2)),
                  rng.uniform(0, 10, (50, 2))], axis=-1)
    near = plan[np.arange(2)[None, :], x[..., 0].astype(int)] + rng.normal(0, 0.02, (50, 2, 2))
    pos = np.where(rng.random((50, 2, 1)) < 0.5, near, rng.uniform(0, 10, (50, 2, 2)))
    got = ctrl.advance(x, 0.05, rng, positions=pos)
    want = ref.lawnmower_advance(plan, count, ctrl.speed, ctrl.patience, ctrl.slack, x, 0.05, pos)
    assert np.array_equal(got, want)
    assert 10 < (want[..., 0] != x[..., 0]).sum() < 90
    p0, p1, p2 = ctrl.params
    for e, j in ((0, 0), (7, 1), (31, 0)):
        row = pk.advance_one(ctrl.kind, p0, p1, p2, *x[e, j], 0.05, 0.0, 0.0, *pos[e, j], plan, j, int(count[j]))
        assert row == tuple(want[e, j])
        assert pk.raw_heading_one(ctrl.kind, x[e, j, 0], *pos[e, j], plan, j) == pytest.approx(
            float(ref.lawnmower_raw_heading(plan, x, pos)[e, j]), abs=TOL)
    with pytest.raises(ValueError, match="positions"):
        ctrl.advance(x, 0.05, rng)
    with pytest.raises(ValueError, match="plan"):
        ctrl.advance(np.zeros((1, 5, 3)), 0.05, rng, positions=np.zeros((1, 5, 2)))


@pytest.mark.parametrize("mode", ["state", "phase", "velocity"])
def test_heading_maps_equal_the_reference(mode):
    rng = np.random.default_rng(4)
    x, dx = rng.normal(size=(3, 5, 4)), rng.normal(size=(3, 5, 4))
    h = HeadingMap(mode, 2, (3, 1))
    np.testing.assert_allclose(h.raw(x, dx), ref.raw_heading(mode, 2, (3, 1), x, dx), atol=TOL, rtol=0)
    assert raw_angle(MODE_CODES[mode], x[1, 2, 2], x[1, 2, 3], x[1, 2, 1], dx[1, 2, 3], dx[1, 2, 1]) == pytest.approx(
        float(ref.raw_heading(mode, 2, (3, 1), x[1, 2], dx[1, 2])), abs=TOL)
    with pytest.raises(IndexError):
        HeadingMap(mode, 7, (9, 1)).raw(x, dx)


def test_velocity_mode_needs_the_derivative_and_embed_is_the_embedding():
    with pytest.raises(ValueError, match="derivative"):
        HeadingMap("velocity", 0, (0, 1)).raw(np.zeros((1, 2, 3)))
    assert embed(-1.0, 2.0, 0.5, 0.25) == ref.embed(-1.0, 2.0, 0.5, 0.25) == -0.75


def grid_with_a_hole():
    free = box(0, 0, 10, 8).difference(Point(5, 4).buffer(1.5))
    return CoverageGrid(free, (0, 0, 10, 8), 0.25, 0.3)


def test_coverage_bias_equals_the_reference_on_random_maps():
    grid = grid_with_a_hole()
    rng = np.random.default_rng(9)
    E, N = 20, 40
    robot_map = rng.random((E, N, grid.n_cells)) < 0.5
    pos = rng.uniform(-1, 11, (E, N, 2))                           # some robots off the grid
    head = rng.uniform(-10, 10, (E, N))
    gain = np.where(rng.random(N) < 0.2, 0.0, rng.uniform(0.5, 3, N))
    look, angle = rng.uniform(0.2, 2, N), rng.uniform(0.1, 1.2, N)
    got = coverage_bias_turn(grid, robot_map, pos, head, gain, look, angle)
    want = ref.coverage_bias_turn(grid, robot_map, pos, head, gain, look, angle)
    assert np.array_equal(got, want)
    assert (got > 0).sum() > 20 and (got < 0).sum() > 20 and (got == 0).sum() > 20


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
def test_coverage_bias_of_non_finite_positions_is_no_turn_like_the_reference():
    grid = grid_with_a_hole()
    pos = np.array([[[np.nan, 1.0], [np.inf, 2.0], [-np.inf, 2.0], [1e300, 1e300]]])
    head, one = np.zeros((1, 4)), np.ones(4)
    rmap = np.zeros((1, 4, grid.n_cells), bool)
    got = coverage_bias_turn(grid, rmap, pos, head, one, one, one)
    assert np.array_equal(got, ref.coverage_bias_turn(grid, rmap, pos, head, one, one, one))
    with pytest.raises(ValueError, match="robot_map"):
        coverage_bias_turn(grid, rmap[:, :, :-1], pos, head, one, one, one)


@njit
def _bias_of_robot(grid_args, rmap, px, py, th):
    free, ox, oy, cell, nx, ny = grid_args
    return coverage_bias_one(px, py, th, 2.0, 1.0, 0.8, rmap, 0, 1, free, ox, oy, cell, nx, ny)


def test_the_per_robot_rule_runs_inside_other_compiled_code():
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    left = grid.centres[:, 1] > 5.5
    args = (grid.free_mask, float(grid.origin[0]), float(grid.origin[1]), grid.cell_size, grid.nx, grid.ny)
    maps = np.ones((1, 2, grid.n_cells), bool)                          # robot 0 has covered everything
    maps[0, 1] = ~left                                                  # robot 1: only the left is uncovered
    assert _bias_of_robot(args, maps, 5.0, 5.0, 0.0) == 2.0
    maps[0, 1] = True
    assert _bias_of_robot(args, maps, 5.0, 5.0, 0.0) == 0.0
