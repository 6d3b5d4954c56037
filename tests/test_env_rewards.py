"""Reward options: the default is the team reward the env always paid (bit for bit); own credit splits
the team's new area and finds among the robots exactly; the time cost and the weights are what they say."""

from __future__ import annotations

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.environment.rewards import RewardSpec, Rewards, own_area
from swarmsearch.errors import SwarmsearchError


def _actions(env, rng):
    return {a: rng.uniform([0, -1], [1, 1]).astype(np.float32) for a in env.agents}


def _reference_team_reward(env, n_covered_before: int, n_found_before: int) -> float:
    """The env's reward as it was written before the options: Python ints and floats."""
    sim = env.sim
    covered, found = int(sim.n_covered[0]), int(np.count_nonzero(sim.discovery.found[0]))
    return (covered - n_covered_before) * sim.grid.cell_size**2 + (found - n_found_before) * 10.0


@pytest.mark.parametrize("name, kwargs", [("open-square", {}), ("fig10c-lorenz-target", {"substeps": 3, "targets__0__position": [0.45, 0.62]}),
                                          ("warehouse", {"substeps": 2})])
def test_default_reward_is_the_team_reward_bit_for_bit(name, kwargs):
    env = ss.parallel_env(name, seed=4, max_cycles=300, **kwargs)
    explicit = ss.parallel_env(name, seed=4, max_cycles=300, reward_credit="team", area_reward=1.0,
                               find_reward=10.0, time_cost=0.0, **kwargs)
    env.reset()
    explicit.reset()
    rng = np.random.default_rng(0)
    paid_find = False
    while env.agents:
        before = int(env.sim.n_covered[0]), int(np.count_nonzero(env.sim.discovery.found[0]))
        actions = _actions(env, rng)
        _, rew, *_ = env.step(actions)
        _, rew2, *_ = explicit.step(actions)
        ref = _reference_team_reward(env, *before)
        assert rew == rew2 == dict.fromkeys(env.possible_agents, ref)
        assert all(type(r) is float for r in rew.values())
        paid_find |= ref >= 10.0
    if name == "fig10c-lorenz-target":
        assert paid_find  # the Lorenz robot of fig. 10(c) finds a target 0.5 m ahead of it


def test_own_area_splits_shared_cells_exactly():
    covered_before = np.array([[True, False, False, False, False, False]])
    covered = np.array([[True, True, True, True, False, True]])
    footprint = np.array([[[0, 1, 2, -1], [2, 3, -1, -1], [2, 4, 0, -1]]])  # cell 5 is covered but in no footprint
    got = own_area(covered, covered_before, footprint, cell_area=0.25)
    # new cells 1, 2, 3 (5 belongs to no robot); cell 2 is under all three robots, cell 4 is not new
    assert got.tolist() == [[0.25 + 0.25 / 3, 0.25 / 3 + 0.25, 0.25 / 3]]
    assert own_area(covered, covered_before, footprint, 0.25, envs=np.array([], dtype=int)).sum() == 0.0


@pytest.mark.parametrize("substeps", [1, 4])
def test_own_credit_adds_up_to_the_team_reward_and_a_robot_held_still_earns_nothing(substeps):
    kw = dict(seed=9, max_cycles=500, substeps=substeps)
    team, own = ss.parallel_env("open-square", **kw), ss.parallel_env("open-square", reward_credit="own", **kw)
    team.reset()
    own.reset()
    rng = np.random.default_rng(1)
    totals = np.zeros(4)
    area = own.sim.grid.cell_size**2
    while team.agents:
        actions = _actions(team, rng)
        actions["robot_0"] = np.array([0.0, 0.3], np.float32)  # held in place (it only turns)
        before = set(np.flatnonzero(own.sim.covered[0]).tolist())
        _, r_team, *_ = team.step(actions)
        _, r_own, *_ = own.step(actions)
        assert team.sim.positions.tobytes() == own.sim.positions.tobytes()  # the credit changes no physics
        values = np.array([r_own[a] for a in own.possible_agents])
        assert values.sum() == pytest.approx(r_team["robot_0"], rel=1e-12, abs=1e-12)
        assert r_own["robot_0"] == 0.0
        if substeps == 1:  # a plain loop over the new cells and the robots' sensor cells
            ref = [0.0] * 4
            for c in set(np.flatnonzero(own.sim.covered[0]).tolist()) - before:
                owners = [n for n in range(4) if c in own.sim.state.footprint[0, n].tolist()]
                for n in owners:
                    ref[n] += area / len(owners)
            assert values.tolist() == pytest.approx(ref, abs=1e-15)
        totals += values
    assert (totals[1:] >= 0.75).all()  # each moving robot earns its own cells (at least 3 of 0.25 m²)


