"""Property tests of the mirror mapping over generated arenas with holes, corridors and acute corners.

Robots steer by ``theta = sigma * raw + phi`` with a random-walk ``raw`` and carry their mirror
parity exactly as the simulator does. Over all examples well over 10^6 robot-steps are checked.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmsearch.world.arena import Arena, free_space
from oracles.geometry_reference import reference_move
from swarmsearch.schema.spec import ArenaSpec

ROBOTS = 1000
STEPS = 50
EXAMPLES = 25


def _rotate(points, angle: float, shift=(0.0, 0.0)):
    c, s = math.cos(angle), math.sin(angle)
    return tuple((c * x - s * y + shift[0], s * x + c * y + shift[1]) for x, y in points)


@st.composite
def star_arena(draw):
    """Star-shaped room (acute spikes) with a star-shaped hole round its centre."""
    n = draw(st.integers(5, 16))
    r_out = draw(st.lists(st.floats(0.35, 1.0), min_size=n, max_size=n))
    jitter = draw(st.lists(st.floats(0.0, 0.8), min_size=n, max_size=n))
    ang = [2 * math.pi * (k + j) / n for k, j in enumerate(jitter)]
    scale = draw(st.floats(1.0, 20.0))
    boundary = tuple((scale * r * math.cos(a), scale * r * math.sin(a)) for r, a in zip(r_out, ang))
    m = draw(st.integers(3, 7))
    r_in = draw(st.lists(st.floats(0.05, 0.2), min_size=m, max_size=m))
    hole = tuple((scale * r * math.cos(2 * math.pi * k / m), scale * r * math.sin(2 * math.pi * k / m))
                 for k, r in enumerate(r_in))
    return ArenaSpec(boundary=boundary, obstacles=(hole,)), 0.1 * scale


@st.composite
def room_with_holes(draw):
    """Rotated rectangular room with rectangular holes on a grid of cells; corridors >= width."""
    gx, gy = draw(st.integers(1, 4)), draw(st.integers(1, 4))
    cell = draw(st.floats(1.0, 4.0))
    width = draw(st.floats(0.05, 0.4)) * cell
    holes = []
    for i in range(gx):
        for j in range(gy):
            if draw(st.booleans()):
                fx = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2)))
                fy = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2)))
                span = cell - width
                x0, x1 = i * cell + width / 2 + span * fx[0], i * cell + width / 2 + span * max(fx[1], fx[0] + 0.05)
                y0, y1 = j * cell + width / 2 + span * fy[0], j * cell + width / 2 + span * max(fy[1], fy[0] + 0.05)
                holes.append(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
    angle = draw(st.floats(-math.pi, math.pi))
    room = ((0.0, 0.0), (gx * cell, 0.0), (gx * cell, gy * cell), (0.0, gy * cell))
    return ArenaSpec(boundary=_rotate(room, angle), obstacles=tuple(_rotate(h, angle) for h in holes)), width


@st.composite
def corridor_shape(draw):
    """Rotated L-, U- or zig-zag-shaped corridor of width ``w`` (concave corners)."""
    w = draw(st.floats(0.1, 1.0))
    a = draw(st.floats(3.0, 10.0)) * w
    b = draw(st.floats(2.0, 10.0)) * w
    kind = draw(st.sampled_from(["L", "U", "Z"]))
    if kind == "L":
        pts = ((0, 0), (a, 0), (a, w), (w, w), (w, b), (0, b))
    elif kind == "U":
        pts = ((0, 0), (a, 0), (a, b), (a - w, b), (a - w, w), (w, w), (w, b), (0, b))
    else:
        pts = ((0, 0), (a, 0), (a, b), (2 * a - w, b), (2 * a - w, b + w), (a - w, b + w), (a - w, w), (0, w))
    angle = draw(st.floats(-math.pi, math.pi))
    return ArenaSpec(boundary=_rotate(pts, angle, (draw(st.floats(-5, 5)), 0.0))), w


@st.composite
def wedge(draw):
    """Triangle with one acute apex (3 to 25 degrees) and a triangular hole."""
    apex = math.radians(draw(st.floats(3.0, 25.0)))
    length = draw(st.floats(1.0, 10.0))
    pts = ((0.0, 0.0), (length * math.cos(apex / 2), -length * math.sin(apex / 2)),
           (length * math.cos(apex / 2), length * math.sin(apex / 2)))
    x = 0.8 * length * math.cos(apex / 2)
    h = 0.3 * x * math.tan(apex / 2)
    hole = ((x - h, 0.0), (x + h, -h / 2), (x + h, h / 2))
    angle = draw(st.floats(-math.pi, math.pi))
    return ArenaSpec(boundary=_rotate(pts, angle), obstacles=(_rotate(hole, angle),)), 0.5 * h


ARENAS = st.one_of(star_arena(), room_with_holes(), corridor_shape(), wedge())


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=ARENAS, seed=st.integers(0, 2**32 - 1), step_frac=st.floats(0.02, 0.5))
def test_robots_never_leave_free_space(case, seed, step_frac):
    """Zero positions outside the free space, no NaN, path length preserved, parity consistent."""
    spec, width = case
    arena = Arena.from_spec(spec)
    free = free_space(spec)  # fresh, independent copy for the inside test
    rng = np.random.default_rng(seed)
    step = step_frac * width  # up to half the narrowest corridor
    pos = arena.sample_free(rng, ROBOTS)
    raw = rng.uniform(-math.pi, math.pi, ROBOTS)
    sigma, phi = np.ones(ROBOTS), np.zeros(ROBOTS)
    outside = stopped = repaired = bounced = checked = 0
    for _ in range(STEPS):
        theta = sigma * raw + phi
        u = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        res = arena.move_traced(pos, step * u, max_bounces=8)
        assert np.isfinite(res.end).all() and np.isfinite(res.offset).all()
        outside += int(np.count_nonzero(~shapely.intersects_xy(free, res.end[:, 0], res.end[:, 1])))
        stopped += int(res.stopped.sum())
        repaired += int(res.repaired.sum())
        ok = ~(res.stopped | res.repaired)
        np.testing.assert_allclose(res.travelled[ok], step, rtol=1e-9)
        # one bounce: the contact is where the incoming ray meets the outgoing one, on a wall,
        # and the two legs add up to the step length
        sigma, phi = res.parity * sigma, res.parity * phi + res.offset
        one = np.flatnonzero((res.bounces == 1) & ok)
        if len(one):
            th_out = sigma[one] * raw[one] + phi[one]
            v = np.stack([np.cos(th_out), np.sin(th_out)], axis=1)
            M = np.stack([u[one], v], axis=2)
            good = np.abs(np.linalg.det(M)) > 1e-3
            legs = np.linalg.solve(M[good], (res.end[one] - pos[one])[good][..., None])[..., 0]
            contact = pos[one][good] + legs[:, :1] * u[one][good]
            np.testing.assert_allclose(legs.sum(axis=1), step, rtol=1e-7, atol=1e-9 * arena.scale)
            assert (legs > -1e-9 * arena.scale).all()
            gap = shapely.distance(arena.walls, shapely.points(contact))
            assert (gap < 1e-7 * arena.scale).all()
            checked += int(good.sum())
        bounced += int(np.count_nonzero(res.bounces))
        pos = res.end
        raw = raw + rng.normal(0.0, 0.3, ROBOTS)
    total = ROBOTS * STEPS
    assert outside == 0
    assert repaired <= 2
    assert stopped <= 1e-3 * total
    assert bounced > 0 and checked > 0


@settings(max_examples=EXAMPLES, deadline=None)
@given(case=ARENAS, seed=st.integers(0, 2**32 - 1), step_frac=st.floats(0.5, 4.0))
def test_fast_move_matches_reference_on_generated_arenas(case, seed, step_frac):
    """Long steps (several bounces) agree with the shapely reference away from exact vertices."""
    spec, width = case
    arena = Arena.from_spec(spec)
    rng = np.random.default_rng(seed)
    n = 25
    start = arena.sample_free(rng, n)
    ang = rng.uniform(-math.pi, math.pi, n)
    delta = step_frac * width * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    res = arena.move_traced(start, delta, max_bounces=16)
    verts = shapely.get_coordinates(arena.walls)
    for i in range(n):
        end, par, off, nb, stopped, path = reference_move(arena.free, start[i], delta[i], 16, return_path=True)
        inner = path[1:-1]
        near = len(inner) and np.min(np.linalg.norm(inner[:, None] - verts[None], axis=2)) < 1e-7 * arena.scale
        if stopped or res.stopped[i] or near:
            continue
        np.testing.assert_allclose(res.end[i], end, atol=1e-9 * arena.scale)
        assert res.parity[i] == par and res.bounces[i] == nb
        assert abs((res.offset[i] - off + math.pi) % (2 * math.pi) - math.pi) < 1e-9
    assert arena.contains(res.end).all()
