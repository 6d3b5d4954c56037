"""The coverage-bias team strategy: the turn rule, and that a map-sharing biased team covers faster."""

import numpy as np
from shapely.geometry import box

import swarmsearch as ss
from swarmsearch.world.coverage import CoverageGrid
from swarmsearch.team.steering import coverage_bias_turn


def test_turn_rule_toward_the_uncovered_side():
    grid = CoverageGrid(box(0, 0, 10, 10), (0, 0, 10, 10), 0.5, 0.25)
    pos = np.array([[[5.0, 5.0]]])
    heading = np.zeros((1, 1))                     # facing +x
    one = np.ones(1)
    args = dict(gain=2.0 * one, lookahead=1.0 * one, angle=0.8 * one)
    cells = grid.centres
    ahead = np.linalg.norm(cells - [6.0, 5.0], axis=1) < 0.4
    left = cells[:, 1] > 5.5
    covered = np.zeros((1, 1, grid.n_cells), bool)
    covered[0, 0] = ~left                          # everything but the left half-plane is covered
    assert coverage_bias_turn(grid, covered, pos, heading, **args)[0, 0] == 2.0
    covered[0, 0] = left | ahead                   # only the right is uncovered
    assert coverage_bias_turn(grid, covered, pos, heading, **args)[0, 0] == -2.0
    covered[0, 0] = ~ahead                         # ahead is uncovered: go on
    assert coverage_bias_turn(grid, covered, pos, heading, **args)[0, 0] == 0.0
    covered[0, 0] = True                           # all covered: the chaos decides
    assert coverage_bias_turn(grid, covered, pos, heading, **args)[0, 0] == 0.0
    covered[0, 0] = ~left
    assert coverage_bias_turn(grid, covered, pos, heading, gain=0 * one, lookahead=one, angle=0.8 * one)[0, 0] == 0.0
    # walls count as covered: ahead is the wall, the right is covered, the left is open: turn left
    near_wall = np.array([[[9.2, 5.0]]])
    covered[0, 0] = cells[:, 1] < 5.0
    assert coverage_bias_turn(grid, covered, near_wall, heading, **args)[0, 0] == 2.0


def square_team(bias, share, comm_range=100.0, n=4):
    return ss.load_scenario("open-square", sim__dt=0.05, robots__0__count=n, robots__0__coverage_bias=bias,
                            comms={"range": comm_range, "share_coverage": share})


def test_zero_bias_is_the_plain_chaotic_team_bit_for_bit():
    plain = ss.Simulator(ss.load_scenario("open-square", sim__dt=0.05), n_envs=2, seed=4)
    zero = ss.Simulator(square_team(0.0, False, comm_range=0.0), n_envs=2, seed=4)
    plain.step(400)
    zero.step(400)
    assert np.array_equal(plain.positions, zero.positions)


def test_a_map_sharing_biased_team_covers_faster_than_independent_robots():
    steps = 4000  # 200 s
    cov = {}
    for label, bias, share in (("independent", 0.0, False), ("own-map", 5.0, False), ("shared-map", 5.0, True)):
        sim = ss.Simulator(square_team(bias, share), n_envs=4, seed=11)
        sim.step(steps)
        cov[label] = sim.coverage.mean()
    assert cov["shared-map"] > cov["independent"] + 0.05, cov
    assert cov["shared-map"] > cov["own-map"], cov
