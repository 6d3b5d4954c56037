"""Evaluate two simple policies through the PettingZoo parallel API and print the team's coverage.

    python docs/examples/evaluate_policy.py --scenario office --steps 2000 --seeds 5

``neutral`` always sends ``(1, 0)``: the pure chaotic robots. ``random`` draws each robot's
``(speed scale, turn)`` uniformly from its action box at every step.
"""

from __future__ import annotations

import argparse

import numpy as np

import swarmsearch as ss


def neutral_policy(env, obs, rng):
    return {agent: np.array([1.0, 0.0], dtype=np.float32) for agent in env.agents}


def random_policy(env, obs, rng):
    return {agent: rng.uniform(env.action_space(agent).low, env.action_space(agent).high).astype(np.float32)
            for agent in env.agents}


def evaluate(policy, scenario: str, steps: int, seeds: int) -> tuple[float, float, float]:
    """Mean final coverage, mean return and mean targets found over ``seeds`` episodes."""
    coverage, returns, found = [], [], []
    env = ss.parallel_env(scenario=scenario, max_cycles=steps)
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        obs, infos = env.reset(seed=seed)
        total = 0.0
        while env.agents:
            obs, rewards, terminations, truncations, infos = env.step(policy(env, obs, rng))
            total += next(iter(rewards.values()))
        last = next(iter(infos.values()))
        coverage.append(last["coverage"])
        returns.append(total)
        found.append(last["targets_found"])
    env.close()
    return float(np.mean(coverage)), float(np.mean(returns)), float(np.mean(found))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="office")
    parser.add_argument("--steps", type=int, default=2000, help="env steps per episode")
    parser.add_argument("--seeds", type=int, default=5, help="episodes per policy")
    args = parser.parse_args()
    print(f"{args.scenario}: {args.seeds} episodes of {args.steps} steps")
    print(f"{'policy':8} {'coverage':>9} {'return':>9} {'found':>6}")
    for name, policy in (("neutral", neutral_policy), ("random", random_policy)):
        cov, ret, found = evaluate(policy, args.scenario, args.steps, args.seeds)
        print(f"{name:8} {cov:8.1%} {ret:9.2f} {found:6.2f}")


if __name__ == "__main__":
    main()
