"""Train one PPO policy shared by the 4 robots of the open square, with a wall-clock budget.

    python benchmarks/train_ppo.py --budget 900 --out docs/results/learned

The policy *modulates* the chaotic robots: its action is ``(speed scale, turn)`` on top of the
oscillator's heading, so the neutral action ``(1, 0)`` is the scenario's own chaotic robot. The
network starts there: the action head's bias is ``(1, 0)`` and its weights are scaled down, so the
untrained policy's mean action is the chaotic robot (plus the Gaussian exploration noise).

Environment: ``ss.vector_env("open-square", E)`` through ``swarmsearch.rl.to_sb3`` (E sub-envs x
4 robots = 4E SB3 agents, one network), at ``dt = 0.05`` s and one simulator step per action — the
control rate at which ``swarmsearch bench`` runs a policy on the ``learned`` suite. Rewards:

- ``reward_credit="own"``: each robot is paid its own share of the newly covered cells (a cell a
  teammate already covered pays nothing), so a robot's advantage is about what *it* did, not the
  noise of three other robots; the robots' rewards add up to the team's covered area;
- ``area_reward=1`` (m²) and ``find_reward=10`` (the defaults: a found target is worth 10 m²; the
  open square has no targets, so that term is zero here);
- ``time_cost=0``: episodes end only by truncation at a fixed length, where a constant cost per step
  shifts every return alike and changes no choice; the coverage reward already pays for speed.

Writes to ``--out``: ``ppo.zip`` (the model), ``curve.csv`` (``agent_steps, env_steps, wall_s,
episodes, return_mean, return_std``: the mean per-robot return of the episodes that ended in each
rollout that ended episodes; the sub-envs start together, so every ``max_cycles`` env steps) and
``curve.png``. Needs ``pip install "swarmsearch[rl]"``.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

import swarmsearch as ss

ENV_KWARGS = dict(max_cycles=4000, reward_credit="own", area_reward=1.0, find_reward=10.0, time_cost=0.0,
                  sim__dt=0.05)
"""The training env: 200 s episodes at dt = 0.05 s, one simulator step per action."""


def make_model(env, seed: int, n_steps: int, lr: float):
    """PPO with an MLP policy whose untrained mean action is the neutral ``(1, 0)``."""
    import torch
    from stable_baselines3 import PPO

    n_agents = env.num_envs
    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=min(4096, n_steps * n_agents), n_epochs=5,
                learning_rate=lr, gamma=0.99, gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, seed=seed,
                policy_kwargs=dict(net_arch=[64, 64], log_std_init=-1.0), device="cpu", verbose=0)
    head = model.policy.action_net
    with torch.no_grad():
        head.weight.mul_(0.01)
        head.bias.copy_(torch.tensor([1.0, 0.0]))
    return model


def train(budget: float, out: Path, seed: int = 0, n_envs: int = 32, n_steps: int = 128,
          lr: float = 3e-4, max_steps: int = 50_000_000) -> dict:
    """Train until ``budget`` wall seconds (checked after each rollout) or ``max_steps`` agent-steps."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from swarmsearch.rl import to_sb3

    torch.set_num_threads(1)
    venv = ss.vector_env("open-square", n_envs, seed=seed, **ENV_KWARGS)
    env = VecMonitor(to_sb3(venv))
    model = make_model(env, seed, n_steps, lr)
    n_robots = venv.n_agents
    rows: list[dict] = []
    t0 = time.perf_counter()

    class Curve(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.returns: list[float] = []
            self.stop = False

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.returns.append(float(info["episode"]["r"]))
            return not self.stop

        def _on_rollout_end(self) -> None:
            wall = time.perf_counter() - t0
            r = np.array(self.returns)
            if len(r):
                rows.append({"agent_steps": self.num_timesteps, "env_steps": self.num_timesteps // n_robots,
                             "wall_s": round(wall, 1), "episodes": len(r),
                             "return_mean": round(float(r.mean()), 3), "return_std": round(float(r.std()), 3)})
            self.returns = []
            self.stop = wall > budget  # the next step ends learn()

    model.learn(max_steps, callback=Curve())
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "ppo.zip")
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    meta = {"seed": seed, "n_envs": n_envs, "n_steps": n_steps, "learning_rate": lr, "budget_s": budget,
            "wall_s": round(wall, 1), "agent_steps": int(model.num_timesteps),
            "env_kwargs": ENV_KWARGS, "scenario": "open-square"}
    (out / "train.json").write_text(json.dumps(meta, indent=2) + "\n")
    plot(out)
    return meta


def plot(out: Path) -> None:
    """``curve.png`` from ``curve.csv``: the mean per-robot episode return against env steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.genfromtxt(out / "curve.csv", delimiter=",", names=True)
    x, m, s = data["agent_steps"] / 1e6, data["return_mean"], data["return_std"]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(x, m, color="C0", label="PPO (shared policy)")
    ax.fill_between(x, m - s, m + s, color="C0", alpha=0.2, lw=0)
    ax.set_xlabel("agent-steps [million] (4 robots per env step)")
    ax.set_ylabel("return per robot per episode [m²]")
    ax.set_title("open square, 4 robots, 200 s episodes (own-cell credit)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=900.0, help="wall-clock seconds of training")
    parser.add_argument("--out", type=Path, default=Path("docs/results/learned"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=32)
    parser.add_argument("--n-steps", type=int, default=128, help="env steps per rollout")
    parser.add_argument("--lr", type=float, default=3e-4)
    parser.add_argument("--max-steps", type=int, default=50_000_000, help="agent-steps at most")
    parser.add_argument("--plot-only", action="store_true", help="redraw curve.png from curve.csv")
    args = parser.parse_args()
    if args.plot_only:
        plot(args.out)
        return
    meta = train(args.budget, args.out, args.seed, args.envs, args.n_steps, args.lr, args.max_steps)
    print(json.dumps(meta))


if __name__ == "__main__":
    main()
