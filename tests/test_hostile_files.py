"""Hostile files at every door that reads one: presets (``--planners p.toml``, ``tune --from``), suites,
bench journals and policy files get the scenario loader's checks (a regular file, within
``SWARMSEARCH_MAX_FILE_BYTES``, bounded nesting); suites are bounded before any per-entry work; ``run``
checks its plotting extra before it simulates; ``list`` and every error line are sanitised and capped;
a finished bench leaves no lock and exits non-zero when a row failed.

Each hostile case asserts exit status 2, one line on stderr naming the file and the field, and no
traceback. Real files only (FIFOs by :func:`os.mkfifo`), no mocks of the package's own code.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarmsearch.bench.store import Journal
from swarmsearch.bench.suite import MAX_LIST, SuiteError, build_jobs
from swarmsearch.cli import main
from swarmsearch.errors import MAX_LINE, SwarmsearchError

from _rooms import room_toml

ROOT = Path(__file__).resolve().parents[1]


def room(path: Path, duration: float = 1.0) -> Path:
    path.write_text(room_toml(duration=duration, start="[[1.0, 1.0]]"))
    return path


def one_line(capsys, rc: int, *names: str) -> str:
    """The single stderr line of a refused command, which names every one of ``names``."""
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert rc == 2, (rc, cap.err)
    assert len(err) == 1, cap.err
    assert "Traceback" not in cap.err
    for n in names:
        assert n in err[0], (n, err[0])
    return err[0]


def cli(*args: str, cwd: Path, pre: str = "", timeout: float = 60) -> subprocess.CompletedProcess:
    """``swarmsearch ARGS`` in a fresh interpreter (``pre`` run first, e.g. to make a module unimportable)."""
    code = f"{pre}\nimport sys\nfrom swarmsearch.cli import main\nsys.exit(main(sys.argv[1:]))"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


# ------------------------------------------------------------------------------ presets


def _hostile_preset(kind: str, tmp_path: Path) -> str:
    p = tmp_path / "p.toml"
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "device":
        return "/dev/zero"
    elif kind == "directory":
        p.mkdir()
    elif kind == "big":
        p.write_text("# " + "x" * 5000 + "\n")
    elif kind == "deep":
        p.write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    elif kind == "binary":
        p.write_bytes(b"name = \"a\x00\"\n")
    return str(p)


@pytest.mark.parametrize("kind", ["fifo", "device", "directory", "big", "deep", "binary"])
def test_a_hostile_preset_is_one_line_at_once(kind, tmp_path, capsys, monkeypatch):
    sc = room(tmp_path / "room.toml")
    if kind == "big":
        monkeypatch.setenv("SWARMSEARCH_MAX_FILE_BYTES", "4000")
    preset = _hostile_preset(kind, tmp_path)
    field = "syntax" if kind == "deep" else "file"
    t0 = time.monotonic()
    rc = main(["tune", str(sc), "--planner", "lorenz", "--from", preset, "--budget", "1"])
    line = one_line(capsys, rc, preset, f": {field}: ")
    assert time.monotonic() - t0 < 5
    if kind in ("fifo", "device"):
        assert "not a regular file" in line
    # the same file as a planner of the bench
    rc = main(["bench", str(sc), "--planners", preset if preset.endswith(".toml") else str(tmp_path / "none.toml"),
               "--executor", "serial", "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    one_line(capsys, rc, ".toml", f": {field if preset.endswith('.toml') else 'file'}: ")
    assert not (tmp_path / "out").exists()


def test_a_fifo_preset_in_a_real_process_ends_at_once(tmp_path):
    sc = room(tmp_path / "room.toml")
    os.mkfifo(tmp_path / "p.toml")
    run = cli("bench", str(sc), "--planners", "p.toml", "--executor", "serial", "--quiet", "--no-plots",
              cwd=tmp_path, timeout=60)
    err = run.stderr.strip().splitlines()
    assert run.returncode == 2 and len(err) == 1 and "Traceback" not in run.stderr
    assert "p.toml: file: not a regular file" in err[0]


# ------------------------------------------------------------------------------ suites


def _suite(tmp_path: Path, text: str) -> Path:
    room(tmp_path / "room.toml")
    p = tmp_path / "suite.toml"
    p.write_text(text)
    return p


def _bench(suite: Path, tmp_path: Path) -> list[str]:
    return ["bench", str(suite), "--executor", "serial", "--out", str(tmp_path / "out"), "--quiet", "--no-plots"]


def test_a_suite_nested_thousands_deep_is_one_line(tmp_path, capsys):
    s = _suite(tmp_path, 'scenarios = ["room.toml"]\nx = ' + "[" * 5000 + "]" * 5000 + "\n")
    one_line(capsys, main(_bench(s, tmp_path)), "suite.toml", ": syntax: ", "nested")


@pytest.mark.parametrize("char, word", [("\\u0000", "NUL byte"), ("\\u001b", "control character")])
def test_a_control_character_in_a_suite_path_names_the_field(char, word, tmp_path, capsys):
    s = _suite(tmp_path, f'scenarios = ["room.toml", "a{char}b.toml"]\n')
    one_line(capsys, main(_bench(s, tmp_path)), "suite.toml", ": scenarios[1]: ", word)


def test_a_suite_that_is_a_fifo_or_too_big_is_refused(tmp_path, capsys, monkeypatch):
    room(tmp_path / "room.toml")
    os.mkfifo(tmp_path / "fifo.toml")
    one_line(capsys, main(_bench(tmp_path / "fifo.toml", tmp_path)), "fifo.toml", ": file: not a regular file")
    monkeypatch.setenv("SWARMSEARCH_MAX_FILE_BYTES", "100")
    s = _suite(tmp_path, 'scenarios = ["room.toml"]\n' + "#" * 200 + "\n")
    one_line(capsys, main(_bench(s, tmp_path)), "suite.toml", ": file: ", "over the limit")


def test_one_scenario_listed_30000_times_is_one_scenario_within_a_second(tmp_path):
    s = _suite(tmp_path, "scenarios = [" + ", ".join(['"room.toml"'] * 30_000) + "]\nrobots = [1, 1, 2, 2]\n"
                         "seeds = 2\n")
    build_jobs([str(s)])  # warm: the imports of the first load
    t0 = time.monotonic()
    jobs, _ = build_jobs([str(s)])
    assert time.monotonic() - t0 < 1.0
    assert len(jobs) == 4  # duplicates removed: 1 scenario x 2 team sizes x 2 seeds


def test_100000_team_sizes_are_refused_before_any_scenario_is_loaded(tmp_path, capsys):
    # the scenario does not exist: the list's length is seen first
    s = _suite(tmp_path, 'scenarios = ["missing.toml"]\nrobots = [' + ", ".join(map(str, range(1, 100_001)))
               + "]\n")
    t0 = time.monotonic()
    with pytest.raises(SuiteError, match=rf"suite.toml: robots: 100000 distinct entries, over the limit of {MAX_LIST}"):
        build_jobs([str(s)])
    assert time.monotonic() - t0 < 2.0
    line = one_line(capsys, main(_bench(s, tmp_path)), "suite.toml", ": robots: ")
    assert "missing.toml" not in line


def test_the_job_count_is_checked_before_any_scenario_is_loaded(tmp_path, capsys):
    s = _suite(tmp_path, 'scenarios = ["missing.toml"]\nrobots = [' + ", ".join(map(str, range(1, 5001)))
               + "]\nseeds = 30\n")
    line = one_line(capsys, main(_bench(s, tmp_path)), "suite.toml", ": seeds: ", "over the limit of 100000 jobs")
    assert "missing.toml" not in line


# ------------------------------------------------------------------------------ journals


def test_resume_skips_journal_lines_whose_key_is_a_list_or_a_dict(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    good = {"scenario": "room", "planner": "random_walk", "robots": 1, "seed": 0, "status": "ok"}
    lines = [json.dumps(good),
             json.dumps({**good, "seed": [1, 2]}),                 # a list in the key
             json.dumps({**good, "planner": {"a": 1}}),            # a dict in the key
             json.dumps({**good, "seed": 2, "coverage": [0.5]}),   # a list where a number belongs
             json.dumps([1, 2, 3]),                                # not a row
             "[" * 100_000 + "]" * 100_000,                        # nested past the parser
             json.dumps({**good, "seed": 1})]
    (out / "journal.jsonl").write_text("\n".join(lines) + "\n")
    journal = Journal(out, resume=True)
    journal.close()
    assert sorted(journal.rows) == [("room", "random_walk", 1, 0), ("room", "random_walk", 1, 1)]
    warn = capsys.readouterr().err.strip().splitlines()
    assert len(warn) == 1 and "journal.jsonl:2,3,4,5,6: 5 lines not rows" in warn[0] and "2 rows kept" in warn[0]
    assert not (out / ".lock").exists()


def test_a_journal_that_is_a_fifo_is_refused_not_opened(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "journal.jsonl")
    with pytest.raises(SwarmsearchError, match="journal.jsonl: file: not a regular file"):
        Journal(out, resume=True)
    assert not (out / ".lock").exists()


# ------------------------------------------------------------------------------ policies, lock, exit status


def test_a_policy_file_that_is_a_fifo_is_refused(tmp_path, capsys):
    sc = room(tmp_path / "room.toml")
    os.mkfifo(tmp_path / "p.py")
    rc = main(["bench", str(sc), "--planners", f"policy:{tmp_path / 'p.py'}:act", "--executor", "serial",
               "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    one_line(capsys, rc, "p.py", ": file: not a regular file")


def test_a_finished_bench_leaves_no_lock_and_a_failed_row_exits_1(tmp_path, capsys):
    sc = room(tmp_path / "room.toml")
    (tmp_path / "bad.py").write_text("def act(obs):\n    raise RuntimeError('boom')\n")
    base = ["bench", str(sc), "--executor", "serial", "--seeds", "1", "--quiet", "--no-plots"]
    assert main(base + ["--out", str(tmp_path / "ok")]) == 0
    assert not (tmp_path / "ok" / ".lock").exists()
    assert main(base + ["--out", str(tmp_path / "ok"), "--resume"]) == 0  # a second bench takes the folder
    assert not (tmp_path / "ok" / ".lock").exists()
    rc = main(base + ["--planners", f"policy:{tmp_path / 'bad.py'}:act", "--out", str(tmp_path / "bad")])
    assert rc == 1
    assert "boom" in capsys.readouterr().err
    assert not (tmp_path / "bad" / ".lock").exists()


# ------------------------------------------------------------------------------ run's extras, output


NO_MATPLOTLIB = "import sys\nsys.modules['matplotlib'] = None"


@pytest.mark.parametrize("flag, file", [("--plot", "fig.png"), ("--animate", "a.gif")])
def test_run_without_matplotlib_fails_before_it_simulates(flag, file, tmp_path):
    sc = room(tmp_path / "room.toml", duration=1e4)  # minutes of simulation if it started
    t0 = time.monotonic()
    run = cli("run", str(sc), flag, file, "--out", "run", "--quiet", cwd=tmp_path, pre=NO_MATPLOTLIB)
    err = run.stderr.strip().splitlines()
    assert run.returncode == 2 and len(err) == 1 and "Traceback" not in run.stderr, run.stderr
    assert f"{flag}: needs matplotlib" in err[0] and "swarmsearch[plot]" in err[0]
    assert not (tmp_path / "run").exists() and time.monotonic() - t0 < 30


def test_list_prints_descriptions_and_names_sanitised(tmp_path, capsys, monkeypatch):
    evil = tmp_path / "evil"
    evil.mkdir()
    text = room_toml().replace('name = "room"', 'name = "room"\ndescription = "x\\u001b]0;owned\\u0007\\u001b[2J"')
    (evil / "calm.toml").write_text(text)
    (evil / "t\x1b[2Jitle.toml").write_text(text)
    (evil / "broken.toml").write_text("arena = 1\n")
    monkeypatch.setenv("SWARMSEARCH_SCENARIO_PATH", str(evil))
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert "x\\x1b]0;owned\\x07\\x1b[2J" in out and "t\\x1b[2Jitle" in out
    assert any(line.lstrip().startswith("broken") and "invalid" in line for line in out.splitlines())


def test_an_error_line_is_capped_with_a_count_of_what_was_cut(tmp_path, capsys):
    p = tmp_path / "long.toml"
    p.write_text(room_toml() + "k" * 200_000 + " = 1\n")
    rc = main(["run", str(p), "--out", str(tmp_path / "run"), "--quiet"])
    line = one_line(capsys, rc, "long.toml", "more characters cut")
    assert len(line) <= MAX_LINE
