"""Multi-agent PPO (MAPPO: shared actor, centralised critic) with TorchRL, through ``swarmsearch.rl.to_torchrl``.

    python docs/examples/learn_torchrl.py --envs 16 --iterations 10

The env has batch size ``(E,)`` and one agent group ``"agents"`` (TorchRL's multi-agent layout, as in
its VMAS wrapper and BenchMARL); the episode ends are per sub-env and are expanded to the group for the
loss, as in TorchRL's multi-agent PPO tutorial. Needs ``pip install "swarmsearch[rl]"``.
"""

from __future__ import annotations

import argparse

import swarmsearch as ss


def train(scenario: str = "open-square", n_envs: int = 16, iterations: int = 10, episode: int = 50, seed: int = 0,
          **env_kwargs) -> dict:
    """Train for ``iterations`` batches of one episode per sub-env; returns the per-batch mean episode
    reward of an agent (``returns``) and mean speed scale (``speeds``)."""
    import torch
    from tensordict.nn import TensorDictModule
    from tensordict.nn.distributions import NormalParamExtractor
    from torchrl.data import LazyTensorStorage, ReplayBuffer
    from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
    from torchrl.envs import RewardSum, TransformedEnv
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    try:
        from torchrl.collectors import Collector
    except ImportError:  # torchrl < 0.11
        from torchrl.collectors import SyncDataCollector as Collector

    from swarmsearch.rl import to_torchrl

    torch.manual_seed(seed)
    torch.set_num_threads(1)
    base = to_torchrl(ss.vector_env(scenario, n_envs, seed=seed, max_cycles=episode, **env_kwargs))
    env = TransformedEnv(base, RewardSum(in_keys=[base.reward_key], out_keys=[("agents", "episode_reward")]))
    N, D = base.n_agents, env.observation_spec["agents", "observation"].shape[-1]
    box = env.full_action_spec_unbatched[env.action_key].space
    actor_net = torch.nn.Sequential(
        MultiAgentMLP(n_agent_inputs=D, n_agent_outputs=4, n_agents=N, centralised=False, share_params=True,
                      depth=2, num_cells=64, activation_class=torch.nn.Tanh),
        NormalParamExtractor())
    policy = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=[("agents", "observation")],
                         out_keys=[("agents", "loc"), ("agents", "scale")]),
        spec=env.action_spec_unbatched, in_keys=[("agents", "loc"), ("agents", "scale")],
        out_keys=[env.action_key], distribution_class=TanhNormal,
        distribution_kwargs={"low": box.low, "high": box.high}, return_log_prob=True)
    critic = TensorDictModule(
        MultiAgentMLP(n_agent_inputs=D, n_agent_outputs=1, n_agents=N, centralised=True, share_params=True,
                      depth=2, num_cells=64, activation_class=torch.nn.Tanh),
        in_keys=[("agents", "observation")], out_keys=[("agents", "state_value")])
    frames = n_envs * episode  # one episode of every sub-env per batch
    collector = Collector(env, policy, frames_per_batch=frames, total_frames=iterations * frames)
    buffer = ReplayBuffer(storage=LazyTensorStorage(frames), sampler=SamplerWithoutReplacement(), batch_size=200)
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, clip_epsilon=0.2, entropy_coeff=1e-3,
                       normalize_advantage=False)
    loss.set_keys(reward=env.reward_key, action=env.action_key, value=("agents", "state_value"),
                  done=("agents", "done"), terminated=("agents", "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.9)
    optim = torch.optim.Adam(loss.parameters(), 3e-3)
    returns, speeds, ends = [], [], []
    for batch in collector:
        shape = batch.get_item_shape(("next", env.reward_key))
        for key in ("done", "terminated"):  # the team's episode end, for every agent of the group
            batch.set(("next", "agents", key), batch.get(("next", key)).unsqueeze(-1).expand(shape))
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)
        buffer.extend(batch.reshape(-1))
        for _ in range(4 * frames // 200):
            terms = loss(buffer.sample())
            (terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]).backward()
            optim.step()
            optim.zero_grad()
        collector.update_policy_weights_()
        done = batch.get(("next", "agents", "done"))
        ends.append(int(done.sum()))
        returns.append(batch.get(("next", "agents", "episode_reward"))[done].mean().item())
        speeds.append(batch.get(("agents", "action"))[..., 0].mean().item())
    collector.shutdown()
    return {"returns": returns, "speeds": speeds, "ends": ends, "policy": policy}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="open-square")
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--iterations", type=int, default=10)
    args = parser.parse_args()
    out = train(args.scenario, args.envs, args.iterations, substeps=10, sim__cell_size=0.1)
    for i, (r, s) in enumerate(zip(out["returns"], out["speeds"])):
        print(f"iteration {i}: mean episode reward per agent {r:.2f} m², mean speed scale {s:.2f}")


if __name__ == "__main__":
    main()
