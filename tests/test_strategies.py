"""Team strategies (swarmsearch.team.strategies): the compiled turn rules against plain references, and
what each does to a team's search, with numbers."""

import math

import numpy as np
import pytest
from scipy import stats
from shapely.geometry import box

import swarmsearch as ss
from swarmsearch.bench import metrics as mx
from swarmsearch.bench.jobs import with_planner, with_robots
from swarmsearch.config.presets import apply_preset, load_preset
from swarmsearch.config.scenario import derive, load_scenario_dict
from swarmsearch.schema.spec import table_dict
from swarmsearch.team.neighbors import neighbor_pairs
from swarmsearch.team.strategy_kernels import (_nearest_uncovered, dispersion_add, frontier_add, probe_unsearched,
                                               sweep_add, territory_add)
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
    dispersion_add(env, i, j, pos, pos, heading, np.array([3.0, 3.0]), 5.0, np.zeros((1, 2, 2)), out)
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
    dispersion_add(env, i, j, pos, pos, heading, gain, 4.0, np.zeros((5, 40, 2)), out)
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
    territory_add(np.zeros((0, 0), np.int64), pos, pos, heading, gain, look, angle, known, *grid_args(grid), out)
    # ahead (7, 5) and right (6.39, 3.57) are nearer the teammate, left (6.39, 6.43) is its own: +2 (left)
    assert out[0] == pytest.approx([2.0, 0.0])
    out[:] = 0.0
    territory_add(np.zeros((0, 0), np.int64), pos, pos, np.full((1, 2), np.pi), gain, look, angle, known,
                  *grid_args(grid), out)
    assert out[0, 0] == 0.0                                        # facing away: every probe is its own


