"""Intruder agents (``[[intruders]]`` with ``strategy = "agent"``): the PettingZoo API, the dwell and
detection rules step by step, free-space motion, the vector env against the ParallelEnv, seeding, and a
short Stable-Baselines3 run of the intruder task."""

from __future__ import annotations

import importlib.util
import math
import pathlib

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import SwarmsearchError

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples"

#: A 6 m square with a pillar, two Arnold robots, two points of interest, two intruder agents.
BASE = {
    "name": "intruder-yard",
    "arena": {"boundary": [[0, 0], [6, 0], [6, 6], [0, 6]], "obstacles": [[[2.5, 2.5], [3.5, 2.5], [3.5, 3.5], [2.5, 3.5]]]},
    "sim": {"dt": 0.1, "duration": 20.0, "cell_size": 0.5},
    "robots": [{"count": 2, "oscillator": "arnold", "speed": 1.0, "sensor_radius": 0.5}],
    "patrol": {"points": [[1, 1], [5, 5]], "radius": 0.8},
    "intruders": [{"strategy": "agent", "count": 2, "dwell": 1.0, "view_radius": 3.0, "speed": 1.0}],
}


def scenario(**tables) -> ss.Scenario:
    return load_scenario_dict({**BASE, **tables})


#: Robots that stand where they start (speed scale 0), at the far corner of the square.
STILL = [{"count": 2, "oscillator": "arnold", "speed": 1.0, "sensor_radius": 0.5, "start": [[5.5, 0.5], [5.5, 1.5]]}]


def _still(env) -> dict:
    return {a: np.array([0.0, 0.0], np.float32) for a in env.agents if a.startswith("robot_")}


def test_parallel_and_aec_api_with_intruder_agents():
    sc = scenario()
    par = ss.parallel_env(sc, seed=0, max_cycles=40)
    assert par.possible_agents == ["robot_0", "robot_1", "intruder_0", "intruder_1"]
    assert par.observation_space("intruder_0").shape == (3 * 2 + 6,)
    assert par.action_space("intruder_1") == par.intruders.action_space()
    parallel_api_test(par, num_cycles=60)
    api_test(ss.env(sc, seed=0, max_cycles=40), num_cycles=60)
    # a scenario whose intruders are only evaluated on the record has no intruder agents
    plain = scenario(intruders=[{"strategy": "random", "dwell": 2.0}])
    assert ss.parallel_env(plain, seed=0).possible_agents == ["robot_0", "robot_1"]


@pytest.mark.parametrize("substeps, steps", [(1, 10), (3, 4)])
def test_an_intruder_standing_on_a_point_unseen_wins_after_dwell(substeps, steps):
    env = ss.parallel_env(scenario(robots=STILL), seed=1, max_cycles=50, substeps=substeps)
    env.reset(seed=1)
    env.intruders.positions[0] = [[1.0, 1.0], [1.0, 4.5]]  # intruder_0 on a point, intruder_1 in no zone
    for k in range(1, steps + 1):
        obs, rew, term, trunc, infos = env.step(_still(env))
        if k < steps:
            assert rew["intruder_0"] == 0.0 and not term["intruder_0"]
            assert obs["intruder_0"][-1] == pytest.approx(min(k * substeps, 10) / 10)
    assert rew["intruder_0"] == 1.0 and term["intruder_0"] and infos["intruder_0"]["won"]
    assert env.intruders.clock[0, 0] == math.ceil(1.0 / 0.1) and env.intruders.won[0].tolist() == [True, False]
    assert rew["intruder_1"] == 0.0 and not term["intruder_1"] and obs["intruder_1"][-1] == 0.0
    assert rew["robot_0"] == 0.0  # no detection: nothing for the robots (and standing, no new area)
    assert "intruder_0" not in env.agents and "intruder_1" in env.agents and "robot_0" in env.agents
    env.intruders.positions[0, 1] = [5.0, 5.0]  # the other wins too: the episode is over
    while env.agents:
        *_, term, _, _ = env.step(_still(env))
    assert env.intruders.won[0].all() and all(term.values()) and env._cycles < 50


