"""Moving targets (``[[targets]] motion``): they stay in the free space, keep their speed, flee, are
seeded per env, and a static motion is the paper's target bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.stats import kstest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.schema.spec import table_dict
from swarmsearch.targets.motion import uniform
from swarmsearch.world.arena import free_space
from test_reflection_properties import room_with_holes, star_arena

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]


def scenario(targets, robots=None, duration=60.0, dt=0.05, cell=0.5, **extra):
    """A 10 m square (or ``extra['arena']``) with billiard robots and the given targets (no fields)."""
    robots = robots or {"count": 2, "oscillator": "billiard", "speed": 1.0}
    return load_scenario_dict({"name": "moving", "arena": extra.pop("arena", {"boundary": SQUARE}),
                               "sim": {"dt": dt, "duration": duration, "cell_size": cell}, "robots": [robots],
                               "targets": [{"field": "none", "radius": 0.3, **t} for t in targets],
                               "search": {"on_found": "release"}, **extra})


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(star_arena(), room_with_holes()), st.sampled_from(["random_walk", "levy", "evasive"]),
       st.integers(0, 2**31 - 1))
def test_targets_stay_in_the_free_space_of_random_concave_arenas(arena_width, kind, seed):
    arena, width = arena_width
    free = free_space(arena, ())
    start = free.representative_point()
    spec = table_dict(arena)
    speed = max(0.05, 2.0 * width)  # a step of up to a tenth of the narrowest corridor at dt = 0.05 s
    sc = scenario([{"position": [start.x, start.y], "motion": {"kind": kind, "speed": speed, "flight_min": width,
                                                               "flee_radius": 10 * width}}] * 3,
                  robots={"count": 3, "oscillator": "random_walk", "speed": speed, "sensor_radius": 0.2 * width},
                  arena=spec, cell=0.5 * width)
    sim = ss.Simulator(sc, n_envs=4, seed=seed)
    tr = sim.run(400, record_every=1)
    pts = tr.target_positions.reshape(-1, 2)
    assert shapely.contains_xy(free.buffer(1e-9), pts[:, 0], pts[:, 1]).all()
    step = np.linalg.norm(np.diff(tr.target_positions, axis=0), axis=-1)
    assert step.max() <= speed * sc.sim.dt * (1 + 1e-9)  # a chord never longer than the step
    path = 400 * speed * sc.sim.dt  # refused steps (rare) only shorten the path
    assert (sim.state.targets.travelled <= path * (1 + 1e-9)).all()


def test_a_transit_target_keeps_its_speed_and_its_loop():
    loop = [[2.0, 2.0], [8.0, 2.0], [8.0, 8.0], [2.0, 8.0]]
    sc = scenario([{"position": loop[0], "motion": {"kind": "transit", "speed": 0.8, "waypoints": loop[1:]}}],
                  duration=100.0)
    sim = ss.Simulator(sc, n_envs=2, seed=0)
    tr = sim.run(2000, record_every=1)
    p = tr.target_positions[:, 0, 0]
    chord = np.linalg.norm(np.diff(p, axis=0), axis=-1)
    ds = 0.8 * sc.sim.dt
    straight = chord > ds * (1 - 1e-9)
    assert straight.mean() > 0.98 and chord.max() <= ds * (1 + 1e-12)  # corners cut only within one step
    assert sim.state.targets.travelled[0, 0] == pytest.approx(2000 * ds, rel=1e-12)
    # on the loop's edges all along, and a lap of 24 m takes 24 / 0.8 s
    on_edge = np.minimum.reduce([np.abs(p[:, 0] - 2), np.abs(p[:, 0] - 8), np.abs(p[:, 1] - 2), np.abs(p[:, 1] - 8)])
    assert on_edge.max() < 1e-9
    lap = round(24.0 / ds)
    assert np.allclose(p[lap], p[0], atol=1e-6)
    assert np.array_equal(tr.target_positions[:, 0], tr.target_positions[:, 1])  # no randomness in a transit


def test_an_evader_keeps_farther_from_the_robots_than_a_random_walker():
    robots = {"count": 4, "oscillator": "lorenz", "speed": 1.0, "state_jitter": 2.0}
    motion = {"speed": 0.6, "turn_noise": 1.0}
    far = {}
    for kind in ("evasive", "random_walk"):
        sc = scenario([{"position": [5.0, 5.0], "motion": {"kind": kind, **motion, "flee_radius": 3.0}}],
                      robots=robots, duration=200.0)
        sim = ss.Simulator(sc, n_envs=16, seed=3)
        tr = sim.run(4000, record_every=5)
        d = np.linalg.norm(tr.positions - tr.target_positions[:, :, :1], axis=-1).min(axis=2)  # (T, E)
        far[kind] = float(d[100:].mean())
    assert far["evasive"] > 1.15 * far["random_walk"], far


def test_an_explicit_static_motion_is_the_paper_target_bit_for_bit():
    base = [{"position": [5.0, 5.0], "radius": 0.5, "field": "vdp", "influence": 2.0}]
    plain = ss.Simulator(scenario(base, robots={"count": 3, "oscillator": "lorenz", "state_jitter": 1.0}), seed=4)
    static = ss.Simulator(scenario([{**base[0], "motion": {"kind": "static"}}],
                                   robots={"count": 3, "oscillator": "lorenz", "state_jitter": 1.0}), seed=4)
    assert static.motion is None and static.state.targets is None
    a, b = plain.run(1500), static.run(1500)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.target_positions, b.target_positions)
    assert np.array_equal(a.target_positions[-1, 0, 0], [5.0, 5.0])


def test_motion_is_seeded_per_env_and_spares_the_other_streams():
    targets = [{"position": [3.0, 3.0], "motion": {"kind": "levy", "speed": 1.0}},
               {"position": [7.0, 7.0], "motion": {"kind": "random_walk", "speed": 0.5}}]
    robots = {"count": 2, "oscillator": "random_walk", "speed": 1.0}
    sc = scenario(targets, robots=robots)
    batch = ss.Simulator(sc, n_envs=3, seed=[5, 6, 7])
    batch.step(300)
    for e, s in enumerate([5, 6, 7]):
        one = ss.Simulator(sc, n_envs=1, seed=s)
        one.step(300)
        assert np.array_equal(batch.target_positions[e], one.target_positions[0])
        assert np.array_equal(batch.positions[e], one.positions[0])
    assert not np.array_equal(batch.target_positions[0], batch.target_positions[1])
    # the robots' run does not change when the targets move (no field, no search: nothing couples them)
    still = ss.Simulator(scenario([{"position": t["position"]} for t in targets], robots=robots), n_envs=3,
                         seed=[5, 6, 7])
    still.step(300)
    assert np.array_equal(still.positions, batch.positions)
    # a vector env's reset of one env gives that env its seed's targets again
    batch.reset_envs([1], seeds=[5])
    fresh = ss.Simulator(sc, n_envs=1, seed=5)
    assert np.array_equal(batch.target_positions[1], fresh.target_positions[0])
    assert np.array_equal(batch.state.targets.heading[1], fresh.state.targets.heading[0])


def test_the_draws_are_uniform_and_independent():
    key = np.uint64(0x1234_5678_9ABC_DEF0)
    u = np.array([uniform(key, c, m, j) for c in range(2000) for m in range(3) for j in range(2)])
    assert 0.0 < u.min() and u.max() < 1.0
    assert kstest(u, "uniform").pvalue > 1e-4
    pairs = u.reshape(-1, 2)
    assert abs(np.corrcoef(pairs[:, 0], pairs[:, 1])[0, 1]) < 0.05
    assert abs(np.corrcoef(u[:-6], u[6:])[0, 1]) < 0.05  # step to step


def test_levy_flight_lengths_are_pareto():
    """A Lévy target's flights, drawn as each one begins, follow ``P(L > l) = (l / flight_min)^(1 - mu)``."""
    big = [[0.0, 0.0], [400.0, 0.0], [400.0, 400.0], [0.0, 400.0]]
    sc = scenario([{"position": [200.0, 200.0], "motion": {"kind": "levy", "speed": 1.0, "mu": 2.0,
                                                            "flight_min": 0.5}}],
                  arena={"boundary": big}, dt=0.1, duration=2000.0, cell=10.0)
    sim = ss.Simulator(sc, n_envs=4, seed=2)
    lengths = []
    for _ in range(8000):
        before = sim.state.targets.flight.copy()
        sim.step()
        turned = sim.state.targets.flight > before  # a new flight began this step
        lengths.extend((sim.state.targets.flight + 0.1)[turned].ravel())  # its drawn length
    lengths = np.array(lengths)
    assert len(lengths) > 500 and lengths.min() >= 0.5
    assert kstest(lengths, lambda x: 1 - (np.maximum(x, 0.5) / 0.5) ** -1.0).pvalue > 1e-4