def test_own_credit_pays_the_find_bonus_to_the_finder():
    # two robots with one hyperchaos cell each, coupled across robots (the figure has one robot)
    pair = dict(robots__0__count=2, robots__0__cells=1, robots__0__start=[[0.0, 0.0], [1.0, 1.0]],
                robots__0__state_jitter=0.001)
    probe = ss.Simulator(ss.load_scenario("fig12c-hyperchaos-target", **pair), seed=0)
    probe.step(80)
    where = probe.positions[0, 1].tolist()  # where robot 1 is after 0.8 s (robot 0 is 1.4 m away)
    kw = dict(seed=0, max_cycles=300, targets__0__position=where, targets__0__influence=0.6, **pair)
    own = ss.parallel_env("fig12c-hyperchaos-target", reward_credit="own", find_reward=7.0, **kw)
    team = ss.parallel_env("fig12c-hyperchaos-target", find_reward=7.0, **kw)
    own.reset()
    team.reset()
    found_step = None
    for k in range(300):
        _, r_own, term, *_ = own.step({})
        _, r_team, *_ = team.step({})
        if term["robot_0"]:
            found_step = k
            break
    assert found_step is not None and found_step > 0
    finder = [e for e in own.sim.events if e["kind"] == "found"][0]["robot"]
    assert finder == 1
    assert r_own["robot_1"] >= 7.0 and r_own["robot_0"] < 7.0
    assert r_own["robot_0"] + r_own["robot_1"] == pytest.approx(r_team["robot_0"], rel=1e-12)
    assert r_team["robot_0"] == r_team["robot_1"] >= 7.0


def test_time_cost_and_weights():
    kw = dict(seed=3, max_cycles=60)
    base = ss.parallel_env("open-square", **kw)
    cost = ss.parallel_env("open-square", time_cost=0.5, **kw)
    weighted = ss.parallel_env("open-square", area_reward=2.0, **kw)
    nothing = ss.parallel_env("open-square", area_reward=0.0, find_reward=0.0, time_cost=0.25, **kw)
    for e in (base, cost, weighted, nothing):
        e.reset()
    total = 0.0
    while base.agents:
        r = [e.step({})[1]["robot_2"] for e in (base, cost, weighted, nothing)]
        assert r[1] == r[0] - 0.5
        assert r[2] == 2.0 * r[0]
        assert r[3] == -0.25
        total += r[0]
    assert total >= 0.75  # the weights were tried on steps that paid (60 steps, four robots: 3+ new cells)


@pytest.mark.parametrize("kwargs, match", [
    (dict(reward_credit="owns"), "did you mean 'own'"),
    (dict(time_cost=float("nan")), "time_cost must be a finite number"),
    (dict(area_reward="a lot"), "area_reward must be a finite number"),
    (dict(find_reward=float("inf")), "find_reward must be a finite number"),
])
def test_bad_reward_options_raise_clear_errors(kwargs, match):
    with pytest.raises(SwarmsearchError, match=match):
        ss.parallel_env("office", **kwargs)


def test_rewards_over_a_batch_of_envs_reset_per_env():
    sim = ss.Simulator(ss.load_scenario("open-square"), n_envs=3, seed=0)
    team, own = Rewards(sim), Rewards(sim, RewardSpec(credit="own"))
    totals_team, totals_own = np.zeros((3, 4)), np.zeros((3, 4))
    for _ in range(40):
        sim.step(1)
        own.substep(sim)
        totals_team += team.step(sim)
        totals_own += own.step(sim)
    assert totals_team.shape == (3, 4)
    gained = (sim.n_covered - Rewards(ss.Simulator(ss.load_scenario("open-square"), n_envs=3, seed=0)).n_covered)
    assert np.allclose(totals_team[:, 0], gained * sim.grid.cell_size**2)
    assert np.allclose(totals_own.sum(axis=1), totals_team[:, 0])
    assert (totals_team == totals_team[:, :1]).all()
    team.reset(sim, envs=np.array([1]))
    sim.step(1)
    own.substep(sim)
    assert team.step(sim).shape == own.step(sim).shape == (3, 4)