def test_an_intruder_driven_into_a_robots_reach_is_caught_and_the_robots_rewarded():
    robots = [{"count": 2, "oscillator": "arnold", "speed": 1.0, "sensor_radius": 0.5, "start": [[1.0, 1.0], [5.5, 0.5]]}]
    env = ss.parallel_env(scenario(robots=robots), seed=2, max_cycles=50)
    env.reset(seed=2)
    env.intruders.positions[0] = [[1.0, 2.45], [1.0, 4.5]]  # 1.45 m above robot_0, which stands on a point
    down = {**_still(env), "intruder_0": np.array([0.0, -1.0], np.float32)}
    for k in range(1, 20):
        obs, rew, term, trunc, infos = env.step(down)
        if k == 1:  # the layout: own position, robots in view nearest first, nearest point, flag, progress
            y, diag = 2.35, 6 * np.sqrt(2)
            np.testing.assert_allclose(obs["intruder_0"], [2 / 6 - 1, 2 * y / 6 - 1, 0.0, (1 - y) / 3, 1.0,
                                                           0.0, 0.0, 0.0, 0.0, (1 - y) / diag, 1.0, 0.0],
                                       rtol=0, atol=1e-6)  # robot_1 (4.6 m away) is out of view
        if rew["intruder_0"] != 0.0:
            break
    # it enters the zone (0.8 m of the point, robot_0 on it) after 0.65 m: at the 7th step of 0.1 m
    assert k == 7 and rew["intruder_0"] == -1.0 and not term["intruder_0"]
    assert rew["robot_0"] == rew["robot_1"] == 1.0  # the catch, shared (standing robots cover nothing new)
    assert infos["intruder_0"]["caught"] == 1 and env.intruders.clock[0, 0] == 0
    # respawned in the free space, at least twice the reach (0.8 m) from every robot
    p = env.intruders.positions[0, 0]
    assert env.sim.arena.contains(p[None])[0]
    assert np.hypot(*(env.sim.positions[0] - p).T).min() >= 1.6
    assert "intruder_0" in env.agents  # a caught intruder plays on


def test_intruders_never_leave_the_free_space_under_random_actions():
    sc = scenario(intruders=[{"strategy": "agent", "count": 8, "dwell": 50.0, "view_radius": 3.0, "speed": 4.0}])
    venv = ss.vector_env(sc, 3, seed=0, max_cycles=60)
    venv.reset()
    rng = np.random.default_rng(0)
    arena = venv.sim.arena
    pillar = np.array([2.5, 3.5])
    for _ in range(150):  # two and a half episodes (autoresets) of 0.4 m steps
        venv.step(rng.uniform([0, -1], [1, 1], (3, 2, 2)), rng.choice([-1.0, 1.0], (3, 8, 2)))
        p = venv.intruders.positions.reshape(-1, 2)
        assert arena.contains(p).all()
        assert ((p >= 0) & (p <= 6)).all()
        assert not ((p > pillar[0]) & (p < pillar[1])).all(axis=1).any()
        assert venv.observation_space.contains(venv._obs.build(venv.sim))
        assert all(venv.intruder_observation_space.contains(o) for o in venv.intruder_obs.reshape(-1, 12))


