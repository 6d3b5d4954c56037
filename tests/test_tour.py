"""Patrol routes and planners: free-space shortest paths, the cyclic tour, the chaotic waypoint patrol."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, box

from swarmsearch import Simulator
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.schema.spec import BASELINE_PLANNERS
from swarmsearch.team.planners import planner_names
from swarmsearch.team.tour import Routes, reflex_vertices, tour_order

BLOCK = [[3, 3], [7, 3], [7, 7], [3, 7]]
POINTS = [[1, 1], [9, 1], [9, 9], [1, 9], [5, 1.5]]


def scenario(planner: str, count: int = 2, params=None, points=POINTS, duration: float = 400.0, **robot):
    return load_scenario_dict({
        "name": "patrol",
        "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]], "obstacles": [BLOCK]},
        "sim": {"dt": 0.05, "duration": duration, "cell_size": 0.5},
        "robots": [{"count": count, "oscillator": planner, "speed": 1.0, "sensor_radius": 0.25, "start": "random",
                    "planner_params": params or {}, **robot}],
        "patrol": {"points": points},
    })


def visit_starts(tr, points, radius: float = 0.25, robot: int | None = None):
    """``(times, point)`` of every visit (a robot's centre entering a point's radius), in time order."""
    pos = tr.positions[:, 0] if robot is None else tr.positions[:, 0, robot:robot + 1]
    near = (np.linalg.norm(pos[:, :, None, :] - np.asarray(points, float)[None, None], axis=-1) <= radius).any(axis=1)
    k, p = np.nonzero(near[1:] & ~near[:-1])
    order = np.argsort(k, kind="stable")
    return tr.t[1:][k[order]], p[order]


def intervals(times, pts, n_points):
    return np.concatenate([np.diff(times[pts == p]) for p in range(n_points)])


def path_length(xy: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def grid_length(free, a, b, h: float = 0.1) -> float:
    """Shortest 8-connected grid path from a to b over grid nodes in ``free`` (each edge in ``free``)."""
    x0, y0, x1, y1 = free.bounds
    xs, ys = np.arange(x0 + h / 2, x1, h), np.arange(y0 + h / 2, y1, h)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    inside = shapely.contains_xy(free, gx, gy)
    g = nx.Graph()
    steps = [(1, 0), (0, 1), (1, 1), (1, -1)]
    for di, dj in steps:
        i0, j0 = np.nonzero(inside)
        i1, j1 = i0 + di, j0 + dj
        ok = (i1 >= 0) & (i1 < len(xs)) & (j1 >= 0) & (j1 < len(ys))
        i0, j0, i1, j1 = i0[ok], j0[ok], i1[ok], j1[ok]
        keep = inside[i1, j1]
        i0, j0, i1, j1 = i0[keep], j0[keep], i1[keep], j1[keep]
        segs = shapely.linestrings(np.stack([np.stack([xs[i0], ys[j0]], 1), np.stack([xs[i1], ys[j1]], 1)], 1))
        keep = shapely.covers(free, segs)
        w = h * np.hypot(di, dj)
        g.add_weighted_edges_from(((a_, b_, w) for a_, b_ in zip(zip(i0[keep], j0[keep]), zip(i1[keep], j1[keep]))))
    near = lambda p: (int(round((p[0] - x0) / h - 0.5)), int(round((p[1] - y0) / h - 0.5)))
    return nx.dijkstra_path_length(g, near(a), near(b)) + 0.0


# ------------------------------------------------------------------ routes


def test_path_around_a_block_bends_at_its_corners_and_is_as_short_as_the_geometry_allows():
    free = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    r = Routes(free, np.array([[1.0, 5.0], [9.0, 5.0]]))
    assert len(r.vertices) == 4 and np.allclose(np.sort(np.abs(r.vertices - 5), axis=None), 2.05)
    path = r.path(0, 1)
    for a, b in zip(path[:-1], path[1:]):
        assert free.covers(LineString([a, b]))
        assert shapely.distance(box(3, 3, 7, 7), LineString([a, b])) >= 0.049
    exact = 2 * np.hypot(2, 2) + 4                     # the geodesic hugging the block's corners
    assert exact <= path_length(path) <= exact + 0.15  # the 5 cm off the corners costs < 0.15 m
    assert r.length(0, 1) == pytest.approx(path_length(path))


def test_paths_in_a_cluttered_room_stay_free_and_are_no_longer_than_a_fine_grid_path():
    free = box(0, 0, 12, 8).difference(shapely.union_all([box(2, 1, 3, 7), box(5, 0, 6, 5), box(8, 3, 9, 8),
                                                           shapely.Point(10.5, 2).buffer(0.8)]))
    pts = np.array([[1, 4], [4, 7.5], [7, 1], [11, 7], [11.5, 0.5]])
    r = Routes(free, pts)
    lengths = r.lengths()
    assert np.allclose(lengths, lengths.T) and np.isfinite(lengths).all()
    for a, b in [(0, 3), (0, 4), (1, 2), (2, 3)]:
        path = r.path(a, b)
        assert np.allclose(path[0], pts[a]) and np.allclose(path[-1], pts[b])
        assert all(free.covers(LineString([p, q])) for p, q in zip(path[:-1], path[1:]))
        grid = grid_length(free, pts[a], pts[b])
        own = path_length(path)
        assert own == pytest.approx(lengths[a, b])
        assert own <= grid + 0.2                         # a grid path is never shorter than the geodesic
        assert own >= grid / 1.0824 - 0.3                # 8-connected paths are at most 8.24 % longer


def test_reflex_vertices_are_the_inner_corners_moved_into_the_free_space():
    room = shapely.Polygon([(0, 0), (6, 0), (6, 3), (3, 3), (3, 6), (0, 6)])     # an L: one inner corner
    v = reflex_vertices(room, 0.1)
    assert v.shape == (1, 2) and np.allclose(v, [[2.9, 2.9]])
    assert len(reflex_vertices(box(0, 0, 1, 1))) == 0


def test_a_point_by_a_wall_is_moved_off_it_and_a_free_start_finds_its_first_hop():
    free = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    r = Routes(free, np.array([[0.0, 0.0], [5.0, 9.0]]))
    assert np.allclose(r.points[0], [0.05, 0.05])
    hop = r.hop_from(np.array([5.0, 0.5]), 1)       # below the block, the point above it
    assert hop >= r.n_points and free.covers(LineString([[5.0, 0.5], r.nodes[hop]]))


def test_tour_order_visits_each_point_once_from_point_zero():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 2]], float)
    lengths = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    order = tour_order(lengths, pts)
    assert order[0] == 0 and sorted(order.tolist()) == list(range(5))
    with pytest.raises(ScenarioError, match="no free-space path"):
        bad = lengths.copy()
        bad[0, 4] = bad[4, 0] = np.inf
        tour_order(bad, pts)


# ------------------------------------------------------------------ planners


def test_patrol_planners_are_registered():
    for name in ("cyclic", "chaotic_tour"):
        assert name in planner_names() and name in BASELINE_PLANNERS


def test_cyclic_visits_every_point_in_the_same_order_each_lap_at_constant_intervals():
    sc = scenario("cyclic", count=1)
    sim = Simulator(sc, seed=3)
    order = sim.controllers[0].order
    tr = sim.run(8000)
    times, pts = visit_starts(tr, POINTS)
    assert set(pts.tolist()) == set(range(len(POINTS)))
    k = int(np.flatnonzero(order == pts[0])[0])
    lap = np.roll(order, -k)
    assert np.array_equal(pts, np.resize(lap, len(pts)))           # the tour, lap after lap
    iv = intervals(times, pts, len(POINTS))
    assert iv.std() / iv.mean() < 0.1
    assert iv.mean() == pytest.approx(sim.controllers[0].length / 1.0, rel=0.05)   # one lap per visit
    assert sim.arena.contains(tr.positions.reshape(-1, 2)).all()


def test_cyclic_robots_each_follow_the_tour_and_start_apart_along_it():
    sim = Simulator(scenario("cyclic", count=2), seed=3)
    ctrl = sim.controllers[0]
    first = sim.states[0][0, :, 1].astype(int)
    k = [int(np.flatnonzero(ctrl.order == f)[0]) for f in first]
    assert abs(ctrl.arcs[k[1]] - ctrl.arcs[k[0]] - ctrl.length / 2) < ctrl.length / 4
    tr = sim.run(6000)
    for j in range(2):
        _, pts = visit_starts(tr, POINTS, robot=j)
        i = int(np.flatnonzero(ctrl.order == pts[0])[0])
        assert np.array_equal(pts, np.resize(np.roll(ctrl.order, -i), len(pts)))
    assert sim.arena.contains(tr.positions.reshape(-1, 2)).all()


def test_chaotic_tour_visits_every_point_aperiodically_with_even_symbols():
    sim = Simulator(scenario("chaotic_tour", count=4, duration=300.0), n_envs=2, seed=[1, 2])
    ctrl = sim.controllers[0]
    prev = sim.states[0][..., 1].copy()
    picks, seqs = [], [[] for _ in range(8)]
    for _ in range(6000):
        sim.step(1)
        cur = sim.states[0][..., 1]
        for e, j in zip(*np.nonzero(cur != prev)):
            picks.append(int(cur[e, j]))
            seqs[2 * j + e].append(int(cur[e, j]))
            assert cur[e, j] != prev[e, j]                          # never the point it stands on
        prev = cur.copy()
        assert sim.arena.contains(sim.positions.reshape(-1, 2)).all()
    counts = np.bincount(picks, minlength=ctrl.n_points)
    assert counts.min() > 0 and counts.sum() > 200
    expected = counts.sum() / ctrl.n_points
    assert np.abs(counts / expected - 1).max() < 0.35, counts      # roughly uniform symbols
    for s in seqs:
        s = np.array(s)
        assert len(s) > 20
        for period in range(1, 9):                                  # no period up to 8 fits the sequence
            assert (s[period:] != s[:-period]).any()
    tr_sim = Simulator(scenario("chaotic_tour", count=2), seed=5)
    times, pts = visit_starts(tr_sim.run(6000), POINTS)
    assert set(pts.tolist()) == set(range(len(POINTS)))


def test_chaotic_tour_source_names_the_points_and_same_seed_same_run():
    a = Simulator(scenario("chaotic_tour", params={"source": "rossler", "component": 1}), seed=4)
    b = Simulator(scenario("chaotic_tour", params={"source": "rossler", "component": 1}), seed=4)
    c = Simulator(scenario("chaotic_tour"), seed=4)
    for s in (a, b, c):
        s.step(1500)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.states[0], b.states[0])
    assert not np.array_equal(a.positions, c.positions)
    assert a.controllers[0].system.name == "rossler"


def test_patrol_planners_on_cells_with_bodies_stay_in_free_space():
    sc = load_scenario_dict({
        "name": "cells", "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]], "obstacles": [[[2, 2], [3, 2], [3, 3], [2, 3]]]},
        "sim": {"dt": 0.05, "duration": 60.0, "cell_size": 0.5},
        "robots": [{"count": 2, "oscillator": "cyclic", "start": "random", "radius": 0.1},
                   {"count": 2, "oscillator": "chaotic_tour", "start": "random", "radius": 0.1}],
        "patrol": {"points": "cells"},
    })
    sim = Simulator(sc, seed=0)
    assert sim.controllers[0].n_points == sim.grid.n_free
    for _ in range(10):
        sim.step(100)
        assert sim.arena.contains(sim.positions.reshape(-1, 2)).all()
    assert sim.coverage[0] > 0.5


@pytest.mark.parametrize("planner, params, field, fragment", [
    ("chaotic_tour", {"source": "lorenzz"}, "source", "did you mean 'lorenz'"),
    ("chaotic_tour", {"source": 3}, "source", "unknown oscillator 3"),
    ("chaotic_tour", {"sauce": "lorenz"}, "sauce", "did you mean 'source'"),
    ("chaotic_tour", {"component": 3}, "component", "lorenz has 3 components"),
    ("chaotic_tour", {"component": 0.5}, "component", "whole number"),
    ("chaotic_tour", {"time_scale": 0}, "time_scale", "> 0"),
    ("cyclic", {"patience": -1.0}, "patience", "> 0"),
    ("cyclic", {"source": "lorenz"}, "source", "unknown parameter of cyclic"),
])
def test_bad_patrol_planner_params_give_one_line_errors(planner, params, field, fragment):
    with pytest.raises(ScenarioError) as info:
        scenario(planner, params=params)
    message = str(info.value)
    assert "\n" not in message and f"robots[0].planner_params.{field}: " in message and fragment in message


def test_a_patrol_planner_without_a_patrol_table_is_an_error():
    with pytest.raises(ScenarioError, match=r"robots\[0\].oscillator: cyclic patrols .* needs a \[patrol\] table"):
        load_scenario_dict({"name": "x", "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]]},
                            "sim": {"dt": 0.05, "duration": 10.0}, "robots": [{"oscillator": "cyclic"}]})


def test_chaotic_tour_with_candidates_picks_among_the_idlest_unclaimed_points():
    """``candidates = k``: every pick is one of the k points the team left idle longest, never one another
    robot heads for; k = 1 is the idlest-first patrol, whose returns are more regular than the plain
    chaotic choice's (a lower interval CV)."""
    from swarmsearch.team.patrol import ChaoticTour

    sims = {}
    for k in (0, 1, 2):
        sim = Simulator(scenario("chaotic_tour", count=2, params={"candidates": k} if k else {}), seed=4)
        ctrl = sim.controllers[0]
        assert isinstance(ctrl, ChaoticTour) and ctrl.memory == bool(k)
        picks = 0
        for _ in range(6000):
            before = sim.states[0].copy()
            sim.step()
            after = sim.states[0]
            for j in np.nonzero(after[0, :, 1] != before[0, :, 1])[0]:
                if not k:
                    continue
                picks += 1
                idle = before[0, j, 4 + ctrl.source_dim:].copy()
                cur = int(before[0, j, 1])
                idle[cur] = 0.0
                new = int(after[0, j, 1])
                others = [int(after[0, i, 1]) for i in range(2) if i != j]
                assert new != cur and new not in others
                allowed = [p for p in range(len(idle)) if p != cur and p not in others]
                rank = sorted(allowed, key=lambda p: -idle[p]).index(new)
                assert rank < k
        if k:
            assert picks > 20
        sims[k] = sim
    cv = {}
    for k in (0, 1):
        sim = Simulator(scenario("chaotic_tour", count=2, params={"candidates": k} if k else {}), seed=5)
        t = sim.run(8000, record_every=1)
        times, pts = visit_starts(t, POINTS, radius=0.5)
        gaps = intervals(times, pts, len(POINTS))
        cv[k] = float(np.std(gaps) / np.mean(gaps))
    assert cv[1] < 0.7 * cv[0], cv  # the memory makes the returns more regular
    with pytest.raises(ScenarioError, match="candidates"):
        Simulator(scenario("chaotic_tour", params={"candidates": 5}))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cyclic_robots_from_random_starts_end_up_evenly_spaced(seed):
    """Robots cannot wait, so the first stops space them: from random starts, two robots' visits of each
    point alternate at half the lap (interval CV < 0.1 after the first lap)."""
    sim = Simulator(scenario("cyclic", count=2), seed=seed)
    ctrl = sim.controllers[0]
    tr = sim.run(8000, record_every=1)
    times, pts = visit_starts(tr, POINTS, radius=0.5)
    lap = ctrl.length / 1.0
    keep = times > 1.5 * lap
    gaps = intervals(times[keep], pts[keep], len(POINTS))
    assert len(gaps) > 20
    assert np.std(gaps) / np.mean(gaps) < 0.1, (np.mean(gaps), np.std(gaps))
    assert np.mean(gaps) == pytest.approx(lap / 2, rel=0.1)


def test_more_candidates_than_other_points_is_a_one_line_error_at_validation():
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.planner_params\.candidates: 5: more than the 4 points"):
        scenario("chaotic_tour", params={"candidates": 5})