def test_a_search_around_a_moving_target_is_centred_where_it_was_found():
    sc = load_scenario_dict({
        "name": "chase", "arena": {"boundary": SQUARE}, "sim": {"dt": 0.05},
        "robots": [{"count": 3, "oscillator": "lorenz", "state_jitter": 1.0}],
        "targets": [{"position": [5.0, 5.0], "radius": 0.6, "field": "none",
                     "motion": {"kind": "random_walk", "speed": 0.4}}],
        "search": {"radius": 1.5, "dwell": 1e4, "on_found": "dwell"}})
    sim = ss.Simulator(sc, n_envs=8, seed=1)
    sim.step(3000)
    d = sim.discovery
    assert d.found[:, 0].sum() >= 4
    finder = {ev["env"]: ev["robot"] for ev in sim.events if ev["kind"] == "found"}
    for e in np.nonzero(d.found[:, 0])[0]:
        n = finder[e]
        assert d.searching[e, n]
        assert np.array_equal(d.search_centre[e, n], d.found_position[e, 0])
        # the finder stays in the disc round the find, wherever the target has gone
        assert np.linalg.norm(sim.positions[e, n] - d.found_position[e, 0]) <= 1.5 + 1e-9
    assert np.abs(sim.target_positions[d.found[:, 0], 0] - d.found_position[d.found[:, 0], 0]).max() > 0.5