def test_vector_sub_env_i_is_parallel_env_seeded_i():
    sc, E, K = scenario(), 3, 2
    seeds = [4, 7, 9]
    venv = ss.vector_env(sc, E, seed=seeds, max_cycles=12, substeps=2)
    venv.reset()
    envs = [ss.parallel_env(sc, seed=s, max_cycles=12, substeps=2) for s in seeds]
    first = [e.reset()[0] for e in envs]
    for e in range(E):
        np.testing.assert_array_equal(venv.intruder_obs[e], np.stack([first[e][f"intruder_{k}"] for k in range(K)]))
    rng = np.random.default_rng(0)
    for t in range(30):  # two and a half episodes
        ra = rng.uniform([0, -1], [1, 1], (E, 2, 2)).astype(np.float32)
        ia = rng.uniform(-1, 1, (E, K, 2)).astype(np.float32)
        _, rew, te, tr, infos = venv.step(ra, ia)
        for e, env in enumerate(envs):
            acts = {f"robot_{n}": ra[e, n] for n in range(2)}
            acts.update({f"intruder_{k}": ia[e, k] for k in range(K) if f"intruder_{k}" in env.agents})
            obs, prew, pterm, ptrunc, _ = env.step(acts)
            np.testing.assert_array_equal(rew[e], [prew["robot_0"], prew["robot_1"]])
            for k in range(K):
                a = f"intruder_{k}"
                if a not in obs:
                    continue
                last = infos["final_intruder_obs"][e, k] if (te[e] or tr[e]) else venv.intruder_obs[e, k]
                np.testing.assert_array_equal(last, obs[a])
                assert prew[a] == venv.intruder_rewards[e, k]
                assert pterm[a] == venv.intruder_terminated[e, k] and ptrunc[a] == venv.intruder_truncated[e, k]
            if not env.agents:  # the autoreset started the sub-env's next episode
                nxt = env.reset()[0]
                np.testing.assert_array_equal(venv.intruder_obs[e], np.stack([nxt[f"intruder_{k}"] for k in range(K)]))
    with pytest.raises(SwarmsearchError, match="intruder actions must have shape"):
        venv.step(ra, np.zeros((E, 3, 2)))
    with pytest.raises(SwarmsearchError, match="no intruder agents"):
        ss.vector_env(scenario(intruders=[]), 2, seed=0).step(np.ones((2, 2, 2)), np.zeros((2, 1, 2)))


def _run(seed: int, steps: int = 40):
    env = ss.parallel_env(scenario(), seed=seed, max_cycles=steps)
    rng = np.random.default_rng(5)
    out = [env.reset()[0]]
    while env.agents:
        acts = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}  # clipped to each box
        obs, rew, *_ = env.step(acts)
        out.append((obs, rew))
    return out, env.reset()[0]


def test_same_seed_same_run_and_reset_starts_a_new_episode():
    (a, next_a), (b, _) = _run(3), _run(3)
    assert len(a) == len(b) and len(a) > 1
    for x, y in zip(a[1:], b[1:]):
        assert x[1] == y[1]
        for agent in x[0]:
            np.testing.assert_array_equal(x[0][agent], y[0][agent])
    assert not np.array_equal(a[0]["intruder_0"], next_a["intruder_0"])  # episode 1 starts elsewhere


def test_intruder_agents_leave_the_robots_run_as_it_was():
    """The intruders draw from their own stream: the robots' observations are those of the same scenario
    without intruder agents, bit for bit (no robot is near an intruder here, so no catch changes a reward)."""
    with_agents = ss.parallel_env(scenario(robots=STILL), seed=6, max_cycles=15, substeps=2)
    plain = ss.parallel_env(scenario(robots=STILL, intruders=[]), seed=6, max_cycles=15, substeps=2)
    oa, ob = with_agents.reset()[0], plain.reset()[0]
    rng = np.random.default_rng(2)
    for _ in range(15):
        for r in ("robot_0", "robot_1"):
            np.testing.assert_array_equal(oa[r], ob[r])
        ra = {r: rng.uniform([0, -1], [1, 1]).astype(np.float32) for r in ("robot_0", "robot_1")}
        oa, rw_a, *_ = with_agents.step(ra)
        ob, rw_b, *_ = plain.step(ra)
        assert rw_a["robot_0"] == rw_b["robot_0"]


def test_sb3_ppo_trains_the_intruders_against_the_chaotic_patrol():
    pytest.importorskip("stable_baselines3")
    from swarmsearch.rl import to_sb3

    spec = importlib.util.spec_from_file_location("learn_intruder_sb3", EXAMPLES / "learn_intruder_sb3.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    sc = example.with_intruder_agents(scenario(), count=1, dwell=1.0, view_radius=3.0)
    model, env = example.train(sc, n_envs=4, timesteps=2048, seed=0, max_cycles=40, substeps=2)
    assert model.num_timesteps == 2048 and env.num_envs == 4
    assert env.observation_space.shape == (12,) and env.action_space.shape == (2,)
    assert len(model.ep_info_buffer) > 0
    for ep in model.ep_info_buffer:  # each episode: captures (-1 each) and at most one win (+1, ending it)
        assert ep["r"] <= 1.0 and ep["l"] <= 40
    with pytest.raises(SwarmsearchError, match="intruder agents"):
        to_sb3(ss.vector_env(scenario(intruders=[]), 2, seed=0), group="intruders")
