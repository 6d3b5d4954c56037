"""Coverage grid: footprint against brute force, monotone coverage, visits, reference curves."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from shapely.geometry import Polygon, box

from swarmsearch.world.coverage import CoverageGrid, koopman, sweep_limit


def brute_footprint(grid, positions, radius):
    out = []
    for e in range(positions.shape[0]):
        cells = set()
        for n in range(positions.shape[1]):
            d = np.linalg.norm(grid.centres - positions[e, n], axis=1)
            cells |= set(np.nonzero((d <= radius[n]) & grid.free_mask)[0].tolist())
        out.append(cells)
    return out


@pytest.mark.parametrize("cell,r", [(0.5, 0.25), (0.5, 1.3), (0.3, 0.2), (1.0, 0.6)])
def test_footprint_matches_brute_force(cell, r):
    free = box(0, 0, 10, 7).difference(box(3, 3, 5, 5))
    grid = CoverageGrid(free, (0, 0, 10, 7), cell, r)
    rng = np.random.default_rng(1)
    pos = rng.uniform([-1, -1], [11, 8], size=(3, 20, 2))
    radius = np.full(20, r)
    fp = grid.footprint(pos, radius)
    expect = brute_footprint(grid, pos, radius)
    for e in range(3):
        got = set(fp[e][fp[e] >= 0].tolist())
        assert got == expect[e]


def test_free_mask_excludes_obstacles():
    free = box(0, 0, 4, 4).difference(box(1, 1, 3, 3))
    grid = CoverageGrid(free, (0, 0, 4, 4), 0.5, 0.25)
    assert grid.n_cells == 64
    assert grid.n_free == 64 - 16
    assert grid.free_mask.reshape(8, 8)[3, 3] == False  # noqa: E712 - centre (1.75, 1.75) in the obstacle


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_coverage_never_decreases_and_visits_count_entries(seed):
    rng = np.random.default_rng(seed)
    free = Polygon([(0, 0), (6, 0), (6, 6), (3, 3), (0, 6)])
    grid = CoverageGrid(free, free.bounds, 0.4, 0.5)
    covered = np.zeros((2, grid.n_cells), bool)
    visits = np.zeros((2, grid.n_cells), np.int64)
    pos = rng.uniform(0, 6, size=(2, 5, 2))
    radius = np.full(5, 0.5)
    prev = None
    last = grid.fraction(covered)
    for _ in range(30):
        fp = grid.footprint(pos, radius)
        grid.mark(covered, visits, fp, prev)
        frac = grid.fraction(covered)
        assert np.all(frac >= last)
        last, prev = frac, fp
        pos = pos + rng.normal(0, 0.2, size=pos.shape)
    assert np.all(covered[visits > 0])
    assert np.all(visits[covered] >= 1)
    assert not covered[:, ~grid.free_mask].any()


def test_a_robot_standing_still_visits_once():
    grid = CoverageGrid(box(0, 0, 5, 5), (0, 0, 5, 5), 0.5, 0.6)
    covered = np.zeros((1, grid.n_cells), bool)
    visits = np.zeros((1, grid.n_cells), np.int64)
    pos = np.array([[[2.5, 2.5]]])
    prev = None
    for _ in range(10):
        fp = grid.footprint(pos, np.array([0.6]))
        grid.mark(covered, visits, fp, prev)
        prev = fp
    assert visits.max() == 1
    assert visits.sum() == covered.sum() == 4  # the four centres at distance 0.354 m


def test_reference_curves():
    t = np.linspace(0, 1000, 11)
    k = koopman(t, 4, 0.25, 1.0, 400.0)
    s = sweep_limit(t, 4, 0.25, 1.0, 400.0)
    assert k[0] == 0 and s[0] == 0
    assert np.all(k <= s + 1e-15)
    assert s[-1] == 1.0
    # 90 % of Koopman's curve at t = A ln 10 / (N W v)
    t90 = 400.0 * np.log(10) / (4 * 0.5 * 1.0)
    assert koopman(t90, 4, 0.25, 1.0, 400.0) == pytest.approx(0.9)
