"""Robot-robot contact (``[sim] collisions = "reflect"``): property tests over crowded random concave arenas.

Bodies of radius r, filling 15–30 % of the room's area, are driven by jittered Lorenz headings in
rooms with holes, in straight corridors one body wide (the width ``2 r`` plus 0.2–10 %) and in L/U/Z
corridors 1.5 to 3 bodies wide. After every
step no two bodies overlap by more than ``TOLERANCE r`` (1e-6 r), no body leaves the free space or
comes closer than r (less the same tolerance) to a wall. Over all examples more than 10^6 robot-steps
are checked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.world.arena import BODY_GROW
from swarmsearch.world.contact import TOLERANCE

ENVS, EXAMPLES = 8, 30
#: Robot-steps checked in each example (the steps follow from the team's size): 30 x 36,000 > 10^6.
PER_EXAMPLE = 36_000
#: What the property test checked over all its examples.
TOTAL = {"robot_steps": 0, "contacts": 0, "examples": 0}


def _rotate(points, angle):
    c, s = math.cos(angle), math.sin(angle)
    return [[c * x - s * y, s * x + c * y] for x, y in points]


@st.composite
def corridor(draw):
    """A straight corridor one body wide, or an L, U or Z corridor 1.5 to 3 bodies wide:
    ``(boundary, [], radius)``."""
    r = draw(st.floats(0.05, 0.3))
    kind = draw(st.sampled_from(["I", "L", "U", "Z"]))
    w = 2 * r * BODY_GROW * (draw(st.floats(1.002, 1.1)) if kind == "I" else draw(st.floats(1.5, 3.0)))
    a, b = draw(st.floats(6.0, 14.0)) * w, draw(st.floats(4.0, 12.0)) * w
    if kind == "I":
        pts = ((0, 0), (a + b, 0), (a + b, w), (0, w))
    elif kind == "L":
        pts = ((0, 0), (a, 0), (a, w), (w, w), (w, b), (0, b))
    elif kind == "U":
        pts = ((0, 0), (a, 0), (a, b), (a - w, b), (a - w, w), (w, w), (w, b), (0, b))
    else:
        pts = ((0, 0), (a, 0), (a, b), (2 * a - w, b), (2 * a - w, b + w), (a - w, b + w), (a - w, w), (0, w))
    return _rotate(pts, draw(st.floats(-math.pi, math.pi))), [], r


@st.composite
def room(draw):
    """Rotated room with rectangular holes (concave corners, passages at least two bodies wide)."""
    r = draw(st.floats(0.05, 0.2))
    g = draw(st.integers(1, 3))
    cell = draw(st.floats(12.0, 20.0)) * r
    holes = []
    for i in range(g):
        for j in range(g):
            if draw(st.booleans()):
                f = draw(st.floats(0.2, 0.55))
                c0, c1 = (i + 0.5 - f / 2) * cell, (i + 0.5 + f / 2) * cell
                d0, d1 = (j + 0.5 - f / 2) * cell, (j + 0.5 + f / 2) * cell
                holes.append([[c0, d0], [c1, d0], [c1, d1], [c0, d1]])
    angle = draw(st.floats(-math.pi, math.pi))
    box = ((0, 0), (g * cell, 0), (g * cell, g * cell), (0, g * cell))
    return _rotate(box, angle), [_rotate(h, angle) for h in holes], r


def _scenario(boundary, holes, r, n, seed_offset=0.0):
    dt = 0.02
    return load_scenario_dict({
        "name": "crowd", "arena": {"boundary": boundary, "obstacles": holes},
        "sim": {"dt": dt, "collisions": "reflect", "cell_size": max(r, 0.05)},
        "robots": [{"count": n, "radius": r, "speed": min(1.0, 0.9 * r / dt), "state_jitter": 2.0,
                    "sensor_radius": r}]})


def _check(sim: ss.Simulator, r: float) -> int:
    walls = sim.arena.space.boundary
    checked = 0
    for t in range(-(-PER_EXAMPLE // (sim.n_envs * sim.n_robots))):
        sim.step()
        for e in range(sim.n_envs):
            gap = pdist(sim.positions[e]).min() if sim.n_robots > 1 else np.inf
            assert gap >= 2 * r - TOLERANCE * r, f"step {t}: overlap {2 * r - gap:.3g} m"
        pts = sim.positions.reshape(-1, 2)
        assert shapely.contains_xy(sim.arena.space, pts[:, 0], pts[:, 1]).all()
        assert shapely.distance(walls, shapely.points(pts)).min() >= r * (1 - TOLERANCE)
        checked += sim.positions.shape[0] * sim.positions.shape[1]
    return checked


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=st.one_of(corridor(), room()), seed=st.integers(0, 2**32 - 1), fill=st.floats(0.15, 0.3))
def test_bodies_never_overlap_in_crowded_arenas(case, seed, fill) -> None:
    boundary, holes, r = case
    free = shapely.Polygon(boundary).difference(shapely.union_all([shapely.Polygon(h) for h in holes]))
    n = int(np.clip(fill * free.area / (math.pi * r * r), 4, 150))
    sc = _scenario(boundary, holes, r, n)
    sim = ss.Simulator(sc, n_envs=ENVS, seed=seed % 2**31)
    TOTAL["robot_steps"] += _check(sim, r)
    TOTAL["contacts"] += int(sim.state.contacts.sum())
    TOTAL["examples"] += 1


def test_the_crowds_did_touch() -> None:
    """The examples above (run first, in this module's order) checked over 10^6 robot-steps with many
    contacts (tens of thousands with this budget)."""
    if TOTAL["examples"] < EXAMPLES:
        pytest.skip("the property test did not run in this session")
    assert TOTAL["robot_steps"] > 1_000_000
    assert TOTAL["contacts"] > 1000


def test_contacts_reflect_the_heading_maps() -> None:
    """Two bodies head-on on a line: at the contact each heading is mirrored about the contact line
    (theta -> 2a - theta, sigma -> -sigma), they separate to 2 r, and the counts say one contact."""
    sc = load_scenario_dict({
        "name": "two", "arena": {"boundary": [[-5, -5], [5, -5], [5, 5], [-5, 5]]},
        "sim": {"dt": 0.01, "collisions": "reflect"},
        "robots": [{"count": 1, "radius": 0.5, "start": [[-0.52, 0.0]], "heading": {"gain": 0.0, "offset": 0.0}},
                   {"count": 1, "radius": 0.5, "start": [[0.52, 0.0]],
                    "heading": {"gain": 0.0, "offset": math.pi}}]})
    sim = ss.Simulator(sc, seed=0)  # gain 0: theta = phi, straight lines toward each other
    sim.step(2)
    assert sim.state.contacts[0] == 0 and sim.positions[0, 1, 0] - sim.positions[0, 0, 0] == pytest.approx(1.0)
    sim.step()  # 0.98 m apart: they touch
    assert sim.state.contacts[0] == 1 and sim.state.contact_steps[0].tolist() == [1, 1]
    assert np.hypot(*(sim.positions[0, 1] - sim.positions[0, 0])) == pytest.approx(1.0, abs=1e-8)
    # the contact line is vertical (a = pi / 2): theta -> pi - theta, sigma -> -sigma
    assert np.cos(sim.headings[0]).tolist() == pytest.approx([-1.0, 1.0])
    assert sim.state.sigma[0].tolist() == [-1.0, -1.0]
    sim.step(20)
    assert sim.state.contacts[0] == 1 and sim.positions[0, 1, 0] - sim.positions[0, 0, 0] > 1.3


def test_collisions_none_is_bit_for_bit_and_out_of_the_hash() -> None:
    base = {"name": "c", "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]]},
            "robots": [{"count": 30, "radius": 0.1}]}
    a = load_scenario_dict(base)
    b = load_scenario_dict({**base, "sim": {"collisions": "none"}})
    c = load_scenario_dict({**base, "sim": {"collisions": "reflect"}})
    assert a.hash == b.hash != c.hash
    sa, sc_ = ss.Simulator(a, n_envs=2, seed=1), ss.Simulator(c, n_envs=2, seed=1)
    sa.step(200)
    sc_.step(200)
    assert sa.state.contacts.sum() == 0 and sc_.state.contacts.sum() > 0


@pytest.mark.parametrize("sim_table, robots, field", [
    ({"collisions": "reflect"}, [{"count": 2}], "sim.collisions"),
    ({"collisions": "reflect", "dt": 0.1}, [{"count": 2, "radius": 0.05, "speed": 1.0}], "robots[0].speed"),
    ({"collisions": "bounce"}, [{"count": 2, "radius": 0.1}], "sim.collisions"),
])
def test_bad_collision_settings_name_the_field(sim_table, robots, field) -> None:
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_scenario_dict({"name": "x", "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]]},
                            "sim": sim_table, "robots": robots})
