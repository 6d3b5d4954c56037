"""Gymnasium's conventions on the PettingZoo env: episode seeds, replay, the factories' signatures,
copies (pickle, deepcopy, spawn subprocesses), a missing render dependency, light infos, and
PettingZoo's own seed, max-cycles and render tests."""

from __future__ import annotations

import copy
import functools
import inspect
import multiprocessing
import pickle
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from pettingzoo.test import max_cycles_test, parallel_seed_test, render_test, seed_test

import swarmsearch as ss
from swarmsearch.environment.parallel import SwarmSearchParallelEnv
from swarmsearch.environment.seeding import episode_seed
from swarmsearch.errors import SwarmsearchError

NEUTRAL = np.array([1.0, 0.0], dtype=np.float32)
SCENARIO = "open-square"  # random starts and jittered oscillators: every seed starts elsewhere


def _start(obs: dict) -> bytes:
    return b"".join(obs[a].tobytes() for a in sorted(obs))


def _episode(env, n_steps: int, seed=None, options=None, rng_seed: int = 0) -> list[bytes]:
    """Observations of a reset and ``n_steps`` seeded random steps, as bytes."""
    rng = np.random.default_rng(rng_seed)
    obs, _ = env.reset(seed=seed, options=options)
    out = [_start(obs)]
    for _ in range(n_steps):
        if not env.agents:
            break
        obs, rew, *_ = env.step({a: rng.uniform([0, -1], [1, 1]).astype(np.float32) for a in env.agents})
        out.append(_start(obs) + np.float64(sum(rew.values())).tobytes())
    return out


def _sim_start(seed: int) -> np.ndarray:
    return ss.Simulator(ss.load_scenario(SCENARIO), n_envs=1, seed=seed).positions


# ---------------------------------------------------------------------- episode seeds
def test_reset_without_seed_starts_a_new_episode_each_time():
    env = ss.parallel_env(SCENARIO, max_cycles=20, seed=11)
    starts = []
    for k in range(4):
        env.reset()
        # episode k runs the simulator with the documented episode seed
        assert env.sim.positions.tobytes() == _sim_start(episode_seed(11, k)).tobytes(), f"episode {k}"
        starts.append(env.sim.positions.tobytes())
        for _ in range(5):
            env.step({})
    assert len(set(starts)) == 4, "four resets without a seed: four different episodes"
    assert episode_seed(11, 0) == 11  # the first episode is the simulator of the same seed


def test_reset_with_a_seed_reproduces_the_whole_sequence_of_episodes():
    a, b = ss.parallel_env(SCENARIO, max_cycles=15), ss.parallel_env(SCENARIO, max_cycles=15, seed=99)
    run_a = [_episode(a, 15, seed=5)] + [_episode(a, 15) for _ in range(2)]
    run_b = [_episode(b, 15, seed=5)] + [_episode(b, 15) for _ in range(2)]
    assert run_a == run_b
    assert len({ep[0] for ep in run_a}) == 3
    # built with the seed is the same as reset with it
    c = ss.parallel_env(SCENARIO, max_cycles=15, seed=5)
    assert [_episode(c, 15) for _ in range(3)] == run_a


def test_replay_runs_the_last_episode_again():
    env = ss.parallel_env(SCENARIO, max_cycles=30, seed=3)
    env.reset()
    second = _episode(env, 30)  # episode 1
    assert _episode(env, 30, options={"replay": True}) == second
    assert _episode(env, 30, options={"replay": True}) == second
    third = _episode(env, 30)  # replays do not move the stream on: this is episode 2
    ref = ss.parallel_env(SCENARIO, max_cycles=30, seed=3)
    for _ in range(3):
        ref_ep = _episode(ref, 30)
    assert third == ref_ep
    assert third != second
    # a replay before any reset is the first episode
    fresh = ss.parallel_env(SCENARIO, max_cycles=30, seed=3)
    assert _episode(fresh, 5, options={"replay": True}) == _episode(ss.parallel_env(SCENARIO, max_cycles=30, seed=3), 5)


@pytest.mark.parametrize("kwargs, match", [
    (dict(options={"replay": True}, seed=1), "not both"),
    (dict(seed=-1), "seed must be"),
    (dict(seed=1.5), "seed must be"),
])
def test_bad_reset_arguments_raise_clear_errors(kwargs, match):
    env = ss.parallel_env(SCENARIO, max_cycles=3, seed=0)
    with pytest.raises(SwarmsearchError, match=match):
        env.reset(**kwargs)


def test_other_reset_options_are_ignored():
    a, b = ss.parallel_env(SCENARIO, max_cycles=5, seed=1), ss.parallel_env(SCENARIO, max_cycles=5, seed=1)
    assert _episode(a, 5, options={"options": 1}) == _episode(b, 5)  # PettingZoo's api_test passes this


def test_envs_built_alike_without_a_seed_run_different_episodes():
    a, b = ss.parallel_env(SCENARIO, max_cycles=10), ss.parallel_env(SCENARIO, max_cycles=10)
    assert _episode(a, 10) != _episode(b, 10)


def test_pettingzoo_seed_tests():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        parallel_seed_test(functools.partial(ss.parallel_env, SCENARIO, max_cycles=40), num_cycles=40)
        seed_test(functools.partial(ss.env, SCENARIO, max_cycles=40), num_cycles=40)
        max_cycles_test(ss)  # ss.parallel_env(max_cycles=4) and ss.env(max_cycles=4): the module itself


