"""A bench on a dask or Ray cluster of its own (``--executor dask``/``ray`` without ``--scheduler``): a
job past ``--job-timeout`` is a failed row saying so, its worker is ended and the next job runs on a
new one; SIGTERM then stops the bench with status 143, no process it started outlives it, and the
journal keeps every finished row. Real ``swarmsearch bench`` processes in sessions of their own; every
process they started is ended by its id whatever the test's outcome."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

psutil = pytest.importorskip("psutil")

from _cluster import env  # noqa: E402
from _rooms import room_toml  # noqa: E402

#: A policy that sleeps for an hour: only a time limit ends its job.
POLICY = '''
import time


def sleeps(obs):
    time.sleep(3600)
'''

LIMIT = 3  # --job-timeout [s]


class Tree:
    """The processes of a command started in a session of its own: every descendant ever seen, ended by
    pid (with its start time, so that a reused pid is not touched) when the test ends."""

    def __init__(self, cmd: list[str], log: Path, cwd: Path):
        with open(log, "wb") as fh:
            self.proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                         start_new_session=True, env=env(), cwd=cwd)
        self.root = psutil.Process(self.proc.pid)
        self.seen: dict[int, float] = {}

    def look(self) -> list:
        """The live descendants now (remembered)."""
        try:
            kids = self.root.children(recursive=True)
        except psutil.NoSuchProcess:
            kids = []
        for k in kids:
            try:
                self.seen.setdefault(k.pid, k.create_time())
            except psutil.NoSuchProcess:
                pass
        return kids

    def alive(self) -> list[int]:
        """The pids seen (the command's own included) that still run."""
        left = []
        for pid, born in list(self.seen.items()) + [(self.proc.pid, None)]:
            try:
                p = psutil.Process(pid)
                if (born is None or p.create_time() == born) and p.status() != psutil.STATUS_ZOMBIE:
                    left.append(pid)
            except psutil.NoSuchProcess:
                pass
        return left

    def end(self) -> None:
        for pid in self.alive():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait(10)


def journal(out: Path) -> list[dict]:
    path = out / "journal.jsonl"
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip().endswith("}")]


def test_timeouts_then_sigterm_stop_a_local_dask_cluster_and_keep_the_journal(tmp_path):
    stop_a_local_cluster(tmp_path, "dask")  # Ray's case: tests/test_cluster_signals_ray.py (run beside this one)


def stop_a_local_cluster(tmp_path: Path, executor: str) -> None:
    """Five jobs that never end, two workers: each is stopped at its limit (the third and fourth on the
    workers started in place of the first two's); SIGTERM while the fifth runs or waits."""
    pytest.importorskip("distributed" if executor == "dask" else "ray")
    (tmp_path / "room.toml").write_text(room_toml(duration=1.0))
    (tmp_path / "p.py").write_text(POLICY)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "swarmsearch", "bench", "room.toml", "--planners", "policy:p.py:sleeps",
           "--seeds", "5", "--executor", executor, "--workers", "2", "--job-timeout", str(LIMIT), "--out", str(out),
           "--quiet", "--no-plots"]
    tree = Tree(cmd, tmp_path / "bench.log", tmp_path)
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end and len(journal(out)) < 4:
            assert tree.proc.poll() is None, (tmp_path / "bench.log").read_text()[-3000:]
            tree.look()
            time.sleep(0.05)
        assert len(journal(out)) == 4, (tmp_path / "bench.log").read_text()[-3000:]
        workers = tree.look()
        tree.proc.send_signal(signal.SIGTERM)
        rc = tree.proc.wait(30)
        stop = time.monotonic()
        while time.monotonic() - stop < 10 and tree.alive():
            time.sleep(0.1)
        log = (tmp_path / "bench.log").read_text()
        assert rc == 143, log[-3000:]
        assert not tree.alive(), f"left running after SIGTERM: {tree.alive()} of {[w.pid for w in workers]}"
        assert "Traceback" not in log and "swarmsearch: stopped by SIGTERM" in log
        assert "4/5 rows in" in log and "--resume runs the rest" in log
        rows = journal(out)
        assert len(rows) == 4 and len({r["seed"] for r in rows}) == 4
        for r in rows:
            assert r["status"] == "failed" and r["attempts"] == 1, r
            assert r["error"] == f"timed out: still running after {LIMIT} s (--job-timeout), stopped", r
    finally:
        tree.end()
