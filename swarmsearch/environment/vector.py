"""A batched vector env: E sub-envs × N robots over one :class:`~swarmsearch.sim.simulator.Simulator`.

The same env as :class:`~swarmsearch.environment.parallel.SwarmSearchParallelEnv`, with arrays in
place of per-agent dicts: sub-env ``i`` of ``vector_env(scenario, E, seed=seeds)`` is exactly
``parallel_env(scenario, seed=seeds[i])`` under the same actions, bit for bit — the same
observation layout (:mod:`~swarmsearch.environment.observation`), the same clipped actions
(:mod:`~swarmsearch.environment.action_kernel`), the same reward, termination and ``max_cycles``
truncation, and the same episode seeds (:mod:`~swarmsearch.environment.seeding`).

Shapes (float32 observations, float64 rewards):

- ``reset(seed=None, options=None) -> (obs (E, N, D), infos)``;
- ``step(actions (E, N, 2)) -> (obs (E, N, D), rewards (E, N), terminated (E,), truncated (E,), infos)``.

Intruder agents (a scenario with an ``[[intruders]]`` entry of ``strategy = "agent"``,
:mod:`~swarmsearch.environment.intruder_agents`) are a second group beside the robots, the robots' API
unchanged: ``step(actions, intruder_actions=(E, K, 2))`` (``None``: they stand still), and after every
``reset`` and ``step`` the attributes ``intruder_obs`` ``(E, K, D_i)``, ``intruder_rewards`` ``(E, K)``,
``intruder_terminated`` and ``intruder_truncated`` ``(E, K)`` (an intruder's episode ends at its win,
or with its sub-env's; a winner then idles, frozen, reward 0, until its sub-env ends). The robots'
rewards include ``catch`` per intruder detected; a sub-env also terminates once all its intruders won.
At an autoreset, ``infos["final_intruder_obs"]`` ``(E, K, D_i)`` (mask ``infos["_final_intruder_obs"]``)
holds the finished episode's last intruder observations and ``intruder_obs`` the new episode's first.

Autoreset: Gymnasium's ``SAME_STEP`` mode (``metadata["autoreset_mode"]``). A sub-env that terminates
or is truncated at a step is reset within that step: the observation returned for it is the first
observation of its next episode; the last observation of the finished episode is in
``infos["final_obs"]`` (``(E, N, D)``, zeros in the rows of sub-envs that did not finish) with the mask
``infos["_final_obs"]`` ``(E,)``, and the finished episode's info entries are in
``infos["final_info"]`` (a dict of ``(E,)`` arrays) with the mask ``infos["_final_info"]``. The rewards,
``terminated`` and ``truncated`` of that step are those of the finished episode. The others go on.

Seeding: the sub-envs' root seeds are :func:`~swarmsearch.environment.seeding.sub_env_roots` of
``seed`` (an int ``s``: roots ``s, s + 1, …``; a list of E ints: those; ``None``: fresh entropy). Each
sub-env runs its episodes ``0, 1, 2, …`` with :func:`~swarmsearch.environment.seeding.episode_seed`
``(root, k)``, whether a new episode starts by ``reset()`` or by an autoreset.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from ..errors import SwarmsearchError
from ..schema.spec import Scenario
from ..sim.arguments import fits_in_memory, whole
from ..sim.summary import agent_counts
from .action_kernel import clip_actions
from .core import TeamCore
from .intruder_agents import IntruderRewardSpec, intruder_names
from .seeding import EpisodeSeeds, fresh_root, sub_env_roots

__all__ = ["SwarmSearchVectorEnv", "vector_env"]

#: The info entries of every step, each an ``(E,)`` array.
INFO_KEYS = ("coverage", "covered_area", "targets_found", "time", "cycle")


class SwarmSearchVectorEnv(VectorEnv):
    """E copies of a scenario's team, stepped together as one batch.

    Args:
        scenario: a Scenario, a packaged scenario name or a ``.toml`` path.
        n_envs: E, the number of sub-envs.
        seed: root seeds of the sub-envs: an int ``s`` (sub-env ``i`` gets ``s + i``), a list of E ints,
            or ``None`` (fresh entropy).
        max_cycles, substeps, max_turn_rate, reward_credit, area_reward, find_reward, time_cost,
        state_scale, patch: as for :class:`~swarmsearch.environment.parallel.SwarmSearchParallelEnv`
            (episode length, sub-steps per env step, turn rate, the reward's terms, the observation).
        autoreset: ``True``: finished sub-envs restart in the same step (``SAME_STEP``); ``False``
            (``DISABLED``): they are reported terminated or truncated and go on stepping as they are
            (the simulator does not stop), until the caller resets — for evaluations over a fixed time.
        backend: kept for old callers; the simulator's step is compiled whatever it says.
        intruder_reward: the intruder agents' terms (:class:`~swarmsearch.environment.intruder_agents.IntruderRewardSpec`
            or a dict of its fields; ``None``: the defaults).
        **overrides: scenario overrides, e.g. ``sim__dt=0.05``, ``robots__0__count=4``.

    Attributes:
        num_envs: E; n_agents: N robots per sub-env; possible_agents: their names.
        sim: the :class:`~swarmsearch.sim.simulator.Simulator` of all E sub-envs.
        single_observation_space, single_action_space: Boxes ``(N, D)`` and ``(N, 2)`` of one sub-env;
        observation_space, action_space: the batched Boxes ``(E, N, D)`` and ``(E, N, 2)``;
        agent_observation_space, agent_action_space: Boxes ``(D,)`` and ``(2,)`` of one robot (the
            spaces of :class:`~swarmsearch.environment.parallel.SwarmSearchParallelEnv`'s agents).
        seeds: one :class:`~swarmsearch.environment.seeding.EpisodeSeeds` per sub-env.
        cycles: ``(E,)`` env steps of each sub-env's current episode.
        intruders: the :class:`~swarmsearch.environment.intruder_agents.IntruderAgents` of all E
            sub-envs, or ``None``; n_intruders: K (0 without); intruder_agents: their names;
            intruder_observation_space, intruder_action_space: Boxes ``(D_i,)`` and ``(2,)`` of one;
            intruder_obs, intruder_rewards, intruder_terminated, intruder_truncated: see the module.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, scenario: Scenario | str | os.PathLike, n_envs: int, seed: int | Sequence[int] | None = None, *,
                 max_cycles: int | None = None, substeps: int = 1, max_turn_rate: float = 1.0,
                 reward_credit: str = "team", area_reward: float = 1.0, find_reward: float = 10.0,
                 time_cost: float = 0.0, state_scale: float = 10.0, patch: int = 5, autoreset: bool = True,
                 backend: str | None = None, intruder_reward: IntruderRewardSpec | dict | None = None,
                 **overrides: Any):
        whole("n_envs", n_envs, 1)
        fits_in_memory("n_envs", n_envs, 512.0 * n_envs)  # before a seed per env is drawn
        self.num_envs = E = int(n_envs)
        self.seeds = [EpisodeSeeds(r) for r in _roots(seed, E)]
        #: whether roots were ever given (construction or reset): copies of an env never seeded draw
        #: their own roots, so that copies do not run the same episodes
        self._seeded = seed is not None
        roots = [s.root for s in self.seeds]
        self.core = core = TeamCore(scenario, E, roots, roots, max_cycles=max_cycles, substeps=substeps,
                                    max_turn_rate=max_turn_rate, reward_credit=reward_credit, area_reward=area_reward,
                                    find_reward=find_reward, time_cost=time_cost, state_scale=state_scale, patch=patch,
                                    backend=backend, intruder_reward=intruder_reward, **overrides)
        self.scenario, self.sim, self.reward_spec = core.scenario, core.sim, core.reward_spec
        self.substeps, self.max_cycles, self.max_turn_rate = core.substeps, core.max_cycles, core.max_turn_rate
        self.find_reward = self.reward_spec.find_reward
        self._obs, self._rewards = core.obs, core.rewards
        N = self.sim.n_robots
        self.n_agents = N
        self.possible_agents = [f"robot_{i}" for i in range(N)]
        self.agent_observation_space, self.agent_action_space = core.agent_observation_space, core.agent_action_space
        low, high = self._obs.low, self._obs.high
        self.single_observation_space = spaces.Box(np.tile(low, (N, 1)), np.tile(high, (N, 1)), dtype=np.float32)
        self.single_action_space = spaces.Box(np.tile(self.agent_action_space.low, (N, 1)),
                                              np.tile(self.agent_action_space.high, (N, 1)), dtype=np.float32)
        self.observation_space = spaces.Box(np.tile(low, (E, N, 1)), np.tile(high, (E, N, 1)), dtype=np.float32)
        self.action_space = spaces.Box(np.tile(self.agent_action_space.low, (E, N, 1)),
                                       np.tile(self.agent_action_space.high, (E, N, 1)), dtype=np.float32)
        self.render_mode = None
        self.autoreset = bool(autoreset)
        if not self.autoreset:
            self.metadata = {**type(self).metadata, "autoreset_mode": AutoresetMode.DISABLED}
        self._cell_area, self._n_free = core.cell_area, core.n_free
        self._n_targets = self.sim.discovery.n_targets
        self._actions = np.empty((E * N, 2))
        self._speed = np.empty((E, N))
        self._turn = np.empty((E, N))
        self._act_low, self._act_high = core.act_low, core.act_high
        self.cycles = np.zeros(E, dtype=np.int64)
        #: whether the infos carry each robot's contacts, turn-limit time and missed detections ``(E, N)``
        self._body_infos = core.body_infos
        self._started = False
        self._count()
        self.intruders = core.intruders
        K = 0 if self.intruders is None else self.intruders.count
        self.n_intruders = K
        self.intruder_agents = intruder_names(K)
        if self.intruders is not None:
            self.intruder_observation_space = self.intruders.observation_space()
            self.intruder_action_space = self.intruders.action_space()
            self.intruder_obs = self.intruders.observe(self.sim)
            self._intruder_flags(np.zeros((E, K)), np.zeros((E, K), bool), np.zeros((E, K), bool))

    def _intruder_flags(self, rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> None:
        self.intruder_rewards, self.intruder_terminated, self.intruder_truncated = rewards, terminated, truncated

    # ------------------------------------------------------------------ episodes
    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        """Start a new episode in every sub-env.

        Args:
            seed: ``None``: each sub-env starts its next episode (the first ``reset`` after
                construction runs episode 0 of the roots given there); an int or a list of E ints:
                new roots (:func:`~swarmsearch.environment.seeding.sub_env_roots`), episode 0.
            options: ``{"replay": True}`` runs every sub-env's last episode again; no other key.

        Returns:
            ``(obs (E, N, D) float32, infos)``: infos is a dict of ``(E,)`` arrays.
        """
        from ..sim.arguments import reset_options

        replay = reset_options(options)
        if replay and seed is not None:
            raise SwarmsearchError("reset: give either a seed or options={'replay': True}, not both")
        if replay:
            episode = [s.last if s.last is not None else s.next() for s in self.seeds]
        elif seed is not None:
            episode = [s.next(r) for s, r in zip(self.seeds, _roots(seed, self.num_envs))]
            self._seeded = True
        else:
            episode = [s.next() for s in self.seeds]
        self._started = True
        self.sim.reset(episode)
        self.cycles[:] = 0
        self._count()
        self._rewards.reset(self.sim)
        it = self.intruders
        if it is not None:
            it.reset(self.sim, episode)
            self.intruder_obs = it.observe(self.sim)
            self._intruder_flags(np.zeros(it.clock.shape), np.zeros(it.clock.shape, bool),
                                 np.zeros(it.clock.shape, bool))
        return self._obs.build(self.sim), self._infos()

    def step(self, actions: np.ndarray, intruder_actions: np.ndarray | None = None):
        """One env step of every sub-env; finished sub-envs restart (``SAME_STEP`` autoreset).

        Args:
            actions: ``(E, N, 2)`` ``(speed scale, turn)`` per robot, clipped to the action box.
            intruder_actions: ``(E, K, 2)`` velocities of the intruder agents in units of their top
                speed, clipped to ``[-1, 1]``; ``None``: they stand still (scenarios with intruder agents).

        Returns:
            ``(obs (E, N, D) float32, rewards (E, N) float64, terminated (E,) bool, truncated (E,) bool,
            infos)``.

        Raises:
            SwarmsearchError: actions of another shape, or not finite.
        """
        if not self._started:
            self._started = True
            for s in self.seeds:  # stepping without a reset runs episode 0, as built
                s.next()
        it = self.intruders
        if it is not None:
            velocity = it.velocities(intruder_actions)
            it.begin_step()
            alive = ~it.won
        elif intruder_actions is not None:
            raise SwarmsearchError("intruder_actions given, but the scenario has no intruder agents "
                                   "([[intruders]] with strategy = 'agent')")
        speed, turn = self._action_arrays(actions)
        sim = self.sim
        self.core.advance(speed, turn, velocity if it is not None else None)
        self.cycles += 1
        rewards = self._rewards.step(sim)
        found = self._found()
        self._n_covered, self._n_found = sim.n_covered.copy(), found
        obs = self._obs.build(sim)
        terminated = (found == self._n_targets) if self._n_targets else np.zeros(self.num_envs, dtype=bool)
        truncated = self.cycles >= self.max_cycles
        if it is not None:
            rewards = rewards + it.robot_bonus()[:, None]
            terminated = terminated | it.won.all(axis=1)
            iobs = it.observe(sim)
            self._intruder_flags(it.step_rewards.copy(), it.step_won | (terminated[:, None] & alive),
                                 truncated[:, None] & alive)
        infos = self._infos()
        done = terminated | truncated
        if self.autoreset and done.any():
            idx = np.flatnonzero(done)
            final_obs = np.zeros_like(obs)
            final_obs[idx] = obs[idx]
            final_info = {k: np.where(done.reshape((-1,) + (1,) * (v.ndim - 1)), v, np.zeros_like(v))
                          for k, v in infos.items()}
            fresh = [self.seeds[e].next() for e in idx]
            sim.reset_envs(idx, fresh)
            self.cycles[idx] = 0
            self._n_covered[idx] = sim.n_covered[idx]
            self._n_found[idx] = self._found()[idx]
            self._rewards.reset(sim, idx)
            obs = self._obs.build(sim)
            infos = self._infos()
            infos.update(final_obs=final_obs, _final_obs=done, final_info=final_info, _final_info=done)
            if it is not None:
                final_iobs = np.zeros_like(iobs)
                final_iobs[idx] = iobs[idx]
                it.reset_rows(sim, idx, fresh)
                iobs = it.observe(sim)
                infos.update(final_intruder_obs=final_iobs, _final_intruder_obs=done)
        if it is not None:
            self.intruder_obs = iobs
        return obs, rewards, terminated, truncated, infos

    def _action_arrays(self, actions) -> tuple[np.ndarray, np.ndarray]:
        """``(speed scale (E, N), turn rate (E, N) [rad/s])`` from the ``(E, N, 2)`` actions."""
        E, N = self.num_envs, self.n_agents
        a = np.asarray(actions)
        if a.shape != (E, N, 2):
            raise SwarmsearchError(f"actions must have shape ({E}, {N}, 2) (envs, robots, (speed scale, turn)), "
                                   f"got {a.shape}")
        buf = self._actions
        if a.dtype.kind not in "biuf":  # strings would be parsed, complex numbers cut to their real part
            raise SwarmsearchError(f"actions must be real numbers, got dtype {a.dtype}")
        try:
            buf[:] = a.reshape(E * N, 2)
        except (TypeError, ValueError):
            raise SwarmsearchError(f"actions must be numbers, got dtype {a.dtype}") from None
        if not clip_actions(buf, self._act_low, self._act_high, self.max_turn_rate,
                            self._speed.reshape(1, E * N), self._turn.reshape(1, E * N)):
            e, n = divmod(int(np.flatnonzero(~np.isfinite(buf).all(axis=1))[0]), N)
            raise SwarmsearchError(f"action of env {e}, robot_{n} is not finite: {buf[e * N + n].tolist()}")
        return self._speed, self._turn

    def _found(self) -> np.ndarray:
        return self.core.found()

    def _count(self) -> None:
        self._n_covered = self.sim.n_covered.copy()
        self._n_found = self._found()

    def _infos(self) -> dict[str, np.ndarray]:
        """The info entries of the ParallelEnv's agents: the team's, one ``(E,)`` array each, and, for
        scenarios with bodies, drive limits or imperfect sensors, each robot's, ``(E, N)`` arrays."""
        n = self._n_covered
        infos = {"coverage": n / self._n_free, "covered_area": n * self._cell_area,
                 "targets_found": self._n_found.copy(), "time": self.sim.env_time.copy(), "cycle": self.cycles.copy()}
        if self._body_infos:
            infos.update(agent_counts(self.sim))
        return infos

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if not self._seeded:
            # nobody asked for reproducible episodes: the copy finishes the episodes under way, then
            # runs its own (a pickled or deep-copied unseeded env does not clone its future)
            for s in self.seeds:
                s.root = fresh_root()

    def close(self, **kwargs: Any) -> None:
        """Nothing to release (no window, no worker)."""

    def __repr__(self) -> str:
        return f"SwarmSearchVectorEnv({self.scenario.name!r}, n_envs={self.num_envs}, n_agents={self.n_agents})"


def _roots(seed, n_envs: int) -> list[int]:
    """The sub-envs' root seeds, with one-line errors for bad input."""
    if isinstance(seed, bool) or (isinstance(seed, (int, np.integer)) and seed < 0):
        from ..sim.arguments import generator_hint

        raise SwarmsearchError(f"seed must be a whole number >= 0, a list of {n_envs} of them, or None; got {seed!r}"
                               f"{generator_hint(seed)}")
    if seed is not None and not isinstance(seed, (int, np.integer)):
        try:
            seeds = list(seed)
        except TypeError:
            from ..sim.arguments import generator_hint

            raise SwarmsearchError(f"seed must be a whole number >= 0, a list of {n_envs} of them, or None; "
                                   f"got {seed!r}{generator_hint(seed)}") from None
        if any(isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in seeds):
            raise SwarmsearchError(f"seed: every seed must be a whole number >= 0, got {seeds!r}")
        if len(seeds) != n_envs:
            raise SwarmsearchError(f"seed: {len(seeds)} seeds given for {n_envs} envs")
    return sub_env_roots(seed, n_envs)


def vector_env(scenario: Scenario | str | os.PathLike, n_envs: int, seed: int | Sequence[int] | None = None, *,
               max_cycles: int | None = None, substeps: int = 1, max_turn_rate: float = 1.0,
               reward_credit: str = "team", area_reward: float = 1.0, find_reward: float = 10.0,
               time_cost: float = 0.0, state_scale: float = 10.0, patch: int = 5, autoreset: bool = True,
               backend: str | None = None, intruder_reward: IntruderRewardSpec | dict | None = None,
               **overrides: Any) -> SwarmSearchVectorEnv:
    """The batched vector env of a scenario: ``vector_env("open-square", 512, seed=0)``.

    The arguments are those of :class:`SwarmSearchVectorEnv`; ``**overrides`` are scenario overrides
    (``sim__dt=0.05``, ``robots__0__count=8``).
    """
    return SwarmSearchVectorEnv(scenario, n_envs, seed, max_cycles=max_cycles, substeps=substeps,
                                max_turn_rate=max_turn_rate, reward_credit=reward_credit, area_reward=area_reward,
                                find_reward=find_reward, time_cost=time_cost, state_scale=state_scale, patch=patch,
                                autoreset=autoreset, backend=backend, intruder_reward=intruder_reward,
                                **overrides)
