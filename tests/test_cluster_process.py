"""Workers that die, on the process executor: a pool worker killed in the middle of a sweep, and a
job that kills its worker on every attempt, in one bench. Nothing is lost or counted twice; the
killed job runs again, the crashing one fails after ``--retries``; the deaths are counted in the
rows, the summary line, ``results.json`` and the report."""

from __future__ import annotations

import json

import pytest

from _cluster import Killer, journal_lines, rows, runs, sweep_args
from swarmsearch.cli import main


def test_a_killed_worker_is_replaced_and_a_crashing_job_fails_after_its_retries(cluster_sweep, tmp_path, capsys):
    scenario, policy, marks, reference = cluster_sweep
    args = sweep_args(scenario, policy, tmp_path, seeds=1)
    args[args.index("--planners") + 1] = f"policy:{policy}:act,policy:{policy}:crash"
    killer = Killer(marks)   # kills the worker of one "act" job once
    killer.start()
    rc = main(args + ["--executor", "process", "--workers", "2", "--retries", "1"])
    killer.join(10)
    assert killer.error is None and killer.pid is not None
    assert rc == 1                                            # a job failed
    cap = capsys.readouterr()
    assert "4/4 rows" in cap.out and "1 failed" in cap.out and "2 retried after a worker died" in cap.out
    assert journal_lines(tmp_path) == 4                       # each job recorded once
    got = {(r["planner"].rsplit(":", 1)[1], r["robots"]): r for r in runs(tmp_path)}
    act = [got[("act", 1)], got[("act", 2)]]
    assert sorted(r["attempts"] for r in act) == [1, 2] and all(r["status"] == "ok" for r in act)
    assert [r for r in rows(tmp_path) if r["planner"].endswith(":act")] == \
        [r for r in reference if r["seed"] == "0"]            # the serial executor's numbers
    assert got[("crash", 1)]["status"] == "ok" and got[("crash", 1)]["attempts"] == 1
    lost = got[("crash", 2)]
    assert lost["status"] == "failed" and lost["attempts"] == 2      # 1 + --retries 1, then no more
    assert "worker died 2 times" in lost["error"] and "worker died 2 times" in cap.err
    assert lost["coverage"] is None
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["retries"] == 1 and doc["retried"] == 2
    report = (tmp_path / "report.md").read_text()
    assert "## Failed runs" in report and "## Runs started again" in report
    assert float(got[("crash", 1)]["path_length"]) == pytest.approx(2.0)
