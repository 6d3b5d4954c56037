"""Train intruders against the chaotic patrol with Stable-Baselines3, through ``to_sb3(venv, group="intruders")``.

    python docs/examples/learn_intruder_sb3.py --envs 16 --timesteps 65536 --dwell 5

The scenario's ``[[intruders]]`` become one ``strategy = "agent"`` entry; the robots keep their own planner
(the fixed patrol), the E·K intruders are the SB3 agents of one ``VecEnv`` sharing a policy. An intruder
earns +1 when it stays ``dwell`` seconds at a point of interest unseen and −1 each time a robot
catches it there. Needs ``pip install "swarmsearch[rl]"``.
"""

from __future__ import annotations

import argparse

import numpy as np

import swarmsearch as ss


def with_intruder_agents(scenario="patrol-yard", count: int = 1, dwell: float = 5.0, view_radius: float = 5.0,
                         speed: float = 1.0) -> ss.Scenario:
    """The scenario with its ``[[intruders]]`` replaced by ``count`` intruder agents."""
    from swarmsearch.config.scenario import load_scenario_dict
    from swarmsearch.environment.parallel import resolve_scenario

    d = resolve_scenario(scenario).to_dict()
    d["intruders"] = [{"strategy": "agent", "count": count, "dwell": dwell, "view_radius": view_radius,
                       "speed": speed}]
    return load_scenario_dict(d)


def train(scenario, n_envs: int = 16, timesteps: int = 65_536, seed: int = 0, **env_kwargs):
    """A PPO model of the intruders trained for ``timesteps`` agent-steps; returns ``(model, vec_env)``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from swarmsearch.rl import to_sb3

    torch.set_num_threads(1)
    venv = ss.vector_env(scenario, n_envs, seed=seed, **env_kwargs)
    env = VecMonitor(to_sb3(venv, group="intruders"))
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=256, n_epochs=4, learning_rate=1e-3, seed=seed,
                device="cpu")
    model.learn(timesteps)
    return model, env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="patrol-yard")
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--timesteps", type=int, default=65_536, help="agent-steps (E·K per env step)")
    parser.add_argument("--dwell", type=float, default=5.0, help="seconds at a point that win")
    parser.add_argument("--save", help="write the model here (.zip)")
    args = parser.parse_args()
    scenario = with_intruder_agents(args.scenario, dwell=args.dwell)
    model, env = train(scenario, args.envs, args.timesteps, max_cycles=300, substeps=10)
    returns = [ep["r"] for ep in model.ep_info_buffer]
    print(f"{model.num_timesteps} agent-steps: mean return of the last {len(returns)} episodes "
          f"{np.mean(returns):.2f} (+1 a win, -1 a capture)")
    if args.save:
        model.save(args.save)


if __name__ == "__main__":
    main()
