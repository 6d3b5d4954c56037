"""Stable-Baselines3: the vector env as one ``VecEnv`` of E·N agents that share a policy.

Agent ``k = e * N + n`` of the ``VecEnv`` is robot ``n`` of sub-env ``e``. Observations ``(E·N, D)``
float32 and actions ``(E·N, 2)`` are the vector env's ``(E, N, D)`` and ``(E, N, 2)`` arrays reshaped
(no copy, no per-agent loop); rewards ``(E·N,)`` are its ``(E, N)`` rewards (the team reward repeated
per robot, or each robot's own with ``reward_credit="own"``); an agent is done when its sub-env is.
A finished sub-env restarts in the same step (the vector env's ``SAME_STEP`` autoreset, which is
SB3's convention): its agents' infos carry ``terminal_observation`` and ``TimeLimit.truncated``, every
other info is an empty dict. Wrap it in SB3's ``VecMonitor`` for episode statistics.

Seeding: ``seed(s)`` (which SB3 calls for ``PPO(..., seed=s)``) makes the next ``reset()`` restart the
vector env at root ``s`` (sub-env ``e`` at ``s + e``, see :mod:`swarmsearch.environment.seeding`);
a ``reset()`` without it starts every sub-env's next episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ..errors import SwarmsearchError

__all__ = ["SB3VecEnv", "need_autoreset"]


def need_autoreset(venv) -> None:
    """Refuse a vector env that does not reset its finished sub-envs itself (SB3's convention)."""
    if not getattr(venv, "autoreset", False):
        raise SwarmsearchError("to_sb3 needs a vector env that resets finished sub-envs itself "
                               "(vector_env(..., autoreset=True), the default)")


class SB3VecEnv(VecEnv):
    """A Stable-Baselines3 ``VecEnv`` over a :class:`~swarmsearch.environment.vector.SwarmSearchVectorEnv`.

    Args:
        venv: the vector env (with its default ``SAME_STEP`` autoreset).

    Attributes:
        venv: the vector env; num_envs: E·N; n_sub_envs: E; n_agents: N.
    """

    def __init__(self, venv):
        need_autoreset(venv)
        self.n_agents = int(venv.n_agents)
        self._open(venv, self.n_agents, venv.agent_observation_space, venv.agent_action_space)

    def _open(self, venv, per_env: int, observation_space, action_space) -> None:
        """Set up the ``VecEnv`` of the ``per_env`` agents of each sub-env of ``venv``, with their spaces."""
        self.venv = venv
        self.n_sub_envs = int(venv.num_envs)
        self.render_mode = None
        VecEnv.__init__(self, self.n_sub_envs * per_env, observation_space, action_space)
        self._actions: np.ndarray | None = None
        self._dim = int(observation_space.shape[0])

    def _reset_venv(self):
        """Reset the vector env at the seed and options SB3 set (then forgotten); returns its ``reset()``."""
        out = self.venv.reset(seed=self._seeds[0], options=self._options[0] or None)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return out

    def _taken(self, per_env: int, meaning: str) -> np.ndarray:
        """The actions of the last ``step_async`` as ``(E, per_env, 2)``; ``meaning`` says what they are in
        the error a wrong size raises."""
        E = self.n_sub_envs
        actions = np.asarray(self._actions)
        if actions.size != E * per_env * 2:
            raise SwarmsearchError(f"actions must hold {E * per_env} x 2 numbers ({meaning}), got shape "
                                   f"{actions.shape}")
        return actions.reshape(E, per_env, 2)

    # ------------------------------------------------------------------ the VecEnv protocol
    def reset(self) -> np.ndarray:
        """Reset every sub-env: ``(E·N, D)`` observations."""
        obs, _ = self._reset_venv()
        return obs.reshape(self.num_envs, self._dim)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        """``(obs (E·N, D), rewards (E·N,) float32, dones (E·N,) bool, infos)``."""
        E, N = self.n_sub_envs, self.n_agents
        actions = self._taken(N, "sub-envs x robots, then speed scale and turn")
        obs, rewards, terminated, truncated, infos = self.venv.step(actions)
        done = terminated | truncated
        dones = np.repeat(done, N)
        out_infos: list[dict[str, Any]] = [{} for _ in range(E * N)]
        if done.any():
            final = infos["final_obs"]
            for e in np.flatnonzero(done):
                cut = bool(truncated[e] and not terminated[e])
                for n in range(N):
                    out_infos[e * N + n] = {"terminal_observation": final[e, n], "TimeLimit.truncated": cut}
        return (obs.reshape(E * N, self._dim), rewards.reshape(E * N).astype(np.float32), dones, out_infos)

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """The vector env's attribute, once per agent asked for (every agent sees the same env)."""
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """Call a method of the vector env once, the result repeated per agent asked for."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [None for _ in range(self.num_envs)]
