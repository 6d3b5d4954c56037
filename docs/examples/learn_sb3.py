"""Train one PPO policy shared by every robot with Stable-Baselines3, through ``swarmsearch.rl.to_sb3``.

    python docs/examples/learn_sb3.py --envs 16 --timesteps 32768 --save ppo_open_square.zip

E sub-envs of the scenario x N robots are E·N SB3 agents of one ``VecEnv``; ``VecMonitor`` records each
agent's episode return (with the default team reward: the team's return, repeated per robot).
Needs ``pip install "swarmsearch[rl]"``.
"""

from __future__ import annotations

import argparse

import numpy as np

import swarmsearch as ss


def train(scenario: str = "open-square", n_envs: int = 16, timesteps: int = 32_768, seed: int = 0,
          **env_kwargs):
    """A PPO model trained for ``timesteps`` agent-steps; returns ``(model, vec_env)``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from swarmsearch.rl import to_sb3

    torch.set_num_threads(1)
    venv = ss.vector_env(scenario, n_envs, seed=seed, **env_kwargs)
    env = VecMonitor(to_sb3(venv))
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=512, n_epochs=4, learning_rate=3e-3, seed=seed,
                device="cpu")
    model.learn(timesteps)
    return model, env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="open-square")
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--timesteps", type=int, default=32_768, help="agent-steps (E·N per env step)")
    parser.add_argument("--save", help="write the model here (.zip)")
    args = parser.parse_args()
    model, env = train(args.scenario, args.envs, args.timesteps, max_cycles=50, substeps=10, sim__cell_size=0.1)
    returns = [ep["r"] for ep in model.ep_info_buffer]
    speed = model.predict(env.reset(), deterministic=True)[0][:, 0].mean()
    print(f"{model.num_timesteps} agent-steps: mean return of the last {len(returns)} episodes "
          f"{np.mean(returns):.2f} m², mean speed scale {speed:.2f}")
    if args.save:
        model.save(args.save)


if __name__ == "__main__":
    main()
