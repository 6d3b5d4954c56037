"""Targets in the simulator: detection, capture, concentric search, hidden objects, VDP obstacles."""

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict


def world(targets=(), vdp_obstacles=(), search=None, robots=None, size=10.0, dt=0.01, comms=None):
    data = {
        "name": "t",
        "arena": {"boundary": [[0, 0], [size, 0], [size, size], [0, size]]},
        "sim": {"dt": dt, "duration": 100.0, "cell_size": 0.5},
        "robots": [robots or {"count": 4, "oscillator": "random_walk", "start": "random", "sensor_radius": 0.25,
                              "planner_params": {"diffusion": 0.5}}],
        "targets": list(targets),
        "vdp_obstacles": list(vdp_obstacles),
    }
    if search:
        data["search"] = search
    if comms:
        data["comms"] = comms
    return load_scenario_dict(data)


def test_first_found_step_is_the_first_visit_both_ways():
    sc = world(targets=[{"position": [7.0, 7.0], "radius": 0.5, "influence": 0.5, "field": "none"},
                        {"position": [2.0, 8.0], "radius": 0.4, "influence": 0.4, "field": "none"}])
    sim = ss.Simulator(sc, n_envs=6, seed=2)
    traj = sim.run(6000, record_every=1)
    centres = np.array([[7.0, 7.0], [2.0, 8.0]])
    radii = np.array([0.5, 0.4])
    d = np.linalg.norm(traj.positions[:, :, :, None, :] - centres, axis=-1)  # (T, E, N, K)
    visited = (d <= radii).any(axis=2)                                         # (T, E, K)
    assert visited.any()
    for e in range(6):
        for k in range(2):
            first_visit = np.argmax(visited[:, e, k]) if visited[:, e, k].any() else None
            first_found = np.argmax(traj.found[:, e, k]) if traj.found[:, e, k].any() else None
            assert first_visit == first_found
            if first_found is not None:
                assert sim.discovery.found_time[e, k] == pytest.approx(traj.t[first_found])


def test_a_robot_entering_the_influence_is_captured_and_searches_for_the_dwell():
    search = {"radius": 1.5, "dwell": 20.0, "on_found": "dwell"}
    sc = world(targets=[{"position": [5.0, 5.0], "radius": 0.5, "influence": 3.0}], search=search,
               robots={"count": 1, "oscillator": "billiard", "start": "random", "sensor_radius": 0.25})
    sim = ss.Simulator(sc, n_envs=48, seed=0)
    traj = sim.run(6000, record_every=1)
    d = np.linalg.norm(traj.positions[:, :, 0] - [5.0, 5.0], axis=-1)   # (T, E)
    found = sim.discovery.found[:, 0]
    entered = (d < 3.0).any(axis=0)
    deep = (d < 1.0).any(axis=0)
    assert entered.sum() >= 40
    # a straight-line robot grazing the rim, where the field's weight is near 0, may pass through;
    # one that comes within twice the target's radius is always captured
    assert found[entered].mean() >= 0.85
    assert found[deep].all()
    assert not found[~entered].any()
    for e in np.nonzero(found)[0]:
        t0 = sim.discovery.found_time[e, 0]
        during = (traj.t >= t0) & (traj.t <= t0 + 20.0 - 1e-9)
        assert d[during, e].max() <= 1.5 + 1e-9
    assert "search_end" in [ev["kind"] for ev in sim.events]


def test_stay_confines_forever_and_release_not_at_all():
    base = dict(targets=[{"position": [5.0, 5.0], "radius": 0.6, "influence": 3.0}],
                robots={"count": 1, "oscillator": "billiard", "start": [[5.2, 5.0]], "sensor_radius": 0.25})
    stay = ss.Simulator(world(search={"radius": 1.0, "dwell": 1.0, "on_found": "stay"}, **base), seed=1)
    tr = stay.run(5000)
    assert np.linalg.norm(tr.positions[:, 0, 0] - 5.0, axis=-1).max() <= 1.0 + 1e-9
    release = ss.Simulator(world(search={"radius": 1.0, "dwell": 1.0, "on_found": "release"}, **base), seed=1)
    tr = release.run(5000)
    assert release.discovery.found[0, 0] and not release.searching.any()
    assert np.linalg.norm(tr.positions[:, 0, 0] - 5.0, axis=-1).max() > 2.0


