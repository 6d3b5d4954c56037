"""The step on several threads (env chunks, :mod:`swarmsearch.sim.threads`) gives the same bits as on one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim import threads

SQUARE = [[0, 0], [8, 0], [8, 8], [0, 8]]
LORENZ = {"oscillator": "lorenz", "params": {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0},
          "state": [0.1, 0.265, 0.27], "state_jitter": 0.5, "heading": {"mode": "state", "index": 2}}


def _scenario(robots, *, boundary=SQUARE, obstacles=(), **sections) -> ss.Scenario:
    data = {"name": "threads", "arena": {"boundary": boundary, "obstacles": list(obstacles)},
            "sim": {"dt": 0.02, "cell_size": 0.25, **sections.pop("sim", {})}, "robots": robots, **sections}
    return load_scenario_dict(data)


#: name -> (scenario, envs); each small enough to run fast, cut into chunks by a lowered MIN_ROBOTS
SCENARIOS = {
    "plain": lambda: _scenario([{"count": 7, "speed": 1.0, **LORENZ}],
                               obstacles=[[[3, 3], [5, 3], [5, 5], [3, 5]]]),
    "moving_targets": lambda: ss.load_scenario("moving-targets"),
    "collisions": lambda: _scenario([{"count": 9, "radius": 0.15, "speed": 1.0, **LORENZ}],
                                    sim={"collisions": "reflect"}),
    "mixed_team": lambda: _scenario([{"count": 3, "speed": 1.0, **LORENZ},
                                     {"count": 3, "oscillator": "arnold", "speed": 1.0, "state_jitter": 0.5},
                                     {"count": 2, "oscillator": "chua", "speed": 1.0, "state_jitter": 0.1},
                                     {"count": 2, "oscillator": "random_walk", "planner_params": {"diffusion": 0.5}},
                                     {"count": 3, "oscillator": "lorenz", "state_jitter": 0.5,
                                      "drive": {"max_turn_rate": 2.84, "max_speed": 0.6}}]),
    "vdp_targets": lambda: _scenario(
        [{"count": 8, "speed": 1.0, "sensor_radius": 0.3, **LORENZ}],
        targets=[{"position": [2.0, 2.0], "radius": 0.5, "influence": 2.5, "mu": 1.0},
                 {"position": [6.0, 5.5], "radius": 0.4, "influence": 2.0, "blend": "edge"}],
        vdp_obstacles=[{"position": [5.0, 2.0], "radius": 0.5, "influence": 1.8}],
        search={"radius": 1.0, "on_found": "dwell", "dwell": 3.0}),
    "shared_maps": lambda: _scenario([{"count": 6, "speed": 1.0, **LORENZ}],
                                     comms={"range": 3.0, "share_coverage": True}),
}


@pytest.fixture
def chunked(monkeypatch):
    """Small batches cut into chunks too (one robot a chunk at least); records the chunks of every run."""
    monkeypatch.setattr(threads, "MIN_ROBOTS", 1)
    seen: list[int] = []
    run = threads.run

    def spy(fn, calls):
        seen.append(len(calls))
        return run(fn, calls)

    monkeypatch.setattr(threads, "run", spy)
    yield seen
    threads.set_threads(None)


def _arrays(obj, prefix="") -> dict[str, np.ndarray]:
    """Every array of a state (nested dataclasses and named tuples included), by name."""
    out = {}
    items = vars(obj).items() if dataclasses.is_dataclass(obj) or hasattr(obj, "__dict__") else \
        (obj._asdict().items() if hasattr(obj, "_asdict") else ())
    for name, v in items:
        if isinstance(v, np.ndarray):
            out[prefix + name] = v
        elif v is not None and (dataclasses.is_dataclass(v) or hasattr(v, "_asdict")):
            out.update(_arrays(v, prefix + name + "."))
    return out


def _run(make, n_threads: int, envs: int, steps: int, seed: int = 5) -> dict[str, np.ndarray]:
    threads.set_threads(n_threads)
    sim = ss.Simulator(make(), n_envs=envs, seed=seed)
    sim.step(steps)
    got = {k: v.copy() for k, v in _arrays(sim.state).items()}
    # the packed oscillator rows of robots the kernel does not advance are never written (unused)
    setup = sim.setup
    kept = np.zeros(sim.n_robots, dtype=bool)
    for sl, compiled in zip(setup.group_slices, setup.model.compiled):
        kept[sl] = compiled
    got["x"] = got["x"][:, kept]
    got["found"], got["coverage"] = np.asarray(sim.found).copy(), np.asarray(sim.coverage).copy()
    return got


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_thread_count_gives_the_same_bits(name, chunked):
    envs, steps = 5, 120
    one = _run(SCENARIOS[name], 1, envs, steps)
    assert not chunked  # one thread: one call
    for t in (2, 3):
        got = _run(SCENARIOS[name], t, envs, steps)
        assert max(chunked) == t, "the step was not cut into chunks"
        chunked.clear()
        assert got.keys() == one.keys()
        for key, want in one.items():
            assert got[key].dtype == want.dtype and got[key].shape == want.shape, key
            assert got[key].tobytes() == want.tobytes(), f"{name}: {key} differs with {t} threads"


def test_numba_thread_count_is_followed(chunked):
    import numba

    threads.set_threads(None)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert threads.n_threads() == 1
        assert threads.bounds(8, 100) == ((0, 8),)
        if numba.config.NUMBA_NUM_THREADS >= 2:
            numba.set_num_threads(2)
            assert threads.n_threads() == 2 and threads.bounds(8, 100) == ((0, 4), (4, 8))
    finally:
        numba.set_num_threads(before)


def test_bounds_cover_the_envs_in_order():
    for envs in range(1, 12):
        for t in range(1, 6):
            b = threads.bounds(envs, 10**6, t)
            assert b[0][0] == 0 and b[-1][1] == envs and len(b) == min(t, envs)
            assert all(hi == lo2 for (_, hi), (lo2, _) in zip(b, b[1:]))
            sizes = [hi - lo for lo, hi in b]
            assert max(sizes) - min(sizes) <= 1 and min(sizes) >= 1
    assert threads.bounds(64, 4, 2) == ((0, 64),)  # 256 robots: one call
    assert threads.bounds(1, 10**6, 4) == ((0, 1),)


def test_set_threads_refuses_what_is_not_a_count():
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError):
            threads.set_threads(bad)
    with threads.threads(3):
        assert threads.n_threads() == 3
    threads.set_threads(None)


def test_vector_env_observations_are_the_same_on_every_thread_count(chunked):
    def run(t):
        threads.set_threads(t)
        sc = _scenario([{"count": 6, "speed": 1.0, **LORENZ}], comms={"range": 3.0, "share_coverage": True})
        venv = ss.vector_env(sc, 5, seed=list(range(5)), max_cycles=40)
        obs, _ = venv.reset()
        rng = np.random.default_rng(0)
        got = [obs.copy()]
        for _ in range(60):  # past an autoreset
            a = rng.uniform(-1.0, 1.0, (5, 6, 2)).astype(np.float32)
            obs, rew, term, trunc, _ = venv.step(a)
            got += [obs.copy(), np.asarray(rew).copy(), np.asarray(term).copy(), np.asarray(trunc).copy()]
        return got

    one = run(1)
    for t in (2, 3):
        got = run(t)
        assert max(chunked) == t
        chunked.clear()
        for a, b in zip(one, got):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_maps_spread_in_chunks_are_the_bits_of_one_spread(chunked):
    """The maps phase cuts the envs into chunks (the radio's labels index each chunk's rows from its first
    label on); labels numbered otherwise (shared across envs, or not from 0) fall back to one spread."""
    from swarmsearch.sim.maps import spread_maps
    from swarmsearch.team.comms import neighbor_pairs, spread
    from swarmsearch.team.radio import components_kernel

    rng = np.random.default_rng(7)
    E, N, C = 5, 9, 40
    pos = rng.uniform(0, 4, size=(E, N, 2))
    e, i, j = neighbor_pairs(pos, 1.2)
    pairs = np.ascontiguousarray(np.stack([e, i, j]), dtype=np.int64)
    labels = np.empty(E * N, dtype=np.int64)
    components_kernel(N, pairs, pairs.shape[1], np.empty(E * N, dtype=np.int64), labels, np.empty(E, dtype=np.int64))
    labels = labels.reshape(E, N)
    assert len(np.unique(labels)) < E * N  # some robots hear each other
    maps = rng.random((E, N, C)) < 0.1
    want = spread(maps, labels)
    for count in (1, 2, 3, 5):
        with threads.threads(count):
            np.testing.assert_array_equal(spread_maps(maps, labels), want)
    shared = labels % 4 + 100  # components across envs, labels from 100
    with threads.threads(3):
        np.testing.assert_array_equal(spread_maps(maps, shared), spread(maps, shared))
    assert max(chunked) >= 3  # the maps were cut into chunks


def test_run_raises_after_every_chunk_and_serves_callers_on_several_threads():
    """``threads.run`` hands chunks to its workers: an exception of one chunk is raised once every chunk
    has finished, and callers on several threads at once each get their own results."""
    import threading

    import numba

    @numba.njit(nogil=True)
    def fill(out, value):
        for i in range(out.shape[0]):
            out[i] = value
        return value

    def fails(out, value):
        if value == 1:
            raise ValueError("chunk 1")
        return fill(out, value)

    bufs = [np.zeros(1000) for _ in range(3)]
    with pytest.raises(ValueError, match="chunk 1"):
        threads.run(fails, [(bufs[i], float(i)) for i in range(3)])
    assert bufs[0][0] == 0.0 and bufs[2][-1] == 2.0  # the other chunks ran to the end
    results: dict[int, list] = {}

    def caller(k: int) -> None:
        own = [np.zeros(1000) for _ in range(3)]
        got = [threads.run(fill, [(own[i], float(10 * k + i)) for i in range(3)]) for _ in range(200)]
        results[k] = [got[-1], [float(b[-1]) for b in own]]

    workers = [threading.Thread(target=caller, args=(k,)) for k in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(timeout=60)
    assert sorted(results) == [0, 1, 2, 3]
    for k, (got, last) in results.items():
        assert got == last == [10.0 * k, 10.0 * k + 1, 10.0 * k + 2]
