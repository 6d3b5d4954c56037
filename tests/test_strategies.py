"""Team strategies (swarmsearch.team.strategies): the compiled turn rules against plain references, and
what each does to a team's search, with numbers."""

import math

import numpy as np
import pytest
from shapely.geometry import box

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.team.neighbors import neighbor_pairs
from swarmsearch.team.strategy_kernels import _nearest_uncovered, dispersion_add, frontier_add, territory_add
from swarmsearch.world.coverage import CoverageGrid


def grid_args(grid):
    return (np.ascontiguousarray(grid.free_mask), float(grid.origin[0]), float(grid.origin[1]), float(grid.cell_size),
            int(grid.nx), int(grid.ny))


def cell_of(grid, x, y):
    return int(math.floor((y - grid.origin[1]) / grid.cell_size)) * grid.nx + int(math.floor((x - grid.origin[0]) / grid.cell_size))


def dispersion_reference(pos, heading, gain, r):
    """All pairs, in numpy: R_n = sum_m (1 - d/r)_+ (p_n - p_m) / d over d <= r."""
    d = pos[:, :, None, :] - pos[:, None, :, :]                    # (E, N, N, 2) p_n - p_m
    dist = np.linalg.norm(d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where((dist > 0) & (dist <= r), np.maximum(0.0, 1.0 - dist / r) / dist, 0.0)
    R = (w[..., None] * d).sum(axis=2)
    m = np.linalg.norm(R, axis=-1)
    delta = np.arctan2(R[..., 1], R[..., 0]) - heading
    s, c = np.sin(delta), np.cos(delta)
    factor = np.where(c >= 0, s, np.where(s >= 0, 1.0, -1.0))
    return np.where(m > 0, gain * np.minimum(1.0, m) * factor, 0.0)


def test_dispersion_turns_away_from_a_neighbour():
    pos = np.array([[[0.0, 0.0], [2.0, 0.0]]])
    heading = np.full((1, 2), math.pi / 2)                         # both face +y
    out = np.zeros((1, 2))
    env, i, j = neighbor_pairs(pos, 5.0)
    dispersion_add(env, i, j, pos, heading, np.array([3.0, 3.0]), 5.0, np.zeros((1, 2, 2)), out)
    # away from the other is -x for robot 0 (a left turn), +x for robot 1; weight 1 - 2/5 = 0.6
    assert out[0] == pytest.approx([3.0 * 0.6, -3.0 * 0.6], abs=1e-12)


def test_dispersion_over_the_radio_pairs_equals_all_pairs():
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 20, (5, 40, 2))
    heading = rng.uniform(-np.pi, np.pi, (5, 40))
    gain = rng.uniform(0, 2, 40)
    gain[::7] = 0.0
    out = np.zeros((5, 40))
    env, i, j = neighbor_pairs(pos, 4.0)
    dispersion_add(env, i, j, pos, heading, gain, 4.0, np.zeros((5, 40, 2)), out)
    ref = dispersion_reference(pos, heading, gain, 4.0)
    assert np.abs(out - ref).max() < 1e-12
    assert np.count_nonzero(out) > 100                             # most robots had a neighbour


def test_territory_turns_back_into_its_own_cell():
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    pos = np.array([[[5.0, 5.0], [8.0, 4.5]]])
    heading = np.zeros((1, 2))                                     # robot 0 faces +x, toward its teammate
    gain, look, angle = np.array([2.0, 0.0]), np.full(2, 2.0), np.full(2, 0.8)
    known = np.array(np.broadcast_to(pos[:, None], (1, 2, 2, 2)))
    out = np.zeros((1, 2))
    territory_add(np.zeros((0, 0), np.int64), pos, heading, gain, look, angle, known, *grid_args(grid), out)
    # ahead (7, 5) and right (6.39, 3.57) are nearer the teammate, left (6.39, 6.43) is its own: +2 (left)
    assert out[0] == pytest.approx([2.0, 0.0])
    out[:] = 0.0
    territory_add(np.zeros((0, 0), np.int64), pos, np.full((1, 2), np.pi), gain, look, angle, known,
                  *grid_args(grid), out)
    assert out[0, 0] == 0.0                                        # facing away: every probe is its own


def test_territory_learns_positions_only_over_the_radio_component():
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    start = np.array([[[1.0, 1.0], [2.0, 1.0], [9.0, 9.0]]])
    known = np.array(np.broadcast_to(start[:, None], (1, 3, 3, 2)))
    now = start + 0.5
    labels = np.array([[0, 0, 1]])                                 # robots 0 and 1 linked, 2 alone
    gain = np.ones(3)
    territory_add(labels, now, np.zeros((1, 3)), gain, np.ones(3), np.full(3, 0.8), known, *grid_args(grid),
                  np.zeros((1, 3)))
    assert np.array_equal(known[0, 0], [now[0, 0], now[0, 1], start[0, 2]])
    assert np.array_equal(known[0, 1], [now[0, 0], now[0, 1], start[0, 2]])
    assert np.array_equal(known[0, 2], [start[0, 0], start[0, 1], now[0, 2]])


