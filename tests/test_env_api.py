"""PettingZoo's API tests on every packaged scenario, multi-step determinism, and the shipped checks
failing where they must."""

from __future__ import annotations

import contextlib
import io
import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test

import swarmsearch as ss
from swarmsearch.environment.parallel import SwarmSearchParallelEnv
from swarmsearch.testing import check_determinism, check_env, check_scenario, check_simulator_invariants

SCENARIOS = ss.list_scenarios()


@pytest.fixture(autouse=True)
def _quiet():
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Agent's m.* observation space value is -?infinity")
        yield


def test_every_packaged_scenario_is_covered():
    assert len(SCENARIOS) >= 15


@pytest.mark.parametrize("name", SCENARIOS)
def test_parallel_and_aec_api_tests_pass(name):
    par = ss.parallel_env(scenario=name, max_cycles=25, seed=0, substeps=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no API warning either
        warnings.filterwarnings("ignore", message="Agent's m.* observation space value is -?infinity")
        parallel_api_test(par, num_cycles=25)
        api_test(ss.env(scenario=name, max_cycles=25, seed=0, substeps=2), num_cycles=25)


@pytest.mark.parametrize("name", ["cluttered", "warehouse", "fig12b-hyperchaos-hidden"])
def test_multi_step_determinism(name):
    env = ss.parallel_env(scenario=name, max_cycles=300, seed=0)
    check_determinism(env, n_steps=300, seed=5)


def test_check_env_on_a_scenario_name_and_on_an_env():
    check_env("office", n_steps=40)
    env = ss.parallel_env(scenario="fig6-lorenz-walls", max_cycles=500, seed=1)
    check_env(env, n_steps=30)
    assert env.max_cycles == 500  # restored after the checks


def test_check_scenario_on_a_packaged_file():
    check_scenario(ss.load_scenario("fig10a-lorenz-target-obstacle").source, n_steps=60)


class _LeakyEnv(SwarmSearchParallelEnv):
    """Observations that depend on a generator shared across resets: not reproducible."""

    _noise = np.random.default_rng(0)

    def _observations(self):
        obs = super()._observations()
        if obs:
            first = next(iter(obs))
            obs[first][4] = np.float32(self._noise.uniform(-1, 1))
        return obs


class _SeedBlindEnv(SwarmSearchParallelEnv):
    """Ignores the seed given to reset: every reset replays the first episode."""

    def reset(self, seed=None, options=None):
        return super().reset(seed=None, options={"replay": True})

    def step(self, actions):
        return super().step({})  # and ignores the actions, so random actions cannot tell seeds apart


def test_determinism_check_catches_a_non_reproducible_env():
    env = _LeakyEnv("office", max_cycles=30, seed=0)
    with pytest.raises(AssertionError, match="same seed 0, step 0: observation of robot_0 differs"):
        check_determinism(env, n_steps=30)


def test_determinism_check_catches_an_env_that_ignores_the_seed():
    env = _SeedBlindEnv("cluttered", max_cycles=20, seed=0)
    with pytest.raises(AssertionError, match="seeds 0 and 1 gave identical runs"):
        check_determinism(env, n_steps=20)


def test_invariant_check_catches_a_robot_outside_the_free_space():
    sim = ss.Simulator(ss.load_scenario("open-square"), seed=0)
    check_simulator_invariants(sim)
    sim.positions = sim.positions.copy()
    sim.positions[0, 2] = (-1.0, 5.0)  # outside the 20 m square
    with pytest.raises(AssertionError, match="robot 2 of env 0 left the free space"):
        check_simulator_invariants(sim)


def test_invariant_check_catches_lost_coverage():
    sim = ss.Simulator(ss.load_scenario("open-square"), seed=0)
    sim.step(20)
    before = sim.covered.copy()
    sim.covered[:] = False
    with pytest.raises(AssertionError, match="coverage decreased"):
        check_simulator_invariants(sim, previous_covered=before)


def test_check_scenario_lists_every_problem_of_an_invalid_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[sim]\ndt = -1.0\n')
    with pytest.raises(AssertionError) as info:
        check_scenario(bad, n_steps=5)
    text = str(info.value)
    assert "invalid scenario" in text
    assert "sim.dt" in text and "arena.boundary" in text
