"""Hostile and concurrent use of ``swarmsearch bench``: scenarios sharing a name, two benches on one
folder, a killed driver's workers, a corrupt journal, names that try to choose where files go."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarmsearch.bench.store import Journal, atomic_write
from swarmsearch.cli import main

from _rooms import room_toml

ROOT = Path(__file__).resolve().parents[1]

def scenario(path: Path, name: str = '"room"', side: float = 4.0, duration: float = 3.0) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(room_toml(name=name, side=side, duration=duration, start="[[1.0, 1.0]]"))
    return path


def rows(out: Path) -> list[dict]:
    with open(out / "results.csv") as fh:
        return list(csv.DictReader(fh))


#: Runs the command lines of ``argv[1]`` (JSON) one after the other with ``swarmsearch.cli.main``, as
#: ``python -m swarmsearch.cli`` would, ending each one's output on stdout and stderr with ``SEP``.
_COMMANDS = """
import json, sys
from swarmsearch.cli import main
codes = []
for args in json.loads(sys.argv[1]):
    try:
        codes.append(main(args))
    except SystemExit as exc:
        codes.append(exc.code)
    for stream in (sys.stdout, sys.stderr):
        stream.write({sep!r})
        stream.flush()
print(json.dumps(codes))
"""
SEP = "\0-- end of command --\n"


def cli(*commands: list[str], cwd: Path) -> list[subprocess.CompletedProcess]:
    """Each command line's exit status, stdout and stderr, the commands run in turn in one Python
    process in ``cwd`` (one start-up for all of them)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-c", _COMMANDS.format(sep=SEP), json.dumps(list(commands))], cwd=cwd,
                       env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    *outs, codes = p.stdout.split(SEP)
    errs = p.stderr.split(SEP)[:-1]
    assert len(outs) == len(errs) == len(commands), (p.stdout[-3000:], p.stderr[-3000:])
    return [subprocess.CompletedProcess(args, code, out, err)
            for args, code, out, err in zip(commands, json.loads(codes), outs, errs)]


def test_two_scenarios_with_one_name_both_run_and_are_told_apart(tmp_path, capsys):
    a = scenario(tmp_path / "v1" / "world.toml", side=4.0)
    b = scenario(tmp_path / "v2" / "world.toml", side=6.0)
    out = tmp_path / "out"
    assert main(["bench", str(a), str(b), "--executor", "serial", "--seeds", "2", "--out", str(out),
                 "--quiet", "--no-plots"]) == 0
    assert "4/4 rows" in capsys.readouterr().out
    got = rows(out)
    labels = sorted({r["scenario"] for r in got})
    assert len(labels) == 2 and all(label.startswith("room@") for label in labels)
    by = {label: [r for r in got if r["scenario"] == label] for label in labels}
    assert all(len(v) == 2 for v in by.values())
    # the 4 m and the 6 m rooms: different coverage after the same 3 s (a fixed start, one robot)
    assert {by[labels[0]][0]["coverage"]} != {by[labels[1]][0]["coverage"]}
    doc = json.loads((out / "results.json").read_text())
    assert set(doc["scenarios"]) == set(labels)
    assert {doc["scenarios"][k]["source"] for k in labels} == {str(a), str(b)}
    # the same file twice is one scenario
    out2 = tmp_path / "out2"
    assert main(["bench", str(a), str(a), "--executor", "serial", "--seeds", "1", "--out", str(out2),
                 "--quiet", "--no-plots"]) == 0
    assert [r["scenario"] for r in rows(out2)] == ["room"]


def test_a_second_bench_on_a_locked_folder_fails_at_once(tmp_path, capsys):
    a = scenario(tmp_path / "a.toml")
    out = tmp_path / "out"
    holder = Journal(out, resume=False)  # a bench writing this folder
    try:
        rc = main(["bench", str(a), "--executor", "serial", "--seeds", "1", "--out", str(out), "--quiet"])
        assert rc == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "another bench is writing this folder" in err[0] and str(out) in err[0]
        assert not (out / "results.csv").exists()
    finally:
        holder.close()
    assert main(["bench", str(a), "--executor", "serial", "--seeds", "1", "--out", str(out), "--quiet",
                 "--no-plots"]) == 0  # released: the folder is usable again


def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_pool_workers_die_with_a_killed_driver(tmp_path):
    a = scenario(tmp_path / "long.toml", side=20.0, duration=4000.0)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "swarmsearch.cli", "bench", str(a), "--executor", "process",
                             "--workers", "2", "--seeds", "2", "--out", str(tmp_path / "out"), "--quiet",
                             "--no-plots"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    deadline = time.monotonic() + 40
    while time.monotonic() < deadline and len(workers) < 2:
        # the spawn pool: a resource tracker and the workers (their command line names multiprocessing)
        workers = [k for k in _children(proc.pid)
                   if b"spawn_main" in (Path("/proc") / str(k) / "cmdline").read_bytes()]
        time.sleep(0.1)
    assert len(workers) == 2, "the pool should have started two workers"
    time.sleep(1.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, "pool workers outlived their driver"


def test_a_corrupt_journal_line_is_skipped_with_a_warning_and_resume_completes(tmp_path, capsys):
    a = scenario(tmp_path / "a.toml")
    out = tmp_path / "out"
    args = ["bench", str(a), "--executor", "serial", "--seeds", "3", "--out", str(out), "--quiet", "--no-plots"]
    assert main(args) == 0
    first = rows(out)
    journal = out / "journal.jsonl"
    lines = journal.read_bytes().splitlines(keepends=True)
    lines[1] = b'{"scenario": "room\xff\xfe", "planner"\n'  # not UTF-8, not JSON
    journal.write_bytes(b"".join(lines))
    capsys.readouterr()
    assert main(args + ["--resume"]) == 0
    cap = capsys.readouterr()
    warn = [line for line in cap.err.splitlines() if "warning" in line]
    assert len(warn) == 1 and "journal.jsonl:2" in warn[0]
    assert "3/3 rows" in cap.out
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]  # noqa: E731
    assert strip(rows(out)) == strip(first)  # the lost row was run again, to the same numbers


def test_atomic_write_leaves_no_temporary_file_when_writing_fails(tmp_path):
    target = tmp_path / "results.csv"
    target.write_text("old\n")
    with pytest.raises(UnicodeEncodeError):
        atomic_write(target, "a lone surrogate \udc80 cannot be written")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]
    assert target.read_text() == "old\n"


@pytest.mark.parametrize("name", ['"/tmp/swarmsearch-hostile-abs"', '"../../escaped"', '"\\u001b[31mred\\u001b[0m"'])
def test_a_scenario_name_never_chooses_where_files_go(tmp_path, name):
    work = tmp_path / "work"
    work.mkdir()
    f = scenario(tmp_path / "evil.toml", name=name, duration=1.0)
    before = set(tmp_path.rglob("*"))
    for res in cli(["run", str(f), "--quiet"],
                   ["bench", str(f), "--executor", "serial", "--seeds", "1", "--quiet", "--no-plots"], cwd=work):
        assert res.returncode == 0, (res.args, res.stderr)
        assert "\x1b" not in res.stdout + res.stderr
    new = set(tmp_path.rglob("*")) - before
    assert new and all(p.is_relative_to(work / "runs") for p in new if p != work / "runs"), new
    assert not Path("/tmp/swarmsearch-hostile-abs").exists()
