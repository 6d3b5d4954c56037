"""The RL adapters: each maps the vector env exactly (observations, rewards, episode ends, final
observations, seeds) and a short real training run through it learns what the reward asks for.

The learning task: on the open square with 0.1 m cells the area a robot covers grows with its speed, so
a policy that starts near speed scale 0 (a Gaussian centred on 0, clipped to the box) must learn to
drive faster (the team reward, repeated per robot, pays every robot for the area of all).
"""

from __future__ import annotations

import importlib.util
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.errors import SwarmsearchError

LEARN = dict(max_cycles=50, substeps=10, sim__cell_size=0.1)
EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples"


def _example(name: str):
    """A training recipe of docs/learning.md (the scripts in docs/examples)."""
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _actions(rng, E, N):
    return rng.uniform([0, -1], [1, 1], size=(E, N, 2)).astype(np.float32)


def test_importing_the_adapters_imports_no_client():
    code = "import sys, swarmsearch.rl; print(sorted(m for m in ('torch', 'torchrl', 'stable_baselines3') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_a_missing_client_is_a_one_line_error_naming_the_extra():
    code = textwrap.dedent("""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("stable_baselines3", "torchrl"):
                    raise ModuleNotFoundError(f"No module named {name!r}")
                return None
        sys.meta_path.insert(0, Block())
        import swarmsearch as ss
        from swarmsearch.errors import SwarmsearchError
        from swarmsearch.rl import to_sb3, to_torchrl
        venv = ss.vector_env("open-square", 2, seed=0)
        for adapt in (to_sb3, to_torchrl):
            try:
                adapt(venv)
            except SwarmsearchError as e:
                print(e)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ['stable-baselines3 is not installed: pip install "swarmsearch[rl]"',
                                       'torchrl is not installed: pip install "swarmsearch[rl]"']


# ---------------------------------------------------------------------- Stable-Baselines3
def test_sb3_vec_env_is_the_vector_env_agent_by_agent():
    pytest.importorskip("stable_baselines3")
    from swarmsearch.rl import to_sb3

    E, N = 3, 4
    ref = ss.vector_env("open-square", E, seed=5, max_cycles=7)
    env = to_sb3(ss.vector_env("open-square", E, seed=99, max_cycles=7))
    assert env.num_envs == E * N
    assert env.observation_space == ref.agent_observation_space and env.action_space == ref.agent_action_space
    env.seed(5)  # the next reset restarts at root 5: sub-env e at 5 + e
    obs = env.reset()
    ref_obs, _ = ref.reset()
    assert obs.dtype == np.float32 and obs.tobytes() == ref_obs.reshape(E * N, -1).tobytes()
    rng = np.random.default_rng(0)
    ends = 0
    for step in range(16):
        a = _actions(rng, E, N)
        obs, rew, dones, infos = env.step(a.reshape(E * N, 2))
        r_obs, r_rew, term, trunc, r_infos = ref.step(a)
        assert obs.tobytes() == r_obs.reshape(E * N, -1).tobytes()
        assert rew.dtype == np.float32 and np.array_equal(rew, r_rew.reshape(-1).astype(np.float32))
        assert np.array_equal(dones, np.repeat(term | trunc, N))
        assert len(infos) == E * N
        for k, info in enumerate(infos):
            e, n = divmod(k, N)
            if dones[k]:
                ends += 1
                assert info["TimeLimit.truncated"] is True  # max_cycles, no targets here
                assert np.array_equal(info["terminal_observation"], r_infos["final_obs"][e, n])
            else:
                assert info == {}
    assert ends == 2 * E * N  # steps 7 and 14
    with pytest.raises(SwarmsearchError, match="autoreset"):
        to_sb3(ss.vector_env("open-square", 2, seed=0, autoreset=False))


def test_sb3_ppo_learns_to_drive_faster_through_the_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    model, env = _example("learn_sb3").train("open-square", n_envs=16, timesteps=32_768, seed=0, **LEARN)
    assert model.num_timesteps == 32_768  # 512 rollout steps of 64 robots
    probe = env.reset()
    untrained = PPO("MlpPolicy", env, seed=0, device="cpu")
    before = untrained.predict(probe, deterministic=True)[0][:, 0].mean()
    after = model.predict(probe, deterministic=True)[0][:, 0].mean()
    assert before < 0.1 and after > 0.5, (before, after)  # speed scale: from standing to driving
    returns = [ep["r"] for ep in model.ep_info_buffer]
    assert len(returns) == 100 and all(ep["l"] == 50 for ep in model.ep_info_buffer)
    # the last episodes pay more than the untrained policy earns in one
    obs, total = env.reset(), np.zeros(64)
    for _ in range(50):
        obs, rew, _, _ = env.step(untrained.predict(obs, deterministic=True)[0])
        total += rew
    assert np.mean(returns) > 2.0 * total.mean(), (np.mean(returns), total.mean())


# ---------------------------------------------------------------------- TorchRL
def test_torchrl_env_specs_and_rollout_match_the_vector_env():
    pytest.importorskip("torchrl")
    import torch
    from torchrl.envs.utils import check_env_specs

    from swarmsearch.rl import to_torchrl

    E, N = 3, 4
    env = to_torchrl(ss.vector_env("open-square", E, seed=0, max_cycles=6))
    check_env_specs(env)
    assert env.batch_size == torch.Size([E]) and env.group_map == {"agents": [f"robot_{i}" for i in range(N)]}
    assert env.action_key == ("agents", "action") and env.reward_key == ("agents", "reward")
    assert env.full_action_spec["agents", "action"].space.low[0, 0].tolist() == [0.0, -1.0]
    rng = np.random.default_rng(1)
    actions = [_actions(rng, E, N) for _ in range(13)]
    ref = ss.vector_env("open-square", E, seed=7, max_cycles=6)
    ref_obs, _ = ref.reset()
    env.set_seed(7)
    td = env.reset()
    assert td["agents", "observation"].numpy().tobytes() == ref_obs.tobytes()
    for k, a in enumerate(actions):
        td["agents", "action"] = torch.from_numpy(a)
        out, td = env.step_and_maybe_reset(td)
        r_obs, r_rew, term, trunc, infos = ref.step(a)
        done = term | trunc
        nxt = out["next"]
        assert np.array_equal(nxt["done"].numpy()[:, 0], done) and np.array_equal(nxt["truncated"].numpy()[:, 0], trunc)
        assert np.array_equal(nxt["agents", "reward"].numpy()[..., 0], r_rew.astype(np.float32))
        shown = np.where(done[:, None, None], infos["final_obs"], r_obs) if done.any() else r_obs
        assert nxt["agents", "observation"].numpy().tobytes() == shown.tobytes()  # the episode's last observation
        assert td["agents", "observation"].numpy().tobytes() == r_obs.tobytes()  # then the next episode's first
        assert done.all() == ((k + 1) % 6 == 0)
    with pytest.raises(SwarmsearchError, match="has not finished"):
        env.reset(env.reset().set("_reset", torch.tensor([[True], [False], [False]])))


def test_torchrl_mappo_learns_to_drive_faster_through_the_adapter():
    pytest.importorskip("torchrl")
    out = _example("learn_torchrl").train("open-square", n_envs=16, iterations=10, episode=50, seed=0,
                                          substeps=10, sim__cell_size=0.1)
    returns, speeds = out["returns"], out["speeds"]
    assert out["ends"] == [16 * 4] * 10  # every sub-env ends once per batch, at its 50th step
    assert speeds[-1] > speeds[0] + 0.1, speeds
    assert returns[-1] > 1.15 * returns[0], returns
