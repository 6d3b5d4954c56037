"""The compiled bent step (fields and concentric search) against the public laws composed in numpy."""

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.targets import search as tg
from swarmsearch.targets.discovery import Discovery

from test_discovery import world


def plain_bent_step(disc: Discovery, start, theta, speed, dt):
    """The step as the public numpy-level laws give it: velocity, field blend, search mirror."""
    vel = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * np.broadcast_to(speed, theta.shape)[..., None]
    t_active = ~disc.known & ~disc.hidden[None, None, : disc.n_targets]
    active = np.concatenate([t_active, disc.sensed], axis=-1) & disc.has_field
    if disc.has_field.any():
        vel = tg.field_velocity(start, vel, disc.centres, disc.field_radii, disc.influence, disc.mu, disc.stable,
                                active, blend=disc.blend)
    end = start + vel * dt
    parity, offset = np.ones(theta.shape), np.zeros(theta.shape)
    centre = disc.search_centre  # where each searched target was found
    s = disc.searching & (np.linalg.norm(start - centre, axis=-1) <= disc.search.radius)
    if s.any():
        e2, p, o = tg.reflect_in_disk(start[s], end[s], centre[s], np.full(int(s.sum()), disc.search.radius))
        end[s], parity[s], offset[s] = e2, p, o
    return end - start, parity, offset


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_bent_step_equals_the_public_laws(seed):
    targets = [{"position": [3.0, 3.0], "radius": 0.5, "influence": 2.5, "mu": 1.0},
               {"position": [7.0, 6.0], "radius": 0.4, "influence": 2.0, "blend": "edge"},
               {"position": [5.0, 8.5], "radius": 0.4, "influence": 1.5, "hidden": True}]
    obstacles = [{"position": [6.0, 2.5], "radius": 0.6, "influence": 2.0},
                 {"position": [2.0, 7.0], "radius": 0.5, "influence": 1.8, "hidden": True}]
    sc = world(targets=targets, vdp_obstacles=obstacles, search={"radius": 1.2, "on_found": "dwell", "dwell": 5.0})
    E, N = 5, 40
    sim = ss.Simulator(sc, n_envs=E, seed=seed)
    disc = Discovery(sc, E, N, np.full(N, 0.25))
    rng = np.random.default_rng(seed)
    # robots near the objects, some knowing targets, some sensing hidden obstacles, some searching
    start = disc.centres[rng.integers(0, len(disc.centres), (E, N))] + rng.uniform(-2.6, 2.6, (E, N, 2))
    theta = rng.uniform(-np.pi, np.pi, (E, N))
    speed = rng.uniform(0.5, 2.5, N)
    disc.known[...] = rng.random(disc.known.shape) < 0.3
    disc.sensed[...] = rng.random(disc.sensed.shape) < 0.5
    disc.searching[...] = rng.random((E, N)) < 0.4
    disc.search_target[...] = np.where(disc.searching, rng.integers(0, disc.n_targets, (E, N)), -1)
    # found where they are, or 0.3 m away (a moving target that was found there)
    disc.search_centre[...] = disc.centres[np.maximum(disc.search_target, 0)] + \
        np.where(rng.random((E, N, 1)) < 0.5, 0.0, rng.uniform(-0.3, 0.3, (E, N, 2)))
    near = disc.search_centre + rng.uniform(-0.8, 0.8, (E, N, 2))
    start = np.where((disc.searching & (rng.random((E, N)) < 0.8))[..., None], near, start)
    dt = 0.8  # long steps: several reflections off the search circle in one step
    got = disc.bent_step(start, theta, speed, None, dt)
    want = plain_bent_step(disc, start, theta, speed, dt)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
    # the bending is real: fields turn some steps, the mirror flips some parities
    chord = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * speed[None, :, None] * dt
    assert (np.abs(got[0] - chord).max(axis=-1) > 1e-6).mean() > 0.2
    assert ((got[1] == -1) | (got[2] != 0)).sum() > 10
    # speed factors scale the robot's own velocity before the blend
    factor = rng.uniform(0, 1, (E, N))
    got = disc.bent_step(start, theta, speed, factor, dt)
    want = plain_bent_step(disc, start, theta, speed[None, :] * factor, dt)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
    del sim
