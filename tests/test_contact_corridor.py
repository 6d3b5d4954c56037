"""Contact in corridors one body wide: bodies meet at the corner of a bent corridor and separate there,
and a dense single file stays separated (which needs more than 200 contact passes in some steps).

The limit these tests leave standing (docs/bodies.md): a push is straight (mirror-mapped off the walls),
so it never carries a body round a corner it fills; more bodies than one arm of a bent corridor one
body wide holds can jam there (random starts that cannot be separated are an error).
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial.distance import pdist

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim.contacts import CONTACT_PASSES
from swarmsearch.world.arena import BODY_GROW
from swarmsearch.world.contact import TOLERANCE

R = 0.25
#: One body wide: the body's diameter (grown as the free space is shrunk) plus 0.2 %.
W = 2 * R * BODY_GROW * 1.002


def _sim(boundary, n: int, seed: int, envs: int = 4) -> ss.Simulator:
    return ss.Simulator(load_scenario_dict({
        "name": "corridor", "arena": {"boundary": boundary},
        "sim": {"dt": 0.02, "collisions": "reflect", "cell_size": 0.25},
        "robots": [{"count": n, "radius": R, "speed": 1.0, "state_jitter": 2.0}]}), n_envs=envs, seed=seed)


def _run(sim: ss.Simulator, steps: int, corner=None) -> int:
    """Step and check every step: no overlap beyond the tolerance, no body out of its free space.
    Returns the steps in which two bodies touched within a body of ``corner``."""
    walls = sim.arena.space.boundary
    at_corner = 0
    for _ in range(steps):
        sim.step()
        for e in range(sim.n_envs):
            assert pdist(sim.positions[e]).min() >= 2 * R - TOLERANCE * R
        pts = sim.positions.reshape(-1, 2)
        assert shapely.contains_xy(sim.arena.space, pts[:, 0], pts[:, 1]).all()
        assert shapely.distance(walls, shapely.points(pts)).min() >= R * (1 - TOLERANCE)
        if corner is not None:
            near = np.linalg.norm(sim.positions - corner, axis=-1) < 2 * R  # (E, N)
            for e in np.flatnonzero(near.sum(axis=1) >= 2):
                p = sim.positions[e][near[e]]
                at_corner += bool(pdist(p).min() < 2 * R * (1 + 1e-3))
    return at_corner


def test_bodies_meet_and_part_at_the_corner_of_a_bent_corridor_one_body_wide() -> None:
    """An L of two 5 m arms, 1.002 bodies wide, 8 bodies of 0.25 m (two fifths of its length): 4 envs x
    1000 steps, 32,000 robot-steps, with pairs touching at the corner."""
    boundary = [[0, 0], [5, 0], [5, 5], [5 - W, 5], [5 - W, W], [0, W]]
    sim = _sim(boundary, 8, seed=1)
    meetings = _run(sim, 1000, corner=np.array([5 - W / 2, W / 2]))
    assert meetings > 20 and sim.state.contacts.sum() > 500


def test_a_dense_single_file_stays_separated() -> None:
    """A straight corridor one body wide, 14 bodies filling 72 % of its 9.75 m: some steps need more
    than 200 contact passes (with 200, as before ``CONTACT_PASSES = 2000``, this run ends a step with an
    overlap beyond the tolerance)."""
    assert CONTACT_PASSES >= 2000
    sim = _sim([[0, 0], [9.75, 0], [9.75, W], [0, W]], 14, seed=1)
    _run(sim, 300)
    assert sim.state.contacts.sum() > 1000
