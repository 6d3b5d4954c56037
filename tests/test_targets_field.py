"""VDP target/obstacle fields (eqs. 13–17), detection and the concentric-search mirror."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.errors import SwarmsearchError
from swarmsearch.targets.search import (
    blend_weight,
    check_on_found,
    detect,
    distracting_force,
    field_velocity,
    reflect_in_disk,
    vdp_direction,
)


# ---------------------------------------------------------------------------------------------
# helpers


def _rk4_field(p, centre, radius, mu, stable, dt, n, form="standard", escape=None):
    """Integrate p' = vdp_direction(p - centre) with RK4. p: (B, 2). Returns (n, B, 2)."""

    def f(x):
        return vdp_direction(x - centre, radius, mu, stable=stable, form=form)

    out = np.empty((n,) + p.shape)
    frozen = np.zeros(p.shape[0], dtype=bool)
    for i in range(n):
        k1 = f(p)
        k2 = f(p + 0.5 * dt * k1)
        k3 = f(p + 0.5 * dt * k2)
        k4 = f(p + dt * k3)
        new = p + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        p = np.where(frozen[:, None], p, new)
        if escape is not None:  # the reversed field blows up outside: stop far away
            frozen |= np.hypot(*(p - centre).T) > escape
        out[i] = p
    return out


def _drive(p0, heading, centres, radii, influence, mu, stable, *, dt=0.01, n=4000, blend="rising"):
    """Robots with a constant own velocity (1 m/s along `heading`) blended with the fields.

    Returns the distances to object 0, shape (n, N).
    """
    p = np.asarray(p0, dtype=float)[None]  # (1, N, 2)
    v = np.stack([np.cos(heading), np.sin(heading)], axis=-1)[None]
    active = np.ones(p.shape[:2] + (len(radii),), dtype=bool)
    dist = np.empty((n, p.shape[1]))
    for i in range(n):
        vel = field_velocity(p, v, centres, radii, influence, mu, stable, active, blend=blend)
        p = p + dt * vel
        dist[i] = np.hypot(*(p[0] - centres[0]).T)
    return dist


def _passes(n_head=12, offsets=(-1.5, -0.8, -0.3, 0.3, 0.8, 1.5), back=2.8):
    """Straight approaches: start `back` before the origin, offset sideways. Returns (p0, heading)."""
    th, b = np.meshgrid(np.linspace(0, 2 * np.pi, n_head, endpoint=False), np.asarray(offsets))
    th, b = th.ravel(), b.ravel()
    d = np.stack([np.cos(th), np.sin(th)], -1)
    nrm = np.stack([-d[:, 1], d[:, 0]], -1)
    return -back * d + b[:, None] * nrm, th


# ---------------------------------------------------------------------------------------------
# vdp_direction


@pytest.mark.parametrize("radius", [0.5, 3.0])
@pytest.mark.parametrize("mu", [0.5, 1.0, 2.0])
def test_target_limit_cycle_has_object_radius(radius, mu):
    centre = np.array([2.0, -1.0])
    start = centre + radius * np.array([[0.05, 0.0], [2.0, 0.0], [0.0, -2.5]])  # inside and outside
    traj = _rk4_field(start, centre, radius, mu, True, dt=0.01, n=8000)
    late = traj[-2000:] - centre  # 20 s, longer than a period (6.3–7.6 s for these mu)
    xmax = np.abs(late[..., 0]).max(axis=0)
    np.testing.assert_allclose(xmax, radius, rtol=0.02)
    # closed orbit: every start ends on the same cycle
    assert np.ptp(xmax) < 0.005 * radius


def test_printed_form_cycle_matches_radius_along_y():
    radius, centre = 1.5, np.zeros(2)
    traj = _rk4_field(np.array([[0.1, 0.0], [3.0, 3.0]]), centre, radius, 1.0, True, 0.01, 8000, form="printed")
    ymax = np.abs(traj[-2000:, :, 1]).max(axis=0)
    np.testing.assert_allclose(ymax, radius, rtol=0.02)


def test_obstacle_cycle_is_unstable():
    radius, mu, centre = 1.0, 1.0, np.array([-3.0, 4.0])
    # points of the limit cycle, from the stable (target) field
    cyc = _rk4_field(centre + np.array([[0.1, 0.0]]), centre, radius, mu, True, 0.01, 6000)[-700:, 0]
    pts = cyc[::100] - centre  # 7 points spread over one period
    inner = centre + 0.9 * pts
    outer = centre + 1.1 * pts
    tr_in = _rk4_field(inner, centre, radius, mu, False, 0.01, 1500)
    tr_out = _rk4_field(outer, centre, radius, mu, False, 0.01, 1500, escape=3 * radius)
    d_in = np.hypot(*(tr_in[-1] - centre).T)
    d_out = np.hypot(*(tr_out[-1] - centre).T)
    assert np.all(d_in < 0.05 * radius)  # inside the unstable cycle: to the centre
    assert np.all(d_out > 3 * radius)  # outside: away