def frontier_setup(obstacles=()):
    sc = load_scenario_dict({"name": "room", "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]],
                                                          "obstacles": [list(map(list, o)) for o in obstacles]},
                                "sim": {"dt": 0.05, "cell_size": 0.5},
                                "robots": [{"count": 1, "start": [[2.0, 5.0]]}]})
    sim = ss.Simulator(sc, seed=0)
    w = sim.model.walls
    return sim.grid, (w.walls, w.wi, w.wf, w.cell_start, w.cell_walls)


def run_frontier(grid, walls, maps, pos, heading, gain=2.0, radius=5.0):
    target, wait, out = np.full((1, 1), -1, np.int64), np.zeros((1, 1), np.int64), np.zeros((1, 1))
    one = np.ones(1)
    frontier_add(pos, heading, gain * one, radius * one, 0.5 * one, 0.8 * one, np.full(1, 20, np.int64), maps,
                 *grid_args(grid), walls, target, wait, out)
    return out[0, 0], int(target[0, 0]), int(wait[0, 0])


def test_frontier_heads_for_the_nearest_uncovered_cell_in_sight():
    grid, walls = frontier_setup()
    pos, heading = np.array([[[2.0, 5.0]]]), np.zeros((1, 1))
    maps = np.ones((1, 1, grid.n_cells), bool)
    goal = cell_of(grid, 2.1, 8.1)              # the cell centred at (2.25, 8.25)
    maps[0, 0, goal] = False
    far = cell_of(grid, 9.6, 9.6)               # farther than the radius
    maps[0, 0, far] = False
    turn, target, _ = run_frontier(grid, walls, maps, pos, heading)
    bearing = math.atan2(8.25 - 5.0, 2.25 - 2.0)
    assert target == goal and turn == pytest.approx(2.0 * math.sin(bearing))
    # behind the robot: the full rate, toward the side it is on
    turn, _, _ = run_frontier(grid, walls, maps, pos, np.full((1, 1), -1.2))
    assert turn == 2.0
    # uncovered ground at hand (a probe sees it): the coverage bias's business, no frontier turn
    maps[0, 0, cell_of(grid, 2.5, 5.0)] = False
    assert run_frontier(grid, walls, maps, pos, heading)[:2] == (0.0, -1)


def test_frontier_ignores_cells_behind_a_wall_and_waits_after_a_failed_search():
    grid, walls = frontier_setup(obstacles=[[[0.5, 6.0], [6.0, 6.0], [6.0, 6.2], [0.5, 6.2]]])
    pos, heading = np.array([[[2.0, 5.0]]]), np.zeros((1, 1))
    maps = np.ones((1, 1, grid.n_cells), bool)
    maps[0, 0, cell_of(grid, 2.1, 8.1)] = False  # behind the wall
    turn, target, wait = run_frontier(grid, walls, maps, pos, heading)
    assert (turn, target, wait) == (0.0, -1, 20)


def test_ring_search_finds_the_nearest_visible_cell():
    grid, walls = frontier_setup(obstacles=[[[3.0, 3.0], [7.0, 3.0], [7.0, 3.4], [3.0, 3.4]]])
    rng = np.random.default_rng(5)
    centres = grid.centres
    for trial in range(40):
        maps = rng.random((1, 1, grid.n_cells)) < 0.97
        p = rng.uniform(0.5, 9.5, 2)
        if 2.9 < p[1] < 3.5:
            continue
        got = _nearest_uncovered(p[0], p[1], 4.0, maps, 0, 0, *grid_args(grid), walls)
        d = np.linalg.norm(centres - p, axis=1)
        ok = grid.free_mask & ~maps[0, 0] & (d <= 4.0)
        # in sight: the segment does not cross the obstacle's lower or upper edge line inside it
        lines = [(3.0, 3.4)]
        for k in np.nonzero(ok)[0]:
            q = centres[k]
            for y0 in lines[0]:
                if (p[1] - y0) * (q[1] - y0) < 0:
                    x = p[0] + (y0 - p[1]) * (q[0] - p[0]) / (q[1] - p[1])
                    if 3.0 <= x <= 7.0:
                        ok[k] = False
        if not ok.any():
            assert got == -1
        else:
            assert d[got] == pytest.approx(d[ok].min()), trial
