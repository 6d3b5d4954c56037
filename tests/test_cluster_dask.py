"""The dask executor on a cluster started as a user starts one: ``dask scheduler`` and two ``dask
worker`` processes (one thread each, under their nannies), the bench connecting by ``tcp://``
address. A worker killed in the middle of a sweep: the scheduler runs its job again, the table is
the serial executor's, every row once, and the deaths are counted."""

from __future__ import annotations

import json
import time

import pytest

from _cluster import Group, Killer, env, journal_lines, python, rows, runs, sweep_args
from swarmsearch.cli import main


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, cluster_sweep):
    """``(scheduler address, sweep files, serial table)``; the processes are ended afterwards."""
    distributed = pytest.importorskip("distributed")  # here, not at collection: it takes a while to import
    folder = tmp_path_factory.mktemp("dask")
    scenario, policy, marks, reference = cluster_sweep
    group = Group(str(folder))
    info = folder / "scheduler.json"
    e = env(DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="2")   # the bench's default --retries
    try:
        group.start([python(), "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(info)], folder / "scheduler.log", env=e)
        end = time.monotonic() + 60
        while time.monotonic() < end and not info.exists():
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            group.start([python(), "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                         "--host", "127.0.0.1", "--no-dashboard", "--memory-limit", "2GB",
                         "--local-directory", str(folder / f"w{k}")], folder / f"worker{k}.log", env=e)
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, (scenario, policy, marks), reference
    finally:
        left = group.stop()
        assert not left, f"cluster processes left: {left}"


def test_rows_equal_serial_on_a_cluster_by_address(cluster, tmp_path, capsys):
    address, (scenario, policy, marks), reference = cluster
    assert main(sweep_args(scenario, policy, tmp_path) + ["--executor", "dask", "--scheduler", address]) == 0
    cap = capsys.readouterr()
    assert "6/6 rows" in cap.out and "retried" not in cap.out and "note" not in cap.err
    assert rows(tmp_path) == reference
    assert [r["attempts"] for r in runs(tmp_path)] == [1] * 6
    # a scheduler whose bound is not --retries: its bound applies, and the bench says so, once
    assert main(sweep_args(scenario, policy, tmp_path / "other") + ["--executor", "dask", "--scheduler", address,
                                                                  "--retries", "5", "--max-jobs", "1"]) == 0
    note = [line for line in capsys.readouterr().err.splitlines() if "note" in line]
    assert len(note) == 1 and "at most 2 times" in note[0] and "not --retries 5" in note[0]


def test_a_worker_killed_mid_sweep_loses_nothing(cluster, tmp_path, capsys):
    address, (scenario, policy, marks), reference = cluster
    killer = Killer(marks)
    killer.start()
    rc = main(sweep_args(scenario, policy, tmp_path) + ["--executor", "dask", "--scheduler", address])
    killer.join(10)
    assert killer.error is None and killer.pid is not None
    assert rc == 0
    out = capsys.readouterr().out
    assert "6/6 rows" in out and "retried after a worker died" in out
    assert rows(tmp_path) == reference                     # each row once, the serial numbers
    assert journal_lines(tmp_path) == 6
    attempts = [r["attempts"] for r in runs(tmp_path)]
    # the killed job, and a job the scheduler had queued on that worker, if any, ran twice
    assert 1 <= attempts.count(2) <= 2 and attempts.count(1) == 6 - attempts.count(2)