def contacts(sim, traj, centre, radius):
    """Steps in which a robot bounced while touching the disk obstacle."""
    d = np.linalg.norm(traj.positions - centre, axis=-1)
    return int(((d[1:] <= radius + 0.05) & (d[:-1] <= radius + 0.05)).sum())


def test_no_robot_enters_a_vdp_obstacle_and_the_field_keeps_them_off():
    counts = {}
    for field in ("vdp", "none"):
        sc = world(vdp_obstacles=[{"position": [5.0, 5.0], "radius": 1.5, "influence": 3.5, "field": field}],
                   robots={"count": 8, "oscillator": "billiard", "start": "random", "sensor_radius": 0.25})
        sim = ss.Simulator(sc, n_envs=8, seed=5)
        traj = sim.run(6000)
        d = np.linalg.norm(traj.positions - [5.0, 5.0], axis=-1)
        assert d.min() >= 1.5, f"a robot entered the obstacle (field={field})"
        counts[field] = contacts(sim, traj, np.array([5.0, 5.0]), 1.5)
    assert counts["none"] > 0
    assert counts["vdp"] < counts["none"]


def test_a_hidden_target_exerts_no_field_until_sensed():
    robots = {"count": 1, "oscillator": "billiard", "start": [[5.0, 2.5]], "sensor_radius": 0.25}
    runs = {}
    for hidden in (True, False):
        sc = world(targets=[{"position": [5.0, 5.0], "radius": 0.3, "influence": 3.0, "hidden": hidden}],
                   robots=robots)
        sim = ss.Simulator(sc, seed=0)
        sim.states[0][:] = 0.0  # heading east: passes 2.5 m below the target, inside its influence
        sim.refresh_headings()
        runs[hidden] = sim.run(300)
    # hidden: a straight line, exactly as if there were no target
    y = runs[True].positions[:, 0, 0, 1]
    assert np.allclose(y, 2.5)
    # visible: the field bends the path
    assert np.abs(runs[False].positions[:, 0, 0, 1] - 2.5).max() > 0.1


def test_a_found_target_stops_capturing_robots_that_know_of_it():
    sc_kw = dict(targets=[{"position": [5.0, 5.0], "radius": 0.5, "influence": 3.0}],
                 search={"radius": 1.0, "dwell": 5.0, "on_found": "dwell"},
                 robots={"count": 6, "oscillator": "billiard", "start": "random", "sensor_radius": 0.25})
    shared = ss.Simulator(world(comms={"range": 100.0}, **sc_kw), n_envs=4, seed=9)
    alone = ss.Simulator(world(comms={"range": 0.0}, **sc_kw), n_envs=4, seed=9)
    ts = shared.run(8000)
    ta = alone.run(8000)
    assert shared.discovery.found.all()
    # once everyone knows, nobody else is captured: detections are the finder's only
    det_shared = sum(ev["kind"] == "detect" for ev in shared.events)
    det_alone = sum(ev["kind"] == "detect" for ev in alone.events)
    assert det_shared == 4          # one finder per env
    assert det_alone > det_shared   # without news, every robot gets captured in turn
    # robots that know the target was found spend less time in its influence
    d_s = np.linalg.norm(ts.positions - [5.0, 5.0], axis=-1)
    d_a = np.linalg.norm(ta.positions - [5.0, 5.0], axis=-1)
    assert (d_s < 3.0).mean() < (d_a < 3.0).mean()


def test_packaged_target_scenarios_find_and_record_events():
    sc = ss.load_scenario("fig11c-hamilton-target")
    sim = ss.Simulator(sc, seed=0)
    sim.step(2000)
    kinds = {ev["kind"] for ev in sim.events}
    assert sim.found.all() and "found" in kinds
    ev = next(ev for ev in sim.events if ev["kind"] == "found")
    assert set(ev) == {"time", "env", "robot", "target", "kind"}


