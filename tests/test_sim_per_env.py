"""Per-env random streams and partial resets of the Simulator: env e of a batch seeded per env is a
one-env simulator seeded seeds[e], bit for bit, also after some envs were reset while others went on."""

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict


def mixed(comms=None, on_found="dwell"):
    """A random-walk group (noise every step), a jittered Lorenz group and a Levy robot, random starts,
    two targets (one hidden), a hidden VDP obstacle, a radio with drops and latency, shared maps."""
    return load_scenario_dict({
        "name": "per-env",
        "arena": {"boundary": [[0, 0], [8, 0], [8, 8], [0, 8]],
                  "obstacles": [[[3.0, 3.0], [4.0, 3.0], [4.0, 4.0], [3.0, 4.0]]]},
        "sim": {"dt": 0.02, "duration": 100.0, "cell_size": 0.5},
        "robots": [
            {"count": 2, "oscillator": "random_walk", "start": "random", "sensor_radius": 0.3,
             "planner_params": {"diffusion": 0.5}},
            {"count": 2, "oscillator": "lorenz", "state": [0.1, 0.265, 0.27], "state_jitter": 0.5,
             "heading": {"mode": "state", "index": 2}, "start": "random", "sensor_radius": 0.3},
            {"count": 1, "oscillator": "levy", "start": "random", "sensor_radius": 0.3},
        ],
        "targets": [{"position": [1.5, 6.5], "radius": 0.6, "influence": 1.2, "field": "vdp"},
                    {"position": [6.5, 1.5], "radius": 0.5, "influence": 0.5, "field": "none", "hidden": True}],
        "vdp_obstacles": [{"position": [6.0, 6.0], "radius": 0.5, "influence": 1.0, "hidden": True}],
        "search": {"radius": 1.0, "dwell": 1.0, "on_found": on_found},
        "comms": comms if comms is not None else {"range": 3.0, "latency": 2, "drop": 0.3, "share_coverage": True},
    })


FIELDS = ("positions", "headings", "sigma", "phi", "covered", "visits", "path_length", "bounces", "found",
          "known", "searching")


def assert_row_equal(batch, e, single, what=""):
    for name in FIELDS:
        a, b = getattr(batch, name)[e], getattr(single, name)[0]
        assert np.array_equal(a, b), f"{what}{name} of env {e}"
    for gi in range(len(batch.states)):
        assert np.array_equal(batch.states[gi][e], single.states[gi][0]), f"{what}group {gi} state of env {e}"
    d, s = batch.discovery, single.discovery
    for name in ("found_time", "all_known_time", "search_until", "search_target"):
        assert np.array_equal(getattr(d, name)[e], getattr(s, name)[0], equal_nan=True), f"{what}{name} of env {e}"
    if batch.robot_map is not None:
        assert np.array_equal(batch.robot_map[e], single.robot_map[0]), f"{what}robot maps of env {e}"
    assert float(batch.env_time[e]) == float(single.env_time[0])


def events_of(sim, e, since=0):
    return [{k: v for k, v in ev.items() if k != "env"} for ev in sim.events[since:] if ev["env"] == e]


def test_an_int_seed_and_a_one_element_list_run_alike():
    a = ss.Simulator(mixed(), n_envs=1, seed=11)
    b = ss.Simulator(mixed(), n_envs=1, seed=[11])
    a.step(300)
    b.step(300)
    assert_row_equal(b, 0, a)
    assert a.events == b.events


def test_each_env_of_a_batch_seeded_per_env_is_its_own_one_env_simulator():
    seeds = [3, 40, 7, 1234]
    batch = ss.Simulator(mixed(), n_envs=4, seed=seeds)
    singles = [ss.Simulator(mixed(), n_envs=1, seed=s) for s in seeds]
    for _ in range(3):
        batch.step(250)
        for s in singles:
            s.step(250)
        for e, s in enumerate(singles):
            assert_row_equal(batch, e, s)
    kinds = {ev["kind"] for ev in batch.events}
    assert {"found", "detect", "sensed", "search_end"} <= kinds, kinds  # the search bookkeeping was exercised
    assert batch.comms.drop > 0 and len(batch.comms.last_pairs[0]) > 0
    for e, s in enumerate(singles):
        assert events_of(batch, e) == events_of(s, 0)
    # the envs really differ (their own streams), and the batch seeded by one int stays as it was
    assert not np.array_equal(batch.positions[0], batch.positions[1])
    plain = ss.Simulator(mixed(), n_envs=4, seed=3)
    assert not np.array_equal(plain.positions[1], batch.positions[1])


