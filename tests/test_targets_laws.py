"""The compiled target laws agree with the plain numpy reference (tests/oracles/targets_reference.py)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit
from oracles import targets_reference as ref

from swarmsearch.targets import field_kernels as fk
from swarmsearch.targets import search_kernels as sk
from swarmsearch.targets.search import (
    BLEND_CODES,
    BLENDS,
    FORM_CODES,
    FORMS,
    blend_weight,
    cycle_max_radius,
    detect,
    distracting_force,
    field_velocity,
    reflect_in_disk,
    vdp_direction,
)

TOL = 1e-12
seeds = st.integers(0, 2**32 - 1)


def _ang_diff(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def _world(rng, e, n, k, spread=6.0):
    """Random robots, velocities and objects; some robots exactly at a centre, some at rest."""
    centres = rng.uniform(-4, 4, (k, 2))
    pos = rng.uniform(-spread, spread, (e, n, 2))
    if k:
        pos.reshape(-1, 2)[:3] = centres[rng.integers(0, k, 3)]  # at an object's centre
    speed = rng.uniform(0.2, 2.0, (e, n))
    speed.reshape(-1)[3:5] = 0.0
    th = rng.uniform(-np.pi, np.pi, (e, n))
    vel = speed[..., None] * np.stack([np.cos(th), np.sin(th)], -1)
    radii = rng.uniform(0.3, 1.5, k)
    infl = radii + rng.uniform(0.2, 3.5, k)
    mu = rng.uniform(0.0, 3.0, k)
    stable = rng.random(k) < 0.5
    active = rng.random((e, n, k)) < 0.8
    return pos, vel, centres, radii, infl, mu, stable, active


# ---------------------------------------------------------------------------------------------
# the VDP field, the distracting force, the weights


@settings(max_examples=60, deadline=None)
@given(seed=seeds, form=st.sampled_from(FORMS))
def test_vdp_direction_matches_reference(seed, form):
    rng = np.random.default_rng(seed)
    rel = rng.normal(scale=3.0, size=(7, 5, 2))
    radius = rng.uniform(0.1, 4.0, (5,))
    mu = rng.uniform(0.0, 4.0, (7, 1))
    stable = rng.random((7, 5)) < 0.5
    got = vdp_direction(rel, radius, mu, stable=stable, form=form)
    want = ref.vdp_direction(rel, radius, mu, stable=stable, form=form)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL)
    # scalar arguments and one point broadcast like numpy
    np.testing.assert_allclose(vdp_direction(rel[0, 0], 0.7, 1.3, form=form),
                               ref.vdp_direction(rel[0, 0], 0.7, 1.3, form=form), rtol=TOL, atol=TOL)


def test_vdp_direction_broadcasts_parameters_over_points():
    rel = np.array([0.3, -0.2])
    got = vdp_direction(rel, np.array([0.5, 1.0, 2.0]), 1.0, stable=np.array([True, False, True]))
    want = ref.vdp_direction(rel, np.array([0.5, 1.0, 2.0]), 1.0, stable=np.array([True, False, True]))
    assert got.shape == (3, 2)
    np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, mode=st.sampled_from(BLENDS))
def test_blend_weight_and_force_match_reference(seed, mode):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.0, 6.0, (4, 9))
    d[0, :3] = [0.0, 2.0, 3.0]  # at the centre, on R, on D0
    d0 = np.full(9, 3.0)
    d0[4:] = rng.uniform(0.5, 5.0, 5)
    r = np.full(9, 2.0)
    r[5:] = rng.uniform(0.0, 6.0, 4)  # some R >= D0: the edge span is clipped
    got = blend_weight(d, d0, mode, radius=r)
    want = ref.blend_weight(d, d0, mode, radius=r)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(distracting_force(d), ref.distracting_force(d), rtol=TOL)
    assert np.shape(distracting_force(1.5)) == () and float(distracting_force(1.5)) == pytest.approx(
        ref.distracting_force(1.5), rel=TOL)


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("mu", [0.1, 1.0, 2.5, 6.0])
def test_cycle_max_radius_matches_reference(mu, form):
    cycle_max_radius.cache_clear()
    assert cycle_max_radius(mu, form) == pytest.approx(ref.cycle_max_radius(mu, form), rel=TOL)


# ---------------------------------------------------------------------------------------------
# the blend of eqs. 15-17


@settings(max_examples=60, deadline=None)
@given(seed=seeds, k=st.integers(0, 6), form=st.sampled_from(FORMS), scale=st.sampled_from(["full", "half"]),
       per_object=st.booleans())
def test_field_velocity_matches_reference(seed, k, form, scale, per_object):
    rng = np.random.default_rng(seed)
    pos, vel, centres, radii, infl, mu, stable, active = _world(rng, 3, 17, k)
    blend = tuple(rng.choice(BLENDS, k)) if per_object else str(rng.choice(BLENDS))
    got = field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=blend, form=form, scale=scale)
    want = ref.field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=blend, form=form,
                              scale=scale)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL)
    # robots with nothing in range keep their velocity bit for bit, as in the reference
    same = np.all(want == vel, axis=-1)
    assert np.array_equal(got[same], vel[same])


def test_field_velocity_dense_world_matches_reference():
    # many robots inside several overlapping influence disks
    rng = np.random.default_rng(11)
    pos, vel, centres, radii, infl, mu, stable, active = _world(rng, 4, 400, 5, spread=4.0)
    for blend in BLENDS:
        got = field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=blend)
        want = ref.field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=blend)
        changed = np.any(want != vel, axis=-1)
        assert changed.mean() > 0.5
        np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL)


# ---------------------------------------------------------------------------------------------
# detection and the concentric-search mirror


@settings(max_examples=60, deadline=None)
@given(seed=seeds, k=st.integers(0, 5))
def test_detect_matches_reference(seed, k):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-3, 3, (k, 2))
    radii = rng.uniform(0.1, 2.0, k)
    pos = rng.uniform(-4, 4, (2, 30, 2))
    if k:  # exactly on a rim
        pos[0, 0] = centres[0] + np.array([radii[0], 0.0])
    got = detect(pos, centres, radii)
    assert got.shape == (2, 30, k) and got.dtype == bool
    np.testing.assert_array_equal(got, ref.detect(pos, centres, radii))


def _steps(rng, b, max_len):
    c = rng.normal(size=(b, 2)) * 5
    r = rng.uniform(0.05, 3.0, b)
    a = rng.uniform(0, 2 * np.pi, b)
    rho = r * np.sqrt(rng.uniform(0, 1.1, b))  # a few start just outside
    rho[: b // 10] = r[: b // 10]  # on the circle
    s = c + rho[:, None] * np.stack([np.cos(a), np.sin(a)], -1)
    th = rng.uniform(-np.pi, np.pi, b)
    length = rng.uniform(0.0, max_len, b)
    length[-3:] = 0.0
    return s, s + length[:, None] * np.stack([np.cos(th), np.sin(th)], -1), c, r


@settings(max_examples=40, deadline=None)
@given(seed=seeds, max_len=st.sampled_from([0.1, 2.0, 12.0]), max_bounces=st.integers(1, 16))
def test_reflect_in_disk_matches_reference(seed, max_len, max_bounces):
    rng = np.random.default_rng(seed)
    s, e, c, r = _steps(rng, 300, max_len)
    got_end, got_par, got_off = reflect_in_disk(s, e, c, r, max_bounces=max_bounces)
    want_end, want_par, want_off = ref.reflect_in_disk(s, e, c, r, max_bounces=max_bounces)
    np.testing.assert_allclose(got_end, want_end, rtol=TOL, atol=TOL * 10)
    np.testing.assert_array_equal(got_par, want_par)
    assert got_par.dtype.kind == "i"
    assert np.all(_ang_diff(got_off, want_off) < TOL)
    assert np.all((got_off >= -np.pi) & (got_off < np.pi))
    untouched = want_par == 1
    assert np.array_equal(got_end[untouched & np.all(want_end == e, axis=-1)],
                          e[untouched & np.all(want_end == e, axis=-1)])


def test_reflect_in_disk_broadcasts_one_disk():
    rng = np.random.default_rng(5)
    s, e, _, _ = _steps(rng, 200, 4.0)
    s, e = s * 0.1, e * 0.1
    got = reflect_in_disk(s, e, np.array([0.2, -0.1]), 1.0)
    want = ref.reflect_in_disk(s, e, np.array([0.2, -0.1]), 1.0)
    np.testing.assert_allclose(got[0], want[0], rtol=TOL, atol=TOL)
    np.testing.assert_array_equal(got[1], want[1])


# ---------------------------------------------------------------------------------------------
# the scalar laws, called from compiled code as a step kernel would


@njit(cache=False)
def _kernel_step(pos, vel, centres, radii, infl, mu, stable, modes, active, dt, disk_r):
    """A toy compiled step: blend the velocity, move, confine to a disk around object 0, detect."""
    out = np.empty_like(pos)
    par = np.empty(pos.shape[0], dtype=np.int64)
    hit = np.empty(pos.shape[0], dtype=np.bool_)
    for i in range(pos.shape[0]):
        vx, vy = fk.field_velocity_at(pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1], centres, radii, infl, mu,
                                      stable, modes, active[i], 0, 1.0)
        ex, ey, p, _ = sk.reflect_in_disk_at(pos[i, 0], pos[i, 1], pos[i, 0] + dt * vx, pos[i, 1] + dt * vy,
                                             centres[0, 0], centres[0, 1], disk_r, 16)
        out[i, 0], out[i, 1], par[i] = ex, ey, p
        hit[i] = sk.detect_at(ex, ey, centres[0, 0], centres[0, 1], radii[0])
    return out, par, hit


def test_scalar_laws_compose_in_a_compiled_step():
    rng = np.random.default_rng(2)
    pos, vel, centres, radii, infl, mu, stable, active = _world(rng, 1, 200, 3, spread=3.0)
    pos, vel, active = pos[0], vel[0], active[0]
    centres[0] = 0.0
    inside = np.hypot(*pos.T) < 2.5
    pos, vel, active = pos[inside], vel[inside], active[inside]
    modes = np.array([BLEND_CODES["edge"], BLEND_CODES["rising"], BLEND_CODES["force"]])
    end, par, hit = _kernel_step(pos, vel, centres, radii, infl, mu, stable, modes, active, 2.0, 2.5)
    v = field_velocity(pos, vel, centres, radii, infl, mu, stable, active, blend=("edge", "rising", "force"))
    want_end, want_par, _ = reflect_in_disk(pos, pos + 2.0 * v, centres[:1], 2.5)
    np.testing.assert_allclose(end, want_end, rtol=TOL, atol=TOL)
    np.testing.assert_array_equal(par, want_par)
    assert (par == -1).any()
    np.testing.assert_array_equal(hit, detect(end, centres[:1], radii[:1])[:, 0])
    assert FORM_CODES == {"standard": 0, "printed": 1}


def test_importing_the_target_laws_compiles_nothing():
    # the array functions import numba only on first use; the compiled laws compile on first call
    code = ("import sys; import swarmsearch.targets.search, swarmsearch.targets.vdp; print('numba' in sys.modules); "
            "from swarmsearch.targets import field_kernels as f, search_kernels as s; "
            "print(sum(len(getattr(m, n).signatures) for m in (f, s) for n in m.__all__ "
            "if hasattr(getattr(m, n), 'signatures')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "0"]


def test_unit_circle_bounce_by_hand():
    # from the centre straight along +x, length 1.5 in a unit disk: bounce at (1, 0), back to (0.5, 0)
    ex, ey, p, off = sk.reflect_in_disk_at(0.0, 0.0, 1.5, 0.0, 0.0, 0.0, 1.0, 16)
    assert (ex, ey, p) == pytest.approx((0.5, 0.0, -1), abs=1e-15)
    assert _ang_diff(off, math.pi) < 1e-15  # theta -> 2 alpha - theta with alpha = pi/2
