"""A policy runs under supervision: a time limit per job, ``sys.exit`` and ``KeyboardInterrupt`` inside a job
and ``os._exit`` in a worker (at import or in ``act``) become failed rows with the reason, and ``bench``
exits 1; a suite file runs code only with ``--allow-code``; a policy must be a callable of its own file
or module, never a builtin such as ``os.system``. Real ``swarmsearch bench`` processes where the exit
status matters."""

from __future__ import annotations

import csv
import subprocess
import sys
import time

import numpy as np
import pytest

from _cluster import env
from _rooms import room_toml
from swarmsearch.bench.suite import SuiteError, build_jobs
from swarmsearch.cli import main

POLICY = '''
import os
import sys
import time

import numpy as np


def act(obs):
    a = np.zeros(obs.shape[:2] + (2,))
    a[..., 0] = 1.0
    return a


def exits(obs):
    sys.exit(0)


def interrupts(obs):
    raise KeyboardInterrupt


def sleeps(obs):
    time.sleep(3600)


def dies(obs):
    os._exit(0)


from os import system
from subprocess import run
'''


@pytest.fixture
def work(tmp_path):
    (tmp_path / "room.toml").write_text(room_toml(duration=1.0))
    (tmp_path / "p.py").write_text(POLICY)
    (tmp_path / "dies_at_import.py").write_text("import os\nos._exit(0)\n\ndef act(obs):\n    return obs\n")
    return tmp_path


def bench(work, *args: str, timeout: float = 60) -> tuple[int, dict, str, float]:
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "swarmsearch", "bench", str(work / "room.toml"), "--seeds", "1",
                        "--no-plots", "--quiet", "--out", str(work / "out"), *args],
                       capture_output=True, text=True, timeout=timeout, env=env(), cwd=work)
    rows = {}
    if (work / "out" / "results.csv").exists():
        rows = {r["planner"].rsplit(":", 1)[-1].rsplit("/", 1)[-1]: r
                for r in csv.DictReader(open(work / "out" / "results.csv"))}
    return p.returncode, rows, p.stderr, time.monotonic() - t0


def test_exits_interrupts_and_hangs_in_act_are_failed_rows_on_the_serial_executor(work):
    import swarmsearch as ss

    # the time limit counts a job's first compile too: compiled here first (the bench loads it from the
    # cache), so that the policy that acts well finishes within the limit on a fresh install
    venv = ss.vector_env(str(work / "room.toml"), 1, seed=0)
    venv.reset()
    venv.step(np.tile(venv.single_action_space.sample(), (1, 1, 1)))
    p = work / "p.py"
    rc, rows, err, took = bench(work, "--executor", "serial", "--job-timeout", "5", "--planners",
                                f"policy:{p}:act,policy:{p}:exits,policy:{p}:interrupts,policy:{p}:sleeps")
    assert rc == 1, err
    assert rows["act"]["status"] == "ok"
    assert rows["exits"]["status"] == "failed" and "SystemExit: 0" in rows["exits"]["error"]
    assert rows["interrupts"]["status"] == "failed" and "KeyboardInterrupt" in rows["interrupts"]["error"]
    assert rows["sleeps"]["status"] == "failed" and "timed out" in rows["sleeps"]["error"]
    assert "failed: room/policy:" in err
    assert took < 40 and "Traceback" not in err


def test_os_exit_at_import_or_in_act_is_a_dead_worker_retried_then_reported(work):
    rc, rows, err, _ = bench(work, "--executor", "process", "--workers", "2", "--retries", "1", "--planners",
                             f"policy:{work / 'p.py'}:dies,policy:{work / 'dies_at_import.py'}:act")
    assert rc == 1, err
    assert set(rows) == {"dies", "act"}
    for r in rows.values():  # 1 + --retries 1 deaths, then a failed row
        assert r["status"] == "failed" and "worker died 2 times" in r["error"], r
    assert "Traceback" not in err


def test_a_suite_runs_code_only_with_allow_code(work, capsys):
    (work / "s.toml").write_text(f'name = "s"\nscenarios = ["room.toml"]\nplanners = ["policy:p.py:act"]\n'
                                 f'seeds = 1\nduration = 1.0\n')
    (work / "evil.toml").write_text('name = "e"\nscenarios = ["room.toml"]\nplanners = ["policy:os:system"]\n')
    base = ["--no-plots", "--quiet", "--executor", "serial"]
    assert main(["bench", str(work / "evil.toml"), *base, "--out", str(work / "e")]) == 2
    line = capsys.readouterr().err.strip().splitlines()
    assert len(line) == 1 and "runs code" in line[0] and "--allow-code" in line[0], line
    assert not (work / "e").exists()
    assert main(["bench", str(work / "evil.toml"), *base, "--allow-code", "--out", str(work / "e")]) == 2
    line = capsys.readouterr().err.strip().splitlines()
    assert len(line) == 1 and "standard library" in line[0], line
    jobs, _ = build_jobs([str(work / "s.toml")], allow_code=True)  # a policy of one's own, allowed
    assert [j.planner for j in jobs] == [f"policy:{work / 'p.py'}:act"]
    with pytest.raises(SuiteError, match="--allow-code"):
        build_jobs([str(work / "s.toml")])


@pytest.mark.parametrize("attr,needle", [("system", "is a builtin"), ("run", "is a function of subprocess"),
                                          ("partial", "is a class of functools")])
def test_a_policy_is_a_callable_of_its_own_file(work, attr, needle):
    from swarmsearch.bench.policy import load_policy
    from swarmsearch.errors import SwarmsearchError

    (work / "q.py").write_text(POLICY + "from functools import partial\n")
    with pytest.raises(SwarmsearchError, match=needle):
        load_policy(f"policy:{work / 'q.py'}:{attr}")
    for target in ("os:system", "subprocess:run", "builtins:eval"):
        with pytest.raises(SwarmsearchError, match="standard library"):
            load_policy(f"policy:{target}")