def test_moving_target_keys_are_one_line_errors():
    bad = [({"kind": "random_walk"}, "targets[0].motion.speed: a random_walk target needs speed > 0"),
           ({"kind": "transit", "speed": 1.0}, "targets[0].motion.waypoints: a transit target needs at least one"),
           ({"kind": "transit", "speed": 1.0, "waypoints": [[20.0, 5.0]]}, "targets[0].motion.waypoints[0]"),
           ({"kind": "levy", "speed": 1.0, "mu": 3.5}, "targets[0].motion.mu"),
           ({"kind": "hover", "speed": 1.0}, "targets[0].motion.kind"),
           ({"kind": "evasive", "speed": 1.0, "flee": 2.0}, "targets[0].motion.flee"),
           ({"kind": "random_walk", "speed": "fast"}, "targets[0].motion.speed")]
    for motion, want in bad:
        with pytest.raises(ss.ScenarioError) as err:
            scenario([{"position": [5.0, 5.0], "motion": motion}])
        assert want in str(err.value) and "\n" not in str(err.value), str(err.value)
    obstacle = {"boundary": SQUARE, "obstacles": [[[4.0, 0.0], [6.0, 0.0], [6.0, 6.0], [4.0, 6.0]]]}
    with pytest.raises(ss.ScenarioError, match="crosses a wall or obstacle"):
        scenario([{"position": [2.0, 2.0], "motion": {"kind": "transit", "speed": 1.0, "waypoints": [[8.0, 2.0]]}}],
                 arena=obstacle)


def test_run_writes_the_target_tracks(tmp_path):
    from swarmsearch.cli import main

    path = tmp_path / "moving.toml"
    path.write_text(f"""name = "moving"
[arena]
boundary = {SQUARE}
[sim]
dt = 0.05
duration = 5.0
[[robots]]
count = 2
oscillator = "billiard"
[[targets]]
position = [5.0, 5.0]
field = "none"
motion = {{ kind = "random_walk", speed = 0.5 }}
""")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    z = np.load(tmp_path / "out" / "trajectory.npz")
    assert z["target_positions"].shape == (z["t"].shape[0], 1, 1, 2)
    assert np.linalg.norm(z["target_positions"][-1, 0, 0] - [5.0, 5.0]) > 0.0
    assert math.isclose(float(z["t"][-1]), 5.0)


def test_the_env_observes_where_a_moving_target_is_now():
    sc = scenario([{"position": [5.0, 5.0], "motion": {"kind": "random_walk", "speed": 1.0}}])
    env = ss.parallel_env(scenario=sc, max_cycles=50)
    env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step({a: env.action_space(a).sample() * 0 + 1 for a in env.agents})
    sim, builder = env.unwrapped.sim, env.unwrapped._obs
    offset = sim.target_positions[0, 0] - sim.positions[0, 0]
    assert np.linalg.norm(sim.target_positions[0, 0] - [5.0, 5.0]) > 0.5
    got = obs["robot_0"][builder.slices["target_offset"]]
    assert np.allclose(got, np.clip(offset / builder._span, -1, 1))


def test_the_mean_relative_speed_of_random_headings():
    """``E|v_r - v_t|`` for independent uniform headings (the elliptic-integral formula) against a
    quadrature, and its limits: ``v`` for a static target, ``4 v / π`` for equal speeds."""
    from swarmsearch.bench.metrics import mean_relative_speed

    phi = np.linspace(0, 2 * np.pi, 200001)[:-1]
    for v, u in ((1.0, 0.0), (1.0, 0.5), (1.0, 1.0), (0.7, 2.0)):
        want = np.mean(np.sqrt(v * v + u * u - 2 * u * v * np.cos(phi)))
        assert mean_relative_speed(v, u) == pytest.approx(want, rel=1e-9)
    assert mean_relative_speed(1.0, 1.0) == pytest.approx(4 / np.pi)


def test_a_bench_row_carries_koopmans_moving_reference():
    from swarmsearch.bench.jobs import measure
    from swarmsearch.bench.metrics import mean_relative_speed

    sc = scenario([{"position": [5.0, 5.0], "motion": {"kind": "random_walk", "speed": 0.5, "turn_noise": 3.0}}],
                  robots={"count": 3, "oscillator": "random_walk", "speed": 1.0, "planner_params": {"diffusion": 3.0}})
    row = measure(ss.Simulator(sc, seed=1), 4000)
    area = row["area"]
    assert row["koopman_find"] == pytest.approx(area / (3 * 2 * 0.25 * 1.0))
    # measured E|v_r - v_t| close to the formula for independent random headings (walls aside)
    assert row["relative_speed"] == pytest.approx(mean_relative_speed(1.0, 0.5), rel=0.05)
    assert row["koopman_moving_find"] == pytest.approx(area / (3 * 2 * 0.25 * row["relative_speed"]))
    assert row["koopman_moving_find"] < row["koopman_find"]  # a moving target meets the searchers sooner
