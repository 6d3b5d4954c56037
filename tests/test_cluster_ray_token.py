"""The ray executor on a cluster with token authentication (Ray's default since 2.61), started on the
machine's own address as ``docs/cluster.md`` says: ``ray start --head`` refuses to start without a
token; ``ray get-auth-token --generate`` makes one; a second node joins with it copied to its
``~/.ray/auth_token``; the bench's driver without it is refused in one line, and with it
(``RAY_AUTH_TOKEN_PATH``) gives the serial executor's table. Every "machine" has a home of its own."""

from __future__ import annotations

import re
import shutil
import socket
import subprocess
import tempfile

import pytest

from _cluster import RAY_GRACE, Group, python, ray_env, ray_token, rows, sweep_args


def _ray(*args: str) -> list[str]:
    return [python(), "-m", "ray.scripts.scripts", *args]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("", 0))
        return s.getsockname()[1]


def test_a_token_cluster_runs_the_bench_with_the_token_and_refuses_it_without(tmp_path, cluster_sweep):
    pytest.importorskip("ray")  # here, not at collection: it takes a while to import
    scenario, policy, _, reference = cluster_sweep
    head, node, driver = (tmp_path / name for name in ("head", "node", "driver"))
    for home in (head, node, driver):
        home.mkdir()
    temp = tempfile.mkdtemp(prefix="sstok-")  # short: Ray's socket paths live under it
    group = Group(temp)
    log = tmp_path / "ray.log"
    common = ["--num-cpus=1", "--object-store-memory=100000000", "--disable-usage-stats", f"--temp-dir={temp}"]
    head_args = ["start", "--head", f"--port={_free_port()}", "--include-dashboard=false", *common]
    try:
        # a fresh machine: no token, the head does not start and says how to make one
        p = group.start(_ray(*head_args), log, env=ray_env(head))
        assert p.wait(timeout=90) != 0
        assert "ray get-auth-token --generate" in log.read_text()
        token = ray_token(head)
        log.write_text("")
        p = group.start(_ray(*head_args), log, env=ray_env(head))
        assert p.wait(timeout=90) == 0, log.read_text()[-3000:]
        address = re.search(r"ray start --address='([^']+)'", log.read_text()).group(1)
        joining = None
        if not address.startswith("127."):  # Ray refuses a second node on loopback
            (node / ".ray").mkdir()
            shutil.copy(token, node / ".ray" / "auth_token")  # the token, distributed
            joining = group.start(_ray("start", f"--address={address}", *common), log, env=ray_env(node))

        def bench(out, **extra) -> subprocess.Popen:
            cmd = [python(), "-m", "swarmsearch.cli", *sweep_args(scenario, policy, out, seeds=1), "--executor",
                   "ray", "--scheduler", address]
            p = subprocess.Popen(cmd, env=ray_env(driver, **extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 stdin=subprocess.DEVNULL, text=True, start_new_session=True)
            group.procs.append(p)  # ended with the cluster if the test fails first
            return p

        def done(p: subprocess.Popen) -> subprocess.CompletedProcess:
            stdout, stderr = p.communicate(timeout=180)
            return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)

        # the two drivers at once (they do not wait for each other), while the second node joins
        refusing, running = bench(tmp_path / "refused"), bench(tmp_path / "ran", RAY_AUTH_TOKEN_PATH=str(token))
        refused = done(refusing)
        assert joining is None or joining.wait(timeout=90) == 0, log.read_text()[-3000:]
        err = [line for line in refused.stderr.splitlines() if line.startswith("swarmsearch: error:")]
        assert refused.returncode == 2 and len(err) == 1 and "Traceback" not in refused.stderr, refused.stderr[-3000:]
        assert err[0] == (f"swarmsearch: error: ray executor: cluster {address!r} refused this driver (no token, or "
                          "the cluster has token authentication disabled; token looked for in ~/.ray/auth_token): "
                          "put the head's token (`ray get-auth-token` there) in ~/.ray/auth_token or a file named "
                          "by RAY_AUTH_TOKEN_PATH")
        res = done(running)
        assert res.returncode == 0, res.stderr[-3000:]
        assert "2/2 rows" in res.stdout
        ran = rows(tmp_path / "ran")
        assert len(ran) == 2 and all(row in reference for row in ran)  # bit for bit: seed 0 of the serial sweep
    finally:
        left = group.stop(RAY_GRACE)
        subprocess.run(["rm", "-rf", temp])
        assert not left, f"cluster processes left: {left}"
