"""Hostile input: scenario files that ask for absurd memory or time, files that are not files, TOML
that breaks parsers, bench and run arguments, and the Python API's arguments. Every case ends in a
one-line error naming the field or argument (exit 2 from the CLI, no traceback), before any work."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.cli import main
from swarmsearch.config.budget import LIMITS, estimate_bytes
from swarmsearch.config.scenario import load_scenario, load_scenario_dict, validate_file
from swarmsearch.environment.parallel import SwarmSearchParallelEnv
from swarmsearch.environment.vector import SwarmSearchVectorEnv
from swarmsearch.errors import ScenarioError, SwarmsearchError
from swarmsearch.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]

BASE = """name = "h"
[arena]
boundary = [[0, 0], [10, 0], [10, 10], [0, 10]]
[sim]
dt = 0.05
duration = 10.0
cell_size = 0.25
[[robots]]
count = 1
oscillator = "lorenz"
speed = 1.0
sensor_radius = 0.3
"""


def edit(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new, 1)


#: (case, file text, the field its error names)
CASES = [
    ("sigma 1e300", BASE + "params = {sigma = 1e300}\n", "robots[0].params.sigma"),
    ("sigma 1e3", BASE + "params = {sigma = 1e3}\n", "sim.dt"),
    ("state 1e10", BASE + "state = [1e10, 1e10, 1e10]\n", "robots[0].state"),
    ("hyperchaos 100", edit('count = 1\noscillator = "lorenz"', 'count = 100\noscillator = "hyperchaos"'),
     "robots[0].count"),
    ("hyperchaos 300", edit('count = 1\noscillator = "lorenz"', 'count = 300\noscillator = "hyperchaos"'),
     "robots[0].count"),
    ("count 1e9", edit("count = 1", "count = 1000000000"), "robots.count"),
    ("cell_size 1e-7", edit("cell_size = 0.25", "cell_size = 1e-7"), "sim.cell_size"),
    ("sensor_radius 1e4", edit("sensor_radius = 0.3", "sensor_radius = 1e4"), "robots[0].sensor_radius"),
    ("lawnmower spacing 1e-9", edit('oscillator = "lorenz"', 'oscillator = "lawnmower"\nplanner_params = {spacing = 1e-9}'),
     "robots[0].planner_params.spacing"),
    ("duration 1e308", edit("duration = 10.0", "duration = 1e308"), "sim.duration"),
    ("coordinates 1e300", edit("[10, 10]", "[1e300, 10]"), "arena.boundary"),
    ("levy alpha 0", edit('oscillator = "lorenz"', 'oscillator = "levy"\nplanner_params = {alpha = 0}'),
     "robots[0].planner_params.alpha"),
    ("planner_params zzz", edit('oscillator = "lorenz"', 'oscillator = "random_walk"\nplanner_params = {zzz = 1}'),
     "robots[0].planner_params.zzz"),
    ("diffusion -1", edit('oscillator = "lorenz"', 'oscillator = "random_walk"\nplanner_params = {diffusion = -1}'),
     "robots[0].planner_params.diffusion"),
    ("lorenz planner_params", BASE + "planner_params = {spacing = 1}\n", "robots[0].planner_params"),
    ("TOML 500 deep", "a = " + "[" * 500 + "]" * 500 + "\n", "syntax"),
    ("TOML 40 deep", "a = " + "[" * 40 + "]" * 40 + "\n", "a"),
    ("400-digit integer", BASE.replace('name = "h"', "seed = " + "9" * 400), "seed"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("hostile")
    out = {}
    for k, (case, text, _) in enumerate(CASES):
        out[case] = d / f"case{k}.toml"
        out[case].write_text(text)
    return out


@pytest.mark.parametrize("case,field", [(c, f) for c, _, f in CASES], ids=[c for c, _, _ in CASES])
def test_validate_refuses_with_one_line_naming_the_field(files, case, field, capsys):
    rc = main(["validate", str(files[case])])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err and f"{files[case]}: {field}" in err[0], err
    assert "Traceback" not in "\n".join(err)


def test_a_team_that_does_not_move_is_benched_not_failed(tmp_path, capsys):
    f = tmp_path / "still.toml"
    f.write_text(edit("speed = 1.0", "speed = 0.0"))
    out = tmp_path / "out"
    assert main(["bench", str(f), "--executor", "serial", "--seeds", "1", "--duration", "1", "--out", str(out),
                 "--quiet", "--no-plots"]) == 0
    row = (out / "results.csv").read_text().splitlines()[1].split(",")
    head = (out / "results.csv").read_text().splitlines()[0].split(",")
    got = dict(zip(head, row))
    assert got["status"] == "ok" and got["path_length"] == "0.0"
    assert got["koopman_t90"] == "" and got["sweep_t90"] == ""  # no search rate: never (inf, written empty)


def test_estimates_are_the_documented_formulas():
    sc = load_scenario_dict({**_base_dict(), "sim": {"dt": 0.05, "duration": 10.0, "cell_size": 0.25}})
    est = estimate_bytes(sc)
    assert est["grid"] == pytest.approx(24 * 40 * 40)
    assert est["recording"] == pytest.approx(8 * 201 * 2)
    assert est["coupling"] == 8.0


def _base_dict() -> dict:
    return {"name": "h", "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]]},
            "robots": [{"count": 1, "oscillator": "random_walk", "speed": 1.0, "sensor_radius": 0.3}]}


def test_a_limit_is_lifted_by_its_environment_variable(files, monkeypatch):
    f = files["cell_size 1e-7"]
    monkeypatch.setenv("SWARMSEARCH_MAX_CELLS", "1e17")
    problems = validate_file(f)
    assert not any("sim.cell_size: 1e-07 m gives" in p for p in problems)
    assert any("SWARMSEARCH_MAX_FOOTPRINT" in p for p in problems)  # the others still hold
    monkeypatch.setenv("SWARMSEARCH_MAX_CELLS", "lots")
    with pytest.raises(SwarmsearchError, match="SWARMSEARCH_MAX_CELLS: expected a positive number"):
        validate_file(f)


@settings(max_examples=25, deadline=None)
@given(cell=st.floats(1e-9, 1.0), radius=st.floats(1e-3, 1e5), duration=st.floats(1.0, 1e300))
def test_any_size_is_refused_or_within_the_memory_budget(cell, radius, duration):
    data = _base_dict()
    data["sim"] = {"dt": 0.05, "duration": duration, "cell_size": cell}
    data["robots"][0]["sensor_radius"] = radius
    try:
        sc = load_scenario_dict(data)
    except ScenarioError as exc:
        assert all(": " in p for p in exc.problems)
        return
    assert sum(estimate_bytes(sc).values()) <= LIMITS["memory"]
    assert sc.sim.duration / sc.sim.dt <= LIMITS["steps"]


def _cli(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "swarmsearch.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_the_cli_gives_one_line_per_problem_never_a_traceback_and_never_hangs(files, tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    big.write_text(BASE + "#" * int(LIMITS["file_bytes"]) + "\n")
    paths = [str(p) for p in files.values()] + [str(fifo), "/dev/zero", str(big)]
    res = _cli("validate", *paths, cwd=tmp_path, timeout=120)  # a FIFO read would block for ever
    assert res.returncode == 2 and "Traceback" not in res.stderr
    named = {line.split(": ", 1)[0] for line in res.stderr.splitlines()}
    assert named == set(paths)  # every file checked, the ones after the 500-deep TOML too
    assert f"{fifo}: file: not a regular file" in res.stderr
    assert "/dev/zero: file: not a regular file" in res.stderr
    assert f"{big}: file: " in res.stderr and "SWARMSEARCH_MAX_FILE_BYTES" in res.stderr
    assert list(tmp_path.iterdir()) == [fifo, big]  # nothing written


@pytest.mark.parametrize("args,needle", [
    (["run", "{ok}", "--plot", "out.xyz"], "--plot: out.xyz: expected a .png / .pdf / .svg file"),
    (["run", "{ok}", "--animate", "a.png"], "--animate: a.png: expected a .gif file"),
    (["bench", "{ok}", "--seeds", "1000000000", "--executor", "serial"], "--seeds: 1 scenarios x 1 planners"),
    (["bench", "{suite_seeds}", "--executor", "serial"], "seeds: 1 scenarios x 1 planners"),
    (["bench", "{suite_nan}", "--executor", "serial"], "duration: must be finite"),
])
def test_cli_arguments_are_checked_before_any_work(tmp_path, capsys, args, needle):
    ok = tmp_path / "ok.toml"
    ok.write_text(edit('oscillator = "lorenz"', 'oscillator = "random_walk"'))
    (tmp_path / "suite_seeds.toml").write_text(f'scenarios = ["{ok}"]\nseeds = 1000000000\n')
    (tmp_path / "suite_nan.toml").write_text(f'scenarios = ["{ok}"]\nduration = nan\n')
    names = {"ok": ok, "suite_seeds": tmp_path / "suite_seeds.toml", "suite_nan": tmp_path / "suite_nan.toml"}
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        before = set(tmp_path.iterdir())
        rc = main([a.format(**names) for a in args])
    finally:
        os.chdir(cwd)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0], err
    assert set(tmp_path.iterdir()) == before  # no run folder, no plot


# ------------------------------------------------------------------------------ the Python API


@pytest.fixture(scope="module")
def scenario():
    return load_scenario_dict({**_base_dict(), "sim": {"dt": 0.05, "duration": 5.0, "cell_size": 0.5}})


@pytest.mark.parametrize("call,needle", [
    (lambda sc: Simulator(sc, n_envs=0), "n_envs must be a whole number >= 1, got 0"),
    (lambda sc: Simulator(sc, n_envs=1.5), "n_envs must be a whole number >= 1, got 1.5"),
    (lambda sc: Simulator(sc, n_envs="office"), "n_envs must be a whole number"),
    (lambda sc: Simulator("office"), "scenario must be a Scenario"),
    (lambda sc: Simulator(sc, seed=-1), "seed must be a whole number in [0, 2**128)"),
    (lambda sc: Simulator(sc, 2, seed=[1, 2]).reset(seed=-1), "seed must be a whole number in [0, 2**128), got -1"),
    (lambda sc: Simulator(sc).reset(seed="abc"), "seed must be a whole number >= 0, a list"),
    (lambda sc: Simulator(sc).reset(seed=1.5), "seed must be a whole number"),
    (lambda sc: Simulator(sc).step(2.9), "n must be a whole number >= 0, got 2.9"),
    (lambda sc: Simulator(sc).step(-1), "n must be a whole number >= 0"),
    (lambda sc: Simulator(sc).step(1, speed_scale=np.full((1, 1), -100.0)), "speed_scale must lie in [0, 1]"),
    (lambda sc: Simulator(sc).step(1, speed_scale=np.full((1, 1), np.nan)), "speed_scale must be finite"),
    (lambda sc: Simulator(sc).step(1, turn=np.array([["a"]])), "turn must be an array of real numbers"),
    (lambda sc: Simulator(sc).step(1, turn=np.array([[1j]])), "turn must be an array of real numbers"),
    (lambda sc: Simulator(sc).step(1, turn=np.zeros((3, 3))), "turn must have shape (1, 1)"),
    (lambda sc: Simulator(sc).run(10, record_every=0), "record_every must be a whole number >= 1"),
    (lambda sc: SwarmSearchParallelEnv(sc, max_cycles=float("nan")), "max_cycles must be a whole number >= 1, got nan"),
    (lambda sc: SwarmSearchParallelEnv(sc, max_turn_rate=-1.0), "max_turn_rate must be a finite number >= 0"),
    (lambda sc: SwarmSearchParallelEnv(sc, substeps=1.5), "substeps must be a whole number >= 1"),
    (lambda sc: SwarmSearchVectorEnv(sc, 1.5), "n_envs must be a whole number >= 1, got 1.5"),
    (lambda sc: SwarmSearchVectorEnv(sc, 2, max_cycles=float("nan")), "max_cycles must be a whole number >= 1"),
    (lambda sc: SwarmSearchVectorEnv(sc, 2, max_turn_rate=-3.0), "max_turn_rate must be a finite number >= 0"),
])
def test_api_arguments_raise_swarmsearch_errors_naming_them(scenario, call, needle):
    with pytest.raises(SwarmsearchError) as info:
        call(scenario)
    assert needle in str(info.value)


@pytest.mark.parametrize("bad", [np.array(["1", "0"]), np.array([1 + 1j, 0])], ids=["str", "complex"])
def test_env_actions_must_be_real_numbers(scenario, bad):
    env = SwarmSearchParallelEnv(scenario, seed=0)
    env.reset()
    with pytest.raises(SwarmsearchError, match="action of robot_0 must be real numbers"):
        env.step({"robot_0": bad})
    venv = SwarmSearchVectorEnv(scenario, 2, seed=0)
    venv.reset()
    with pytest.raises(SwarmsearchError, match="actions must be real numbers"):
        venv.step(np.broadcast_to(bad, (2, 1, 2)))


def test_valid_arguments_still_run(scenario):
    sim = Simulator(scenario, n_envs=np.int64(2), seed=[np.uint64(3), 4])
    sim.step(2.0, speed_scale=np.full((2, 1), 0.5), turn=np.zeros((2, 1), dtype=np.float32))
    assert sim.steps_done == 2
    sim.step(0)
    assert sim.steps_done == 2
