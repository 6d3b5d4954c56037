"""The team in the simulator: shared discovery over the communication graph, shared coverage maps,
oscillators coupled across robots, and large teams."""

import tracemalloc

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.lyapunov import lyapunov_spectrum
from swarmsearch.config.scenario import load_scenario_dict


def team(count=6, comms=None, targets=(), robots=None, size=20.0, coupling=None, dt=0.01, duration=50.0):
    data = {
        "name": "team",
        "arena": {"boundary": [[0, 0], [size, 0], [size, size], [0, size]]},
        "sim": {"dt": dt, "duration": duration, "cell_size": 0.5},
        "robots": [robots or {"count": count, "oscillator": "random_walk", "start": "random", "sensor_radius": 0.25}],
        "targets": list(targets),
        "search": {"radius": 1.0, "dwell": 5.0, "on_found": "release"},
    }
    if comms is not None:
        data["comms"] = comms
    if coupling is not None:
        data["coupling"] = coupling
    return load_scenario_dict(data)


def chain(comm_range, latency=0):
    """Robots A–B–C in a chain 1.5 m apart; A sits on a target, so A finds it at once."""
    robots = {"count": 3, "oscillator": "billiard", "speed": 0.0, "start": [[2.0, 2.0], [3.5, 2.0], [5.0, 2.0]],
              "sensor_radius": 0.25}
    return team(robots=robots, comms={"range": comm_range, "latency": latency},
                targets=[{"position": [2.0, 2.0], "radius": 0.3, "influence": 0.3, "field": "none"}])


def test_multi_hop_in_one_step_and_latency_in_steps():
    sim = ss.Simulator(chain(2.0), seed=0)
    assert sim.known[0, :, 0].all()          # A finds at t = 0; A -> B -> C in the same step
    far = ss.Simulator(chain(1.0), seed=0)
    far.step(10)
    assert far.known[0, :, 0].tolist() == [True, False, False]   # out of range: nobody hears
    for L in (1, 4):
        sim = ss.Simulator(chain(2.0, latency=L), seed=0)
        assert sim.known[0, :, 0].tolist() == [True, False, False]
        for s in range(1, L + 1):
            sim.step(1)
            assert sim.known[0, 1:, 0].all() == (s >= L)
            assert sim.known[0, 1:, 0].any() == (s >= L)


def test_range_zero_only_the_finder_and_full_range_everyone_at_once():
    tgt = [{"position": [10.0, 10.0], "radius": 1.0, "influence": 1.0, "field": "none"}]
    alone = ss.Simulator(team(count=8, comms={"range": 0.0}, targets=tgt), n_envs=4, seed=3)
    everyone = ss.Simulator(team(count=8, comms={"range": 100.0}, targets=tgt), n_envs=4, seed=3)
    for _ in range(60):
        alone.step(100)
        everyone.step(100)
        # nobody knows of a find it could not have heard of: with range 0, knowing = having been there
        d = alone.discovery
        detectors = np.zeros_like(d.known)
        for ev in d.events:
            if ev["kind"] == "detect":
                detectors[ev["env"], ev["robot"], ev["target"]] = True
        assert np.array_equal(d.known, detectors)
        # full range: the whole team knows exactly when the target is found
        assert np.array_equal(everyone.known.all(axis=1), everyone.found)
        assert np.array_equal(everyone.known.any(axis=1), everyone.found)
    assert everyone.found.any() and alone.found.any()
    assert np.array_equal(everyone.discovery.all_known_time[everyone.found],
                          everyone.discovery.found_time[everyone.found])


def test_nobody_learns_outside_the_finders_component():
    sim = ss.Simulator(team(count=12, comms={"range": 2.0},
                            targets=[{"position": [10.0, 10.0], "radius": 0.8, "influence": 0.8, "field": "none"}]),
                       n_envs=3, seed=8)
    prev = sim.known
    for _ in range(3000):
        sim.step(1)
        now = sim.known
        learned = now & ~prev
        if learned.any():
            labels = sim.comms.last_labels
            for e, n, k in zip(*np.nonzero(learned)):
                finders = [ev["robot"] for ev in sim.events if ev["kind"] == "detect" and ev["env"] == e
                           and ev["target"] == k and ev["time"] == pytest.approx(sim.time)]
                same = labels[e] == labels[e, n]
                assert prev[e, same, k].any() or same[finders].any()
        prev = now
    assert sim.found.any()


