"""The batched vector env: sub-env i is parallel_env(seed=seeds[i]) under the same actions, bit for bit,
across autoresets; shapes, spaces, seeding and bad input."""

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.environment.seeding import episode_seed


def small(comms=None):
    """Episodes that end both ways: two targets found fast in a small room (terminated), or not
    within max_cycles (truncated); a random-walk robot (noise), two Lorenz robots, a radio with drops."""
    return load_scenario_dict({
        "name": "vector-small",
        "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]]},
        "sim": {"dt": 0.05, "duration": 20.0, "cell_size": 0.5},
        "robots": [
            {"count": 1, "oscillator": "random_walk", "start": "random", "sensor_radius": 0.3},
            {"count": 2, "oscillator": "lorenz", "state": [0.1, 0.265, 0.27], "state_jitter": 0.5,
             "heading": {"mode": "state", "index": 2}, "start": "random", "sensor_radius": 0.3},
        ],
        "targets": [{"position": [1.2, 3.8], "radius": 0.7, "influence": 0.7, "field": "none"},
                    {"position": [3.8, 1.2], "radius": 0.7, "influence": 0.7, "field": "none"}],
        "search": {"radius": 1.0, "dwell": 0.5, "on_found": "dwell"},
        "comms": comms if comms is not None else {"range": 2.5, "drop": 0.2, "latency": 1},
    })


@pytest.mark.parametrize("kwargs", [{}, {"reward_credit": "own", "time_cost": 0.01, "area_reward": 2.0, "substeps": 2}])
def test_each_sub_env_is_its_parallel_env_across_autoresets(kwargs):
    E, T, max_cycles = 4, 260, 90 // kwargs.get("substeps", 1)
    roots = [21, 3, 1000, 77]
    venv = ss.vector_env(small(), E, seed=roots, max_cycles=max_cycles, max_turn_rate=2.0, **kwargs)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    rng = np.random.default_rng(5)
    actions = rng.uniform(-0.3, 1.3, size=(T, E, venv.n_agents, 2))  # some outside the box: clipped alike
    obs, _ = venv.reset()
    record = {"obs": [obs], "rew": [], "term": [], "trunc": [], "final": []}
    for t in range(T):
        obs, rew, term, trunc, info = venv.step(actions[t])
        record["obs"].append(obs)
        record["rew"].append(rew)
        record["term"].append(term)
        record["trunc"].append(trunc)
        record["final"].append(info.get("final_obs"))
    terms, truncs = np.array(record["term"]), np.array(record["trunc"])
    assert terms.any() and truncs.any(), "both ways of ending an episode are exercised"
    assert (terms | truncs).sum(axis=0).min() >= 2, "every sub-env ran at least three episodes"
    for i, root in enumerate(roots):
        penv = ss.parallel_env(small(), seed=root, max_cycles=max_cycles, max_turn_rate=2.0, **kwargs)
        episode = 0
        pobs, _ = penv.reset()
        agents = penv.possible_agents
        assert np.array_equal(np.stack([pobs[a] for a in agents]), record["obs"][0][i])
        for t in range(T):
            pobs, prew, pterm, ptrunc, _ = penv.step({a: actions[t, i, n] for n, a in enumerate(agents)})
            assert np.array_equal([prew[a] for a in agents], record["rew"][t][i]), (i, t)
            assert pterm[agents[0]] == record["term"][t][i] and ptrunc[agents[0]] == record["trunc"][t][i], (i, t)
            last = np.stack([pobs[a] for a in agents])
            if pterm[agents[0]] or ptrunc[agents[0]]:
                assert np.array_equal(last, record["final"][t][i]), (i, t)
                episode += 1
                pobs, _ = penv.reset()  # the ParallelEnv's next episode: reset() continues its stream
                assert penv.seeds.last == episode_seed(root, episode)
                last = np.stack([pobs[a] for a in agents])
            assert np.array_equal(last, record["obs"][t + 1][i]), (i, t)
        assert venv.seeds[i].episode == episode and venv.seeds[i].last == episode_seed(root, episode)
    rew = np.array(record["rew"])
    if kwargs.get("reward_credit") == "own":  # the robots' own shares really differ
        assert (rew.max(axis=2) != rew.min(axis=2)).any()


def test_the_final_observation_is_masked_and_the_new_episode_starts_in_the_same_step():
    venv = ss.vector_env("open-square", 3, seed=0, max_cycles=5)
    obs, infos = venv.reset()
    first = obs.copy()
    assert set(infos) == {"coverage", "covered_area", "targets_found", "time", "cycle"}
    ones = np.tile([1.0, 0.0], (3, venv.n_agents, 1))
    for _ in range(4):
        obs, rew, term, trunc, infos = venv.step(ones)
        assert "final_obs" not in infos and not trunc.any()
    obs, rew, term, trunc, infos = venv.step(ones)
    assert trunc.all() and not term.any()
    assert infos["_final_obs"].all() and infos["final_info"]["cycle"].tolist() == [5, 5, 5]
    assert infos["cycle"].tolist() == [0, 0, 0] and np.all(infos["time"] == 0.0)
    assert not np.array_equal(infos["final_obs"], obs)
    # the new episodes are episode 1 of each root, not a replay of episode 0
    assert not np.array_equal(obs, first)
    replay = ss.vector_env("open-square", 3, seed=[episode_seed(r, 1) for r in (0, 1, 2)])
    assert np.array_equal(replay.reset()[0], obs)
    assert rew.shape == (3, venv.n_agents) and rew.dtype == np.float64


