"""The benchmark harness end to end: rows, report, figures, executors, resume, failures, metrics."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.bench import build_jobs, derive_seed, run_job, with_planner, with_robots
from swarmsearch.bench import metrics as mx
from swarmsearch.bench.jobs import COLUMNS, Job
from swarmsearch.cli import main
from swarmsearch.world.coverage import koopman
from swarmsearch.errors import SwarmsearchError
from swarmsearch.config.scenario import load_scenario
from swarmsearch.sim.simulator import Simulator

SCENARIO = """
name = "tiny"
description = "a 6 m square with one target"
[arena]
boundary = [[0, 0], [6, 0], [6, 6], [0, 6]]
obstacles = [[[2.5, 4.0], [3.5, 4.0], [3.5, 5.0], [2.5, 5.0]]]
[sim]
dt = {dt}
duration = 20.0
cell_size = 0.25
[[robots]]
count = 1
oscillator = "{osc}"
speed = 1.0
sensor_radius = 0.3
start = "random"
[[targets]]
position = [3.0, 2.0]
radius = 0.4
influence = 1.0
[search]
on_found = "release"
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench")
    (d / "tiny.toml").write_text(SCENARIO.format(dt=0.05, osc="random_walk"))
    (d / "coarse.toml").write_text(SCENARIO.format(dt=0.2, osc="random_walk").replace('"tiny"', '"coarse"'))
    (d / "small.toml").write_text('scenarios = ["tiny.toml"]\nplanners = ["random_walk", "lawnmower", "levy"]\n'
                                  'robots = [1, 2]\nseeds = 2\nduration = 20.0\n')
    return d


def read_rows(path: Path) -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


