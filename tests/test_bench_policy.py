"""Policies in the bench: ``policy:FILE.py:CALLABLE`` and ``policy:module:CALLABLE`` evaluated on the vector
env's observations, measured like every planner; command line and suite files only."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from swarmsearch.bench import build_jobs, run_job
from swarmsearch.bench.jobs import Job, measure
from swarmsearch.cli import main
from swarmsearch.config.scenario import load_scenario, load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.sim.simulator import Simulator

POLICIES = '''
import numpy as np

CALLS = []

def neutral(obs):
    CALLS.append(obs.shape)
    a = np.zeros(obs.shape[:2] + (2,))
    a[..., 0] = 1.0
    return a

def parked(obs):
    return np.zeros(obs.shape[:2] + (2,))

def half_speed(obs):
    a = np.zeros(obs.shape[:2] + (2,))
    a[..., 0] = 0.5
    return a

def wrong_shape(obs):
    return np.zeros((3,))

not_callable = 3
'''


@pytest.fixture
def policies(tmp_path):
    path = tmp_path / "my_policies.py"
    path.write_text(POLICIES)
    return path


def test_a_neutral_policy_is_the_chaotic_robot_bit_for_bit(policies):
    scenario = load_scenario("fig10c-lorenz-target")
    job = Job("", scenario, f"policy:{policies}:neutral", None, 0, 20.0)
    row = run_job(job)
    assert row["status"] == "ok", row["error"]
    sim = Simulator(job.variant(), n_envs=1, seed=job.seed)
    ref = measure(sim, int(round(20.0 / scenario.sim.dt)))
    assert row["curve"] == ref["curve"] and row["path_length"] == ref["path_length"]
    assert row["targets_found"] == ref["targets_found"]
    assert row["entropy_rate"] == ref["entropy_rate"]


def test_what_a_policy_does_shows_in_the_metrics(policies):
    scenario = load_scenario("fig10c-lorenz-target")
    # 15 s: before the robot finds the target (18.9 s), so that no search step bends its path
    rows = {name: run_job(Job("", scenario, f"policy:{policies}:{name}", None, 0, 15.0))
            for name in ("neutral", "parked", "half_speed")}
    assert all(r["status"] == "ok" for r in rows.values()), [r["error"] for r in rows.values()]
    assert rows["parked"]["path_length"] == 0.0 and rows["parked"]["curve"][-1] == rows["parked"]["curve"][0]
    assert rows["neutral"]["path_length"] == pytest.approx(15.0, rel=1e-9)    # 1 m/s for 15 s
    assert rows["half_speed"]["path_length"] == pytest.approx(7.5, rel=1e-9)  # the speed scale acts
    assert rows["parked"]["coverage"] < rows["half_speed"]["coverage"]


def test_bench_runs_policies_from_the_command_line_and_from_suites(policies, tmp_path):
    out = tmp_path / "b"
    code = main(["bench", "fig10c-lorenz-target", "--planners",
                 f"policy:{policies}:half_speed,policy:swarmsearch.bench.policy:chaotic,lorenz",
                 "--seeds", "1", "--duration", "5", "--executor", "serial", "--no-plots", "--quiet",
                 "--out", str(out)])
    assert code == 0
    rows = list(csv.DictReader(open(out / "results.csv")))
    assert {r["planner"] for r in rows} == {f"policy:{policies}:half_speed",
                                            "policy:swarmsearch.bench.policy:chaotic", "lorenz"}
    assert all(r["status"] == "ok" for r in rows)
    assert "policy:swarmsearch.bench.policy:chaotic" in (out / "report.md").read_text()
    suite = tmp_path / "s.toml"  # a suite names its policy file relative to itself
    suite.write_text('name = "pol"\nscenarios = ["fig10c-lorenz-target"]\n'
                     'planners = ["policy:my_policies.py:neutral"]\nseeds = 1\nduration = 2.0\n')
    jobs, _ = build_jobs([str(suite)], allow_code=True)  # a suite runs code only when opted in (bench --allow-code)
    assert jobs[0].planner == f"policy:{tmp_path / 'my_policies.py'}:neutral"


@pytest.mark.parametrize("spec,message", [
    ("policy:nowhere.py:act", "no such file nowhere.py"),
    ("policy:{p}:missing", "has no callable 'missing'"),
    ("policy:{p}:not_callable", "has no callable 'not_callable'"),
    ("policy:no_such_module_xyz:act", "cannot import module 'no_such_module_xyz'"),
    ("policy:{p}", "expected policy:FILE.py:CALLABLE"),
])
def test_a_bad_policy_is_a_one_line_error_before_anything_runs(policies, tmp_path, capsys, spec, message):
    code = main(["bench", "fig10c-lorenz-target", "--planners", spec.format(p=policies), "--seeds", "1",
                 "--duration", "1", "--executor", "serial", "--quiet", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "o" / "results.csv").exists()


def test_a_policy_returning_bad_actions_fails_its_row(policies):
    row = run_job(Job("", load_scenario("fig10c-lorenz-target"), f"policy:{policies}:wrong_shape", None, 0, 1.0))
    assert row["status"] == "failed" and "actions must have shape (1, 1, 2)" in row["error"]


def test_scenario_files_cannot_name_a_policy():
    with pytest.raises(ScenarioError, match="unknown oscillator 'policy:x.py:act'"):
        load_scenario_dict({"name": "x", "arena": {"boundary": [[0, 0], [5, 0], [5, 5], [0, 5]]},
                            "robots": [{"count": 1, "oscillator": "policy:x.py:act"}]})


def test_a_saved_sb3_model_is_a_policy_with_one_shared_network(tmp_path):
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import PPO

    from swarmsearch.bench.policy import load_policy
    from swarmsearch.environment.vector import vector_env

    venv = vector_env("open-square", 2, seed=0)

    class OneRobot(gym.Env):  # the spaces of one robot: what an SB3 model of the vector env sees
        observation_space, action_space = venv.agent_observation_space, venv.agent_action_space

        def reset(self, seed=None, options=None):
            return self.observation_space.sample(), {}

        def step(self, action):
            return self.observation_space.sample(), 0.0, False, False, {}

    model = PPO("MlpPolicy", OneRobot(), n_steps=64, batch_size=32, seed=0, device="cpu")
    path = tmp_path / "ppo.zip"
    model.save(path)
    act = load_policy(f"policy:{path}:PPO")
    obs, _ = venv.reset()
    actions = act(obs)
    assert actions.shape == (2, venv.n_agents, 2)
    ref, _ = model.predict(obs.reshape(-1, obs.shape[-1]), deterministic=True)
    assert np.array_equal(actions.reshape(-1, 2), ref)
    row = run_job(Job("", load_scenario("open-square"), f"policy:{path}:PPO", None, 0, 2.0))
    assert row["status"] == "ok", row["error"]
    with pytest.raises(Exception, match="names its algorithm"):
        load_policy(f"policy:{path}:act")
