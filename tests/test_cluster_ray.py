"""The ray executor on a Ray cluster started as a user starts one: a head (``ray start --head``) and a
worker node (``ray start --address=...``), one CPU each, the bench connecting by address. The
cluster lives in a network namespace of its own, so that it listens on loopback only (Ray gives a
node the machine's interface address otherwise, and refuses several nodes on loopback).

A worker killed in the middle of a sweep and a driver killed in the middle of one (then
``--resume``) both end in the serial executor's table, every row once."""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

from _cluster import (RAY_GRACE, Group, Killer, env, journal_lines, python, ray_token, release, rows, runs,
                      sweep_args, wait_held)
from swarmsearch.cli import main

ADDRESS = "127.0.0.1:6379"  # in the cluster's own network namespace: nothing else listens there
#: The cluster's token (Ray 2.61 starts no head without one), for its nodes and the bench: set by ``cluster``.
AUTH: dict[str, str] = {}


def _ray(*args: str) -> list[str]:
    return [python(), "-m", "ray.scripts.scripts", *args]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, cluster_sweep):
    """``(netns prefix, sweep files, serial table)``; the cluster is ended afterwards, whatever happened."""
    pytest.importorskip("ray")  # here, not at collection: it takes a while to import
    folder = tmp_path_factory.mktemp("ray")
    scenario, policy, marks, reference = cluster_sweep
    ns = f"swarmsearch-ray-{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", ns], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"a network namespace of its own is needed (ip netns add: {made.stderr.strip()})")
    temp = tempfile.mkdtemp(prefix="ssray-")  # short: Ray's socket paths live under it
    group = Group(temp)
    try:
        prefix = ["ip", "netns", "exec", ns]
        subprocess.run(prefix + ["ip", "link", "set", "lo", "up"], check=True)
        AUTH["RAY_AUTH_TOKEN_PATH"] = str(ray_token(folder / "home"))  # not whatever ~/.ray holds
        e = env(RAY_USAGE_STATS_ENABLED="0", **AUTH)
        common = ["--num-cpus=1", "--object-store-memory=100000000", "--disable-usage-stats", f"--temp-dir={temp}"]
        for args in (["start", "--head", "--port=6379", "--include-dashboard=false"],
                     ["start", f"--address={ADDRESS}"]):
            p = group.start(prefix + _ray(*args, *common), folder / "ray.log", env=e)
            assert p.wait(timeout=90) == 0, (folder / "ray.log").read_text()[-3000:]
        yield prefix, (scenario, policy, marks), reference
    finally:
        left = group.stop(RAY_GRACE)
        subprocess.run(["ip", "netns", "delete", ns], capture_output=True)
        subprocess.run(["rm", "-rf", temp])
        assert not left, f"cluster processes left: {left}"


def bench(prefix, args, **kw) -> subprocess.CompletedProcess:
    cmd = prefix + [python(), "-m", "swarmsearch.cli", *args, "--executor", "ray", "--scheduler", ADDRESS]
    return subprocess.run(cmd, env=env(**AUTH), capture_output=True, text=True, timeout=180, **kw)


def drain_orphans(marks, quiet: float = 1.5) -> None:
    """Wait until no job of the killed driver still runs on the cluster.

    Ray ends a dead driver's tasks only once it notices, and a job still running calls the policy at
    every step, so it would take the next token (and the resumed bench would never see that worker
    die). A token is offered until nobody takes it for ``quiet`` seconds; a job that takes one is the
    dead driver's and is killed."""
    while True:
        (marks / "armed").touch()
        end = time.monotonic() + quiet
        held = []
        while time.monotonic() < end and not held:
            held = list(marks.glob("held-*"))
            time.sleep(0.01)
        if not held:
            (marks / "armed").unlink(missing_ok=True)
            return
        try:
            os.kill(int(held[0].name.split("-", 1)[1]), signal.SIGKILL)
        except ProcessLookupError:
            pass
        release(marks)


def test_a_killed_driver_resumes_and_a_killed_worker_loses_nothing(cluster, tmp_path):
    """The driver is killed while one job is held on one node and others have finished on the other;
    ``--resume`` runs the rest on the same cluster, a worker of it killed while it runs a job."""
    prefix, (scenario, policy, marks), reference = cluster
    args = sweep_args(scenario, policy, tmp_path)
    (marks / "armed").touch()
    driver = subprocess.Popen(prefix + [python(), "-m", "swarmsearch.cli", *args, "--executor", "ray",
                                        "--scheduler", ADDRESS], env=env(**AUTH), stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
    try:
        wait_held(marks)
        end = time.monotonic() + 60
        while time.monotonic() < end and not ((tmp_path / "journal.jsonl").exists() and journal_lines(tmp_path) >= 3):
            time.sleep(0.02)
        driver.send_signal(signal.SIGKILL)
        driver.wait(10)
    finally:
        release(marks)
        if driver.poll() is None:
            driver.kill()
    done = journal_lines(tmp_path)
    assert 3 <= done < 6, f"the driver should have been killed part way ({done} rows)"
    drain_orphans(marks)
    killer = Killer(marks)
    killer.start()
    res = bench(prefix, args + ["--resume"])
    killer.join(10)
    assert killer.error is None and killer.pid is not None, (killer.error, res.stderr[-3000:])
    assert res.returncode == 0, res.stderr[-3000:]
    assert "6/6 rows" in res.stdout and "1 retried after a worker died" in res.stdout, res.stdout + res.stderr[-3000:]
    assert journal_lines(tmp_path) == 6                   # no finished row was run again
    assert rows(tmp_path) == reference                    # bit for bit
    assert sorted(r["attempts"] for r in runs(tmp_path)) == [1, 1, 1, 1, 1, 2]
