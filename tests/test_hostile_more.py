"""More hostile input: fields of every section that asked for hours or gigabytes (many disks, a
bounce budget of 1e12, a VDP ``mu`` of 1000, a start jitter of 1e300), files of 100,000 unknown keys,
CLI flags of ``run``, ``tune`` and ``chaos`` that hung or were checked only after the work, a policy
module that calls ``sys.exit``, an unreachable ray cluster, and the API's ``vector_env``, the RL
adapters and ``load_scenario``. Each ends in a one-line error naming the field or flag, before any
work, or in a correct run; the siblings that already did are kept here so that none comes back."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmsearch as ss
from swarmsearch.cli import main
from swarmsearch.config.scenario import validate_file
from swarmsearch.errors import ScenarioError, SwarmsearchError, slug

BASE = """name = "h"
[arena]
boundary = [[0, 0], [10, 0], [10, 10], [0, 10]]
[sim]
dt = 0.05
duration = 2.0
cell_size = 0.25
[[robots]]
count = 1
oscillator = "lorenz"
speed = 1.0
sensor_radius = 0.3
"""
SQUARE = "[[0, 0], [10, 0], [10, 10], [0, 10]]"


def edit(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new, 1)


def with_arena(extra: str) -> str:
    return edit("[sim]", extra + "\n[sim]")


HYPER3 = edit("count = 1", "count = 3").replace('"lorenz"', '"hyperchaos"')

#: (case, file text, the field the first problem names); "" for a file that is valid.
FILES = [
    # failed before: a traceback, minutes, or gigabytes
    ("1,600 disks (102,404 edges)", with_arena("circles = [" + ", ".join(
        f"[{0.2 + (k % 40) * 0.24:.2f}, {0.2 + (k // 40) * 0.24:.2f}, 0.05]" for k in range(1600)) + "]"), "arena"),
    ("max_bounces 1e12", edit("cell_size = 0.25", "cell_size = 0.25\nmax_bounces = 1000000000000"),
     "sim.max_bounces"),
    ("target mu 1e300", BASE + "[[targets]]\nposition = [5, 5]\nmu = 1e300\n", "targets[0].mu"),
    ("target mu 1000", BASE + "[[targets]]\nposition = [5, 5]\nmu = 1000\n", "targets[0].mu"),
    ("vdp obstacle mu 500", BASE + "[[vdp_obstacles]]\nposition = [5, 5]\nmu = 500\n", "vdp_obstacles[0].mu"),
    ("state_jitter 1e300", BASE + "state_jitter = 1e300\n", "robots[0].state_jitter"),
    ("duration shorter than dt", edit("duration = 2.0", "duration = 1e-300"), "sim.duration"),
    ("byte-order mark", "\ufeff" + BASE, ""),
    # siblings that held already
    ("empty file", "", "arena.boundary"),
    ("zero-area arena", edit(SQUARE, "[[0, 0], [10, 0], [20, 0]]"), "arena.boundary"),
    ("all vertices equal", edit(SQUARE, "[[1, 1], [1, 1], [1, 1], [1, 1]]"), "arena.boundary"),
    ("duplicate vertices", edit(SQUARE, "[[0, 0], [0, 0], [10, 0], [10, 0], [10, 10], [0, 10], [0, 0]]"), ""),
    ("obstacle is the arena", with_arena(f"obstacles = [{SQUARE}]"), "arena"),
    ("disk covers the arena", with_arena("circles = [[5, 5, 100]]"), "arena.circles[0]"),
    ("vdp obstacle covers the arena", BASE + "[[vdp_obstacles]]\nposition = [5, 5]\nradius = 50\ninfluence = 60\n",
     "arena"),
    ("target on a wall", BASE + "[[targets]]\nposition = [10, 5]\n", "targets[0].position"),
    ("target in an obstacle", with_arena("obstacles = [[[4, 4], [6, 4], [6, 6], [4, 6]]]")
     + "[[targets]]\nposition = [5, 5]\n", "targets[0].position"),
    ("robot outside", edit("sensor_radius = 0.3", "sensor_radius = 0.3\nstart = [[50, 50]]"), "robots[0].start[0]"),
    ("robot on a wall", edit("sensor_radius = 0.3", "sensor_radius = 0.3\nstart = [[10, 5]]"), "robots[0].start[0]"),
    ("body does not fit", BASE + "radius = 6\n", "robots[0].radius"),
    ("inverted extent", edit(f"boundary = {SQUARE}", "unbounded = true\nextent = [[10, 10], [0, 0]]"),
     "arena.extent"),
    ("count true", edit("count = 1", "count = true"), "robots[0].count"),
    ("name a number", edit('name = "h"', "name = 5"), "name"),
    ("speed 1e400", edit("speed = 1.0", "speed = 1e400"), "robots[0].speed"),
    ("speed a date", edit("speed = 1.0", "speed = 1979-05-27T07:32:00Z"), "robots[0].speed"),
    ("heading component 99", BASE + "[robots.heading]\nindex = 99\n", "robots[0].heading.index"),
    ("coupling edge outside the team", HYPER3 + "[coupling]\ngraph = [[0, 7]]\n", "coupling.graph[0]"),
    ("coupling D 1e300", HYPER3 + "[coupling]\nstrength = 1e300\n", "sim.dt"),
    ("100,000 hyperchaos cells", edit('oscillator = "lorenz"', 'oscillator = "hyperchaos"\ncells = 100000'),
     "robots[0].cells"),
    ("UTF-16 file", None, "file"),
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("more")


@pytest.mark.parametrize("case,text,field", FILES, ids=[c for c, _, _ in FILES])
def test_a_scenario_file_is_refused_naming_the_field_or_valid(folder, case, text, field):
    path = folder / f"{slug(case)}.toml"
    if text is None:
        path.write_bytes(BASE.encode("utf-16"))
    else:
        path.write_text(text, encoding="utf-8")
    problems = validate_file(path)
    if not field:
        assert problems == []
        return
    assert problems and problems[0].startswith(f"{path}: {field}: "), problems


def test_a_file_of_thousands_of_unknown_keys_is_summed_up(folder, capsys):
    path = folder / "keys.toml"
    path.write_text(BASE + "".join(f"k{i} = {i}\n" for i in range(3000)))
    problems = validate_file(path)
    assert len(problems) == 201 and problems[-1] == f"{path}: <top>: and 2800 more problems"
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 51 and err[-1] == f"{path}: and 151 more problems"


OK = edit('oscillator = "lorenz"', 'oscillator = "random_walk"')


@pytest.fixture()
def work(tmp_path, monkeypatch) -> Path:
    (tmp_path / "ok.toml").write_text(OK)
    (tmp_path / "adir.toml").mkdir()
    (tmp_path / "exits.py").write_text("raise SystemExit(3)\n")
    (tmp_path / "broken.py").write_text("def act(:\n")
    (tmp_path / "empty_suite.toml").write_text("scenarios = []\n")
    (tmp_path / "no_planner.toml").write_text('name = "p"\n')
    (tmp_path / "fast.toml").write_text('name = "p"\n[planner]\noscillator = "lorenz"\nheading = {time_scale = 1e300}\n')
    monkeypatch.chdir(tmp_path)
    return tmp_path


#: (argv, what the one line says); every one refused before any work
FLAGS = [
    (["run", "ok.toml", "--envs", "1000000000"], "--envs: 1000000000 envs of h would need about"),
    (["run", "ok.toml", "--out", "ok.toml"], "--out: ok.toml: a file is in the way of this folder"),
    (["run", "ok.toml", "--plot", "ok.toml/x.png"], "--plot: ok.toml: a file is in the way of this folder"),
    (["run", "ok.toml", "--duration", "1e-300"], "sim.duration: 1e-300 s is shorter than one step"),
    (["run", "adir.toml"], "adir.toml: file: is a directory"),
    (["tune", "ok.toml", "--planner", "lorenz", "--budget", "1000000000"], "tune: --budget 1000000000 x --seeds 3"),
    (["tune", "ok.toml", "--planner", "lorenz", "--seeds", "1000000000"], "over the limit of 1000 candidates"),
    (["tune", "ok.toml", "--planner", "lorenz", "--executor", "nope"], "argument --executor: invalid choice"),
    (["tune", "ok.toml", "--planner", "lorenz", "--out", "adir.toml"], "--out: adir.toml: is a directory"),
    (["chaos", "lorenz", "--total", "1e12"], "--total: (--transient 100 s + --total 1e+12 s) / --dt 0.01 s is"),
    (["chaos", "lorenz", "--dt", "1e-12", "--total", "10"], "is 1.1e+14 steps, over the limit"),
    (["chaos", "lorenz", "--transient", "1e12"], "SWARMSEARCH_MAX_STEPS"),
    (["chaos", "hyperchaos", "--cells", "100000"], "--cells: a network of 100000 cells, over the limit of 32"),
    (["bench", "ok.toml", "--planners", "policy:exits.py:act", "--executor", "serial"],
     "importing exits.py failed: SystemExit: 3"),
    # siblings that held already
    (["run", "/dev/zero"], "/dev/zero: file: not a regular file"),
    (["run", "ok.toml", "--seed", "-1"], "argument --seed: must be non-negative"),
    (["bench", "adir.toml", "--executor", "serial"], "adir.toml: file: is a directory"),
    (["bench", "ok.toml", "--robots", "100000000", "--executor", "serial"],
     "robots.count: 100000000 robots, over the limit of 10000"),
    (["bench", "ok.toml", "--seeds", "-1"], "argument --seeds: must be positive"),
    (["bench", "ok.toml", "--duration", "inf"], "argument --duration: must be positive"),
    (["bench", "empty_suite.toml", "--executor", "serial"], "scenarios: expected a non-empty list"),
    (["bench", "ok.toml", "--planners", "no_planner.toml", "--executor", "serial"], "no_planner.toml: planner: required"),
    (["bench", "ok.toml", "--planners", "fast.toml", "--executor", "serial"], "sim.dt: 0.05 s (x heading.time_scale 1e+300"),
    (["bench", "ok.toml", "--planners", "policy:broken.py:act", "--executor", "serial"],
     "importing broken.py failed: SyntaxError"),
    (["bench", "ok.toml", "--planners", "policy:ok.toml", "--executor", "serial"],
     "expected policy:FILE.py:CALLABLE or policy:package.module:CALLABLE"),
]


@pytest.mark.parametrize("argv,needle", FLAGS, ids=[" ".join(a)[:60] for a, _ in FLAGS])
def test_cli_flags_are_refused_in_one_line_before_any_work(work, capsys, argv, needle):
    before = set(work.rglob("*"))
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert set(work.rglob("*")) == before  # no run folder, no figure, no preset


def test_an_unreachable_ray_cluster_is_refused_at_once(work, capsys):
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main(["bench", "ok.toml", "--executor", "ray", "--scheduler", f"127.0.0.1:{port}", "--seeds", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"ray executor: cannot reach cluster '127.0.0.1:{port}'" in err[0], err


TUNE = ["--planner", "lorenz", "--budget", "1", "--seeds", "1", "--duration", "12", "--executor", "serial"]


def test_tune_writes_its_preset_under_runs_tune_whatever_the_names(tmp_path, monkeypatch, capsys):
    """The fewest candidates, seeds and seconds the chaos constraint allows (lambda1 * 12 s >= 10)."""
    work = tmp_path / "work"
    work.mkdir()
    evil = tmp_path / "evil.toml"
    evil.write_text(OK.replace('name = "h"', 'name = "../../\\u001b[31m/tmp/swarmsearch-hostile-tune"')
                    .replace(SQUARE, "[[0, 0], [4, 0], [4, 4], [0, 4]]").replace("0.25", "0.5"))
    monkeypatch.chdir(work)
    before = set(tmp_path.rglob("*"))
    assert main(["tune", str(evil), *TUNE]) == 0
    assert main(["tune", str(evil), *TUNE, "--name", "/tmp/swarmsearch-hostile-tune/../../x"]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out
    new = {p for p in set(tmp_path.rglob("*")) - before if p.is_file()}
    assert {p.relative_to(work).as_posix() for p in new} == {
        "runs/tune/lorenz-.._.._31m_tmp_swarmsearch-hostile-tune.toml",  # one plain file name each
        "runs/tune/tmp_swarmsearch-hostile-tune_.._.._x.toml"}
    assert not Path("/tmp/swarmsearch-hostile-tune").exists()
    from swarmsearch.config.presets import load_preset

    for p in new:  # each a preset the bench can load
        assert load_preset(p).planner.oscillator == "lorenz"


# ------------------------------------------------------------------------------ the Python API


@pytest.fixture(scope="module")
def scenario():
    return ss.load_scenario_dict({"name": "h", "arena": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]]},
                                  "sim": {"dt": 0.1, "duration": 2.0, "cell_size": 0.5},
                                  "robots": [{"count": 1, "oscillator": "random_walk"}]})


def _stepped(env, actions):
    env.reset(seed=0)
    return env.step(actions)


API = [
    ("vector_env 1e9 envs", lambda sc: ss.vector_env(sc, 10**9), "n_envs=1000000000: the arrays would need about"),
    ("Simulator 1e9 envs", lambda sc: ss.Simulator(sc, n_envs=10**9), "n_envs=1000000000: the arrays would need about"),
    ("run 1e12 steps recorded", lambda sc: ss.Simulator(sc).run(10**12),
     "n_steps = 1000000000000, over the limit of 1e+08 (SWARMSEARCH_MAX_STEPS)"),
    ("parallel step a list", lambda sc: _stepped(ss.parallel_env(sc), [1, 2]),
     "actions must be a dict of agent name -> action, got list"),
    ("load_scenario(None)", lambda sc: ss.load_scenario(None), "scenario: expected a file path or a packaged"),
    ("load_scenario(5)", lambda sc: ss.load_scenario(5), "got int"),
    ("load_scenario_dict([])", lambda sc: ss.load_scenario_dict([1, 2]), "<top>: expected a table, got array"),
]


@pytest.mark.parametrize("case,call,needle", API, ids=[c for c, _, _ in API])
def test_api_misuse_raises_a_swarmsearch_error(scenario, case, call, needle):
    with pytest.raises(SwarmsearchError) as info:
        call(scenario)
    assert needle in str(info.value)


def test_rl_adapters_refuse_bad_actions_and_devices(scenario):
    pytest.importorskip("stable_baselines3")
    from swarmsearch.rl import to_sb3

    venv = to_sb3(ss.vector_env(scenario, 2, seed=[0, 1]))
    venv.reset()
    with pytest.raises(SwarmsearchError, match=r"actions must hold 2 x 2 numbers .* got shape \(3,\)"):
        venv.step(np.zeros(3))
    obs, rewards, dones, infos = venv.step(np.zeros((2, 2)))  # the right size still steps
    assert obs.shape[0] == 2 and rewards.shape == (2,)
    pytest.importorskip("torchrl")
    from swarmsearch.rl import to_torchrl

    with pytest.raises(SwarmsearchError, match="to_torchrl: device 'nope' cannot be used"):
        to_torchrl(ss.vector_env(scenario, 2), device="nope")


# ------------------------------------------------------------------------------ properties


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
def test_no_text_makes_validate_raise(tmp_path, text):
    """Any text as a scenario file: problems named by file and field, never an exception."""
    path = tmp_path / "fuzz.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    problems = validate_file(path)
    assert all(isinstance(p, str) and p.startswith(f"{path}: ") for p in problems)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=300))
def test_any_name_gives_one_plain_file_name(name):
    s = slug(name)
    assert s and len(s) <= 80 and "/" not in s and "\\" not in s and s not in (".", "..")
    assert s.isprintable() and not s.startswith((".", "-")) and os.path.basename(s) == s
    assert (Path("runs") / s).resolve().parent == Path("runs").resolve()


def test_load_scenario_dict_is_public():
    assert "load_scenario_dict" in ss.__all__ and ss.load_scenario_dict is not None
    with pytest.raises(ScenarioError):
        ss.load_scenario_dict({"arena": 5})
