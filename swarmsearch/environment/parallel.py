"""PettingZoo environment over the batched :class:`~swarmsearch.sim.simulator.Simulator` (one env, N robots).

The environment is a thin adapter: every physical step is ``Simulator.step``; the policy only
modulates the chaotic controller through a speed scale and a heading-offset rate.

- Agents ``robot_0 … robot_{N-1}``, all alive for the whole episode.
- Observation: a float32 Box per robot, laid out in :mod:`swarmsearch.environment.observation`.
- Action: float32 Box ``low = (0, -1)``, ``high = (1, 1)``: ``(speed scale, turn)``; the robot moves
  at ``speed scale × v`` and its heading offset phi changes at ``turn × max_turn_rate`` rad/s.
  Actions are clipped to the box; a missing agent's action (or ``None``) is the neutral ``(1, 0)``,
  which reproduces the pure chaotic robot bit for bit.
- Reward (:mod:`swarmsearch.environment.rewards`): by default shared by the team, the newly covered
  free area [m²] since the last step plus ``find_reward`` per target found for the first time;
  ``reward_credit="own"`` gives each robot its own share, ``time_cost`` charges every step.
- Terminations: all ``True`` once every target is found (scenarios with targets only);
  truncations: all ``True`` after ``max_cycles`` steps; then ``agents`` becomes ``[]``.
- Seeding (Gymnasium convention, :mod:`swarmsearch.environment.seeding`): ``reset(seed=s)``
  reproduces, ``reset()`` starts a new episode, ``reset(options={"replay": True})`` replays the last.
- Intruders: a scenario with an ``[[intruders]]`` entry of ``strategy = "agent"`` adds the agents
  ``intruder_0 … intruder_{K-1}`` after the robots, with their own spaces, rewards and episode ends
  (:mod:`swarmsearch.environment.intruder_agents`); the robots then also earn ``catch`` per intruder
  detected, and the episode terminates once every intruder has won. Without one, nothing changes.
"""

from __future__ import annotations

import collections
import os
from typing import Any, Literal

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv

from ..compiled import BoundKernel
from ..errors import SwarmsearchError, did_you_mean
from .action_kernel import clip_actions, take_actions
from .intruder_agents import IntruderAgents, IntruderRewardSpec, intruder_names
from .core import TeamCore
from .rewards import combine, team_terms
from .scenarios import resolve_scenario
from .seeding import EpisodeSeeds, fresh_root
from ..sim.arguments import agent_name, bounded_whole, generator_hint, reset_options
from ..sim.summary import AGENT_KEYS, agent_counts
from ..schema.spec import Scenario

__all__ = ["INFOS", "SwarmSearchParallelEnv", "parallel_env", "env", "resolve_scenario"]

_NON_INTERACTIVE = ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template")

_F32 = np.dtype(np.float32)  # the dtype of the action Boxes' samples

#: What the info dicts carry: every step, only at the episode's last step, or nothing.
INFOS = ("full", "final", "none")