@pytest.mark.parametrize("comms", [None, {"range": 0.0}, {"range": 3.0, "latency": 3}])
def test_a_partial_reset_restarts_those_envs_and_leaves_the_others_alone(comms):
    seeds = [5, 6, 7, 8]
    batch = ss.Simulator(mixed(comms), n_envs=4, seed=seeds)
    never = ss.Simulator(mixed(comms), n_envs=4, seed=seeds)
    batch.step(400)
    never.step(400)
    mark = len(batch.events)
    batch.reset_envs([2, 0], seeds=[99, 5])
    fresh99, fresh5 = (ss.Simulator(mixed(comms), n_envs=1, seed=s) for s in (99, 5))
    assert_row_equal(batch, 2, fresh99, "at the reset: ")
    assert_row_equal(batch, 0, fresh5, "at the reset: ")
    assert batch.env_steps.tolist() == [0, 400, 0, 400]
    for _ in range(3):
        for sim in (batch, never, fresh99, fresh5):
            sim.step(300)
        assert_row_equal(batch, 2, fresh99)
        assert_row_equal(batch, 0, fresh5)
        for e in (1, 3):
            assert_row_equal(batch, e, _Row(never, e))
    assert events_of(batch, 2, mark) == events_of(fresh99, 0)
    assert events_of(batch, 0, mark) == events_of(fresh5, 0)
    assert events_of(batch, 1) == events_of(never, 1)
    # event times run on the env's own clock: the reset envs' finds are stamped from their own t = 0
    assert min(ev["time"] for ev in events_of(batch, 2, mark) + events_of(batch, 0, mark)) < 8.0


class _Row:
    """Env ``e`` of a simulator seen as a one-env simulator (for :func:`assert_row_equal`)."""

    def __init__(self, sim, e):
        self._sim, self._e = sim, e

    def __getattr__(self, name):
        value = getattr(self._sim, name)
        if name == "discovery":
            return _Row(value, self._e)
        if name == "states":
            return [x[self._e:self._e + 1] for x in value]
        if isinstance(value, np.ndarray) and value.ndim >= 1 and name != "centres":
            return value[self._e:self._e + 1]
        return value


def test_reset_envs_needs_per_env_seeds_and_valid_indices():
    sim = ss.Simulator(mixed(), n_envs=3, seed=1)
    with pytest.raises(ss.SwarmsearchError, match="seeded per env"):
        sim.reset_envs([0])
    sim = ss.Simulator(mixed(), n_envs=3, seed=[1, 2, 3])
    with pytest.raises(ss.SwarmsearchError, match="distinct"):
        sim.reset_envs([0, 0])
    with pytest.raises(ss.SwarmsearchError, match="distinct"):
        sim.reset_envs([3])
    with pytest.raises(ss.SwarmsearchError, match="2 seeds given for 1"):
        sim.reset_envs([1], seeds=[1, 2])
    with pytest.raises(ss.SwarmsearchError, match="2 seeds given for 3"):
        ss.Simulator(mixed(), n_envs=3, seed=[1, 2])


@pytest.mark.parametrize("name", ["cluttered", "office", "fig10b-lorenz-hidden"])
def test_placing_robots_from_several_streams_equals_each_stream_alone(name):
    import shapely

    from swarmsearch.world.clearance import CLEAR, NEAR, clearance_codes

    arena = ss.Simulator(ss.load_scenario(name), seed=0).arena
    for margin in (0.0, 0.25, 0.6):
        together = arena.sample_free_each([np.random.default_rng(s) for s in range(6)], 7, margin)
        for s in range(6):
            alone = arena.sample_free(np.random.default_rng(s), 7, margin)
            assert np.array_equal(together[s], alone)
        # the compiled first pass never contradicts shapely's exact test
        x0, y0, x1, y1 = arena.bounds
        pts = np.random.default_rng(1).uniform((x0, y0), (x1, y1), size=(4000, 2))
        exact = shapely.dwithin(arena.walls, shapely.points(pts), margin)
        code = clearance_codes(pts, arena.edges, margin, 1e-9 * arena.scale)
        assert not (exact & (code == CLEAR)).any() and not (~exact & (code == NEAR)).any()
        assert (code == CLEAR).sum() > 1000
