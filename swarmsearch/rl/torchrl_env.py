"""TorchRL: the vector env as an ``EnvBase`` with batch size ``(E,)`` and one agent group ``"agents"``.

The layout of TorchRL's multi-agent envs (its VMAS wrapper, BenchMARL, the multi-agent PPO tutorial):

- ``("agents", "observation")``: ``(E, N, D)`` float32; ``("agents", "action")``: ``(E, N, 2)``
  bounded by the action box ``[0, 1] x [-1, 1]``; ``("agents", "reward")``: ``(E, N, 1)`` float32
  (the team reward repeated per robot, or each robot's own with ``reward_credit="own"``);
- ``"done"``, ``"terminated"``, ``"truncated"``: ``(E, 1)`` bool, one per sub-env (the whole team ends
  together; expand them to the group for a per-agent loss, as the tutorial does).

Resets: TorchRL resets finished sub-envs itself (``"_reset"`` masks). The vector env already started
their next episode in the step that finished them (``SAME_STEP``), so the step's ``"next"`` holds the
last observation of the finished episode and a partial reset hands out the first observation of the
next one, which the vector env produced: no simulator work is done twice and the episode seeds are the
vector env's. A partial reset of a sub-env that has not finished is refused (truncate with the env's
``max_cycles`` rather than a ``StepCounter``).

Seeding: ``set_seed(s)`` makes the next full reset restart the vector env at root ``s``.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from ..errors import SwarmsearchError

__all__ = ["TorchRLEnv"]

GROUP = "agents"


class TorchRLEnv(EnvBase):
    """A TorchRL env over a :class:`~swarmsearch.environment.vector.SwarmSearchVectorEnv`.

    Args:
        venv: the vector env (with its default ``SAME_STEP`` autoreset).
        device: torch device of the tensors (the simulator runs on the CPU).

    Attributes:
        venv: the vector env; n_agents: N robots per sub-env; group_map: ``{"agents": [robot names]}``.
    """

    batch_locked = True

    def __init__(self, venv, device: str = "cpu"):
        if not getattr(venv, "autoreset", False):
            raise SwarmsearchError("to_torchrl needs a vector env that resets finished sub-envs itself "
                                   "(vector_env(..., autoreset=True), the default)")
        try:
            dev = torch.device(device)
            torch.empty(0, device=dev)  # an unknown or absent device fails here, not in the first step
        except (RuntimeError, TypeError, AssertionError) as exc:
            raise SwarmsearchError(f"to_torchrl: device {device!r} cannot be used ({' '.join(str(exc).split())[:200]})"
                                   ) from None
        E, N = int(venv.num_envs), int(venv.n_agents)
        super().__init__(device=device, batch_size=torch.Size([E]))
        self.venv = venv
        self.n_agents = N
        self.group_map = {GROUP: list(venv.possible_agents)}
        D = int(venv.agent_observation_space.shape[0])
        low = torch.as_tensor(venv.agent_action_space.low, device=self.device).expand(E, N, 2)
        high = torch.as_tensor(venv.agent_action_space.high, device=self.device).expand(E, N, 2)
        self.observation_spec = Composite(
            {GROUP: Composite({"observation": Unbounded((E, N, D), dtype=torch.float32, device=self.device)},
                              shape=(E, N))}, shape=(E,))
        self.action_spec = Composite(
            {GROUP: Composite({"action": Bounded(low.clone(), high.clone(), (E, N, 2), dtype=torch.float32,
                                                 device=self.device)}, shape=(E, N))}, shape=(E,))
        self.reward_spec = Composite(
            {GROUP: Composite({"reward": Unbounded((E, N, 1), dtype=torch.float32, device=self.device)},
                              shape=(E, N))}, shape=(E,))
        self.done_spec = Composite(
            {k: Categorical(2, (E, 1), dtype=torch.bool, device=self.device)
             for k in ("done", "terminated", "truncated")}, shape=(E,))
        self._seed: int | None = None
        self._next_obs: np.ndarray | None = None  # the vector env's observation after the last step
        self._finished = np.zeros(E, dtype=bool)  # sub-envs that finished at the last step
        self._started = False

    # ------------------------------------------------------------------ EnvBase
    def _obs_td(self, obs: np.ndarray) -> TensorDict:
        E, N = self.batch_size[0], self.n_agents
        return TensorDict({GROUP: TensorDict({"observation": torch.from_numpy(obs).to(self.device)},
                                             batch_size=(E, N))}, batch_size=(E,), device=self.device)

    def _done_td(self, td: TensorDict, terminated: np.ndarray, truncated: np.ndarray) -> TensorDict:
        term = torch.from_numpy(np.ascontiguousarray(terminated)).reshape(-1, 1).to(self.device)
        trunc = torch.from_numpy(np.ascontiguousarray(truncated)).reshape(-1, 1).to(self.device)
        td.set("terminated", term)
        td.set("truncated", trunc)
        td.set("done", term | trunc)
        return td

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        E = self.batch_size[0]
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(E).cpu().numpy()
        if mask is None or mask.all() and not self._finished.all() or not self._started:
            obs, _ = self.venv.reset(seed=self._seed)
            self._seed = None
            self._started = True
            self._finished[:] = False
        else:
            unfinished = mask & ~self._finished
            if unfinished.any():
                e = int(np.flatnonzero(unfinished)[0])
                raise SwarmsearchError(f"sub-env {e} has not finished: only finished sub-envs reset on their own "
                                       "(end episodes with the env's max_cycles)")
            obs = self._next_obs  # finished sub-envs: the first observation of their next episode
            self._finished &= ~mask
        zeros = np.zeros(E, dtype=bool)
        return self._done_td(self._obs_td(obs), zeros, zeros)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self._finished.any():
            raise SwarmsearchError("step() with finished sub-envs: reset them first (TorchRL's collectors do)")
        action = tensordict.get((GROUP, "action")).detach().cpu().numpy()
        obs, rewards, terminated, truncated, infos = self.venv.step(action)
        done = terminated | truncated
        self._next_obs = obs
        if done.any():
            self._finished = done.copy()
            shown = obs.copy()
            shown[done] = infos["final_obs"][done]  # the last observation of the finished episodes
        else:
            shown = obs
        td = self._obs_td(shown)
        td.get(GROUP).set("reward", torch.from_numpy(rewards.astype(np.float32)[..., None]).to(self.device))
        return self._done_td(td, terminated, truncated)

    def _set_seed(self, seed: int | None) -> None:
        self._seed = None if seed is None else int(seed)