def strip_wall(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


@pytest.fixture(scope="module")
def serial_run(files, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rc = main(["bench", str(files / "small.toml"), "--executor", "serial", "--out", str(out), "--quiet"])
    assert rc == 0
    return out


def test_small_suite_end_to_end(serial_run):
    rows = read_rows(serial_run / "results.csv")
    assert list(rows[0]) == list(COLUMNS)
    assert len(rows) == 3 * 2 * 2
    assert len({(r["scenario"], r["planner"], r["robots"], r["seed"]) for r in rows}) == len(rows)
    area = 36.0 - 1.0
    for r in rows:
        assert r["status"] == "ok" and r["error"] == ""
        n = int(r["robots"])
        assert 0 < float(r["coverage"]) <= 1
        assert float(r["path_length"]) == pytest.approx(20.0 * n, rel=1e-6)   # v t per robot
        rate = n * 2 * 0.3 * 1.0
        assert float(r["koopman_t90"]) == pytest.approx(area * math.log(10) / rate, rel=1e-3)
        assert float(r["sweep_t90"]) == pytest.approx(0.9 * area / rate, rel=1e-3)
        assert float(r["redundancy"]) >= 1 and 0 <= float(r["uniformity"]) <= 1
        assert 0 <= int(r["targets_found"]) <= 1
    doc = json.loads((serial_run / "results.json").read_text())
    assert {"numpy", "shapely", "swarmsearch", "python"} <= set(doc["versions"])
    assert doc["scenarios"]["tiny"]["hash"]
    run = doc["runs"][0]
    c = np.asarray(run["curve"])
    assert len(c) == 201 and np.all(np.diff(c) >= 0) and run["curve_t"][-1] == pytest.approx(20.0)
    assert c[-1] == pytest.approx(run["coverage"])
    report = (serial_run / "report.md").read_text()
    assert "## tiny" in report and "lawnmower" in report and "Koopman t90" in report
    figs = sorted(p.name for p in (serial_run / "figures").iterdir())
    assert figs == ["tiny-by-team.png", "tiny-coverage.png", "tiny-visits.png"]
    assert all((serial_run / "figures" / f).stat().st_size > 5000 for f in figs)


def test_entropy_rate_is_low_for_sweeps_and_high_for_a_random_walk():
    """One robot, 150 s in the open square (about 190 coarse transitions; measured: lawnmower 0.25, billiard
    1.27, random walk 1.79 bits). The billiard's straight tracks cross the coarse grid at an angle: one
    cell ahead from the last move they are not predictable (the estimator's tests: tests/test_metrics_entropy.py)."""
    sc = load_scenario("open-square", sim__dt=0.05)
    h = {p: run_job(Job("", sc, p, 1, 0, 150.0))["entropy_rate"] for p in ("lawnmower", "billiard", "random_walk")}
    assert h["lawnmower"] < 0.4
    assert h["random_walk"] > 1.5 and h["random_walk"] > h["billiard"] + 0.3 and h["billiard"] > h["lawnmower"]


def test_executors_give_identical_rows(files, serial_run, tmp_path):
    from distributed import LocalCluster

    ref = strip_wall(read_rows(serial_run / "results.csv"))
    rc = main(["bench", str(files / "small.toml"), "--executor", "process", "--workers", "2",
               "--out", str(tmp_path / "p"), "--quiet"])
    assert rc == 0
    assert strip_wall(read_rows(tmp_path / "p" / "results.csv")) == ref
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        rc = main(["bench", str(files / "small.toml"), "--executor", "dask", "--scheduler",
                   cluster.scheduler_address, "--out", str(tmp_path / "d"), "--quiet"])
    assert rc == 0
    assert strip_wall(read_rows(tmp_path / "d" / "results.csv")) == ref


def test_ray_executor(files, serial_run, tmp_path, capsys):
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        rc = main(["bench", str(files / "small.toml"), "--executor", "ray", "--out", str(tmp_path), "--quiet"])
        assert rc == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "ray is not installed" in err[0]
        pytest.skip("ray is not installed")
    # a local Ray of 2 CPUs (tests/test_cluster_ray.py runs a cluster by address); 4 of the 12 jobs
    rc = main(["bench", str(files / "small.toml"), "--executor", "ray", "--workers", "2", "--max-jobs", "4",
               "--out", str(tmp_path), "--quiet", "--no-plots"])
    assert rc == 0
    assert strip_wall(read_rows(tmp_path / "results.csv")) == strip_wall(read_rows(serial_run / "results.csv"))[:4]


def test_killed_run_resumes_to_the_same_table(files, serial_run, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "swarmsearch", "bench", str(files / "small.toml"), "--executor", "serial",
           "--out", str(out), "--quiet", "--no-plots"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_text().count("\n") >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = journal.read_text().count("\n")
    assert 3 <= done < 12, "the run should have been killed part way"
    assert main(["bench", str(files / "small.toml"), "--executor", "serial", "--out", str(out), "--quiet"]) == 2
    rc = main(["bench", str(files / "small.toml"), "--executor", "serial", "--out", str(out), "--resume",
               "--quiet"])
    assert rc == 0
    lines = journal.read_text().splitlines()
    assert len(lines) == 12                               # nothing was run twice
    assert strip_wall(read_rows(out / "results.csv")) == strip_wall(read_rows(serial_run / "results.csv"))


def test_job_limit_then_resume(files, serial_run, tmp_path):
    args = ["bench", str(files / "small.toml"), "--executor", "serial", "--out", str(tmp_path), "--quiet",
            "--no-plots"]
    assert main(args + ["--max-jobs", "5"]) == 0
    assert len(read_rows(tmp_path / "results.csv")) == 5
    assert main(args + ["--resume"]) == 0
    assert main(args + ["--resume"]) == 0                 # nothing left: no duplicates
    assert strip_wall(read_rows(tmp_path / "results.csv")) == strip_wall(read_rows(serial_run / "results.csv"))
    assert main(args + ["--resume", "--duration", "10"]) == 2   # other settings are refused


ESCAPE = """name = "escape"
[arena]
boundary = [[0, 0], [6, 0], [6, 6], [0, 6]]
[sim]
dt = 0.05
duration = 100.0
cell_size = 0.25
[[robots]]
count = 1
oscillator = "hamilton"
state = [0.0, 0.0, 0.1531, 0.5714]   # above the escape energy 1/6: leaves the well near t = 97 s
speed = 1.0
sensor_radius = 0.3
start = "random"
"""


def test_a_step_size_that_blows_up_is_refused_before_any_job_runs(files, tmp_path, capsys):
    # dt = 0.2 s is fine for a random walk and blows up the Lorenz system under RK4
    rc = main(["bench", str(files / "coarse.toml"), "--planners", "random_walk,lorenz", "--seeds", "2",
               "--duration", "10", "--executor", "serial", "--out", str(tmp_path), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coarse.toml: sim.dt: 0.2 s is too large" in err[0] and "lorenz" in err[0]
    assert not (tmp_path / "results.csv").exists()


def test_failing_jobs_are_isolated_and_reported(files, tmp_path, capsys):
    """A Hénon–Heiles robot above the escape energy passes the step-size check (its first 20 s are
    bounded) and leaves the well later: its jobs fail in the workers, the others complete."""
    (files / "escape.toml").write_text(ESCAPE)
    rc = main(["bench", str(files / "tiny.toml"), str(files / "escape.toml"), "--seeds", "2", "--duration", "100",
               "--executor", "process", "--workers", "2", "--out", str(tmp_path), "--quiet"])
    assert rc == 1
    rows = read_rows(tmp_path / "results.csv")
    assert len(rows) == 4
    for r in rows:
        if r["scenario"] == "escape":
            assert r["status"] == "failed" and "non-finite" in r["error"] and r["coverage"] == ""
        else:
            assert r["status"] == "ok" and float(r["coverage"]) > 0
    assert "## Failed runs" in (tmp_path / "report.md").read_text()


@pytest.mark.parametrize("argv, text", [
    (["bench", "{d}/bad.toml"], "unknown key 'seed'"),
    (["bench", "{d}/tiny.toml", "--planners", "lorenzz"], "did you mean 'lorenz'"),
    (["bench", "{d}/tiny.toml", "--robots", "0"], "at least 1"),
    (["bench", "nonexistent-scenario"], "unknown scenario"),
    (["bench", "{d}/tiny.toml", "--executor", "mpi"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2(files, tmp_path, capsys, argv, text):
    (files / "bad.toml").write_text('scenarios = ["tiny.toml"]\nseed = 3\n')
    argv = [a.format(d=files) for a in argv] + ["--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0], err


def test_table_agrees_with_the_recorded_trajectory(files):
    jobs, _ = build_jobs([str(files / "tiny.toml")], planners=["lawnmower"], robots=[2], seeds=1, duration=20.0)
    job = jobs[0]
    row = run_job(job)
    variant = job.variant()
    sim = Simulator(variant, seed=job.seed)
    steps = int(round(20.0 / variant.sim.dt))
    traj = sim.run(steps, record_every=1)
    g = sim.grid
    covered = np.zeros((1, g.n_cells), bool)
    visits = np.zeros((1, g.n_cells), np.int64)
    cov, prev = [], None
    for k in range(len(traj.t)):
        fp = g.footprint(traj.positions[k], sim.sensor_radius)
        g.mark(covered, visits, fp, prev)
        prev = fp
        cov.append(g.fraction(covered)[0])
    cov = np.array(cov)
    assert row["coverage"] == pytest.approx(cov[-1], abs=1e-12)
    for level, col in ((0.5, "t50"), (0.9, "t90")):
        t = mx.threshold_time(traj.t, cov, level)
        assert (row[col] is None and math.isnan(t)) or row[col] == pytest.approx(t)
    d = np.linalg.norm(traj.positions[:, 0] - np.array([3.0, 2.0]), axis=-1).min(axis=-1)
    hit = np.nonzero(d <= 0.4)[0]
    assert hit.size, "the sweep passes the target"
    assert row["t_first_target"] == pytest.approx(traj.t[hit[0]])
    assert row["targets_found"] == 1
    assert row["redundancy"] == pytest.approx(visits[0][covered[0] & g.free_mask].sum()
                                              / (covered[0] & g.free_mask).sum())


def test_uniform_random_searcher_follows_koopman():
    """Independent of the simulator: straight 10 m tracks of random place and direction, on a torus
    (each track's end caps add only pi r^2 / (W L) = 4 % to its swept area)."""
    rng = np.random.default_rng(11)
    side, r, v, leg = 20.0, 0.25, 1.0, 10.0
    n = 200
    xs = (np.arange(n) + 0.5) * side / n
    px, py = np.meshgrid(xs, xs)
    pts = np.stack([px.ravel(), py.ravel()], axis=1)
    covered = np.zeros(len(pts), bool)
    t_end, samples = 800.0, {}
    for k in range(int(t_end / leg)):
        start = rng.uniform(0, side, 2)
        ang = rng.uniform(-np.pi, np.pi)
        d = np.array([np.cos(ang), np.sin(ang)])
        mid = start + 0.5 * v * leg * d
        rel = (pts - mid + side / 2) % side - side / 2           # torus: nearest image of the midpoint
        s = np.clip(rel @ d, -0.5 * v * leg, 0.5 * v * leg)
        dist2 = ((rel - s[:, None] * d) ** 2).sum(axis=1)
        covered |= dist2 <= r * r
        if (k + 1) % 10 == 0:
            samples[(k + 1) * leg] = covered.mean()
    for t, c in samples.items():
        assert c == pytest.approx(koopman(t, 1, r, v, side * side), abs=0.03), t


def test_seeds_come_from_the_job_identity():
    a = derive_seed("paper", "fig6", "lorenz", 1, 0)
    assert a == derive_seed("paper", "fig6", "lorenz", 1, 0)
    others = {derive_seed("paper", "fig6", "lorenz", 1, 1), derive_seed("paper", "fig6", "levy", 1, 0),
              derive_seed("paper", "fig6", "lorenz", 2, 0), derive_seed("", "fig6", "lorenz", 1, 0)}
    assert a not in others and len(others) == 4


def test_with_planner_and_with_robots():
    sc = load_scenario("fig8-hyperchaos-walls")
    same = with_planner(sc, "hyperchaos")
    assert same.robots == sc.robots
    lev = with_planner(sc, "levy")
    g = lev.robots[0]
    assert g.oscillator == "levy" and g.state is None and dict(g.params) == {} and g.start == sc.robots[0].start
    big = with_robots(sc, 5)
    assert big.n_robots == 5 and big.robots[0].start == "random" and len(big.robots) == 1
    sim = Simulator(with_planner(with_robots(sc, 3), "hyperchaos"), seed=0)
    sim.step(5)
    assert np.isfinite(sim.positions).all()
    with pytest.raises(SwarmsearchError, match="did you mean"):
        with_planner(sc, "bilard")


def test_a_suite_may_set_the_step_size(tmp_path):
    from swarmsearch.bench.suite import SuiteError, build_jobs, load_suite

    good = tmp_path / "s.toml"
    good.write_text('scenarios = ["open-square"]\nplanners = ["billiard"]\nseeds = 1\nduration = 10.0\ndt = 0.05\n')
    jobs, _ = build_jobs([str(good)])
    assert jobs[0].variant().sim.dt == 0.05 and jobs[0].variant().sim.steps == 200
    bad = tmp_path / "b.toml"
    bad.write_text('scenarios = ["open-square"]\ndt = -1\n')
    with pytest.raises(SuiteError, match="dt"):
        load_suite(str(bad))


def test_rows_record_the_communication_topology_over_time():
    from swarmsearch.bench.jobs import Job, run_job
    from swarmsearch.config.scenario import load_scenario

    base = load_scenario("open-square", sim__dt=0.05)
    linked = load_scenario("open-square", sim__dt=0.05, comms={"range": 100.0})
    apart = run_job(Job("", base, "billiard", 4, 0, 20.0))
    together = run_job(Job("", linked, "billiard", 4, 0, 20.0))
    assert apart["components"] == 4 and apart["connectivity"] == 0
    assert together["components"] == 1
    # a complete graph of 4 nodes has algebraic connectivity 4
    assert together["connectivity"] == pytest.approx(4.0)
    assert len(together["components_curve"]) == len(together["curve"])


def test_redundancy_at_90_percent_is_taken_when_the_team_first_covers_90_percent(tmp_path):
    suite = tmp_path / "s.toml"
    suite.write_text('scenarios = ["open-square"]\nplanners = ["billiard"]\nrobots = [16]\nseeds = 1\n'
                     'duration = 160.0\ndt = 0.05\n')
    job = build_jobs([str(suite)])[0][0]
    row = run_job(job)
    sim = Simulator(job.variant(), seed=job.seed)
    free = sim.grid.free_mask
    while sim.coverage[0] < 0.9:
        sim.step()
    assert row["t90"] == pytest.approx(sim.time)
    expected = sim.visits[0][free].sum() / sim.covered[0][free].sum()
    assert row["redundancy_90"] == pytest.approx(expected, rel=1e-12)
    assert 1.5 < row["redundancy_90"] < row["redundancy"]          # fewer visits per cell than at the end


def test_a_suite_may_set_a_duration_per_team_size(tmp_path):
    from swarmsearch.bench.suite import SuiteError, build_jobs, load_suite

    good = tmp_path / "s.toml"
    good.write_text('scenarios = ["open-square"]\nplanners = ["billiard"]\nrobots = [1, 8]\nseeds = 1\n'
                    'durations = [300.0, 40.0]\n')
    jobs, _ = build_jobs([str(good)])
    assert sorted((j.team, j.duration) for j in jobs) == [(1, 300.0), (8, 40.0)]
    jobs, _ = build_jobs([str(good)], duration=5.0)                 # --duration overrides them
    assert {j.duration for j in jobs} == {5.0}
    bad = tmp_path / "b.toml"
    bad.write_text('scenarios = ["open-square"]\nrobots = [1, 8]\ndurations = [300.0]\n')
    with pytest.raises(SuiteError, match="durations: 1 durations for 2 team sizes"):
        load_suite(str(bad))