# ---------------------------------------------------------------------- factories
def test_factories_take_the_scenario_positionally_with_real_signatures():
    env = ss.parallel_env("office", max_cycles=3, seed=0)
    assert isinstance(env, SwarmSearchParallelEnv) and env.scenario.name == "office"
    aec = ss.env("office", max_cycles=3, seed=0)
    aec.reset()
    assert aec.agents == env.possible_agents
    init = inspect.signature(SwarmSearchParallelEnv.__init__)
    init_params = [p for name, p in init.parameters.items() if name != "self"]
    for factory in (ss.parallel_env, ss.env):
        sig = inspect.signature(factory)
        params = list(sig.parameters.values())
        assert params == init_params, factory.__name__
        assert params[0].name == "scenario" and params[0].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
        for name in ("max_cycles", "seed", "render_mode", "reward_credit", "time_cost", "infos"):
            assert sig.parameters[name].kind is inspect.Parameter.KEYWORD_ONLY
    assert "reward_credit" in ss.parallel_env.__doc__ + SwarmSearchParallelEnv.__doc__
    with pytest.raises(TypeError):
        ss.parallel_env("office", 10)  # everything after the scenario is a keyword


# ---------------------------------------------------------------------- copies
def _rollout_after(env, n: int) -> list[bytes]:
    out = []
    for _ in range(n):
        obs, *_ = env.step({})
        out.append(_start(obs))
    return out


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))], ids=["deepcopy", "pickle"])
def test_copies_go_on_identically_and_seeded_copies_keep_the_stream(clone):
    env = ss.parallel_env(SCENARIO, max_cycles=40, seed=8, render_mode="rgb_array", render_size=32)
    env.reset()
    env.step({})
    twin = clone(env)
    assert _rollout_after(twin, 10) == _rollout_after(env, 10)  # mid-episode: the same future
    assert twin.render().shape == (32, 32, 3)
    assert _episode(twin, 10) == _episode(env, 10)  # seeded: the same next episodes too


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))], ids=["deepcopy", "pickle"])
def test_copies_of_an_unseeded_env_run_their_own_next_episodes(clone):
    env = ss.parallel_env(SCENARIO, max_cycles=40)
    env.reset()
    env.step({})
    twins = [clone(env) for _ in range(2)]
    assert _rollout_after(twins[0], 5) == _rollout_after(twins[1], 5) == _rollout_after(env, 5)
    nexts = [_episode(e, 5) for e in (env, *twins)]
    assert len({tuple(ep) for ep in nexts}) == 3
    # once seeded, a copy is seeded too
    env.reset(seed=4)
    assert _episode(clone(env), 5) == _episode(env, 5)


def _worker_episodes(seed):
    """Two episodes of an env built in a fresh (spawned) interpreter."""
    import swarmsearch as ss_

    env = ss_.parallel_env(SCENARIO, max_cycles=5, seed=seed)
    return [_episode(env, 5) for _ in range(2)]


def test_envs_build_and_run_in_spawn_subprocesses():
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        seeded = pool.map(_worker_episodes, [21, 21])
        unseeded = pool.map(_worker_episodes, [None, None])
        pickled = pool.map(_episode_of_pickled, [pickle.dumps(ss.parallel_env(SCENARIO, max_cycles=5, seed=21))])
    here = _worker_episodes(21)
    assert seeded[0] == seeded[1] == here
    assert pickled[0] == here[0]
    assert unseeded[0][0] != unseeded[1][0] and unseeded[0][1] != unseeded[1][1]


def _episode_of_pickled(blob: bytes):
    return _episode(pickle.loads(blob), 5)


# ---------------------------------------------------------------------- rendering
def test_a_missing_matplotlib_fails_at_construction_naming_the_extra():
    code = textwrap.dedent("""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name == "matplotlib" or name.startswith("matplotlib."):
                    raise ModuleNotFoundError(f"No module named {name!r}")
                return None
        sys.meta_path.insert(0, Block())
        import swarmsearch as ss
        from swarmsearch.errors import SwarmsearchError
        env = ss.parallel_env("office", max_cycles=2, seed=0)   # no render mode: fine
        env.reset(); env.step({})
        for mode in ("rgb_array", "human"):
            try:
                ss.parallel_env("office", render_mode=mode)
            except SwarmsearchError as e:
                print(e)
            else:
                print("built")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) == 2, out.stdout
    for mode, line in zip(("rgb_array", "human"), lines):
        assert line == (f"render_mode={mode!r} needs matplotlib, which is not installed: "
                        'pip install "swarmsearch[plot]"')


def test_pettingzoo_render_test():
    import matplotlib

    matplotlib.use("Agg")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        render_test(functools.partial(ss.env, "office", max_cycles=20, render_size=48, seed=0))


# ---------------------------------------------------------------------- infos
def test_light_infos():
    kw = dict(max_cycles=6, seed=2)
    full, final, none = (ss.parallel_env(SCENARIO, infos=m, **kw) for m in ("full", "final", "none"))
    _, i_full = full.reset()
    assert set(i_full["robot_0"]) == {"coverage", "covered_area", "targets_found", "time", "cycle"}
    assert final.reset()[1] == none.reset()[1] == {a: {} for a in full.possible_agents}
    for k in range(6):
        outs = [e.step({}) for e in (full, final, none)]
        for o in outs[1:]:
            assert all(np.array_equal(o[0][a], outs[0][0][a]) for a in o[0])  # same run, same rewards
            assert o[1] == outs[0][1]
        assert outs[2][4] == {a: {} for a in full.possible_agents}
        if k < 5:
            assert outs[1][4] == {a: {} for a in full.possible_agents}
        else:  # the last step carries the episode's summary
            assert outs[1][4] == outs[0][4] and outs[1][4]["robot_0"]["cycle"] == 6
    with pytest.raises(SwarmsearchError, match="did you mean 'final'"):
        ss.parallel_env(SCENARIO, infos="finals")