def test_field_is_world_velocity_and_stable_flag_broadcasts():
    rel = np.array([[0.25, 0.0], [0.0, 0.25], [0.0, 0.0]])
    f = vdp_direction(rel, 0.5, 1.0, stable=np.array([True, False, True]))
    # s = 0.25: u = (1, 0) -> f = s (0, -1); u = (0, 1) -> f = s (1, 1), reversed
    np.testing.assert_allclose(f, [[0.0, -0.25], [-0.25, -0.25], [0.0, 0.0]], atol=1e-15)
    with pytest.raises(SwarmsearchError, match="did you mean 'printed'"):
        vdp_direction(rel, 0.5, 1.0, form="printd")


# ---------------------------------------------------------------------------------------------
# distracting force and weights


def test_distracting_force_as_printed():
    for d in (0.0, 0.5, 1.0, 2.5, 5.0, 10.0):
        expected = 0.325 / ((0.2 * d + 1.0) * math.exp(3.0 * (0.2 * d - 1.0)))
        assert distracting_force(np.array(d)) == pytest.approx(expected, rel=1e-14)
    assert distracting_force(0.0) == pytest.approx(0.325 * math.e**3, rel=1e-14)  # 6.5277...
    d = np.linspace(0, 20, 201)
    assert np.all(np.diff(distracting_force(d)) < 0)


def test_blend_weight_rising():
    d0 = 3.0
    d = np.linspace(0, 5, 501)
    w = blend_weight(d, d0)
    assert w[0] == 1.0
    assert np.all(w[d >= d0] == 0.0)
    assert np.all(np.diff(w) <= 0) and np.all(np.diff(w[d < d0]) < 0)
    np.testing.assert_allclose(blend_weight(np.array([0.75, 1.5]), d0), [0.75, 0.5])