def _plain_changes(pos, centres, radii, k, sensor, known, sensed, searching, until, dwell, t):
    """The distance tests of one observation written with plain numpy (the rules of the docs); ``centres``
    ``(E, K + O, 2)``, each env's objects."""
    rel = pos[:, :, None, :] - centres[:, None, :k]
    within = rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1] <= radii[:k] * radii[:k]
    d = np.linalg.norm(pos[:, :, None, :] - centres[:, None, k:], axis=-1)
    rim = d <= radii[None, None, k:] + sensor[None, :, None]
    ended = searching & (until <= t + 1e-12) if dwell else np.zeros_like(searching)
    return within & ~known, rim & ~sensed, ended


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_distance_tests_equal_plain_numpy(seed):
    from swarmsearch.targets.discovery import _changes_kernel

    rng = np.random.default_rng(seed)
    E, N, K, O = 3, 9, 2 + seed % 3, seed % 4
    pos = rng.uniform(0, 10, size=(E, N, 2))
    centres = rng.uniform(0, 10, size=(E, K + O, 2))  # each env's own (targets move)
    centres[0, 0] = pos[0, 0] + [0.5, 0.0]  # one robot exactly at the radius below
    radii = rng.uniform(0.3, 2.0, size=K + O)
    radii[0] = 0.5
    sensor = rng.uniform(0.1, 0.5, size=N)
    known = rng.random((E, N, K)) < 0.3
    sensed = rng.random((E, N, O)) < 0.3
    searching = rng.random((E, N)) < 0.5
    until = rng.uniform(0, 2, size=(E, N))
    for dwell in (True, False):
        new_t, new_o = np.empty((E, N, K), bool), np.empty((E, N, O), bool)
        ended, counts = np.empty((E, N), bool), np.zeros(3, dtype=np.int64)
        reach = radii[None, :] + sensor[:, None]
        influence = radii + rng.uniform(0.0, 3.0, size=K + O)
        field_hidden = (rng.random((2, K + O)) < 0.6).astype(np.uint8)
        sensed_time, absorbed_time = np.full((E, K + O), np.nan), np.full((E, K + O), np.nan)
        sensed_time[0, 0] = absorbed_time[0, 0] = 0.5  # set before: kept
        _changes_kernel(pos, centres, radii, K, sensor, known, sensed, searching, until, dwell, np.full(E, 1.0),
                        new_t, new_o, ended, counts, reach, influence, field_hidden, sensed_time, absorbed_time)
        d = np.linalg.norm(pos[:, :, None] - centres[:, None], axis=-1)  # (E, N, K + O)
        acts = np.concatenate([~known & ~field_hidden[1, :K].astype(bool), sensed | (d[..., K:] <= reach[:, K:])],
                              axis=-1) & field_hidden[0].astype(bool)
        want_s = np.where((d <= reach).any(axis=1), 1.0, np.nan)
        want_a = np.where(((d <= influence) & acts).any(axis=1), 1.0, np.nan)
        want_s[0, 0] = want_a[0, 0] = 0.5
        np.testing.assert_array_equal(sensed_time, want_s)
        np.testing.assert_array_equal(absorbed_time, want_a)
        ref_t, ref_o, ref_end = _plain_changes(pos, centres, radii, K, sensor, known, sensed, searching, until,
                                               dwell, 1.0)
        assert np.array_equal(new_t, ref_t) and np.array_equal(new_o, ref_o) and np.array_equal(ended, ref_end)
        assert counts.tolist() == [ref_end.sum(), ref_o.sum(), ref_t.sum()]
    assert new_t[0, 0, 0] == (not known[0, 0, 0])


def test_link_drops_and_latency_are_seeded_in_the_simulator():
    kw = dict(targets=[{"position": [2.0, 2.0], "radius": 0.8, "influence": 0.8, "field": "none"},
                       {"position": [8.0, 8.0], "radius": 0.8, "influence": 0.8, "field": "none"}],
              vdp_obstacles=[{"position": [5.0, 5.0], "radius": 0.6, "influence": 1.5, "hidden": True}],
              search={"radius": 1.0, "dwell": 2.0, "on_found": "dwell"},
              comms={"range": 4.0, "latency": 3, "drop": 0.5})
    runs = []
    for seed in (4, 4, 5):
        sim = ss.Simulator(world(**kw), n_envs=3, seed=seed)
        sim.step(3000)
        runs.append((sim.events, sim.known, sim.comms.last_pairs, sim.positions))
    assert runs[0][0] == runs[1][0] and np.array_equal(runs[0][1], runs[1][1])
    assert all(np.array_equal(a, b) for a, b in zip(runs[0][2], runs[1][2]))
    assert not np.array_equal(runs[0][3], runs[2][3])
    kinds = {ev["kind"] for ev in runs[0][0]}
    assert {"found", "detect", "sensed", "search_end"} <= kinds, kinds