def require_matplotlib(render_mode: str) -> None:
    """Raise a one-line error naming the extra when the render mode's dependency is missing."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise SwarmsearchError(f"render_mode={render_mode!r} needs matplotlib, which is not installed: "
                               f'pip install "swarmsearch[plot]"') from None


class SwarmSearchParallelEnv(ParallelEnv):
    """The team of a scenario as a PettingZoo ``ParallelEnv``.

    Args:
        scenario: a Scenario, a packaged scenario name or a ``.toml`` path.
        max_cycles: episode length in env steps (``None``: the scenario's duration).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        substeps: simulator steps of ``dt`` per env step (the action is held over them).
        seed: root seed of the episodes (:class:`~swarmsearch.environment.seeding.EpisodeSeeds`):
            the first episode runs the simulator with this seed, the next ones continue the stream;
            ``None``: fresh entropy.
        max_turn_rate: heading-offset rate at ``turn = ±1`` [rad/s].
        reward_credit: ``"team"`` (every robot gets the team's reward) or ``"own"`` (each robot its
            share of the new area and the targets it found), see :mod:`swarmsearch.environment.rewards`.
        area_reward: reward per m² of newly covered free area.
        find_reward: reward per newly found target.
        time_cost: cost paid by every robot at every env step.
        intruder_reward: the intruder agents' terms (:class:`~swarmsearch.environment.intruder_agents.IntruderRewardSpec`
            or a dict of its fields; ``None``: win +1, caught −1, catch +1 to the robots, no shaping).
        infos: ``"full"`` (the team's entries in every agent's info, every step), ``"final"`` (only
            at the episode's last step; empty dicts before) or ``"none"`` (always empty dicts).
        state_scale: divisor inside ``tanh`` for the oscillator entries of the observation.
        patch: side of the local coverage patch in the observation (odd).
        tail: recent positions kept for rendering (env steps).
        render_size: side of an ``rgb_array`` frame [px].
        backend: kept for old callers; the simulator's step is compiled whatever it says.
        **overrides: scenario overrides, e.g. ``sim__dt=0.05``, ``robots__0__count=4``.

    Attributes:
        sim: the :class:`~swarmsearch.sim.simulator.Simulator` (``n_envs = 1``).
        scenario: the resolved scenario.
        possible_agents, agents: agent names (the robots, then the intruders).
        intruders: the :class:`~swarmsearch.environment.intruder_agents.IntruderAgents` (one env), or
            ``None`` without intruder agents.
        state_space: Box of :meth:`state` (all agents' observations concatenated, agent order).
    """

    metadata = {"name": "swarmsearch_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True,
                "render_fps": 100}

    def __init__(self, scenario: Scenario | str | os.PathLike = "fig6-lorenz-walls", *,
                 max_cycles: int | None = None, render_mode: Literal["human", "rgb_array"] | None = None,
                 substeps: int = 1, seed: int | None = None, max_turn_rate: float = 1.0,
                 reward_credit: Literal["team", "own"] = "team", area_reward: float = 1.0,
                 find_reward: float = 10.0, time_cost: float = 0.0,
                 infos: Literal["full", "final", "none"] = "full", state_scale: float = 10.0,
                 patch: int = 5, tail: int = 50, render_size: int = 480, backend: str | None = None,
                 intruder_reward: IntruderRewardSpec | dict | None = None, **overrides: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise SwarmsearchError(f"render_mode {render_mode!r} is not one of None, 'human', 'rgb_array'"
                                   f"{did_you_mean(render_mode, self.metadata['render_modes'])}")
        if render_mode is not None:
            require_matplotlib(render_mode)
        if infos not in INFOS:
            raise SwarmsearchError(f"infos {infos!r} is not one of {', '.join(map(repr, INFOS))}"
                                   f"{did_you_mean(str(infos), INFOS)}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise SwarmsearchError(f"seed must be a whole number >= 0 or None, got {seed!r}{generator_hint(seed)}")
        bounded_whole("tail", tail, 0, "steps")
        render_size = bounded_whole("render_size", render_size, 1, "render_size")
        self.seeds = EpisodeSeeds(seed)
        #: whether a seed was ever given (construction or reset); copies of an env never seeded draw
        #: their own root, so that copies do not run the same episodes
        self._seeded = seed is not None
        self.core = core = TeamCore(scenario, 1, [self.seeds.root], self.seeds.root, max_cycles=max_cycles,
                                    substeps=substeps, max_turn_rate=max_turn_rate, reward_credit=reward_credit,
                                    area_reward=area_reward, find_reward=find_reward, time_cost=time_cost,
                                    state_scale=state_scale, patch=patch, backend=backend,
                                    intruder_reward=intruder_reward, **overrides)
        self.scenario, self.sim, self.reward_spec = core.scenario, core.sim, core.reward_spec
        self.substeps, self.max_cycles, self.max_turn_rate = core.substeps, core.max_cycles, core.max_turn_rate
        self.render_mode = render_mode
        self.find_reward = self.reward_spec.find_reward
        self.infos_mode = infos
        self.render_size = int(render_size)
        #: own credit: the batch rewards of the simulator (one env); team credit: the same formulas on ints
        self._rewards = core.rewards if self.reward_spec.per_substep else None
        self._obs = core.obs
        n = self.sim.n_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self._robots = self.possible_agents  # the robots' names (the same list without intruder agents)
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._observation_spaces = {a: spaces.Box(self._obs.low, self._obs.high, dtype=np.float32)
                                    for a in self.possible_agents}
        self._action_spaces = {a: spaces.Box(np.array([0.0, -1.0], np.float32), np.array([1.0, 1.0], np.float32),
                                             dtype=np.float32) for a in self.possible_agents}
        self.observation_spaces = self._observation_spaces  # the same cached objects, for tools reading the dicts
        self.action_spaces = self._action_spaces
        self.state_space = spaces.Box(np.tile(self._obs.low, n), np.tile(self._obs.high, n), dtype=np.float32)
        #: the intruder agents (``None`` without an ``agent`` entry in ``[[intruders]]``)
        self.intruders: IntruderAgents | None = core.intruders
        self._intruder_index: dict[str, int] = {}
        if self.intruders is not None:
            self._add_intruders()
        step_time = self.sim.dt * self.substeps
        self.metadata = {**type(self).metadata, "render_fps": max(1, int(round(1.0 / step_time)))}
        self._cell_area = core.cell_area
        self._free_mask = self.sim.grid.free_mask
        self._actions = np.empty((n, 2))
        self._speed_view = np.empty((1, n))
        self._turn_buf = np.empty((1, n))
        self._neutral = np.array([1.0, 0.0])
        self._act_low, self._act_high = core.act_low, core.act_high
        self._take32 = BoundKernel(take_actions)  # float32 (N, 2) actions only: bound to those types
        self._tail: collections.deque = collections.deque(maxlen=max(int(tail), 1))
        self._figure = None
        self._cycles = 0
        self._current = self._obs.build(self.sim)[0]
        self._n_covered = self._covered_cells()
        self._n_found = int(self.sim.discovery.found[0].sum())
        #: whether the infos carry each robot's contacts, turn-limit time and missed detections
        self._body_infos = core.body_infos

    # ------------------------------------------------------------------ copies
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_figure"] = None  # a window does not travel
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if not self._seeded:
            # nobody asked for reproducible episodes: this copy goes on with the episode under way
            # and then runs its own (a pickled or deep-copied unseeded env does not clone its future)
            self.seeds.root = fresh_root()

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        """The (cached) observation Box of an agent."""
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        """The (cached) action Box of an agent: ``(speed scale in [0, 1], turn in [-1, 1])``."""
        return self._action_spaces[self._check_agent(agent)]

    def _add_intruders(self) -> None:
        """Add the intruder agents' names and spaces (scenarios with an ``agent`` entry)."""
        it = self.intruders
        names = intruder_names(it.count)
        self._intruder_index = {a: k for k, a in enumerate(names)}
        self.possible_agents = self._robots + names
        for a in names:
            self._observation_spaces[a] = it.observation_space()
            self._action_spaces[a] = it.action_space()
        low = self.state_space.low
        self.state_space = spaces.Box(np.concatenate([low, np.tile(it.low, it.count)]),
                                      np.concatenate([self.state_space.high, np.tile(it.high, it.count)]),
                                      dtype=np.float32)
        self._intruder_obs = it.observe(self.sim)[0]

    def _split_actions(self, actions) -> tuple[dict | None, np.ndarray]:
        """``(the robots' action dict, the intruders' actions (1, K, 2))``; a missing intruder stands still."""
        if actions is not None and not isinstance(actions, dict):
            raise SwarmsearchError(f"actions must be a dict of agent name -> action, got {type(actions).__name__}")
        it, index = self.intruders, self._intruder_index
        out = np.zeros((1, it.count, 2))
        if not actions:
            return actions, out
        robots = {}
        for agent, act in actions.items():
            k = index.get(agent)
            if k is None:
                robots[agent] = act
                continue
            if act is None:
                continue
            out[0, k] = _action_vector(agent, act, "(vx, vy)")
        return robots, out

    def _check_agent(self, agent: str) -> str:
        agent_name(agent)
        if agent not in self._index and agent not in self._intruder_index:
            raise SwarmsearchError(f"unknown agent {agent!r}{did_you_mean(agent, self.possible_agents)}")
        return agent

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode.

        Args:
            seed: ``None`` starts the next episode of the env's seed stream (a new episode at every
                call); an int restarts the stream at that root, so ``reset(seed=s)`` reproduces.
            options: ``{"replay": True}`` runs the last episode again (same simulator seed as the
                last reset); other keys are ignored (PettingZoo's ``api_test`` passes one).

        Returns:
            ``(observations, infos)``: dicts keyed by agent.
        """
        replay = reset_options(options, strict=False)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise SwarmsearchError(f"seed must be a whole number >= 0 or None, got {seed!r}{generator_hint(seed)}")
        if replay and seed is not None:
            raise SwarmsearchError("reset: give either a seed or options={'replay': True}, not both")
        if replay and self.seeds.last is not None:
            episode_seed = self.seeds.last
        else:
            if seed is not None:
                self._seeded = True
            episode_seed = self.seeds.next(seed)
        self.sim.reset(episode_seed)
        if self._rewards is not None:
            self._rewards.reset(self.sim)
        self.agents = list(self.possible_agents)
        self._cycles = 0
        self._n_covered = self._covered_cells()
        self._n_found = int(self.sim.discovery.found[0].sum())
        self._tail.clear()
        self._tail.append(self.sim.positions[0].copy())
        self._current = self._obs.build(self.sim)[0]
        if self.intruders is not None:
            self.intruders.reset(self.sim, [episode_seed])
            self._intruder_obs = self.intruders.observe(self.sim)[0]
        return self._observations(), self._infos(False)

    def step(self, actions: dict[str, Any]):
        """Advance ``substeps`` simulator steps with the given actions.

        Args:
            actions: ``{agent: (speed scale, turn)}``; missing agents (or ``None``) act neutrally.

        Returns:
            ``(observations, rewards, terminations, truncations, infos)``, fresh dicts keyed by the
            agents alive during this step.
        """
        if not self.agents:
            raise SwarmsearchError("step() after the episode ended; call reset() first")
        it = self.intruders
        if it is not None:
            actions, velocity = self._split_actions(actions)
            velocity = it.velocities(velocity)
            it.begin_step()
        speed, turn = self._action_arrays(actions)
        own, sim = self._rewards, self.sim
        self.core.advance(speed, turn, velocity if it is not None else None)
        self._cycles += 1
        n_targets = sim.discovery.n_targets
        covered, found = int(sim.state.n_covered[0]), self._found_targets() if n_targets else 0
        if own is None:
            reward = combine(self.reward_spec, *team_terms(covered, self._n_covered, found, self._n_found,
                                                           self._cell_area))
        else:
            reward = own.step(sim)[0]
        self._n_covered, self._n_found = covered, found
        if self.render_mode is not None:
            self._tail.append(sim.positions[0].copy())
        self._current = self._obs.build(sim)[0]
        done = n_targets > 0 and found == n_targets
        cut = self._cycles >= self.max_cycles
        agents = self.agents
        if it is not None:
            reward = reward + float(it.robot_bonus()[0])
            done = done or bool(it.won[0].all())
            self._intruder_obs = it.observe(sim)[0]
        obs, infos = self._observations(), self._infos(done or cut)
        if own is None:
            rewards = dict.fromkeys(agents, float(reward))
        else:
            rewards = dict(zip(self._robots, reward.tolist()))
        terminations = dict.fromkeys(agents, done)
        truncations = dict.fromkeys(agents, cut)
        if it is not None:
            index = self._intruder_index
            won, got = it.step_won[0], it.step_rewards[0]
            for a in agents:
                k = index.get(a)
                if k is not None:
                    rewards[a] = float(got[k])
                    terminations[a] = done or bool(won[k])
            if not (done or cut):
                self.agents = [a for a in agents if not terminations[a]]
        if done or cut:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _action_arrays(self, actions: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """``(speed scale (1, N), turn rate (1, N) [rad/s])`` from an action dict."""
        if actions is not None and not isinstance(actions, dict):
            raise SwarmsearchError(f"actions must be a dict of agent name -> action, got {type(actions).__name__}")
        a = self._actions
        if actions and len(actions) == len(self._robots) and list(actions) == self._robots:
            # the common case: every agent, in order, each a 2-vector: one conversion, one compiled clip
            try:
                v = np.asarray(list(actions.values()))
                if v.dtype is _F32 and v.shape == a.shape:  # as the action Boxes sample them: one compiled call
                    if not self._take32.call(v, a, self._act_low, self._act_high, self.max_turn_rate, self._speed_view,
                                        self._turn_buf):
                        return self._action_arrays_checked(actions)
                    return self._speed_view, self._turn_buf
                if v.dtype.kind not in "biuf":  # strings would be parsed, complex cut to the real part
                    return self._action_arrays_checked(actions)
                a[:] = v.reshape(a.shape)
            except (TypeError, ValueError):
                return self._action_arrays_checked(actions)
        else:
            a[:] = self._neutral
            if actions:
                index = self._index
                try:
                    for agent, act in actions.items():
                        if act is None:
                            continue
                        i = index.get(agent)
                        if i is None or type(act) is not np.ndarray or act.size != 2 or act.dtype.kind not in "biuf":
                            return self._action_arrays_checked(actions)
                        a[i] = act.reshape(2)
                except (TypeError, ValueError):
                    return self._action_arrays_checked(actions)
        if not clip_actions(a, self._act_low, self._act_high, self.max_turn_rate, self._speed_view, self._turn_buf):
            return self._action_arrays_checked(actions)
        return self._speed_view, self._turn_buf

    def _action_arrays_checked(self, actions: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_action_arrays` agent by agent, raising on the first bad entry."""
        a = self._actions
        a[:] = self._neutral
        for agent, act in actions.items():
            if act is None:
                continue
            a[self._index[self._check_agent(agent)]] = _action_vector(agent, act, "(speed scale, turn)")
        clip_actions(a, self._act_low, self._act_high, self.max_turn_rate, self._speed_view, self._turn_buf)
        return self._speed_view, self._turn_buf

    def _found_targets(self) -> int:
        found = self.sim.discovery.found
        return int(np.count_nonzero(found[0])) if found.shape[1] else 0

    def _covered_cells(self) -> int:
        return int(self.sim.n_covered[0])

    def _observations(self) -> dict[str, np.ndarray]:
        rows = self._current  # a fresh array each step (the builder's); each agent gets its own row
        if self.intruders is not None:
            index, irows, ii = self._index, self._intruder_obs, self._intruder_index
            return {a: rows[index[a]] if a in index else irows[ii[a]] for a in self.agents}
        if len(self.agents) == len(rows):  # every agent alive, in order: the rows as they come
            return dict(zip(self.agents, rows))
        index = self._index
        return {a: rows[index[a]] for a in self.agents}

    def _infos(self, last: bool) -> dict[str, dict]:
        """The info dicts: the team's entries in each (``infos="full"``, or ``"final"`` at the last step);
        an intruder's: ``caught`` (times detected), ``won``, ``dwell`` (progress), ``time``, ``cycle``."""
        if self.intruders is None:
            return self._robot_infos(last, self.agents)
        mode = self.infos_mode
        index = self._intruder_index
        robots = [a for a in self.agents if a not in index]
        out = self._robot_infos(last, robots)
        it = self.intruders
        empty = mode != "full" and (mode == "none" or not last)
        time, cycle = float(self.sim.time), self._cycles
        for a in self.agents:
            k = index.get(a)
            if k is not None:
                out[a] = {} if empty else {"caught": int(it.caught[0, k]), "won": bool(it.won[0, k]),
                                           "dwell": float(it.clock[0, k] / it.dwell_steps), "time": time,
                                           "cycle": cycle}
        return out

    def _robot_infos(self, last: bool, agents: list[str]) -> dict[str, dict]:
        """The robots' info dicts (``agents``: the robots alive)."""
        mode = self.infos_mode
        if mode != "full" and (mode == "none" or not last):
            return {a: {} for a in agents}
        n_free = max(self.sim.grid.n_free, 1)
        coverage, area = self._n_covered / n_free, self._n_covered * self._cell_area
        found, time, cycle = self._n_found, float(self.sim.time), self._cycles
        if not self._body_infos:  # one dict of the team's entries, a copy for each agent
            team = {"coverage": coverage, "covered_area": area, "targets_found": found, "time": time, "cycle": cycle}
            return {a: team.copy() for a in agents}
        per = agent_counts(self.sim)
        rows = list(zip(*(per[k][0].tolist() for k in AGENT_KEYS)))  # (N,) tuples of the robots' counts
        index = self._index
        return {a: {"coverage": coverage, "covered_area": area, "targets_found": found, "time": time, "cycle": cycle,
                    **dict(zip(AGENT_KEYS, rows[index[a]]))} for a in agents}

    def observe(self, agent: str) -> np.ndarray:
        """The current observation of one agent (a copy)."""
        k = self._intruder_index.get(self._check_agent(agent))
        if k is not None:
            return self._intruder_obs[k].copy()
        return self._current[self._index[agent]].copy()

    def state(self) -> np.ndarray:
        """The global state: every robot's observation concatenated in agent order, ``(N * D,)`` float32
        (then every intruder's, ``(N * D + K * D_i,)``, with intruder agents)."""
        if self.intruders is not None:
            return np.concatenate([self._current.reshape(-1), self._intruder_obs.reshape(-1)])
        return self._current.reshape(-1).copy()

    # ------------------------------------------------------------------ rendering
    def render(self, _ignored: Any = None):
        """Draw the current state.

        ``rgb_array``: returns an ``(H, W, 3)`` uint8 frame (arena, coverage, targets, comm links, a
        tail of recent positions). ``human``: draws into a matplotlib window (opened on the first
        call, never at construction). Any positional argument is ignored.
        """
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        tail = np.stack(self._tail) if len(self._tail) > 1 else None
        if self.render_mode == "rgb_array":
            from .render import frame_rgb

            return frame_rgb(self.sim, env=0, size=self.render_size, tail=tail)
        self._render_human(tail)
        return None

    def _render_human(self, tail: np.ndarray | None) -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        from .render import draw_arena, draw_targets

        interactive = matplotlib.get_backend().lower() not in _NON_INTERACTIVE
        if self._figure is None or not plt.fignum_exists(self._figure.number):
            if interactive:  # pragma: no cover - needs a display
                plt.ion()
            self._figure = plt.figure("swarmsearch", figsize=(6, 6))
        fig = self._figure
        fig.clf()
        ax = fig.add_subplot(1, 1, 1)
        sim = self.sim
        draw_arena(ax, sim, coverage=True, env=0)
        draw_targets(ax, sim, 0)
        e, i, j = sim.comms.last_pairs
        p = sim.positions[0]
        for a, b in zip(i[e == 0], j[e == 0]):
            ax.plot(*np.stack([p[a], p[b]]).T, color="tab:purple", lw=0.7, alpha=0.7, zorder=5)
        if tail is not None:
            for n in range(sim.n_robots):
                ax.plot(tail[:, n, 0], tail[:, n, 1], lw=0.6, color="tab:gray", zorder=2)
        ax.scatter(p[:, 0], p[:, 1], s=14, c="tab:red", edgecolors="black", zorder=6)
        ax.set_title(f"t = {sim.time:.1f} s  coverage {sim.coverage[0]:.1%}", fontsize=8)
        if interactive:  # pragma: no cover - needs a display
            plt.pause(1.0 / self.metadata["render_fps"])
        else:
            fig.canvas.draw()

    def close(self) -> None:
        """Close the human-mode window, if one was opened."""
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None


def _action_vector(agent: str, act: Any, entries: str) -> np.ndarray:
    """One agent's action as a finite float ``(2,)`` array, or a one-line error naming the agent."""
    v = np.asarray(act)
    if v.dtype.kind not in "biuf":
        raise SwarmsearchError(f"action of {agent} must be real numbers, got dtype {v.dtype}")
    v = v.astype(float).reshape(-1)
    if v.shape != (2,):
        raise SwarmsearchError(f"action of {agent} must have 2 entries {entries}, got {v.size}")
    if not np.isfinite(v).all():
        raise SwarmsearchError(f"action of {agent} is not finite: {v.tolist()}")
    return v


def parallel_env(scenario: Scenario | str | os.PathLike = "fig6-lorenz-walls", *,
                 max_cycles: int | None = None, render_mode: Literal["human", "rgb_array"] | None = None,
                 substeps: int = 1, seed: int | None = None, max_turn_rate: float = 1.0,
                 reward_credit: Literal["team", "own"] = "team", area_reward: float = 1.0,
                 find_reward: float = 10.0, time_cost: float = 0.0,
                 infos: Literal["full", "final", "none"] = "full", state_scale: float = 10.0,
                 patch: int = 5, tail: int = 50, render_size: int = 480, backend: str | None = None,
                 intruder_reward: IntruderRewardSpec | dict | None = None,
                 **overrides: Any) -> SwarmSearchParallelEnv:
    """The PettingZoo ``ParallelEnv`` of a scenario: ``parallel_env("office", seed=0)``.

    The arguments are those of :class:`SwarmSearchParallelEnv`; ``**overrides`` are scenario
    overrides (``sim__dt=0.05``, ``robots__0__count=4``).
    """
    return SwarmSearchParallelEnv(scenario, max_cycles=max_cycles, render_mode=render_mode, substeps=substeps,
                                  seed=seed, max_turn_rate=max_turn_rate, reward_credit=reward_credit,
                                  area_reward=area_reward, find_reward=find_reward, time_cost=time_cost,
                                  infos=infos, state_scale=state_scale, patch=patch, tail=tail,
                                  render_size=render_size, backend=backend, intruder_reward=intruder_reward,
                                  **overrides)


def env(scenario: Scenario | str | os.PathLike = "fig6-lorenz-walls", *,
        max_cycles: int | None = None, render_mode: Literal["human", "rgb_array"] | None = None,
        substeps: int = 1, seed: int | None = None, max_turn_rate: float = 1.0,
        reward_credit: Literal["team", "own"] = "team", area_reward: float = 1.0,
        find_reward: float = 10.0, time_cost: float = 0.0,
        infos: Literal["full", "final", "none"] = "full", state_scale: float = 10.0,
        patch: int = 5, tail: int = 50, render_size: int = 480, backend: str | None = None,
        intruder_reward: IntruderRewardSpec | dict | None = None, **overrides: Any) -> "AECEnv":
    """The AEC env of a scenario: ``parallel_to_aec`` of :func:`parallel_env` (order-enforcing wrapped),
    with the same arguments."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(scenario, max_cycles=max_cycles, render_mode=render_mode, substeps=substeps,
                                        seed=seed, max_turn_rate=max_turn_rate, reward_credit=reward_credit,
                                        area_reward=area_reward, find_reward=find_reward, time_cost=time_cost,
                                        infos=infos, state_scale=state_scale, patch=patch, tail=tail,
                                        render_size=render_size, backend=backend,
                                        intruder_reward=intruder_reward, **overrides))