def test_blend_weight_other_modes():
    d = np.array([0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(blend_weight(d, 3.0, "edge", radius=1.0), [1, 1, 1, 0.5, 0, 0])
    np.testing.assert_allclose(blend_weight(d, 3.0, "printed"), [0, 1 / 6, 1 / 3, 2 / 3, 0, 0])
    force = distracting_force(d) / distracting_force(0.0)
    np.testing.assert_allclose(blend_weight(d, 3.0, "force"), np.where(d < 3.0, force, 0.0))
    with pytest.raises(SwarmsearchError, match="did you mean 'rising'"):
        blend_weight(d, 3.0, "risng")


# ---------------------------------------------------------------------------------------------
# field_velocity


def _random_world(rng, e=3, n=50, k=4):
    pos = rng.uniform(-6, 6, (e, n, 2))
    speed = rng.uniform(0.2, 2.0, (e, n))
    th = rng.uniform(-np.pi, np.pi, (e, n))
    vel = speed[..., None] * np.stack([np.cos(th), np.sin(th)], -1)
    centres = rng.uniform(-4, 4, (k, 2))
    radii = rng.uniform(0.3, 1.0, k)
    infl = radii + rng.uniform(0.5, 2.5, k)
    mu = rng.uniform(0.2, 2.0, k)
    stable = rng.random(k) < 0.5
    active = rng.random((e, n, k)) < 0.8
    return pos, vel, centres, radii, infl, mu, stable, active


@pytest.mark.parametrize("blend", ["rising", "edge", "force", "printed"])
@pytest.mark.parametrize("scale", ["full", "half"])
def test_field_velocity_invariants(blend, scale):
    rng = np.random.default_rng(7)
    pos, vel, centres, radii, infl, mu, stable, active = _random_world(rng)
    out = field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=blend, scale=scale)
    assert out.shape == vel.shape and np.all(np.isfinite(out))
    np.testing.assert_allclose(np.hypot(*np.moveaxis(out, -1, 0)), np.hypot(*np.moveaxis(vel, -1, 0)), rtol=1e-12)
    dist = np.hypot(*np.moveaxis(pos[..., None, :] - centres, -1, 0))
    free = ~np.any(active & (dist < infl), axis=-1)
    assert free.any() and (~free).any()
    assert np.array_equal(out[free], vel[free])  # bitwise untouched
    # inactive objects exert nothing
    none = field_velocity(pos, vel, centres, radii, infl, mu, stable, np.zeros_like(active))
    assert np.array_equal(none, vel)
    # deactivating one object equals removing it
    keep = np.arange(len(radii)) != 1
    a = active.copy()
    a[..., 1] = False
    full = field_velocity(pos, vel, centres, radii, infl, mu, stable, a, blend=blend, scale=scale)
    drop = field_velocity(
        pos, vel, centres[keep], radii[keep], infl[keep], mu[keep], stable[keep], active[..., keep],
        blend=blend, scale=scale,
    )
    np.testing.assert_array_equal(full, drop)


def test_field_velocity_average_of_two_objects_by_hand():
    # robot at the origin moving +x at 1 m/s; A at (-1, 0) (D0 = 3, w = 2/3), B at (2, 0) (D0 = 4,
    # w = 1/2), both R = 0.5. A's field there points -y, B's points +y (u = (4, 0) and (-8, 0)).
    pos = np.zeros((1, 1, 2))
    vel = np.array([[[1.0, 0.0]]])
    args = (np.array([[-1.0, 0.0], [2.0, 0.0]]), np.array([0.5, 0.5]), np.array([3.0, 4.0]),
            np.array([1.0, 1.0]), np.array([True, True]), np.ones((1, 1, 2), bool))
    out = field_velocity(pos, vel, *args)
    # mean of (1/3, -2/3) and (1/2, 1/2) = (5/12, -1/12), rescaled to speed 1
    np.testing.assert_allclose(out[0, 0], np.array([5.0, -1.0]) / math.sqrt(26), rtol=1e-12)
    half = field_velocity(pos, vel, *args, scale="half")
    np.testing.assert_allclose(half[0, 0], np.array([10.0, -1.0]) / math.sqrt(101), rtol=1e-12)
    # printed weights: w_A = 1/3, w_B = 1/2 -> mean of (2/3, -1/3) and (1/2, 1/2) = (7/12, 1/12)
    printed = field_velocity(pos, vel, *args, blend="printed")
    np.testing.assert_allclose(printed[0, 0], np.array([7.0, 1.0]) / math.sqrt(50), rtol=1e-12)
    # B an obstacle: its field flips to -y -> mean (5/12, -7/12)
    stable = np.array([True, False])
    obst = field_velocity(pos, vel, args[0], args[1], args[2], args[3], stable, args[5])
    np.testing.assert_allclose(obst[0, 0], np.array([5.0, -7.0]) / math.sqrt(74), rtol=1e-12)


def test_field_velocity_at_object_centre_is_finite():
    out = field_velocity(np.zeros((1, 1, 2)), np.array([[[0.0, 1.0]]]), np.zeros((1, 2)), np.ones(1),
                         np.full(1, 3.0), np.ones(1), np.ones(1, bool), np.ones((1, 1, 1), bool))
    np.testing.assert_array_equal(out, [[[0.0, 1.0]]])  # field vanishes, w = 1: keep own velocity


# ---------------------------------------------------------------------------------------------
# capture and repulsion with constant-heading robots


def test_target_captures_constant_heading_robots():
    # packaged target defaults: R = 0.5, D0 = 3, mu = 1; 72 straight approaches through the disk
    p0, th = _passes(back=2.8)
    pos = _positions(p0, th, 0.5, 3.0, n=4000)  # 40 s
    dist = np.hypot(pos[..., 0], pos[..., 1])
    entered = np.argmax(dist < 3.0, axis=0)  # some starts lie just outside D0
    assert np.all(dist[entered, np.arange(dist.shape[1])] < 3.0)
    after = np.arange(len(dist))[:, None] >= entered
    assert np.all(dist[after] < 3.0)  # once in, never leaves the influence disk
    late = dist[-1000:]  # last 10 s
    assert late.min() > 0.6 * 0.5 and late.max() < 2.5 * 0.5  # near the cycle (|y| extent 1.34 R)
    ang = np.unwrap(np.arctan2(pos[-1000:, :, 1], pos[-1000:, :, 0]), axis=0)
    loops = np.abs(ang[-1] - ang[0]) / (2 * np.pi)
    # circling: over two loops in 10 s. A constant heading can also balance the field where it
    # turns sharply (its nullcline, about 2.4 R out): 2 of the 72 approaches end parked there.
    assert np.mean(loops > 2) > 0.9


def _positions(p0, th, radius, infl, n, blend="rising", stable=True, mu=1.0):
    p = np.asarray(p0, dtype=float)[None]
    v = np.stack([np.cos(th), np.sin(th)], -1)[None]
    out = np.empty((n,) + p0.shape)
    args = (np.zeros((1, 2)), np.array([radius]), np.array([infl]), np.array([mu]), np.array([stable]),
            np.ones(p.shape[:2] + (1,), bool))
    for i in range(n):
        p = p + 0.01 * field_velocity(p, v, *args, blend=blend)
        out[i] = p[0]
    return out


def test_edge_blend_captures_larger_targets():
    # R = 1, D0 = 3: the rising weight at the cycle (2/3) lets a constant heading drift away; the
    # edge weight (1 on the cycle) holds the robot
    p0, th = _passes(back=2.8)
    rising = _drive(p0, th, np.zeros((1, 2)), np.array([1.0]), np.array([3.0]), np.array([1.0]),
                    np.array([True]), n=3000)
    edge = _drive(p0, th, np.zeros((1, 2)), np.array([1.0]), np.array([3.0]), np.array([1.0]),
                  np.array([True]), n=3000, blend="edge")
    assert np.all(edge[300:] < 3.0) and edge[-1000:].min() > 0.6 and edge[-1000:].max() < 2.0
    assert np.mean(rising[-1] > 3.0) > 0.9


def test_obstacle_pushes_robots_out():
    # VDP obstacle R = 1, D0 = 2.5, nearly circular cycle (mu = 0.1), edge weight: no robot passing
    # through the influence disk gets within R, and all leave it
    p0, th = _passes(n_head=16, offsets=np.linspace(-2.3, 2.3, 11), back=3.0)
    dist = _drive(p0, th, np.zeros((1, 2)), np.array([1.0]), np.array([2.5]), np.array([0.1]),
                  np.array([False]), n=1200, blend="edge")
    assert dist.min() > 1.0
    assert np.all(dist[-1] > 2.5)
    # a robot started between the cycle and D0 with its own heading straight at the centre is
    # pushed out too
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    start = 1.6 * np.stack([np.cos(a), np.sin(a)], -1)
    dist = _drive(start, a + np.pi, np.zeros((1, 2)), np.array([1.0]), np.array([2.5]),
                  np.array([0.1]), np.array([False]), n=1200, blend="edge")
    assert dist.min() > 1.0 and np.all(dist[-1] > 2.5)


# ---------------------------------------------------------------------------------------------
# detection


def test_detect():
    pos = np.array([[[0.0, 0.0], [1.0, 0.0], [3.0, 4.0]]])  # (1, 3, 2)
    centres = np.array([[0.0, 0.0], [3.0, 3.0]])
    got = detect(pos, centres, np.array([1.0, 0.5]))
    assert got.shape == (1, 3, 2)
    np.testing.assert_array_equal(got[0], [[True, False], [True, False], [False, False]])
    assert detect(pos, centres, np.array([1.0, 1.0]))[0, 2, 1]  # exactly on the rim counts


def test_on_found_modes():
    assert check_on_found("dwell") == "dwell"
    with pytest.raises(SwarmsearchError, match="did you mean 'stay'"):
        check_on_found("stya")


# ---------------------------------------------------------------------------------------------
# concentric-search mirror


def _reference_reflect(s, e, c, r, max_bounces=16):
    """Slow scalar mirror: returns (end, hits, final direction, path length)."""
    x, y = s[0] - c[0], s[1] - c[1]
    dx, dy = e[0] - s[0], e[1] - s[1]
    left = math.hypot(dx, dy)
    ux, uy = dx / left, dy / left
    hits, path = [], 0.0
    for _ in range(max_bounces):
        b = x * ux + y * uy
        t = -b + math.sqrt(max(b * b - (x * x + y * y - r * r), 0.0))
        if t >= left:
            break
        x, y = x + t * ux, y + t * uy
        path += t
        left -= t
        nx, ny = x / math.hypot(x, y), y / math.hypot(x, y)
        dot = ux * nx + uy * ny
        ux, uy = ux - 2 * dot * nx, uy - 2 * dot * ny
        hits.append((x + c[0], y + c[1]))
    path += left
    return np.array([x + left * ux + c[0], y + left * uy + c[1]]), hits, (ux, uy), path


def _random_steps(rng, b, max_len=6.0):
    c = rng.normal(size=(b, 2)) * 5
    r = rng.uniform(0.5, 3.0, b)
    a = rng.uniform(0, 2 * np.pi, b)
    rho = r * np.sqrt(rng.uniform(0, 1, b))
    s = c + rho[:, None] * np.stack([np.cos(a), np.sin(a)], -1)
    th = rng.uniform(-np.pi, np.pi, b)
    length = rng.uniform(0.01, max_len, b)
    e = s + length[:, None] * np.stack([np.cos(th), np.sin(th)], -1)
    return s, e, c, r, th


def _ang_diff(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def test_reflect_in_disk_never_outside_and_heading_map():
    rng = np.random.default_rng(3)
    s, e, c, r, th = _random_steps(rng, 20000, max_len=3.0)
    end, parity, offset = reflect_in_disk(s, e, c, r)
    assert np.all(np.hypot(*(end - c).T) <= r * (1 + 1e-12))
    assert set(np.unique(parity)) == {-1, 1}
    stayed = np.hypot(*(e - c).T) <= r
    assert np.array_equal(end[stayed], e[stayed]) and np.all(parity[stayed] == 1) and np.all(offset[stayed] == 0)
    # a few hundred against the slow reference: end, direction after the step, path length
    for i in rng.choice(len(s), 400, replace=False):
        ref_end, hits, (ux, uy), path = _reference_reflect(s[i], e[i], c[i], r[i])
        np.testing.assert_allclose(end[i], ref_end, atol=1e-9)
        assert path == pytest.approx(np.hypot(*(e[i] - s[i])), rel=1e-12)
        assert parity[i] == (-1) ** len(hits)
        assert _ang_diff(parity[i] * th[i] + offset[i], math.atan2(uy, ux)) < 1e-9


def test_reflect_in_disk_single_bounce_geometry():
    rng = np.random.default_rng(4)
    s, e, c, r, th = _random_steps(rng, 5000, max_len=2.0)
    end, parity, offset = reflect_in_disk(s, e, c, r)
    checked = 0
    for i in np.flatnonzero(parity == -1)[:500]:
        _, hits, _, _ = _reference_reflect(s[i], e[i], c[i], r[i])
        if len(hits) != 1:
            continue
        h = np.array(hits[0])
        n = (h - c[i]) / r[i]
        t = np.array([-n[1], n[0]])
        d_in = (h - s[i]) / np.hypot(*(h - s[i]))
        d_out = (end[i] - h) / np.hypot(*(end[i] - h))
        # angle of reflection = angle of incidence on the tangent line
        assert d_out @ t == pytest.approx(d_in @ t, abs=1e-9)
        assert d_out @ n == pytest.approx(-(d_in @ n), abs=1e-9)
        # path length preserved
        assert np.hypot(*(h - s[i])) + np.hypot(*(end[i] - h)) == pytest.approx(np.hypot(*(e[i] - s[i])), rel=1e-10)
        # theta -> 2 alpha - theta with alpha the tangent direction
        alpha = math.atan2(t[1], t[0])
        assert _ang_diff(offset[i], 2 * alpha) < 1e-9
        assert _ang_diff(-th[i] + offset[i], math.atan2(d_out[1], d_out[0])) < 1e-9
        checked += 1
    assert checked > 100


def test_reflect_in_disk_last_resort_clip():
    c, r = np.zeros((2, 2)), np.ones(2)
    # a step that starts outside the disk is not mirrored but pulled onto the circle
    end, parity, offset = reflect_in_disk(np.array([[2.0, 0.0], [0.0, 0.0]]), np.array([[3.0, 0.0], [0.0, 0.5]]), c, r)
    np.testing.assert_allclose(end, [[1.0, 0.0], [0.0, 0.5]], atol=1e-11)
    np.testing.assert_array_equal(parity, [1, 1])
    with pytest.raises(SwarmsearchError, match="radius"):
        reflect_in_disk(np.zeros((1, 2)), np.ones((1, 2)), np.zeros((1, 2)), np.zeros(1))


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-1, 1), y=st.floats(-1, 1), th=st.floats(-4, 4), length=st.floats(0, 50),
    r=st.floats(0.05, 20), on_rim=st.booleans(),
)
def test_reflect_in_disk_property_inside(x, y, th, length, r, on_rim):
    p = np.array([x, y])
    rho = math.hypot(x, y)
    if on_rim or rho > 1:
        p = p / rho if rho > 0 else np.array([1.0, 0.0])  # on the circle
    s = r * p[None] + np.array([[10.0, -3.0]])
    e = s + length * np.array([[math.cos(th), math.sin(th)]])
    end, parity, offset = reflect_in_disk(s, e, np.array([[10.0, -3.0]]), np.array([r]))
    assert np.all(np.isfinite(end)) and np.isfinite(offset).all() and abs(parity[0]) == 1
    assert np.hypot(*(end[0] - [10.0, -3.0])) <= r * (1 + 1e-9)
