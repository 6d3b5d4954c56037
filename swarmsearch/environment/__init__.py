"""Layer 8 — environments: the PettingZoo adapter, observations and rendering."""

from .parallel import SwarmSearchParallelEnv, env, parallel_env, resolve_scenario

__all__ = ["SwarmSearchParallelEnv", "env", "parallel_env", "resolve_scenario"]
