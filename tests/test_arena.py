"""Arena setup and the mirror-mapping step: single walls, corners, the shapely reference, broad phase."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
import shapely

from swarmsearch.world.arena import CIRCLE_RESOLUTION, Arena, free_space
from swarmsearch.errors import ScenarioError, SwarmsearchError
from oracles.geometry_reference import line_reflection, reference_move
from swarmsearch.world.reflect import BRUTE_FORCE_MAX_EDGES, reflection_matrix
from swarmsearch.schema.spec import ArenaSpec

SQUARE = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))


def _rotated_square(alpha: float, half: float = 5.0):
    """Square of side 2*half centred at the origin, first side at direction ``alpha``."""
    c = [(-half, -half), (half, -half), (half, half), (-half, half)]
    ca, sa = math.cos(alpha), math.sin(alpha)
    return tuple((ca * x - sa * y, sa * x + ca * y) for x, y in c)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _vertices(geom) -> np.ndarray:
    return shapely.get_coordinates(geom.boundary if geom.geom_type.endswith("Polygon") else geom)


# --------------------------------------------------------------------------- eq. 11 / 12


def test_reflection_matrix_is_eq12_and_eq11():
    rng = np.random.default_rng(3)
    for alpha in rng.uniform(-1.5, 1.5, 20):
        m = math.tan(alpha)
        eq12 = np.array([[1 - m * m, 2 * m], [2 * m, m * m - 1]]) / (1 + m * m)
        np.testing.assert_allclose(reflection_matrix(alpha), eq12, atol=1e-12)
        np.testing.assert_allclose(line_reflection(np.zeros(2), np.array([1.0, m])), eq12, atol=1e-12)
    vertical = np.array([[-1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(reflection_matrix(np.pi / 2), vertical, atol=1e-15)
    np.testing.assert_array_equal(line_reflection(np.array([2.0, 0.0]), np.array([2.0, 5.0])), vertical)
    R = reflection_matrix(rng.uniform(-3, 3, 7))
    np.testing.assert_allclose(R @ R, np.broadcast_to(np.eye(2), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), -1.0, atol=1e-12)


# --------------------------------------------------------------------------- setup


def test_free_space_and_arena_attributes():
    spec = ArenaSpec(boundary=SQUARE, obstacles=(((4, 4), (6, 4), (6, 6), (4, 6)),), circles=((2.0, 8.0, 1.0),))
    free = free_space(spec)
    arena = Arena.from_spec(spec)
    n_sides = 4 * CIRCLE_RESOLUTION
    disk_area = n_sides * math.tan(math.pi / n_sides)  # polygon circumscribing the unit disk
    assert arena.area == pytest.approx(100.0 - 4.0 - disk_area, rel=1e-12)
    assert free.area == pytest.approx(arena.area, rel=1e-12)
    assert arena.bounds == (0.0, 0.0, 10.0, 10.0)
    assert not arena.unbounded
    assert arena.edges.shape == (4 + 4 + 4 * CIRCLE_RESOLUTION, 2, 2) and arena.edges.dtype == np.float64
    # free side on the left of every edge: the shoelace sum over the edges is +free area
    a, b = arena.edges[:, 0], arena.edges[:, 1]
    assert 0.5 * np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) == pytest.approx(arena.area, rel=1e-12)
    with_vdp = Arena.from_spec(spec, extra_disks=((8.0, 2.0, 1.0),))
    assert with_vdp.area == pytest.approx(arena.area - disk_area, rel=1e-12)
    assert with_vdp.n_edges == arena.n_edges + 4 * CIRCLE_RESOLUTION


def test_unbounded_arena_reflects_off_obstacles_only():
    box = ((4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0))
    arena = Arena.from_spec(ArenaSpec(unbounded=True, extent=((0.0, 0.0), (10.0, 10.0)), obstacles=(box,)))
    assert arena.unbounded and arena.bounds == (0.0, 0.0, 10.0, 10.0)
    assert arena.n_edges == 4 and arena.area == pytest.approx(96.0)
    a, b = arena.edges[:, 0], arena.edges[:, 1]  # free outside the obstacle: clockwise, -obstacle area
    assert 0.5 * np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) == pytest.approx(-4.0)
    assert arena.contains(np.array([[-50.0, 3.0], [5.0, 5.0], [4.0, 5.0], [20.0, 20.0]])).tolist() == [True, False, True, True]
    start = np.array([[9.0, 5.0], [1.0, 1.0], [2.0, 5.0]])
    delta = np.array([[30.0, 0.0], [-5.0, -7.0], [3.0, 0.0]])  # two leave the extent, one hits the box
    end, parity, offset, nb = arena.move(start, delta)
    np.testing.assert_allclose(end[:2], start[:2] + delta[:2], atol=0)
    assert nb.tolist() == [0, 0, 1] and parity.tolist() == [1.0, 1.0, -1.0]
    np.testing.assert_allclose(end[2], [3.0, 5.0], atol=1e-12)  # 2 m to the wall x = 4, 1 m back
    assert _wrap(offset[2] - np.pi) == pytest.approx(0.0, abs=1e-12)  # vertical wall: theta -> pi - theta


def test_setup_errors():
    with pytest.raises(ScenarioError, match="extent"):
        Arena.from_spec(ArenaSpec(unbounded=True))
    with pytest.raises(ScenarioError, match="boundary"):
        Arena.from_spec(ArenaSpec())
    with pytest.raises(ScenarioError, match="no free space"):
        Arena.from_spec(ArenaSpec(boundary=SQUARE, circles=((5.0, 5.0, 20.0),)))
    arena = Arena.from_spec(ArenaSpec(boundary=SQUARE))
    with pytest.raises(SwarmsearchError, match="non-finite"):
        arena.move(np.array([[1.0, 1.0]]), np.array([[np.nan, 0.0]]))
    with pytest.raises(SwarmsearchError, match="max_bounces"):
        arena.move(np.array([[1.0, 1.0]]), np.array([[1.0, 0.0]]), max_bounces=-1)
    with pytest.raises(SwarmsearchError, match=r"\(\.\.\., 2\)"):
        arena.move(np.ones((3, 2)), np.ones((2, 2)))
    with pytest.raises(SwarmsearchError, match="cannot place"):
        arena.sample_free(np.random.default_rng(0), 10, margin=6.0)


def test_sample_free_uniform_with_margin():
    spec = ArenaSpec(boundary=SQUARE, obstacles=(((2, 2), (8, 2), (8, 4), (2, 4)),))
    arena = Arena.from_spec(spec)
    pts = arena.sample_free(np.random.default_rng(7), 20000, margin=0.5)
    again = arena.sample_free(np.random.default_rng(7), 20000, margin=0.5)
    np.testing.assert_array_equal(pts, again)
    assert pts.shape == (20000, 2) and arena.contains(pts).all()
    assert shapely.distance(arena.walls, shapely.points(pts)).min() >= 0.5
    # uniform: the share in the top strip y > 6 is its share of the admissible area
    admissible = free_space(spec).buffer(-0.5)
    top = admissible.intersection(shapely.box(0, 6, 10, 10)).area / admissible.area
    share = np.mean(pts[:, 1] > 6)
    assert abs(share - top) < 4 * math.sqrt(top * (1 - top) / len(pts))


# --------------------------------------------------------------------------- single walls, corners


@pytest.mark.parametrize("alpha", [0.0, 0.3, math.pi / 2, 1.1, 2.5, -0.7])
def test_single_wall_heading_map_and_equal_angles(alpha):
    """theta_out = 2 alpha_w - theta_in; angle of incidence equals angle of reflection."""
    arena = Arena.from_spec(ArenaSpec(boundary=_rotated_square(alpha)))
    rng = np.random.default_rng(11)
    n = 400
    tangent = np.array([math.cos(alpha), math.sin(alpha)])
    normal = np.array([-tangent[1], tangent[0]])  # points into the room from the first wall
    wall_point = -5.0 * normal  # the first wall is the line through this point along ``tangent``
    dist = rng.uniform(0.05, 1.0, n)
    along = rng.uniform(-1.0, 1.0, n)
    start = wall_point + dist[:, None] * normal + along[:, None] * tangent
    theta_in = alpha - rng.uniform(0.3, math.pi - 0.3, n)  # heading towards the wall
    length = dist / np.sin(alpha - theta_in) + rng.uniform(0.01, 0.7, n)
    u_in = np.stack([np.cos(theta_in), np.sin(theta_in)], axis=1)
    res = arena.move_traced(start, length[:, None] * u_in)
    assert (res.bounces == 1).all() and (res.parity == -1.0).all()
    theta_out = res.parity * theta_in + res.offset
    np.testing.assert_allclose(_wrap(theta_out - (2 * alpha - theta_in)), 0.0, atol=1e-12)
    contact = start + (dist / np.sin(alpha - theta_in))[:, None] * u_in
    out = res.end - contact
    u_out = out / np.linalg.norm(out, axis=1)[:, None]
    np.testing.assert_allclose(u_out, np.stack([np.cos(theta_out), np.sin(theta_out)], axis=1), atol=1e-9)
    np.testing.assert_allclose(u_out @ normal, -(u_in @ normal), atol=1e-9)  # incidence = reflection
    np.testing.assert_allclose(u_out @ tangent, u_in @ tangent, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1) + np.linalg.norm(contact - start, axis=1), length, rtol=1e-12)
    np.testing.assert_allclose(res.travelled, length, rtol=1e-12)


def test_room_corner_retroreflects():
    arena = Arena.from_spec(ArenaSpec(boundary=SQUARE))
    start = np.array([[0.3, 0.3], [9.0, 9.5], [0.25, 9.75]])
    delta = np.array([[-0.5, -0.5], [2.0, 1.0], [-0.5, 0.5]])  # exactly into corners (0,0), (10,10), (0,10)
    end, parity, offset, nb = arena.move(start, delta)
    np.testing.assert_allclose(end, [[0.2, 0.2], [9.0, 9.5], [0.25, 9.75]], atol=1e-12)
    assert nb.tolist() == [2, 2, 2] and parity.tolist() == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(np.abs(_wrap(offset)), np.pi, atol=1e-12)  # rotation by pi: theta -> theta + pi


def test_exact_vertex_hits_end_inside():
    """Steps aimed exactly at vertices (convex obstacle corners, concave room corners) end inside."""
    l_shape = ((0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10))
    tri = ((6.0, 1.0), (8.0, 1.0), (7.0, 3.0))
    spec = ArenaSpec(boundary=l_shape, obstacles=(tri,), circles=((2.0, 7.0, 1.0),))
    arena = Arena.from_spec(spec)
    verts = np.unique(np.round(arena.edges[:, 0], 12), axis=0)
    rng = np.random.default_rng(5)
    start = arena.sample_free(rng, 4000, margin=0.05)
    aim = verts[rng.integers(len(verts), size=len(start))]
    visible = ~shapely.crosses(shapely.linestrings(np.stack([start, aim], 1)), arena.walls)
    start, aim = start[visible], aim[visible]
    assert len(start) > 500
    res = arena.move_traced(start, (aim - start) * rng.uniform(1.01, 3.0, len(start))[:, None], max_bounces=8)
    assert np.isfinite(res.end).all()
    assert arena.contains(res.end).all()
    assert shapely.intersects_xy(free_space(spec), res.end[:, 0], res.end[:, 1]).all()


def test_safety_rule_stops_inside():
    arena = Arena.from_spec(ArenaSpec(boundary=SQUARE))
    start = np.array([[5.0, 5.0], [1.0, 1.0]])
    delta = np.array([[30.0, 3.0], [-2.0, 0.0]])
    res = arena.move_traced(start, delta, max_bounces=0)
    assert res.stopped.all() and (res.bounces == 0).all() and not res.repaired.any()
    assert arena.contains(res.end).all()
    np.testing.assert_allclose(res.end[1], [1e-7 * arena.scale, 1.0], atol=1e-12)  # eta short of x = 0
    res = arena.move_traced(start, delta, max_bounces=2)
    assert res.stopped[0] and res.bounces[0] == 2 and arena.contains(res.end[:1]).all()
    assert res.travelled[0] < np.linalg.norm(delta[0])
    assert not res.stopped[1] and res.end[1] == pytest.approx([1.0, 1.0], abs=1e-12)


def test_zero_step_and_batch_axes():
    arena = Arena.from_spec(ArenaSpec(boundary=SQUARE))
    start = np.random.default_rng(2).uniform(1, 9, (3, 4, 2))
    end, parity, offset, nb = arena.move(start, np.zeros_like(start))
    np.testing.assert_array_equal(end, start)
    assert parity.shape == offset.shape == nb.shape == (3, 4)
    assert (parity == 1).all() and (offset == 0).all() and (nb == 0).all()


# --------------------------------------------------------------------------- against the reference


def _near_vertex(path: np.ndarray, verts: np.ndarray, eps: float) -> bool:
    inner = path[1:-1]
    if not len(inner):
        return False
    return bool(np.min(np.linalg.norm(inner[:, None] - verts[None], axis=2)) < eps)


ARENAS = {
    "l_with_holes": ArenaSpec(
        boundary=((0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)),
        obstacles=(((1, 1), (2.5, 1), (2, 2.2)), ((6, 1), (8, 1.5), (7, 3))),
        circles=((2.0, 7.0, 1.0),),
    ),
    "star": ArenaSpec(boundary=tuple(
        ((3 + 2 * (k % 2)) * math.cos(2 * math.pi * k / 14), (3 + 2 * (k % 2)) * math.sin(2 * math.pi * k / 14))
        for k in range(14)), obstacles=(((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)),)),
    "unbounded": ArenaSpec(unbounded=True, extent=((-5, -5), (5, 5)),
                           obstacles=(((-1, -1), (1, -1), (0, 2)), ((2, 2), (4, 2), (4, 2.5), (2.5, 2.5), (2.5, 4), (2, 4))),
                           circles=((-3.0, 3.0, 1.0),)),
}


@pytest.mark.parametrize("name", list(ARENAS))
def test_fast_move_agrees_with_reference(name):
    spec = ARENAS[name]
    arena = Arena.from_spec(spec)
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    n = 300
    if spec.unbounded:
        start = rng.uniform(-5, 5, (4 * n, 2))
        start = start[arena.contains(start)][:n]
    else:
        start = arena.sample_free(rng, n)
    delta = rng.normal(size=(n, 2)) * rng.choice([0.3, 2.0, 8.0], size=(n, 1))
    res = arena.move_traced(start, delta, max_bounces=12)
    verts = _vertices(arena.walls)
    compared = multi = 0
    for i in range(n):
        end, par, off, nb, stopped, path = reference_move(arena.free, start[i], delta[i], 12, walls=arena.walls,
                                                          return_path=True)
        if stopped or res.stopped[i] or _near_vertex(path, verts, 1e-6):
            continue
        assert np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)) == pytest.approx(np.linalg.norm(delta[i]), rel=1e-9)
        assert res.travelled[i] == pytest.approx(np.linalg.norm(delta[i]), rel=1e-9)
        compared += 1
        multi += nb >= 2
        np.testing.assert_allclose(res.end[i], end, atol=1e-9)
        assert res.parity[i] == par and res.bounces[i] == nb
        assert abs(_wrap(res.offset[i] - off)) < 1e-9
    assert compared > 0.9 * n and multi > (3 if spec.unbounded else 20)
    assert arena.contains(res.end).all() and not res.repaired.any()


# --------------------------------------------------------------------------- broad phase


def _many_edges_arena(broad_phase, unbounded=False):
    rng = np.random.default_rng(0)
    obstacles = []
    for cx, cy in rng.uniform(0.5, 9.5, (60, 2)):
        r = rng.uniform(0.05, 0.25, 8)
        ang = 2 * np.pi * np.arange(8) / 8 + rng.uniform(0, 0.6, 8)
        obstacles.append(tuple(zip(cx + r * np.cos(ang), cy + r * np.sin(ang))))
    if unbounded:
        spec = ArenaSpec(unbounded=True, extent=((0, 0), (10, 10)), obstacles=tuple(obstacles))
    else:
        spec = ArenaSpec(boundary=SQUARE, obstacles=tuple(obstacles))
    return Arena.from_spec(spec, broad_phase=broad_phase)


@pytest.mark.parametrize("unbounded", [False, True])
def test_broad_phase_matches_brute_force(unbounded):
    grid, brute = _many_edges_arena(None, unbounded), _many_edges_arena(False, unbounded)
    assert grid.n_edges >= 450 and grid.uses_broad_phase and not brute.uses_broad_phase
    assert grid.n_edges > BRUTE_FORCE_MAX_EDGES
    rng = np.random.default_rng(1)
    n = 3000
    start = grid.sample_free(rng, n)
    delta = rng.normal(size=(n, 2)) * rng.choice([0.01, 0.1, 0.5, 3.0, 20.0], size=(n, 1))
    a = grid.move_traced(start, delta, max_bounces=10)
    b = brute.move_traced(start, delta, max_bounces=10)
    np.testing.assert_allclose(a.end, b.end, atol=1e-12)
    np.testing.assert_array_equal(a.parity, b.parity)
    np.testing.assert_array_equal(a.bounces, b.bounces)
    np.testing.assert_allclose(_wrap(a.offset - b.offset), 0.0, atol=1e-12)
    assert (a.bounces > 0).sum() > 500 and (a.bounces > 2).sum() > 50
    assert grid.contains(a.end).all()


def test_numpy_inside_test_equals_shapely_on_every_packaged_arena():
    import swarmsearch as ss
    from swarmsearch.sim.simulator import Simulator

    rng = np.random.default_rng(0)
    for name in ss.list_scenarios():
        arena = Simulator(ss.load_scenario(name)).arena
        x0, y0, x1, y1 = arena.bounds
        pad = 0.1 * max(x1 - x0, y1 - y0)
        pts = rng.uniform([x0 - pad, y0 - pad], [x1 + pad, y1 + pad], size=(4000, 2))
        a = arena.edges[:, 0]
        b = arena.edges[:, 1]
        u = rng.random((len(a), 1))
        on_walls = np.concatenate([a, b, a + u * (b - a)])          # vertices and points on edges
        for p in (pts, on_walls):
            assert np.array_equal(arena.contains_fast(p), arena.contains(p)), name
