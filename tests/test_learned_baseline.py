"""The committed learned baseline (docs/learned-baseline.md) against its committed files: the saved PPO
model loads and runs as a bench planner, and one seed of its bench row, rerun for its first 50 s, gives the
committed coverage curve."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.bench.jobs import run_job
from swarmsearch.bench.policy import load_policy
from swarmsearch.bench.suite import build_jobs

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results" / "learned"
POLICY = "policy:docs/results/learned/ppo.zip:PPO"


@pytest.fixture
def sb3():
    """The model's library (and torch), imported by the tests that load the model, not at collection
    (it takes seconds, in every worker that collects this file)."""
    return pytest.importorskip("stable_baselines3")


def test_the_committed_model_acts_on_the_vector_env_and_modulates_the_robots(sb3, monkeypatch):
    import swarmsearch as ss

    monkeypatch.chdir(ROOT)
    act = load_policy(POLICY)
    meta = json.loads((RESULTS / "train.json").read_text())
    venv = ss.vector_env("open-square", 3, seed=5, **meta["env_kwargs"])
    obs = venv.reset()[0]
    actions = act(obs)
    assert actions.shape == (3, 4, 2) and np.isfinite(actions).all()
    assert (actions[..., 0] >= 0).all() and (actions[..., 0] <= 1).all()
    assert (np.abs(actions[..., 1]) <= 1).all()
    # a trained policy, not the neutral (1, 0) it started from
    assert np.abs(actions - np.array([1.0, 0.0])).max() > 0.05


def _committed_rows() -> list[dict]:
    return json.loads((RESULTS / "bench" / "results.json").read_text())["runs"]


def test_one_seed_of_the_committed_report_reruns_to_the_committed_curve(sb3, monkeypatch):
    """Seed 0 of the learned row rerun for its first 50 s (1,000 policy steps; the whole 1000 s run
    takes 40-90 s): the coverage curve is the committed one, point for point."""
    monkeypatch.chdir(ROOT)  # the report names the model relative to the repository root
    rows = [r for r in _committed_rows() if r["status"] == "ok"]
    planners = {r["planner"] for r in rows}
    assert POLICY in planners and {"billiard", "random_walk", "lorenz-search"} <= planners
    row = next(r for r in rows if r["planner"] == POLICY and r["seed"] == 0)
    jobs, _ = build_jobs(["learned"], planners=[POLICY])
    job = next(j for j in jobs if j.seed_index == 0)
    assert job.seed == row["seed_value"] and job.variant().hash == row["scenario_hash"]
    new = run_job(dataclasses.replace(job, duration=50.0))
    assert new["status"] == "ok", new["error"]
    t_new, c_new = np.array(new["curve_t"]), np.array(new["curve"])
    t_old, c_old = np.array(row["curve_t"]), np.array(row["curve"])
    early = t_old <= 50.0 + 1e-9
    assert early.sum() == 11 and c_old[early][-1] > 0.15  # 0, 5, ..., 50 s; the robots have moved
    idx = [int(np.argmin(np.abs(t_new - t))) for t in t_old[early]]
    assert np.allclose(t_new[idx], t_old[early])
    # the run is deterministic; a different torch build could round the network otherwise, and the
    # chaotic run would then drift: regenerate the report (the commands are in the docs page)
    assert np.array_equal(c_new[idx], c_old[early])


def test_the_report_page_quotes_the_committed_numbers():
    page = (ROOT / "docs" / "learned-baseline.md").read_text()
    report = (RESULTS / "bench" / "report.md").read_text()
    table = [line for line in report.splitlines() if line.startswith(f"| {POLICY} ")]
    assert table, "the learned row is missing from the committed report"
    cells = [c.strip() for c in table[0].split("|")]  # "", planner, robots, coverage, t50, t90, ...
    for name, cell in (("coverage", cells[3]), ("t50", cells[4])):
        assert cell in page, f"docs/learned-baseline.md does not quote the report's {name} {cell!r}"
