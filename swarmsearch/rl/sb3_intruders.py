"""Stable-Baselines3: the intruder agents of the vector env as one ``VecEnv``, against a fixed patrol.

Agent ``k = e * K + j`` of the ``VecEnv`` is ``intruder_j`` of sub-env ``e``: observations ``(E·K, D_i)``
float32 and actions ``(E·K, 2)`` are the vector env's ``intruder_obs`` ``(E, K, D_i)`` and
``intruder_actions`` ``(E, K, 2)`` reshaped; rewards ``(E·K,)`` its ``intruder_rewards``. The robots are
not learners here: every step they get the neutral action ``(1, 0)``, which is the chaotic planner of
the scenario bit for bit (the fixed patrol the intruders learn to beat).

An agent is done when its intruder's episode ends (its win, or its sub-env's end); its info then carries
``terminal_observation`` and ``TimeLimit.truncated``. With ``count = 1`` (the natural setting) a win
ends the sub-env, so every SB3 episode is one intruder's episode. With ``count > 1`` a winner idles
(frozen observation, reward 0, not done) until its sub-env ends, and those steps run on into its next
episode in SB3's view. Seeding as :class:`~swarmsearch.rl.sb3_vec.SB3VecEnv`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import SwarmsearchError
from .sb3_vec import SB3VecEnv, need_autoreset

__all__ = ["SB3IntruderVecEnv"]


class SB3IntruderVecEnv(SB3VecEnv):
    """A Stable-Baselines3 ``VecEnv`` of the intruder agents of a
    :class:`~swarmsearch.environment.vector.SwarmSearchVectorEnv` (robots on their chaotic planner).

    Args:
        venv: the vector env (with its default ``SAME_STEP`` autoreset) of a scenario with intruder agents.

    Attributes:
        venv: the vector env; num_envs: E·K; n_sub_envs: E; n_intruders: K.
    """

    def __init__(self, venv):
        need_autoreset(venv)
        if getattr(venv, "intruders", None) is None:
            raise SwarmsearchError("to_sb3(group='intruders') needs a scenario with intruder agents "
                                   "([[intruders]] with strategy = 'agent')")
        self.n_intruders = int(venv.n_intruders)
        # the robots' set-up (SB3VecEnv's), over the intruders; close, attributes and methods are SB3VecEnv's
        self._open(venv, self.n_intruders, venv.intruder_observation_space, venv.intruder_action_space)
        self._robots = np.tile(np.array([1.0, 0.0], np.float32), (self.n_sub_envs, int(venv.n_agents), 1))

    # ------------------------------------------------------------------ the VecEnv protocol
    def reset(self) -> np.ndarray:
        """Reset every sub-env: ``(E·K, D_i)`` observations."""
        self._reset_venv()
        return self.venv.intruder_obs.reshape(self.num_envs, self._dim)

    def step_wait(self):
        """``(obs (E·K, D_i), rewards (E·K,) float32, dones (E·K,) bool, infos)``."""
        E, K = self.n_sub_envs, self.n_intruders
        actions = self._taken(K, "sub-envs x intruders, then vx and vy")
        venv = self.venv
        _, _, terminated, truncated, infos = venv.step(self._robots, actions)
        obs = venv.intruder_obs
        term, trunc = venv.intruder_terminated, venv.intruder_truncated
        ended = term | trunc
        out_infos: list[dict[str, Any]] = [{} for _ in range(E * K)]
        if ended.any():
            reset = terminated | truncated
            final = infos.get("final_intruder_obs")
            for e, j in zip(*np.nonzero(ended)):
                last = final[e, j] if reset[e] else obs[e, j]
                out_infos[e * K + j] = {"terminal_observation": last,
                                        "TimeLimit.truncated": bool(trunc[e, j] and not term[e, j])}
        return (obs.reshape(E * K, self._dim), venv.intruder_rewards.reshape(E * K).astype(np.float32),
                ended.reshape(E * K), out_infos)
