"""Intruders against a patrol: detection recomputed from the trajectory, the watcher against a regular
patrol, the forecaster, streams and seeds, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.errors import ScenarioError, SwarmsearchError
from swarmsearch.sim.intruders import evaluate_intruders, wilson
from swarmsearch.sim.summary import bench_patrol, run_summary

from test_patrol import CORRIDOR, YARD, corridor_sim, scenario

THREE = [{"strategy": "random", "dwell": 4.0, "attempts": 60},
         {"strategy": "watching", "dwell": 4.0, "watch": 10.0, "attempts": 60},
         {"strategy": "predicting", "dwell": 4.0, "attempts": 8, "precision": 1e-6}]


def in_range(traj, sim) -> np.ndarray:
    """``(T, E, P)`` whether some robot is within its visit radius of each point, per recorded step."""
    pts, r2 = sim.patrol.table.points, sim.patrol.table.r2
    d2 = ((traj.positions[:, :, :, None, :] - pts[None, None, None]) ** 2).sum(-1)
    return (d2 <= r2[None, None, :, None]).any(axis=2)


@pytest.fixture(scope="module")
def yard_run():
    sim = ss.Simulator(scenario(YARD, intruders=THREE), n_envs=2, seed=7)
    traj = sim.run(sim.scenario.sim.steps, record_every=1)
    return sim, traj, evaluate_intruders(sim)


def test_detection_is_exact_on_the_trajectory(yard_run):
    sim, traj, outcomes = yard_run
    inr = in_range(traj, sim)
    dt, T = sim.dt, sim.time
    assert [o.strategy for o in outcomes] == ["random", "watching", "predicting"]
    for o in outcomes:
        assert o.evaluated.all()
        for e in range(2):
            for a in range(o.point.shape[1]):
                lo, hi = o.window[e, a]
                p = o.point[e, a]
                assert lo == math.ceil(o.t0[e, a] / dt - 1e-9) and hi == math.floor((o.t0[e, a] + o.dwell) / dt + 1e-9)
                assert o.t0[e, a] >= 2.025 - 1e-9 and o.t0[e, a] + o.dwell <= T + 1e-9
                assert o.detected[e, a] == inr[lo:hi + 1, e, p].any()
                if o.strategy == "watching" and hi < len(traj.t) - 1:
                    assert not inr[lo, e, p]  # it strikes when no robot is there (the visit has just ended)
    random, watching, predicting = (o.result() for o in outcomes)
    assert random["attempts"] == watching["attempts"] == 120 and predicting["attempts"] == 16
    assert 0 < random["detected"] < 120
    # knowing the state to 1e-6, the forecast over 4 s is the run itself: it always finds a point left alone
    assert predicting["detected"] == 0
    lo, hi = random["ci95"]
    assert (lo, hi) == pytest.approx(wilson(random["detected"], 120)) and lo < random["probability"] < hi


def test_a_watcher_times_a_regular_patrol():
    """One robot back and forth: the point is visited for 1 s every 10 s. A random 4 s attempt is caught
    about 20/36 of the time; a watcher strikes just after a visit and is never caught."""
    sc = scenario(CORRIDOR, intruders=[{"strategy": "random", "dwell": 4.0, "attempts": 200},
                                       {"strategy": "watching", "dwell": 4.0, "watch": 15.0, "attempts": 200}])
    sim = corridor_sim(sc)
    sim.run(sc.sim.steps)
    random, watching = (o.result() for o in evaluate_intruders(sim))
    assert watching["detected"] == 0 and watching["ci95"][0] == 0.0
    assert 0.45 < random["probability"] < 0.67
    assert watching["ci95"][1] < random["ci95"][0]


def test_same_seed_same_attempts_and_env_streams_of_their_own(yard_run):
    sim, _, outcomes = yard_run
    again = ss.Simulator(sim.scenario, n_envs=2, seed=7)
    again.step(sim.steps_done)
    for a, b in zip(outcomes, evaluate_intruders(again)):
        assert np.array_equal(a.point, b.point) and np.array_equal(a.t0, b.t0)
        assert np.array_equal(a.detected, b.detected)
    # seeded per env, env 1 draws what a one-env simulator of its seed draws
    sc = scenario(YARD, intruders=THREE[:2])
    pair = ss.Simulator(sc, n_envs=2, seed=[5, 6])
    one = ss.Simulator(sc, seed=6)
    pair.step(400)
    one.step(400)
    for a, b in zip(evaluate_intruders(pair), evaluate_intruders(one)):
        assert np.array_equal(a.t0[1], b.t0[0]) and np.array_equal(a.point[1], b.point[0])
        assert np.array_equal(a.detected[1], b.detected[0])
    # the intruders' draws leave the run's streams as they were
    plain = ss.Simulator(scenario(YARD), n_envs=2, seed=7)
    plain.step(sim.steps_done)
    assert np.array_equal(plain.positions, sim.positions)


def test_a_forecast_needs_a_run_it_can_replay():
    sim = ss.Simulator(scenario(YARD, intruders=THREE[2:]), seed=1)
    sim.step(100, turn=np.full((1, 2), 0.2))
    sim.step(300)
    with pytest.raises(SwarmsearchError, match="replay differs"):
        evaluate_intruders(sim)
    assert bench_patrol(sim)["detect_predicting"] is None
    assert evaluate_intruders(sim, ("random",)) == []


def test_without_patrol_points_intruders_strike_at_the_free_cells():
    plain = {k: v for k, v in YARD.items() if k != "patrol"}
    sc = scenario(plain, sim={"dt": 0.05, "duration": 20.0, "cell_size": 1.0}, intruders=THREE[:1])
    sim = ss.Simulator(sc, seed=3)
    traj = sim.run(sc.sim.steps, record_every=1)
    table = sim.patrol.table
    assert table.cells and table.n_points == sim.grid.n_free and table.warmup == 0.0
    (o,) = evaluate_intruders(sim)
    inr = in_range(traj, sim)
    for a in range(o.point.shape[1]):
        lo, hi = o.window[0, a]
        assert o.detected[0, a] == inr[lo:hi + 1, 0, o.point[0, a]].any()
    s = run_summary(sim)
    assert "patrol" not in s and s["intruders"][0]["attempts"] == 60
    assert s["envs"][0]["intruders"] == s["intruders"]


def test_wilson_interval():
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == 1.0
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(0, 0) is None


@pytest.mark.parametrize("entry,field,fragment", [
    ({"strategy": "sneaky"}, "intruders[0].strategy", ""),
    ({"strategy": "random", "dwel": 3.0}, "intruders[0].dwel", "did you mean 'dwell'"),
    ({"strategy": "random", "dwell": 40.0}, "intruders[0].dwell", "not shorter than the run"),
    ({"strategy": "watching", "dwell": 10.0, "watch": 30.0}, "intruders[0].watch", "not shorter than the run"),
    ({"strategy": "predicting", "precision": 0.0}, "intruders[0].precision", ""),
    ({"strategy": "random", "attempts": 0}, "intruders[0].attempts", ""),
])
def test_bad_intruders_give_one_line_errors(entry, field, fragment):
    with pytest.raises(ScenarioError) as info:
        scenario(YARD, intruders=[entry])
    message = str(info.value)
    assert "\n" not in message and f"{field}: " in message and fragment in message, message