def test_territory_learns_positions_only_over_the_radio_component():
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    start = np.array([[[1.0, 1.0], [2.0, 1.0], [9.0, 9.0]]])
    known = np.array(np.broadcast_to(start[:, None], (1, 3, 3, 2)))
    now = start + 0.5
    labels = np.array([[0, 0, 1]])                                 # robots 0 and 1 linked, 2 alone
    gain = np.ones(3)
    territory_add(labels, now, now, np.zeros((1, 3)), gain, np.ones(3), np.full(3, 0.8), known, *grid_args(grid),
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
        got = _nearest_uncovered(p[0], p[1], 4.0, 0.0, maps, 0, 0, *grid_args(grid), walls)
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


def unsearched_reference(grid, maps, q, radius):
    """In numpy: q in a free cell not covered, and no covered free cell whose centre is within ``radius`` of q."""
    ix, iy = int(math.floor((q[0] - grid.origin[0]) / grid.cell_size)), int(math.floor((q[1] - grid.origin[1]) / grid.cell_size))
    if not (0 <= ix < grid.nx and 0 <= iy < grid.ny):
        return 0.0
    own = iy * grid.nx + ix
    if not grid.free_mask[own] or maps[own]:
        return 0.0
    near = np.linalg.norm(grid.centres - q, axis=1) <= radius
    return 0.0 if (near & grid.free_mask & maps).any() else 1.0


def test_a_probe_is_unsearched_only_when_its_whole_disk_is_uncovered():
    grid, _ = frontier_setup(obstacles=[[[3.0, 3.0], [7.0, 3.0], [7.0, 3.4], [3.0, 3.4]]])
    rng = np.random.default_rng(11)
    seen = {0.0: 0, 1.0: 0}
    for trial in range(300):
        maps = rng.random(grid.n_cells) < rng.choice([0.005, 0.02, 0.1])
        q, r = rng.uniform(-0.5, 10.5, 2), float(rng.choice([0.0, 0.3, 0.5, 0.75, 1.2]))
        got = probe_unsearched(q[0], q[1], r, maps[None, None], 0, 0, *grid_args(grid))
        want = unsearched_reference(grid, maps, q, r)
        assert got == want, (trial, q, r)
        seen[want] += 1
    assert min(seen.values()) > 50, seen                          # both answers were tested
    maps = np.zeros(grid.n_cells, bool)
    maps[cell_of(grid, 5.1, 5.1)] = True                           # one covered cell, centred at (5.25, 5.25)
    one = lambda x, y, r: probe_unsearched(x, y, r, maps[None, None], 0, 0, *grid_args(grid))
    assert one(6.0, 5.25, 0.7) == 1.0 and one(6.0, 5.25, 0.8) == 0.0  # its centre 0.75 m away
    assert one(5.25, 5.25, 0.0) == 0.0 and one(4.1, 5.3, 0.0) == 1.0


def run_sweep(grid, walls, maps, pos, heading, gain=3.0, radius=0.5, reach=1.0, far=5.0):
    target, wait, out = np.full((1, 1), -1, np.int64), np.zeros((1, 1), np.int64), np.zeros((1, 1))
    one = np.ones(1)
    sweep_add(pos, heading, gain * one, radius * one, reach * one, 0.5 * one, 0.8 * one, far * one,
              np.full(1, 20, np.int64), maps, *grid_args(grid), walls, target, wait, out)
    return out[0, 0], int(target[0, 0]), int(wait[0, 0])


def test_the_sweep_turns_to_unsearched_ground_then_heads_for_it_then_fills_the_gaps():
    grid, walls = frontier_setup()
    pos, heading = np.array([[[5.0, 5.0]]]), np.zeros((1, 1))     # facing +x
    maps = np.zeros((1, 1, grid.n_cells), bool)
    assert run_sweep(grid, walls, maps, pos, heading) == (0.0, -1, 0)  # unsearched all round: no turn
    # probes 1 m ahead at 0, +-0.8 rad: ahead (6, 5) and right (5.70, 4.28) near covered cells, left (5.70, 5.72) not
    maps[0, 0, cell_of(grid, 6.0, 5.0)] = True
    maps[0, 0, cell_of(grid, 5.7, 4.28)] = True
    assert run_sweep(grid, walls, maps, pos, heading) == (3.0, -1, 0)
    assert run_sweep(grid, walls, maps, pos, np.full((1, 1), math.pi))[0] == 0.0  # facing away: all unsearched
    # everything covered but a 2 x 2 block of cells 3 m off: no probe sees unsearched ground, the robot heads
    # for the nearest cell of the block whose centre has no covered cell within 0.5 m (none of the four: each
    # has covered neighbours 0.5 m away) -> with radius 0.2 the block's nearest cell
    maps[:] = True
    block = [cell_of(grid, x, y) for x in (5.1, 5.6) for y in (8.1, 8.6)]  # centres (5.25|5.75, 8.25|8.75)
    maps[0, 0, block] = False
    turn, target, wait = run_sweep(grid, walls, maps, pos, heading, radius=0.2)
    bearing = math.atan2(8.25 - 5.0, 5.25 - 5.0)
    assert target == cell_of(grid, 5.1, 8.1) and turn == pytest.approx(3.0 * math.sin(bearing)) and wait == 0
    # radius 0.5: no unsearched cell anywhere; the search waits 20 steps and the coverage bias's rule on
    # uncovered cells (0.5 m ahead) decides: none of its probes is uncovered here -> no turn
    assert run_sweep(grid, walls, maps, pos, heading, radius=0.5) == (0.0, -1, 20)
    maps[0, 0, cell_of(grid, 5.0 + 0.5 * math.cos(0.8), 5.0 + 0.5 * math.sin(0.8))] = False  # the left probe's cell
    assert run_sweep(grid, walls, maps, pos, heading, radius=0.5) == (3.0, -1, 20)


def test_ring_search_with_a_search_radius_finds_the_nearest_unsearched_cell():
    grid, walls = frontier_setup()
    rng = np.random.default_rng(8)
    centres = grid.centres
    hits = 0
    for trial in range(30):
        maps = rng.random(grid.n_cells) < 0.4
        p = rng.uniform(0.5, 9.5, 2)
        got = _nearest_uncovered(p[0], p[1], 4.0, 0.5, maps[None, None], 0, 0, *grid_args(grid), walls)
        d = np.linalg.norm(centres - p, axis=1)
        ok = np.array([unsearched_reference(grid, maps, c, 0.5) == 1.0 for c in centres]) & (d <= 4.0)
        if not ok.any():
            assert got == -1
        else:
            hits += 1
            assert d[got] == pytest.approx(d[ok].min()) and ok[got], trial
    assert hits > 10


# ---------------------------------------------------------------------------- what the strategies do


def team(n, planner, strategy=None, comms=None, scenario="open-square"):
    """``n`` robots of ``planner`` (a preset) in ``scenario`` at dt = 0.05 s, every group with ``strategy``."""
    sc = with_planner(with_robots(ss.load_scenario(scenario, sim__dt=0.05), n), planner)
    groups = [dict(table_dict(g), strategy=strategy) if strategy else table_dict(g) for g in sc.robots]
    return derive(sc, robots=groups, **({"comms": comms} if comms else {}))


def first_90(sim, max_steps):
    """Per env: the time of the first step with 90 % coverage, and the redundancy then."""
    free = sim.grid.free_mask
    t90, red = np.full(sim.n_envs, np.nan), np.full(sim.n_envs, np.nan)
    for _ in range(max_steps):
        sim.step()
        for e in np.nonzero(np.isnan(t90) & (sim.coverage >= 0.9))[0]:
            t90[e], red[e] = sim.time, sim.visits[e][free].sum() / sim.covered[e][free].sum()
        if not np.isnan(t90).any():
            break
    return t90, red


def test_zero_gains_are_the_run_without_strategies_bit_for_bit():
    plain = ss.Simulator(team(4, "lorenz-search-team"), n_envs=2, seed=4)
    zero = ss.Simulator(team(4, "lorenz-search-team", {"dispersion": 0.0, "territory": 0.0, "frontier": 0.0}),
                        n_envs=2, seed=4)
    assert not zero.strategies.on
    plain.step(300)
    zero.step(300)
    assert np.array_equal(plain.positions, zero.positions) and np.array_equal(plain.phi, zero.phi)
    assert team(4, "lorenz-search-team").hash == apply_preset(
        with_robots(ss.load_scenario("open-square", sim__dt=0.05), 4), load_preset("lorenz-search-team")).hash


def test_dispersion_spreads_the_team():
    """8 unbiased chaotic robots, 5 m radio, 6 envs, 100 s: the mean distance between robots (all pairs,
    averaged over the last 80 s) is 7.4 m without dispersion and 11.1 m with 2 rad/s (uniformly spread
    points in the 20 m square: 10.4 m)."""
    iu = np.triu_indices(8, 1)
    mean = {}
    for gain in (0.0, 2.0):
        sim = ss.Simulator(team(8, "lorenz-plain", {"dispersion": gain} if gain else None, comms={"range": 5.0}),
                           n_envs=6, seed=3)
        samples = []
        for k in range(100):
            sim.step(20)
            if k >= 20:
                p = sim.positions
                samples.append(np.linalg.norm(p[:, iu[0]] - p[:, iu[1]], axis=-1).mean(axis=1))
        mean[gain] = np.mean(samples, axis=0)                     # (E,)
    assert mean[2.0].min() > mean[0.0].max(), mean
    assert mean[2.0].mean() > 1.3 * mean[0.0].mean(), mean


def test_territory_lowers_the_redundancy_at_90_percent():
    """16 robots with their own coverage maps (lorenz-search) and a 5 m radio that carries only positions,
    6 envs: visits per covered cell when the team first covers 90 % fall from 2.85 to 2.53 with territory
    at 5 rad/s (Welch's t-test p < 0.01)."""
    red = {}
    for gain in (0.0, 5.0):
        sim = ss.Simulator(team(16, "lorenz-search", {"territory": gain} if gain else None, comms={"range": 5.0}),
                           n_envs=6, seed=5)
        red[gain] = first_90(sim, 6000)[1]
    assert np.isfinite(red[0.0]).all() and np.isfinite(red[5.0]).all()
    assert red[5.0].mean() < red[0.0].mean() - 0.2, red
    assert stats.ttest_ind(red[5.0], red[0.0], equal_var=False, alternative="less").pvalue < 0.01, red


def test_frontier_lowers_t90():
    """4 robots sharing maps (lorenz-search-team) in the cluttered yard, 4 envs: median T90 falls from
    about 160 s to about 110 s with the frontier at 5 rad/s within 10 m (every env faster)."""
    t90 = {}
    for gain in (0.0, 5.0):
        strategy = {"frontier": gain, "frontier_radius": 10.0} if gain else None
        sim = ss.Simulator(team(4, "lorenz-search-team", strategy, scenario="cluttered"), n_envs=4, seed=2)
        t90[gain] = first_90(sim, 8000)[0]
    assert np.isfinite(t90[5.0]).all()
    assert np.nanmax(t90[5.0]) < np.nanmin(np.where(np.isnan(t90[0.0]), np.inf, t90[0.0])), t90
    assert np.median(t90[5.0]) < 0.8 * np.median(t90[0.0]), t90


def searched_fraction(sc, seed, steps, reach=0.5, n_envs=4):
    """Per env: the fraction of free cell centres within ``reach`` of the robots' path (sampled every step)
    after ``steps`` steps, and the coverage then."""
    sim = ss.Simulator(sc, n_envs=n_envs, seed=seed)
    centres, free = sim.grid.centres[sim.grid.free_mask], sim.grid.free_mask
    near = np.zeros((n_envs, len(centres)), bool)
    for _ in range(steps):
        sim.step()
        d2 = ((centres[None, :, None, :] - sim.positions[:, None, :, :]) ** 2).sum(-1).min(-1)  # (E, cells)
        near |= d2 <= reach * reach
    return near.mean(axis=1), sim.coverage


def test_the_sweep_searches_more_ground_per_metre_than_the_coverage_bias():
    """One lorenz-swarm robot in the open square (0.25 m sensor), 4 envs, 300 s: the free ground within 0.5 m
    of its path (the radius within which a hidden target of the search-scale arenas is found) is 64-68 %
    with the sweep (search radius 0.5 m) against 52-57 % with the coverage bias at 10 rad/s in its place
    (every env more, 1.17x on average), while its coverage map reads 36-37 % against 37.5-38 % (the sweep
    leaves gaps between its passes)."""
    base = team(1, "lorenz-swarm")
    g = table_dict(base.robots[0])
    assert g["coverage_bias"] == 0.0 and g["strategy"]["sweep"] > 0.0
    bias = derive(base, robots=[dict(g, coverage_bias=10.0, strategy=dict(g["strategy"], sweep=0.0))])
    searched, coverage = {}, {}
    for name, sc in (("sweep", base), ("bias", bias)):
        searched[name], coverage[name] = searched_fraction(sc, 6, 6000)
    assert searched["sweep"].min() > searched["bias"].max(), searched
    assert searched["sweep"].mean() > 1.1 * searched["bias"].mean(), searched
    assert coverage["sweep"].mean() < coverage["bias"].mean(), coverage


def test_the_chaotic_oscillator_still_drives_the_heading():
    """lorenz-swarm (every strategy on), 8 robots: the oscillators run exactly as without strategies; a
    1e-9 nudge of one robot's Lorenz state grows at lambda1 (the slope of log |dx| against oscillator time
    while 1e-7 < |dx| < 1e-1: measured 0.67, one trajectory with its alignment transient, against the 0.906 of
    Lorenz's system; bounds 0.5-1.3) and ends 14 m away after 600 s; the entropy rate of the team's coarse
    cells (1 m, sampled every 0.5 s) stays within 15 % of the same team's without strategies (measured: 1.80
    against 1.86 bits; 1.87 with the coverage bias in the sweep's place)."""
    lam = ss.lyapunov_spectrum(ss.oscillators.make("lorenz"), np.array([1.0, 1.0, 20.0]), dt=0.01,
                               t_transient=10.0, t_total=200.0)[0]
    assert lam > 0.8
    swarm, steps = team(8, "lorenz-swarm"), 12000                 # 600 s
    sim = ss.Simulator(swarm, n_envs=2, seed=[9, 9])
    bare = ss.Simulator(team(8, "lorenz-search-team"), n_envs=1, seed=9)
    sim.states[0][1, 0, 0] += 1e-9
    sim.refresh_headings()
    scale = swarm.robots[0].heading.time_scale
    cells = [mx.coarse_cells(sim.positions[0], sim.arena.bounds, 4.0 * 0.25)]
    bare_cells = [mx.coarse_cells(bare.positions[0], bare.arena.bounds, 4.0 * 0.25)]
    t, logd = [], []
    for k in range(steps // 10):
        sim.step(10)
        bare.step(10)
        if k == 199:                                              # the strategies never touch the oscillator
            assert np.array_equal(sim.states[0][0], bare.states[0][0])
        cells.append(mx.coarse_cells(sim.positions[0], sim.arena.bounds, 4.0 * 0.25))
        bare_cells.append(mx.coarse_cells(bare.positions[0], bare.arena.bounds, 4.0 * 0.25))
        d = np.linalg.norm(sim.states[0][1, 0] - sim.states[0][0, 0])
        if 1e-7 < d < 1e-1:
            t.append(sim.time * scale)
            logd.append(math.log(d))
    slope = np.polyfit(t, logd, 1)[0]
    assert len(t) > 100 and 0.5 < slope < 1.3, (len(t), slope)
    assert np.linalg.norm(sim.positions[1, 0] - sim.positions[0, 0]) > 1.0
    shape = mx.coarse_shape(sim.arena.bounds, 4.0 * 0.25)
    h, h_bare = mx.entropy_rate(np.array(cells), shape), mx.entropy_rate(np.array(bare_cells), shape)
    assert h >= 0.85 * h_bare and h > 1.0, (h, h_bare)


def test_dispersion_without_a_radio_is_a_one_line_error():
    with pytest.raises(ss.ScenarioError, match=r"robots\[0\]\.strategy\.dispersion: .*\[comms\] range > 0"):
        ss.load_scenario("open-square", robots__0__strategy={"dispersion": 1.0})
    with pytest.raises(ss.ScenarioError, match=r"robots\[0\]\.strategy\.frontier_radius"):
        ss.load_scenario("open-square", robots__0__strategy={"frontier": 1.0, "frontier_radius": 0.0})
    with pytest.raises(ss.ScenarioError, match=r"robots\[0\]\.strategy\.sweep_lookahead: 0\.6 m must exceed"):
        ss.load_scenario("open-square", robots__0__strategy={"sweep": 1.0, "sweep_radius": 0.5, "sweep_lookahead": 0.6})
    ss.load_scenario("open-square", robots__0__strategy={"sweep": 1.0, "sweep_radius": 0.5, "sweep_lookahead": 1.0})


def test_a_restarted_env_runs_like_a_fresh_one_with_every_strategy():
    sc = team(4, "lorenz-swarm")
    sim = ss.Simulator(sc, n_envs=2, seed=[1, 2])
    sim.step(200)
    sim.reset_envs([1], seeds=[7])
    fresh = ss.Simulator(sc, n_envs=1, seed=7)
    sim.step(300)
    fresh.step(300)
    assert np.array_equal(sim.positions[1], fresh.positions[0])
    assert np.array_equal(sim.robot_map[1], fresh.robot_map[0])


# ---------------------------------------------------------------------------- what the strategies read: reports


def dispersion_reported_reference(pos, rep, heading, gain, r):
    """All pairs linked by true distance ``<= r``, in numpy: R_n = sum_m (1 - d/r)_+ (p_n - q_m) / d, ``q_m`` the
    reported position of m, ``d = |p_n - q_m|``."""
    true_d = np.linalg.norm(pos[:, :, None, :] - pos[:, None, :, :], axis=-1)
    d = pos[:, :, None, :] - rep[:, None, :, :]                   # (E, N, N, 2) p_n - q_m
    dist = np.linalg.norm(d, axis=-1)
    N = pos.shape[1]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where((true_d <= r) & ~np.eye(N, dtype=bool) & (dist > 0), np.maximum(0.0, 1.0 - dist / r) / dist, 0.0)
    R = (w[..., None] * d).sum(axis=2)
    m = np.linalg.norm(R, axis=-1)
    delta = np.arctan2(R[..., 1], R[..., 0]) - heading
    s, c = np.sin(delta), np.cos(delta)
    factor = np.where(c >= 0, s, np.where(s >= 0, 1.0, -1.0))
    return np.where(m > 0, gain * np.minimum(1.0, m) * factor, 0.0)


def test_the_rules_read_the_teammates_reports_and_the_robots_own_true_position():
    rng = np.random.default_rng(11)
    E, N = 3, 12
    pos = rng.uniform(0, 10, (E, N, 2))
    rep = pos + rng.normal(0.0, 1.0, (E, N, 2))
    heading = rng.uniform(-np.pi, np.pi, (E, N))
    gain = rng.uniform(0.5, 2, N)
    env, i, j = neighbor_pairs(pos, 4.0)                           # the radio links true distances

    def disp(reported):
        out = np.zeros((E, N))
        dispersion_add(env, i, j, pos, reported, heading, gain, 4.0, np.zeros((E, N, 2)), out)
        return out

    noisy = disp(rep)
    assert np.abs(noisy - dispersion_reported_reference(pos, rep, heading, gain, 4.0)).max() < 1e-12
    assert np.abs(noisy - disp(pos)).max() > 0.1                  # the reports matter
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    labels = rng.integers(0, 3, (E, N))

    def terr(reported):
        known = np.full((E, N, N, 2), np.nan)
        out = np.zeros((E, N))
        territory_add(labels, pos, reported, heading, gain, np.full(N, 1.5), np.full(N, 0.8), known,
                      *grid_args(grid), out)
        return out, known

    t_noisy, known = terr(rep)
    linked = (labels[:, :, None] == labels[:, None, :]) & ~np.eye(N, dtype=bool)
    for e, n, m in zip(*np.nonzero(linked)):
        assert np.array_equal(known[e, n, m], rep[e, m])           # a teammate: its report
    for n in range(N):
        assert np.array_equal(known[:, n, n], pos[:, n])           # itself: the truth
    # a robot's own report never enters its own rule: moving it moves only the others' turns
    for n in range(N):
        moved = rep.copy()
        moved[:, n] += rng.normal(0.0, 3.0, (E, 2))
        assert np.array_equal(disp(moved)[:, n], noisy[:, n])
        assert np.array_equal(terr(moved)[0][:, n], t_noisy[:, n])
    assert np.count_nonzero(noisy) > E * N // 2 and np.count_nonzero(t_noisy) > 0


def noisy_team(gain, noise, n=8, planner="lorenz-plain", rule="dispersion"):
    """``team`` with a 5 m radio, every group with ``{rule: gain}`` and ``report_noise = noise`` [m]."""
    sc = team(n, planner, {rule: gain} if gain else None, comms={"range": 5.0})
    return derive(sc, robots=[dict(table_dict(g), report_noise=noise) for g in sc.robots])


def test_report_noise_weakens_dispersion():
    """The team of test_dispersion_spreads_the_team (8 robots, 5 m radio, dispersion 2 rad/s), 12 envs, 100 s,
    robots reporting their positions with noise: the mean pair distance (last 80 s) is 8.0 m without
    dispersion, 11.15 m with it and exact reports, 11.2 m at 1 m noise (no measurable loss) and 10.1 m at
    5 m noise (the radio's range: the gain over no dispersion falls from 3.1 m to 2.1 m, Welch's p < 0.001)."""
    iu = np.triu_indices(8, 1)
    mean = {}
    for gain, noise in ((0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (2.0, 5.0)):
        sim = ss.Simulator(noisy_team(gain, noise), n_envs=12, seed=3)
        assert sim.reports.on == (noise > 0)
        samples = []
        for k in range(100):
            sim.step(20)
            if k >= 20:
                p = sim.positions
                samples.append(np.linalg.norm(p[:, iu[0]] - p[:, iu[1]], axis=-1).mean(axis=1))
        mean[noise if gain else None] = np.mean(samples, axis=0)  # (E,)
    base = mean[None].mean()
    gain_exact, gain_noisy = mean[0.0].mean() - base, mean[5.0].mean() - base
    assert gain_exact > 2.5 and 0.4 * gain_exact < gain_noisy < 0.8 * gain_exact, mean
    assert stats.ttest_ind(mean[5.0], mean[0.0], equal_var=False, alternative="less").pvalue < 1e-3, mean
    assert abs(mean[1.0].mean() - mean[0.0].mean()) < 0.4, mean


def test_report_noise_undoes_territory():
    """The team of test_territory_lowers_the_redundancy_at_90_percent (16 lorenz-search robots, 5 m radio,
    territory 5 rad/s), 6 envs: visits per covered cell at 90 % coverage are 2.85 without territory and 2.53
    with it and exact reports; with 20 m report noise (the team's Voronoi cells drawn anew from random
    positions every step) 2.93, back at the level of no territory (measured 2.62 at 5 m)."""
    red = {}
    for gain, noise in ((0.0, 0.0), (5.0, 0.0), (5.0, 20.0)):
        sim = ss.Simulator(noisy_team(gain, noise, n=16, planner="lorenz-search", rule="territory"), n_envs=6, seed=5)
        red[(gain, noise)] = first_90(sim, 6000)[1]
    assert all(np.isfinite(r).all() for r in red.values()), red
    none, exact, noisy = red[(0.0, 0.0)], red[(5.0, 0.0)], red[(5.0, 20.0)]
    assert noisy.mean() > exact.mean() + 0.2, red
    assert stats.ttest_ind(noisy, exact, equal_var=False, alternative="greater").pvalue < 0.01, red
    assert abs(noisy.mean() - none.mean()) < 0.5 * (none.mean() - exact.mean()), red
