"""Each robot's contacts, time at the turn bound and missed detections in the envs' infos, through
PettingZoo's parallel API and the vector env (sub-env ``i`` equal to the parallel env of its seed)."""

from __future__ import annotations

import numpy as np
from pettingzoo.test import parallel_api_test

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

REAL = {
    "name": "real", "arena": {"boundary": [[0, 0], [3, 0], [3, 3], [0, 3]]},
    "sim": {"dt": 0.02, "collisions": "reflect", "cell_size": 0.25},
    "robots": [{"count": 10, "radius": 0.1, "speed": 1.0, "state_jitter": 1.0, "detection_probability": 0.2,
                "drive": {"max_turn_rate": 2.84, "max_speed": 0.9}}],
    "targets": [{"position": [0.4, 0.4], "radius": 0.15, "field": "none"},
                {"position": [2.6, 2.6], "radius": 0.15, "field": "none"}],
    "search": {"on_found": "release"},
}
KEYS = ("contacts", "contact_time", "turn_limit_time", "missed_detections")


def _check_against_counters(infos: dict, sim, env: int = 0) -> None:
    st, d, dt = sim.state, sim.discovery, sim.dt
    for n in range(sim.n_robots):
        info = infos[f"robot_{n}"]
        assert info["contacts"] == st.robot_contacts[env, n]
        assert info["contact_time"] == st.contact_steps[env, n] * dt
        assert info["turn_limit_time"] == st.drive.limited_steps[env, n] * dt
        assert info["missed_detections"] == d.missed_by_robot[env, n]
    # each contact is one pair: it counts for both of its robots
    assert sum(infos[a]["contacts"] for a in infos) == 2 * st.contacts[env]
    assert sum(infos[a]["missed_detections"] for a in infos) == d.missed[env].sum()


def test_parallel_env_infos_count_each_robot() -> None:
    scenario = load_scenario_dict(REAL)
    parallel_api_test(ss.parallel_env(scenario, seed=3, max_cycles=60), num_cycles=40)
    env = ss.parallel_env(scenario, seed=3, max_cycles=300)
    _, infos = env.reset(seed=3)
    assert all(infos[a][k] == 0 for a in infos for k in KEYS)  # separating the random starts counts nothing
    rng = np.random.default_rng(0)
    last = {a: dict.fromkeys(KEYS, 0) for a in env.agents}
    while env.agents:
        actions = {a: rng.uniform([0.5, -1.0], [1.0, 1.0]).astype(np.float32) for a in env.agents}
        _, _, _, _, infos = env.step(actions)
        _check_against_counters(infos, env.sim)
        for a in infos:  # the counts add up over the episode
            assert all(infos[a][k] >= last[a][k] for k in KEYS)
            last[a] = {k: infos[a][k] for k in KEYS}
    # the run had all three, and they were told apart robot by robot
    for k in KEYS:
        values = [last[a][k] for a in last]
        assert sum(values) > 0 and len(set(values)) > 1, (k, values)
    # "final": the same entries, at the last step only
    env = ss.parallel_env(scenario, seed=3, max_cycles=5, infos="final")
    env.reset(seed=3)
    for step in range(5):
        _, _, _, _, infos = env.step({})
        assert (set(infos["robot_0"]) >= set(KEYS)) == (step == 4)


def test_ideal_robots_have_no_body_entries() -> None:
    env = ss.parallel_env("open-square", seed=0, max_cycles=3)
    _, infos = env.reset(seed=0)
    assert not set(KEYS) & set(infos["robot_0"])
    venv = ss.vector_env("open-square", 2, seed=0, max_cycles=3)
    assert not set(KEYS) & set(venv.reset()[1])


def test_vector_env_infos_per_robot_and_autoreset() -> None:
    scenario = load_scenario_dict(REAL)
    seeds = [3, 4]
    venv = ss.vector_env(scenario, 2, seed=seeds, max_cycles=120)
    envs = [ss.parallel_env(scenario, seed=s, max_cycles=120) for s in seeds]
    _, infos = venv.reset()
    assert all(infos[k].shape == (2, 10) and not infos[k].any() for k in KEYS)
    for e in envs:
        e.reset()
    neutral = np.tile(np.array([1.0, 0.0]), (2, 10, 1))
    for step in range(120):
        _, _, _, truncated, infos = venv.step(neutral)
        outs = [e.step({}) for e in envs]
    assert truncated.all()
    for i, (_, _, _, _, pinfo) in enumerate(outs):  # the finished episode: final_info, equal to the parallel env
        for k in KEYS:
            assert infos["final_info"][k][i].tolist() == [pinfo[f"robot_{n}"][k] for n in range(10)]
    assert all(infos["final_info"][k].any() for k in ("contacts", "contact_time", "turn_limit_time"))
    # the new episodes start from zero
    assert all(not infos[k].any() for k in KEYS)