def test_shared_coverage_maps_merge_over_components():
    shared = ss.Simulator(team(count=6, comms={"range": 100.0, "share_coverage": True}), n_envs=2, seed=1)
    private = ss.Simulator(team(count=6, comms={"range": 0.0, "share_coverage": True}), n_envs=2, seed=1)
    shared.step(500)
    private.step(500)
    # everyone in range knows the team's whole map; alone, a robot knows only its own footprints
    assert np.array_equal(shared.robot_map, np.broadcast_to(shared.covered[:, None], shared.robot_map.shape))
    assert np.array_equal(private.robot_map.any(axis=1), private.covered)
    assert (private.robot_map.sum(axis=2) < private.covered.sum(axis=1)[:, None]).all()
    assert ss.Simulator(team(count=2), seed=0).robot_map is None


def test_hyperchaos_ring_of_four_robots_is_hyperchaotic():
    system = osc.make("hyperchaos", cells=4, graph="ring", coupling="y", strength=0.01)
    spectrum = lyapunov_spectrum(system, dt=0.01, t_transient=50.0, t_total=400.0)
    assert (spectrum > 0.1).sum() >= 4, spectrum


def hyper_team(graph, comm_range, count=4, strength=0.5):
    robots = {"count": count, "oscillator": "hyperchaos", "start": "random", "sensor_radius": 0.25,
              "state": [0.1, -0.1, 0.1]}
    return team(robots=robots, comms={"range": comm_range},
                coupling={"graph": graph, "component": "y", "strength": strength})


def test_comms_coupling_with_range_zero_is_the_uncoupled_team():
    live = ss.Simulator(hyper_team("comms", 0.0), seed=2)
    uncoupled = ss.Simulator(hyper_team("path", 0.0, strength=0.0), seed=2)
    static = ss.Simulator(hyper_team("path", 0.0), seed=2)
    for s in (live, uncoupled, static):
        s.step(3000)
    assert np.array_equal(live.oscillator_state(0), uncoupled.oscillator_state(0))
    assert not np.array_equal(static.oscillator_state(0), uncoupled.oscillator_state(0))


def test_comms_coupling_in_range_equals_the_static_graph_of_the_links():
    """Four robots standing still, all in range: the live graph is complete and constant."""
    robots = {"count": 4, "oscillator": "hyperchaos", "speed": 0.0, "sensor_radius": 0.25,
              "start": [[5.0, 5.0], [6.0, 5.0], [5.0, 6.0], [6.0, 6.0]], "state": [0.1, -0.1, 0.1]}
    live = ss.Simulator(team(robots=robots, comms={"range": 5.0}, coupling={"graph": "comms", "strength": 0.3}), seed=0)
    static = ss.Simulator(team(robots=robots, comms={"range": 5.0}, coupling={"graph": "complete", "strength": 0.3}), seed=0)
    live.step(2000)
    static.step(2000)
    assert np.allclose(live.oscillator_state(0), static.oscillator_state(0), rtol=1e-9, atol=1e-9)


def test_ten_thousand_robots_step_without_quadratic_memory():
    sc = team(count=10_000, size=400.0, comms={"range": 2.0}, dt=0.05,
              robots={"count": 10_000, "oscillator": "random_walk", "start": "random", "sensor_radius": 0.25})
    sim = ss.Simulator(sc, seed=0)
    tracemalloc.start()
    sim.step(3)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 10_000 ** 2 // 4   # far below one N x N byte array (100 MB)
    assert sim.arena.contains(sim.positions).all()
    assert sim.comms.n_components[0] < 10_000   # some robots are in range of each other


def test_the_observation_counts_the_robots_in_range_of_the_current_positions():
    from oracles.radio_reference import brute_force_pairs, degrees

    sc = team(count=8, size=10.0, comms={"range": 3.0, "drop": 0.5})
    env = ss.parallel_env(scenario=sc, seed=4)
    obs, _ = env.reset(seed=4)
    checked = 0
    for step in range(40):
        sim = env.sim
        ref = degrees(1, 8, *brute_force_pairs(sim.positions, 3.0))[0] / 7  # links before drops
        got = np.array([obs[a][-1] for a in env.possible_agents])  # the last field: neighbours
        assert np.allclose(got, ref.astype(np.float32)), step
        checked += ref.any()
        obs, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
    assert checked > 0
