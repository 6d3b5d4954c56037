"""Run summaries: bounces per reflecting object, event times of targets and obstacles."""

import numpy as np
import shapely

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim.summary import bench_events, env_summary, run_summary

SQUARE = [[3.0, 3.0], [5.0, 3.0], [5.0, 5.0], [3.0, 5.0]]
TRIANGLE = [[6.0, 6.0], [9.0, 6.0], [7.5, 8.5]]


def walled(obstacles=(SQUARE, TRIANGLE), vdp_obstacles=(), targets=(), n=6, search=None):
    data = {"name": "s", "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]], "obstacles": list(obstacles),
                                   "circles": [[2.0, 8.0, 0.6]]},
            "sim": {"dt": 0.02, "duration": 60.0, "cell_size": 0.5},
            "robots": [{"count": n, "oscillator": "billiard", "start": "random"}],
            "vdp_obstacles": list(vdp_obstacles), "targets": list(targets)}
    if search:
        data["search"] = search
    return load_scenario_dict(data)


def test_every_edge_is_labelled_with_the_object_it_lies_on():
    sim = ss.Simulator(walled(vdp_obstacles=[{"position": [7.0, 2.0], "radius": 0.5, "influence": 1.0}]), seed=0)
    arena = sim.arena
    assert arena.wall_names == ("boundary", "obstacles[0]", "obstacles[1]", "circles[0]", "vdp_obstacles[0]")
    mids = arena.edges.mean(axis=1)
    polys = [shapely.Polygon([[0, 0], [10, 0], [10, 10], [0, 10]]).exterior, shapely.Polygon(SQUARE).exterior,
             shapely.Polygon(TRIANGLE).exterior]
    for j, ring in enumerate(polys):
        on = shapely.distance(shapely.points(mids), ring) < 1e-9
        assert on.sum() >= 3 and (arena.edge_labels[on] == j).all()
    r_circle = np.hypot(*(mids[arena.edge_labels == 3] - [2.0, 8.0]).T)
    r_disk = np.hypot(*(mids[arena.edge_labels == 4] - [7.0, 2.0]).T)
    assert np.allclose(r_circle, 0.6, atol=0.01) and np.allclose(r_disk, 0.5, atol=0.01)


def test_bounces_per_object_add_up_and_follow_the_geometry():
    sim = ss.Simulator(walled(), n_envs=3, seed=1)
    sim.step(15000)  # 300 s of six billiard robots in each of three envs
    per = sim.wall_bounces
    assert per.shape == (3, 4)
    np.testing.assert_array_equal(per.sum(axis=1), sim.bounces.sum(axis=1))
    assert (per > 0).all(), per  # every env meets the wall, both obstacles and the circle
    # a wall taken away gets no bounce, and the boundary then counts what the square had
    bare = ss.Simulator(walled(obstacles=()), n_envs=3, seed=1)
    bare.step(15000)
    assert bare.arena.wall_names == ("boundary", "circles[0]")
    np.testing.assert_array_equal(bare.wall_bounces.sum(axis=1), bare.bounces.sum(axis=1))
    # per unit of perimeter the outer wall and the square are hit at comparable rates (billiards fill
    # the table uniformly): within a factor of 2 over 90 robot-minutes
    rate_wall = per[:, 0].sum() / 40.0
    rate_square = per[:, 1].sum() / 8.0
    assert 0.5 < rate_square / rate_wall < 2


def test_summary_records_sensing_absorption_finding_and_the_search():
    sc = walled(obstacles=(), n=4,
                vdp_obstacles=[{"position": [7.0, 3.0], "radius": 0.5, "influence": 1.2, "hidden": True}],
                targets=[{"position": [3.0, 7.0], "radius": 0.4, "influence": 1.5}],
                search={"radius": 1.0, "dwell": 5.0, "on_found": "dwell"})
    sim = ss.Simulator(sc, n_envs=2, seed=3)
    sim.step(3000)
    s = run_summary(sim, seed=3)
    assert s["walls"] == ["boundary", "circles[0]", "vdp_obstacles[0]"]
    for e, env in enumerate(s["envs"]):
        assert env == env_summary(sim, e)
        assert sum(env["bounces"]["by_wall"].values()) == env["bounces"]["total"] == int(sim.bounces[e].sum())
        (t,), (o,) = env["targets"], env["vdp_obstacles"]
        assert t["found"] is not None and t["found"] == sim.discovery.found_time[e, 0]
        # the sensor (0.25 m) reaches the rim before the robot is within the radius, and the field
        # (influence 1.5 m) acts earlier still, unless the robot starts inside the influence
        assert t["absorbed"] <= t["sensed"] <= t["found"]
        assert o["hidden"] and o["sensed"] is not None
        sensed_ev = [ev["time"] for ev in sim.events if ev["env"] == e and ev["kind"] == "sensed"]
        assert o["sensed"] == min(sensed_ev)
        first = env["searches"][0]
        assert first["target"] == 0 and first["start"] >= t["found"]
        assert first["end"] is None or abs(first["end"] - first["start"] - 5.0) < 0.03
    row = bench_events(sim)
    assert row["bounces"] == int(sim.bounces[0].sum()) and row["wall_bounces"] == s["envs"][0]["bounces"]["by_wall"]


def test_a_reset_env_starts_its_counts_and_times_afresh():
    sc = walled(n=4, vdp_obstacles=[{"position": [7.0, 3.0], "radius": 0.5, "influence": 1.2}],
                targets=[{"position": [3.0, 7.0], "radius": 0.4, "influence": 1.5}])
    sim = ss.Simulator(sc, n_envs=2, seed=[5, 6])
    sim.step(3000)
    kept = env_summary(sim, 1)
    sim.reset_envs([0], seeds=[7])
    fresh = ss.Simulator(sc, n_envs=1, seed=7)
    assert (sim.wall_bounces[0] == 0).all()
    np.testing.assert_array_equal(sim.discovery.absorbed_time[0], fresh.discovery.absorbed_time[0])
    assert env_summary(sim, 1)["bounces"] == kept["bounces"]
    sim.step(1000)
    fresh.step(1000)
    np.testing.assert_array_equal(sim.wall_bounces[0], fresh.wall_bounces[0])
    np.testing.assert_array_equal(sim.discovery.sensed_time[0], fresh.discovery.sensed_time[0])
