"""What the README and docs/when-chaos-pays.md say of the packaged patrol (scenarios/patrol-yard.toml),
on a shortened run: the cyclic tour leaves the points less idle but a watching intruder times it; the
chaotic waypoint patrol costs idleness and catches watchers."""

from __future__ import annotations

import pytest

import swarmsearch as ss
from swarmsearch.bench.jobs import with_planner
from swarmsearch.config.scenario import derive
from swarmsearch.sim.summary import bench_patrol

INTRUDERS = [{"strategy": "random", "dwell": 15.0, "attempts": 300},
             {"strategy": "watching", "dwell": 15.0, "watch": 100.0, "attempts": 300}]


@pytest.fixture(scope="module")
def rows() -> dict[str, dict]:
    base = derive(ss.load_scenario("patrol-yard"), sim__duration=700.0, intruders=INTRUDERS)
    out = {}
    for planner in ("cyclic", "chaotic_tour"):
        sc = base if planner == "chaotic_tour" else with_planner(base, planner)
        sim = ss.Simulator(sc, seed=0)
        sim.step(int(round(sc.sim.duration / sc.sim.dt)))
        out[planner] = bench_patrol(sim)
    return out


def test_the_cyclic_tour_is_timed_by_a_watcher(rows):
    cyc = rows["cyclic"]
    assert cyc["detect_watching"] < 0.05 < 0.5 < cyc["detect_random"]
    assert cyc["interval_cv"] < 0.35


def test_the_chaotic_patrol_catches_watchers_at_a_cost_in_idleness(rows):
    cyc, chaos = rows["cyclic"], rows["chaotic_tour"]
    assert chaos["detect_watching"] > 0.2 and chaos["detect_watching"] > cyc["detect_watching"] + 0.15
    assert chaos["interval_cv"] > 0.5  # irregular returns: what a watcher cannot time
    assert 1.5 < chaos["idleness_mean"] / cyc["idleness_mean"] < 4.0  # where chaos loses: the idleness
