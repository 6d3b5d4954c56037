"""The PettingZoo environment: neutral actions are the pure simulator, actions, rewards, episode end,
observation layout, state, rendering, seeding and errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import swarmsearch as ss  # noqa: E402
from swarmsearch.environment.parallel import SwarmSearchParallelEnv  # noqa: E402
from swarmsearch.errors import SwarmsearchError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NEUTRAL = np.array([1.0, 0.0], dtype=np.float32)


# ---------------------------------------------------------------------- neutral action = pure simulator
@pytest.mark.parametrize("name, substeps", [("cluttered", 1), ("fig12a-hyperchaos-target-obstacle", 1),
                                            ("warehouse", 3), ("fig10b-lorenz-hidden", 2)])
def test_neutral_action_is_the_simulator_bit_for_bit(name, substeps):
    env = ss.parallel_env(scenario=name, seed=7, max_cycles=1000, substeps=substeps)
    env.reset(seed=7)
    sim = ss.Simulator(ss.load_scenario(name), n_envs=1, seed=7)
    for step in range(150):
        actions = {a: NEUTRAL for a in env.agents}
        if step % 2:  # missing agents act neutrally too
            actions.pop(env.agents[0])
        env.step(actions)
        sim.step(substeps)
        assert env.sim.positions.tobytes() == sim.positions.tobytes(), f"step {step}"
        assert env.sim.headings.tobytes() == sim.headings.tobytes(), f"step {step}"
    assert np.array_equal(env.sim.covered, sim.covered)
    assert env.sim.events == sim.events


def test_speed_scale_zero_holds_a_robot_and_turn_rotates_the_heading():
    kw = dict(scenario="open-square", seed=3, max_cycles=50, max_turn_rate=2.0)
    a, b = ss.parallel_env(**kw), ss.parallel_env(**kw)
    a.reset(seed=3)
    b.reset(seed=3)
    start = a.sim.positions.copy()
    a.step({"robot_0": np.array([0.0, 0.0], np.float32), "robot_1": np.array([1.0, 0.5], np.float32)})
    b.step({})
    assert np.array_equal(a.sim.positions[0, 0], start[0, 0])
    assert not np.array_equal(a.sim.positions[0, 2], start[0, 2])
    # one step of dt at 0.5 * 2 rad/s turns robot 1's heading offset by 1 rad/s * dt, nothing else changes
    dt = a.sim.dt
    assert a.sim.headings[0, 1] - b.sim.headings[0, 1] == pytest.approx(1.0 * dt, abs=1e-12)
    assert np.array_equal(a.sim.headings[0, 2:], b.sim.headings[0, 2:])
    assert np.array_equal(a.sim.positions[0, 2:], b.sim.positions[0, 2:])


def test_actions_are_clipped_to_the_box():
    kw = dict(scenario="open-square", seed=1, max_cycles=30)
    a, b = ss.parallel_env(**kw), ss.parallel_env(**kw)
    a.reset(seed=1)
    b.reset(seed=1)
    for _ in range(20):
        a.step({ag: np.array([5.0, -7.0]) for ag in a.agents})
        b.step({ag: np.array([1.0, -1.0], np.float32) for ag in b.agents})
    assert a.sim.positions.tobytes() == b.sim.positions.tobytes()


# ---------------------------------------------------------------------- rewards and episode end
def test_rewards_add_up_to_the_new_covered_area():
    env = ss.parallel_env(scenario="open-square", seed=2, max_cycles=400)
    _, infos = env.reset(seed=2)
    area0 = infos["robot_0"]["covered_area"]
    total = 0.0
    while env.agents:
        _, rew, _, _, infos = env.step({})
        assert len(set(rew.values())) == 1, "the team shares one reward"
        assert rew["robot_0"] >= 0.0
        total += rew["robot_0"]
    sim = env.sim
    covered_area = sim.coverage[0] * sim.grid.n_free * sim.grid.cell_size**2
    assert infos["robot_0"]["covered_area"] == pytest.approx(covered_area, rel=1e-12)
    assert total == pytest.approx(covered_area - area0, rel=1e-9)
    assert total > 1.0  # four robots at 1 m/s with 0.25 m sensors sweep a few m² in 4 s


def test_target_found_during_the_episode_pays_the_bonus_and_terminates():
    # the Lorenz robot of fig. 10(c) starts at (0, 0.5) heading 0.27 rad; a target 0.5 m ahead
    env = ss.parallel_env(scenario="fig10c-lorenz-target", targets__0__position=[0.45, 0.62], seed=0,
                          max_cycles=300, find_reward=7.0)
    _, infos = env.reset()
    area0, total, last = infos["robot_0"]["covered_area"], 0.0, None
    while env.agents:
        obs, rew, term, trunc, infos = env.step({})
        total += rew["robot_0"]
        last = (rew, term, trunc, infos)
    rew, term, trunc, infos = last
    assert term == {"robot_0": True} and trunc == {"robot_0": False}
    assert rew["robot_0"] >= 7.0
    assert infos["robot_0"]["targets_found"] == 1
    assert 0.1 < infos["robot_0"]["time"] < 1.0
    assert total == pytest.approx(infos["robot_0"]["covered_area"] - area0 + 7.0, rel=1e-9)
    assert env.agents == []


def test_target_at_the_start_terminates_at_the_first_step():
    env = ss.parallel_env(scenario="fig10c-lorenz-target", targets__0__position=[0.0, 0.5], seed=0, max_cycles=50)
    env.reset()
    _, _, term, trunc, infos = env.step({"robot_0": NEUTRAL})
    assert term == {"robot_0": True}
    assert infos["robot_0"]["targets_found"] == 1
    assert env.agents == []
    with pytest.raises(SwarmsearchError, match="reset"):
        env.step({})


def test_truncation_at_max_cycles_and_fresh_dicts():
    env = ss.parallel_env(scenario="office", seed=0, max_cycles=5, substeps=2)
    obs0, _ = env.reset(seed=0)
    seen = []
    for k in range(5):
        assert len(env.agents) == 4
        out = env.step({})
        seen.append(out)
        assert all(v is False for v in out[2].values())  # no termination
        assert all(v == (k == 4) for v in out[3].values())
    assert env.agents == []
    assert seen[-1][4]["robot_0"]["time"] == pytest.approx(5 * 2 * env.sim.dt)
    assert seen[0][0] is not seen[1][0] and seen[0][1] is not seen[1][1]
    obs0["robot_0"][:] = 99.0  # the caller owns what it got
    assert not np.any(env.observe("robot_0") == 99.0)


# ---------------------------------------------------------------------- observations and state
def _reference_observation(env: SwarmSearchParallelEnv, n: int) -> dict:
    """The documented layout, entry by entry, with plain Python loops."""
    sim = env.sim
    x0, y0, x1, y1 = sim.arena.bounds
    p = sim.positions[0, n]
    g = sim.grid
    ix, iy = int(np.floor((p[0] - g.origin[0]) / g.cell_size)), int(np.floor((p[1] - g.origin[1]) / g.cell_size))
    patch = []
    for dy in (-2, -1, 0, 1, 2):
        for dx in (-2, -1, 0, 1, 2):
            cx, cy = ix + dx, iy + dy
            if not (0 <= cx < g.nx and 0 <= cy < g.ny):
                patch.append(1.0)
                continue
            k = cy * g.nx + cx
            patch.append(1.0 if (not g.free_mask[k] or sim.covered[0, k]) else 0.0)
    best, offset = np.inf, (0.0, 0.0)
    d = sim.discovery
    for k in range(d.n_targets):
        if d.hidden[k] or d.known[0, n, k]:
            continue
        r = d.centres[k] - p
        if np.hypot(*r) < best:
            best, offset = np.hypot(*r), (r[0] / (x1 - x0), r[1] / (y1 - y0))
    others = [m for m in range(sim.n_robots) if m != n]
    near = sum(np.hypot(*(sim.positions[0, m] - p)) <= sim.scenario.comms.range for m in others)
    return {"position": [2 * (p[0] - x0) / (x1 - x0) - 1, 2 * (p[1] - y0) / (y1 - y0) - 1],
            "heading": [np.cos(sim.headings[0, n]), np.sin(sim.headings[0, n])],
            "target_offset": list(offset), "target_flag": [float(np.isfinite(best))], "patch": patch,
            "searching": [float(d.searching[0, n])],
            "neighbours": [near / max(len(others), 1)]}


@pytest.mark.parametrize("name", ["office", "warehouse", "fig10a-lorenz-target-obstacle"])
def test_observation_layout_matches_a_loop_reference(name):
    env = ss.parallel_env(scenario=name, seed=4, max_cycles=400)
    obs, _ = env.reset(seed=4)
    builder = env._obs
    assert env.observation_space("robot_0").shape == (builder.size,) == (38,)
    for step in range(300):
        if step % 60 == 0:
            for n, agent in enumerate(env.agents):
                ref = _reference_observation(env, n)
                o = obs[agent]
                assert o.dtype == np.float32 and env.observation_space(agent).contains(o)
                for field, values in ref.items():
                    got = o[builder.slices[field]]
                    np.testing.assert_allclose(got, values, atol=2e-6, err_msg=f"{field} step {step}")
                osc = env.sim.states[0][0, n]
                w = min(4, osc.size)
                np.testing.assert_allclose(o[builder.slices["oscillator"]][:w], np.tanh(osc[:w] / 10.0), atol=1e-6)
        obs, *_ = env.step({})
    assert env.state().shape == env.state_space.shape
    assert np.array_equal(env.state(), np.concatenate([obs[a] for a in env.possible_agents]))
    assert env.state_space.contains(env.state())


def test_spaces_are_cached_and_the_action_box_is_documented():
    env = ss.parallel_env(scenario="office", seed=0)
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
    box = env.action_space("robot_3")
    assert box.dtype == np.float32
    assert box.low.tolist() == [0.0, -1.0] and box.high.tolist() == [1.0, 1.0]
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    assert env.metadata["name"] == "swarmsearch_v0" and env.metadata["is_parallelizable"] is True
    assert env.metadata["render_fps"] == 100  # dt = 0.01 s


def test_unbounded_arena_position_is_not_clipped():
    # a 1 m plot window around the start: the free-plane robot leaves it within a few seconds
    env = ss.parallel_env(scenario="fig2-lorenz", arena__extent=[[-0.5, -0.5], [0.5, 0.5]], seed=0,
                          max_cycles=100, substeps=5)
    obs, _ = env.reset()
    assert np.isinf(env.observation_space("robot_0").high[:2]).all()
    outside = False
    while env.agents:
        obs, *_ = env.step({})
        if obs:
            assert env.observation_space("robot_0").contains(obs["robot_0"])
            outside |= bool(np.abs(obs["robot_0"][:2]).max() > 1.0)
    assert outside, "the free-plane Lorenz robot leaves its 1 m window within 5 s"


# ---------------------------------------------------------------------- seeding
def test_reset_without_seed_continues_a_new_seed_reseeds_and_replay_replays():
    env = ss.parallel_env(scenario="cluttered", max_cycles=100, seed=11)
    first, _ = env.reset()
    for _ in range(30):
        env.step({})
    again, _ = env.reset(options={"replay": True})
    assert all(np.array_equal(first[a], again[a]) for a in first)
    second, _ = env.reset()  # the next episode of the stream
    assert not all(np.array_equal(first[a], second[a]) for a in first)
    other, _ = env.reset(seed=12)
    assert not all(np.array_equal(first[a], other[a]) for a in first)
    back, _ = env.reset(seed=11)
    assert all(np.array_equal(first[a], back[a]) for a in first)
    next_, _ = env.reset()  # and the stream again
    assert all(np.array_equal(second[a], next_[a]) for a in first)


# ---------------------------------------------------------------------- rendering
def test_rgb_array_frames_and_ignored_render_argument():
    env = ss.parallel_env(scenario="office", seed=0, max_cycles=10, render_mode="rgb_array", render_size=160)
    env.reset(seed=0)
    for _ in range(3):
        env.step({})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (160, 160, 3)
    assert frame.std() > 0  # not a blank image
    assert env.render("human").shape == frame.shape  # RLlib passes a mode; it is ignored
    env.close()


def test_human_mode_opens_nothing_until_rendered():
    plt.close("all")
    env = ss.parallel_env(scenario="fig6-lorenz-walls", seed=0, max_cycles=3, render_mode="human")
    assert plt.get_fignums() == []
    env.reset()
    assert plt.get_fignums() == []
    env.step({})  # human mode draws each step (into an Agg figure here)
    assert len(plt.get_fignums()) == 1
    env.close()
    assert plt.get_fignums() == []


def test_render_without_mode_returns_none():
    env = ss.parallel_env(scenario="fig6-lorenz-walls", seed=0, max_cycles=3)
    env.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


# ---------------------------------------------------------------------- construction
def test_aec_env_and_scenario_objects():
    aec = ss.env(scenario="office", seed=0, max_cycles=3)
    aec.reset(seed=0)
    assert aec.agent_selection == "robot_0"
    aec.step(NEUTRAL)
    assert aec.agent_selection == "robot_1"
    scenario = ss.load_scenario("office")
    par = ss.parallel_env(scenario=scenario, robots__0__count=2, robots__0__start="random", max_cycles=3)
    assert par.possible_agents == ["robot_0", "robot_1"]
    assert ss.parallel_env(scenario=str(ROOT / "scenarios" / "office.toml")).sim.n_robots == 4


@pytest.mark.parametrize("kwargs, match", [
    (dict(render_mode="rgb_aray"), "did you mean 'rgb_array'"),
    (dict(substeps=0), "substeps"),
    (dict(max_cycles=0), "max_cycles"),
    (dict(patch=4), "patch"),
    (dict(scenario="ofice"), "did you mean 'office'"),
    (dict(scenario=3), "scenario must be"),
])
def test_bad_arguments_raise_clear_errors(kwargs, match):
    with pytest.raises(SwarmsearchError, match=match):
        ss.parallel_env(**{"scenario": "office", **kwargs})


def test_bad_actions_raise_clear_errors():
    env = ss.parallel_env(scenario="office", seed=0, max_cycles=3)
    env.reset()
    with pytest.raises(SwarmsearchError, match="did you mean 'robot_1'"):
        env.step({"robot_01": NEUTRAL})
    with pytest.raises(SwarmsearchError, match="2 entries"):
        env.step({"robot_0": np.zeros(3)})
    with pytest.raises(SwarmsearchError, match="not finite"):
        env.step({"robot_0": np.array([np.nan, 0.0])})


def test_overrides_need_a_file_for_scenarios_built_in_code():
    from swarmsearch.config.scenario import load_scenario_dict

    s = load_scenario_dict({"name": "box", "arena": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]]},
                            "robots": [{"count": 1, "start": [[2.0, 2.0]]}]})
    assert ss.parallel_env(scenario=s, max_cycles=2).sim.n_robots == 1
    with pytest.raises(SwarmsearchError, match="built in code"):
        ss.parallel_env(scenario=s, sim__dt=0.02)


# ---------------------------------------------------------------------- the docs example
def test_evaluate_policy_example_runs():
    script = ROOT / "docs" / "examples" / "evaluate_policy.py"
    out = subprocess.run([sys.executable, str(script), "--scenario", "office", "--steps", "40", "--seeds", "2"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    lines = [ln for ln in out.splitlines() if ln.startswith(("neutral", "random"))]
    assert len(lines) == 2, out
    for ln in lines:
        coverage = float(ln.split()[1].rstrip("%")) / 100
        assert 0.0 < coverage < 1.0


def test_package_level_env_functions_survive_importing_the_module():
    import swarmsearch as ss
    import swarmsearch.environment.parallel  # noqa: F401

    aec = ss.env(scenario="fig2-lorenz", max_cycles=3)
    aec.reset(seed=0)
    assert aec.agents == ["robot_0"]
    par = ss.parallel_env(scenario="fig2-lorenz", max_cycles=3)
    obs, _ = par.reset(seed=0)
    assert set(obs) == {"robot_0"}