def test_seeding_reset_reproduces_and_continues():
    venv = ss.vector_env("open-square", 2, seed=4)
    a, _ = venv.reset()
    b, _ = venv.reset()
    c, _ = venv.reset(seed=4)
    d, _ = venv.reset(options={"replay": True})
    assert np.array_equal(a, c) and np.array_equal(c, d) and not np.array_equal(a, b)
    # an int seed s gives sub-env i the root s + i: its first episode is the ParallelEnv seeded s + i
    p, _ = ss.parallel_env(scenario="open-square", seed=5).reset(seed=5)
    assert np.array_equal(a[1], np.stack(list(p.values())))
    fresh1, fresh2 = ss.vector_env("open-square", 2), ss.vector_env("open-square", 2)
    assert not np.array_equal(fresh1.reset()[0], fresh2.reset()[0])


def test_spaces_single_and_batched():
    venv = ss.vector_env("office", 3, seed=0)
    N, D = venv.n_agents, venv.agent_observation_space.shape[0]
    assert venv.single_observation_space.shape == (N, D) and venv.observation_space.shape == (3, N, D)
    assert venv.single_action_space.shape == (N, 2) and venv.action_space.shape == (3, N, 2)
    penv = ss.parallel_env(scenario="office", seed=0)
    assert venv.agent_observation_space == penv.observation_space("robot_0")
    assert venv.agent_action_space == penv.action_space("robot_0")
    obs, _ = venv.reset()
    assert obs.dtype == np.float32 and venv.observation_space.contains(obs)
    obs, *_ = venv.step(venv.action_space.sample())
    assert venv.observation_space.contains(obs)


def test_bad_input_is_a_one_line_error():
    venv = ss.vector_env("open-square", 2, seed=0)
    venv.reset()
    with pytest.raises(ss.SwarmsearchError, match=r"shape \(2, 4, 2\)"):
        venv.step(np.zeros((2, 4)))
    bad = np.ones((2, 4, 2))
    bad[1, 3, 0] = np.nan
    with pytest.raises(ss.SwarmsearchError, match="env 1, robot_3 is not finite"):
        venv.step(bad)
    for seed, match in (([1, 2, 3], "3 seeds given for 2"), (-1, "whole number"), ([1, -2], "every seed"),
                        ("x", "whole number")):
        with pytest.raises(ss.SwarmsearchError, match=match):
            ss.vector_env("open-square", 2, seed=seed)
    with pytest.raises(ss.SwarmsearchError, match="n_envs"):
        ss.vector_env("open-square", 0)
    with pytest.raises(ss.SwarmsearchError, match="only option is 'replay'"):
        venv.reset(options={"replya": True})


@pytest.mark.parametrize("name", ["cluttered", "office", "warehouse", "fig12b-hyperchaos-hidden", "fig10a-lorenz-target-obstacle"])
def test_packaged_scenarios_sub_envs_are_their_parallel_envs(name):
    """Mixed teams, coupled networks over the live radio, shared maps, hidden targets, VDP fields."""
    E, T = 2, 60
    venv = ss.vector_env(name, E, seed=[5, 9], max_cycles=40)
    actions = np.random.default_rng(1).uniform(-0.2, 1.2, size=(T, E, venv.n_agents, 2))
    obs, _ = venv.reset()
    got = [obs]
    for t in range(T):
        got.append(venv.step(actions[t])[0])
    for i, root in enumerate((5, 9)):
        penv = ss.parallel_env(name, seed=root, max_cycles=40)
        pobs, _ = penv.reset()
        agents = penv.possible_agents
        assert np.array_equal(np.stack([pobs[a] for a in agents]), got[0][i])
        for t in range(T):
            pobs, _, pterm, ptrunc, _ = penv.step({a: actions[t, i, n] for n, a in enumerate(agents)})
            if pterm[agents[0]] or ptrunc[agents[0]]:
                pobs, _ = penv.reset()
            assert np.array_equal(np.stack([pobs[a] for a in agents]), got[t + 1][i]), (name, i, t)


def test_copies_go_on_alike_and_unseeded_copies_then_run_their_own_episodes():
    import copy
    import pickle

    ones = np.tile([1.0, 0.0], (2, 4, 1))
    for seed in (3, None):
        venv = ss.vector_env("open-square", 2, seed=seed, max_cycles=5)
        venv.reset()
        venv.step(ones)
        twins = [copy.deepcopy(venv), pickle.loads(pickle.dumps(venv))]
        for _ in range(3):  # the episode under way goes on identically (cycles 2-4)
            obs = venv.step(ones)[0]
            assert all(np.array_equal(obs, t.step(ones)[0]) for t in twins)
        obs = venv.step(ones)[0]  # cycle 5: every sub-env autoresets here
        same = [np.array_equal(obs, t.step(ones)[0]) for t in twins]
        assert same == ([True, True] if seed is not None else [False, False]), seed
