"""The clear rectangles of the step's fast path (:func:`swarmsearch.world.reflect.clear_boxes`).

A step that starts and ends in a robot's clear rectangle is not tested against the walls, so every
rectangle must be wall-free (farther than the walls' reach from every wall, checked with shapely),
hold its own cell, and the step's result must not depend on which rectangle a robot holds.
"""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario
from swarmsearch.world.arena import Arena
from swarmsearch.world.reflect import clear_boxes
from swarmsearch.schema.spec import ArenaSpec

from test_reflection_properties import ARENAS


def _cell_boxes(ws):
    ox, oy = ws.clear_origin
    nx, ny = ws.clear_shape
    j, i = np.divmod(np.arange(nx * ny), nx)
    return ox + i * ws.clear_cell, oy + j * ws.clear_cell


@settings(max_examples=30, deadline=None)
@given(case=ARENAS)
def test_every_box_is_wall_free_and_holds_its_cell(case):
    spec, _ = case
    arena = Arena.from_spec(spec)
    ws = arena.wall_set
    boxes = ws.boxes
    live = np.isfinite(boxes[:, 0])
    assert (live == ws.clear).all()
    x0, y0 = _cell_boxes(ws)
    c = ws.clear_cell
    assert (boxes[live, 0] <= x0[live] + 1e-12).all() and (boxes[live, 1] >= x0[live] + c - 1e-12).all()
    assert (boxes[live, 2] <= y0[live] + 1e-12).all() and (boxes[live, 3] >= y0[live] + c - 1e-12).all()
    rects = shapely.box(boxes[live, 0], boxes[live, 2], boxes[live, 1], boxes[live, 3])
    gap = shapely.distance(rects, arena.walls)
    # the clear grid keeps 2 (back + tol) from the walls; a rectangle of clear cells keeps it too
    assert (gap >= 2.0 * (ws.back + ws.tol) * (1 - 1e-9)).all()


def test_boxes_grow_over_the_clear_cells():
    """Each box is maximal along each side: one more row or column would take in a blocked cell."""
    rng = np.random.default_rng(7)
    nx, ny = 40, 30
    clear = rng.random(nx * ny) > 0.08
    boxes = clear_boxes(clear, nx, ny, np.array([0.0, 0.0]), 1.0)
    grid = clear.reshape(ny, nx)
    for k in np.flatnonzero(clear):
        x0, x1, y0, y1 = boxes[k].astype(int)
        assert grid[y0:y1, x0:x1].all()
        assert x0 == 0 or not grid[y0:y1, x0 - 1].all()
        assert x1 == nx or not grid[y0:y1, x1].all()
        assert y0 == 0 or not grid[y0 - 1, x0:x1].all()
        assert y1 == ny or not grid[y1, x0:x1].all()
    assert not np.isfinite(boxes[~clear]).any()


def test_square_room_is_one_box():
    """In an empty square every clear cell's rectangle is the whole clear interior (the fast path of
    nearly every step)."""
    arena = Arena.from_spec(ArenaSpec(boundary=((0, 0), (20, 0), (20, 20), (0, 20))))
    ws = arena.wall_set
    live = ws.boxes[ws.clear]
    assert (live == live[0]).all()
    area = (live[0, 1] - live[0, 0]) * (live[0, 3] - live[0, 2])
    assert area > 0.95 * 400


def test_step_does_not_depend_on_the_boxes_held():
    """Robots given other clear rectangles (or none) than their own move exactly as before."""
    sc = load_scenario("scenarios/cluttered.toml")
    runs = []
    for mode in ("own", "random", "none"):
        sim = ss.Simulator(sc, 2, seed=11)
        boxes = sim.arena.wall_set.boxes
        live = np.flatnonzero(np.isfinite(boxes[:, 0]))
        rng = np.random.default_rng(0)
        for k in range(40):
            if mode == "random":
                sim._scratch.box[:] = boxes[rng.choice(live, sim._scratch.box.shape[:2])]
            elif mode == "none":
                sim._scratch.box[:] = (np.inf, -np.inf, np.inf, -np.inf)
            sim.step(25)
        runs.append((sim.positions.copy(), sim.headings.copy(), sim.bounces.copy(), sim.visits.copy()))
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            np.testing.assert_array_equal(a, b)
    assert runs[0][2].sum() > 0
