"""Adapters of the batched vector env (:func:`swarmsearch.vector_env`) to RL clients.

- :func:`to_sb3`: a Stable-Baselines3 ``VecEnv`` of E·N agents sharing one policy (or, with
  ``group="intruders"``, of the E·K intruder agents against the robots' chaotic patrol);
- :func:`to_torchrl`: a TorchRL ``EnvBase`` with batch size ``(E,)`` and one agent group ``"agents"``.

Each imports its client only when called (``pip install "swarmsearch[rl]"``): ``import
swarmsearch.rl`` imports neither torch nor the clients.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import SwarmsearchError

if TYPE_CHECKING:  # pragma: no cover
    from ..environment.vector import SwarmSearchVectorEnv
    from .sb3_intruders import SB3IntruderVecEnv
    from .sb3_vec import SB3VecEnv
    from .torchrl_env import TorchRLEnv

__all__ = ["to_sb3", "to_torchrl"]


def _require(module: str, package: str) -> None:
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        raise SwarmsearchError(f"{package} is not installed: pip install \"swarmsearch[rl]\"") from None


def to_sb3(venv: "SwarmSearchVectorEnv", group: str = "robots") -> "SB3VecEnv | SB3IntruderVecEnv":
    """The vector env as a Stable-Baselines3 ``VecEnv``.

    Args:
        venv: the vector env.
        group: ``"robots"``: ``E * N`` agents, one policy for all robots
            (:class:`swarmsearch.rl.sb3_vec.SB3VecEnv`); ``"intruders"``: the ``E * K`` intruder agents,
            the robots on their chaotic planner (:class:`swarmsearch.rl.sb3_intruders.SB3IntruderVecEnv`).
    """
    if group not in ("robots", "intruders"):
        raise SwarmsearchError(f"to_sb3: group must be 'robots' or 'intruders', got {group!r}")
    _require("stable_baselines3", "stable-baselines3")
    if group == "intruders":
        from .sb3_intruders import SB3IntruderVecEnv

        return SB3IntruderVecEnv(venv)
    from .sb3_vec import SB3VecEnv

    return SB3VecEnv(venv)


def to_torchrl(venv: "SwarmSearchVectorEnv", device: str = "cpu") -> "TorchRLEnv":
    """The vector env as a TorchRL ``EnvBase``: batch size ``(E,)``, one group ``"agents"`` of N robots.

    See :class:`swarmsearch.rl.torchrl_env.TorchRLEnv`.
    """
    _require("torchrl", "torchrl")
    from .torchrl_env import TorchRLEnv

    return TorchRLEnv(venv, device=device)
