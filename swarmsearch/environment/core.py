"""What the PettingZoo env and the vector env both stand on: one simulator and the env's reading of it.

A :class:`TeamCore` holds a :class:`~swarmsearch.sim.simulator.Simulator` of E envs and everything an
env adds to it, written once for both adapters: the argument checks, the episode length, the
observation builder (:mod:`~swarmsearch.environment.observation`), the rewards
(:mod:`~swarmsearch.environment.rewards`), the intruder agents
(:mod:`~swarmsearch.environment.intruder_agents`), the action box, and the env step over its
simulator sub-steps (:meth:`TeamCore.advance`). :class:`~swarmsearch.environment.parallel.SwarmSearchParallelEnv`
is its E = 1 case with per-agent dicts; :class:`~swarmsearch.environment.vector.SwarmSearchVectorEnv`
its arrays, with autoreset.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from ..config.budget import check_run
from ..schema.spec import Scenario
from ..sim.arguments import bounded_whole, number, whole
from ..sim.simulator import Simulator
from ..sim.summary import counts_bodies
from .intruder_agents import IntruderAgents, IntruderRewardSpec, agent_entry
from .observation import ObservationBuilder
from .rewards import RewardSpec, Rewards
from .scenarios import resolve_scenario

__all__ = ["TeamCore"]


class TeamCore:
    """One simulator of E envs as both envs read and drive it.

    Args:
        scenario: a Scenario, a packaged scenario name or a ``.toml`` path (with ``overrides``).
        n_envs: E; roots: the E episode roots (the intruder agents' streams are drawn from them);
        sim_seed: the simulator's seed (an int, or E ints, one per env).
        max_cycles, substeps, max_turn_rate, reward_credit, area_reward, find_reward, time_cost,
        state_scale, patch, backend, intruder_reward: as the envs document them.

    Attributes:
        scenario; sim; obs: the :class:`~swarmsearch.environment.observation.ObservationBuilder`;
        rewards: the :class:`~swarmsearch.environment.rewards.Rewards` of the batch; reward_spec;
        intruders: the :class:`~swarmsearch.environment.intruder_agents.IntruderAgents` or ``None``;
        substeps, max_cycles, max_turn_rate; agent_observation_space, agent_action_space: one robot's
        Boxes ``(D,)`` and ``(2,)``; act_low, act_high: the action box ``(2,)``; cell_area [m²];
        n_free: free cells (at least 1); body_infos: the infos carry each robot's body counts.
    """

    def __init__(self, scenario: Scenario | str | os.PathLike, n_envs: int, roots: Sequence[int], sim_seed, /, *,
                 max_cycles: int | None, substeps: int, max_turn_rate: float, reward_credit: str,
                 area_reward: float, find_reward: float, time_cost: float, state_scale: float, patch: int,
                 backend: str | None, intruder_reward: IntruderRewardSpec | dict | None, **overrides: Any):
        bounded_whole("substeps", substeps, 1, "steps")
        number("max_turn_rate", max_turn_rate, 0.0)
        self.reward_spec = RewardSpec(credit=reward_credit, area_reward=area_reward, find_reward=find_reward,
                                      time_cost=time_cost)
        self.scenario = resolve_scenario(scenario, **overrides)
        if n_envs > 1:
            check_run(self.scenario, int(n_envs), flag="n_envs")  # before E envs of arrays are built
        self.substeps = int(substeps)
        if max_cycles is None:
            max_cycles = max(1, self.scenario.sim.steps // self.substeps)
        self.max_cycles = int(whole("max_cycles", max_cycles, 1))
        self.max_turn_rate = float(max_turn_rate)
        self.sim = Simulator(self.scenario, n_envs=n_envs, seed=sim_seed, backend=backend)
        self.obs = ObservationBuilder(self.sim, state_scale=state_scale, patch=patch)
        self.rewards = Rewards(self.sim, self.reward_spec)
        self.act_low, self.act_high = np.array([0.0, -1.0]), np.array([1.0, 1.0])
        self.agent_observation_space = spaces.Box(self.obs.low, self.obs.high, dtype=np.float32)
        self.agent_action_space = spaces.Box(self.act_low.astype(np.float32), self.act_high.astype(np.float32),
                                             dtype=np.float32)
        self.cell_area = self.sim.grid.cell_size ** 2
        self.n_free = max(self.sim.grid.n_free, 1)
        self.body_infos = counts_bodies(self.scenario)
        spec = IntruderRewardSpec.of(intruder_reward)  # checked with or without intruder agents
        self.intruders = None if agent_entry(self.scenario) is None else IntruderAgents(self.sim, list(roots), spec)

    def advance(self, speed: np.ndarray, turn: np.ndarray, velocity: np.ndarray | None) -> None:
        """One env step: ``substeps`` simulator steps under the checked actions ``speed``, ``turn``
        ``(E, N)``; the intruder agents move (at ``velocity`` ``(E, K, 2)``) and meet the robots after
        every simulator step, and own credit reads the sensors' cells after every one."""
        sim, it, own = self.sim, self.intruders, self.reward_spec.per_substep
        if it is None and not own:
            sim.advance(self.substeps, speed_scale=speed, turn=turn)
            return
        for _ in range(self.substeps):
            sim.advance(1, speed_scale=speed, turn=turn)
            if own:
                self.rewards.substep(sim)
            if it is not None:
                it.substep(sim, velocity)

    def found(self) -> np.ndarray:
        """``(E,)`` int, targets found in each env."""
        found = self.sim.discovery.found
        return np.count_nonzero(found, axis=1) if found.shape[1] else np.zeros(self.sim.n_envs, dtype=np.int64)
