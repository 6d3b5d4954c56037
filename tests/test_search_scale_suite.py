"""The search-scale suite: its arenas each hide eight targets on their free ground."""

from __future__ import annotations

import shapely

from swarmsearch.bench.suite import SUITE_DIR, load_suite
from swarmsearch.config.scenario import load_scenario
from swarmsearch.world.arena import Arena


def test_every_arena_hides_eight_targets_inside_its_free_ground():
    suite = load_suite("search-scale")
    assert len(suite.scenarios) == 3 and tuple(suite.robots) == (1, 4, 8, 16, 32)
    for name in suite.scenarios:
        sc = load_scenario(SUITE_DIR / name)
        free = Arena.from_spec(sc.arena).free
        assert len(sc.targets) == 8 and all(t.hidden for t in sc.targets), name
        for t in sc.targets:  # the whole target disc is free ground
            assert shapely.Point(t.position).buffer(t.radius).within(free), (name, t.position)
        xs = sorted(t.position[0] for t in sc.targets)
        ys = sorted(t.position[1] for t in sc.targets)
        x0, y0, x1, y1 = free.bounds                   # spread: over most of the arena in both directions
        assert xs[-1] - xs[0] > 0.6 * (x1 - x0) and ys[-1] - ys[0] > 0.6 * (y1 - y0), name
