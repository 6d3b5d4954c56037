"""Target: Stable-Baselines3 rollout collection through ``swarmsearch.rl.to_sb3`` against the SuperSuit route.

The same agents on both routes: E sub-envs of a scenario × N robots = E·N SB3 agents sharing one policy.

- ``to_sb3``: ``to_sb3(ss.vector_env(scenario, E))`` — one batched simulator, arrays in and out;
- ``supersuit``: SuperSuit's documented route for PettingZoo + SB3,
  ``concat_vec_envs_v1(pettingzoo_env_to_vec_env_v1(ss.parallel_env(scenario)), E, num_cpus=0,
  base_class="stable_baselines3")`` — E ParallelEnvs stepped one after the other in this process
  (``num_cpus=0``; worker processes would only share the same two cores here), with ``infos="none"``
  so that it does not pay for the info entries ``to_sb3`` does not carry.

Two figures per route, best of ``--repeats`` blocks after a warm-up, the routes' blocks interleaved
(one of each per round):

- ``env_rate``: agent-steps/s of ``VecEnv.step`` with random actions drawn up front (the env alone);
- ``rollout_rate``: agent-steps/s of ``PPO.collect_rollouts`` (``MlpPolicy``, ``n_steps``) — policy
  forward passes, the rollout buffer and the env, i.e. what a PPO iteration spends collecting.

Usage: ``python benchmarks/perf_sb3.py [--scenario open-square] [--envs 64] [--steps 256]``; needs the
``rl`` extra and ``pip install supersuit`` (the route it is compared with). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from importlib import metadata

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import perf_common as pc  # noqa: E402

import swarmsearch as ss  # noqa: E402


def _ours(scenario: str, E: int, max_cycles: int):
    from swarmsearch.rl import to_sb3

    return to_sb3(ss.vector_env(scenario, E, seed=0, max_cycles=max_cycles))


def _supersuit(scenario: str, E: int, max_cycles: int):
    import supersuit

    env = ss.parallel_env(scenario, max_cycles=max_cycles, seed=0, infos="none")
    vec = supersuit.pettingzoo_env_to_vec_env_v1(env)
    return supersuit.concat_vec_envs_v1(vec, E, num_cpus=0, base_class="stable_baselines3")


def _env_block(vec, actions) -> float:
    """Agent-steps/s of one block of ``VecEnv.step`` with the given actions."""
    t0 = time.perf_counter()
    for a in actions:
        vec.step(a)
    return len(actions) * vec.num_envs / (time.perf_counter() - t0)


def _ppo(vec, n_steps: int):
    """A PPO model on ``vec`` set up for :func:`_rollout_block` (and warmed up)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList

    torch.set_num_threads(1)
    torch.manual_seed(0)  # (no seed= for PPO: SuperSuit's ConcatVecEnv has no seed())
    model = PPO("MlpPolicy", vec, n_steps=n_steps, batch_size=n_steps * vec.num_envs, device="cpu")
    model._setup_learn(total_timesteps=10**9, callback=None)
    callback = CallbackList([])
    callback.init_callback(model)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=min(n_steps, 20))
    return model, callback


def _rollout_block(model, callback, n_steps: int) -> float:
    """Agent-steps/s of one ``PPO.collect_rollouts`` of ``n_steps``."""
    t0 = time.perf_counter()
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=n_steps)
    return n_steps * model.env.num_envs / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="open-square")
    parser.add_argument("--envs", type=int, default=64, help="sub-envs E (the agents are E x N robots)")
    parser.add_argument("--steps", type=int, default=256, help="env steps per timed block (and PPO n_steps)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    max_cycles = 1000  # longer than a block: resets are rare on both routes, as in training
    routes = {"to_sb3": _ours, "supersuit": _supersuit}
    out: dict = {"scenario": args.scenario, "envs": args.envs, "steps": args.steps, "repeats": args.repeats,
                 "machine": pc.machine(),
                 "versions": {p: metadata.version(p) for p in ("stable-baselines3", "supersuit", "torch")}}
    envs = {name: make(args.scenario, args.envs, max_cycles) for name, make in routes.items()}
    models = {name: _ppo(make(args.scenario, args.envs, max_cycles), args.steps) for name, make in routes.items()}
    rng = np.random.default_rng(0)
    actions = rng.uniform([0, -1], [1, 1], size=(args.steps, next(iter(envs.values())).num_envs, 2)).astype(np.float32)
    for vec in envs.values():
        vec.reset()
        for a in actions[:20]:  # warm-up
            vec.step(a)
    best = {name: {"env_rate": 0.0, "rollout_rate": 0.0} for name in routes}
    for _ in range(args.repeats):  # interleaved: one block of each route per round, so load hits both alike
        for name in routes:
            best[name]["env_rate"] = max(best[name]["env_rate"], _env_block(envs[name], actions))
            best[name]["rollout_rate"] = max(best[name]["rollout_rate"], _rollout_block(*models[name], args.steps))
    for name in routes:
        out[name] = {"agents": envs[name].num_envs, **best[name]}
    for key in ("env_rate", "rollout_rate"):
        out[f"{key}_ratio"] = out["to_sb3"][key] / out["supersuit"][key]
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
