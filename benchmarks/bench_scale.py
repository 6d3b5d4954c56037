"""The bench's executors at scale: >= 1,000 short jobs on serial, process, Dask and Ray.

Each executor runs the same jobs (one robot, a 4 m room, ``--duration`` simulated seconds, seeds
0 .. N-1) through :func:`swarmsearch.bench.executors.execute`, with ``--workers`` workers (Dask: a
``LocalCluster`` of that many one-thread worker processes; Ray: a local Ray of that many CPUs;
start-up and shut-down included). Per executor:

* ``jobs_per_s``: jobs / wall time;
* ``job_s``: the mean time inside a job (``run_job``'s own ``wall_time``);
* ``overhead_per_job_s``: ``(workers x wall - sum of job times) / jobs`` — the worker-seconds per job
  not spent running it (start-up, scheduling, moving jobs and rows, idle); for serial, workers = 1;
* ``first_row_s``: seconds to the first row (start-up);
* ``identical``: whether its rows equal the serial executor's (wall time aside).

``--cli`` also times ``swarmsearch bench`` itself with the process executor (the journal, fsynced,
and ``results.csv`` rewritten per row).

Usage: ``python benchmarks/bench_scale.py [--jobs 1000] [--workers 2] [--duration 1.0]
[--executors serial,process,dask,ray] [--cli] [--out scale.json]``; prints a table and JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmsearch.bench.executors import execute  # noqa: E402
from swarmsearch.bench.suite import build_jobs  # noqa: E402

SCENARIO = """
name = "scale-room"
[arena]
boundary = [[0, 0], [4, 0], [4, 4], [0, 4]]
[sim]
dt = 0.1
duration = 1.0
cell_size = 0.5
[[robots]]
count = 1
oscillator = "random_walk"
speed = 1.0
sensor_radius = 0.3
start = "random"
"""


def _plain(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in ("wall_time", "attempts")}


def run(executor: str, jobs, workers: int) -> tuple[dict, list[dict]]:
    got: list[dict] = []
    t0 = time.perf_counter()
    first: list[float] = []

    def on_result(row: dict) -> None:
        if not first:
            first.append(time.perf_counter() - t0)
        got.append(row)

    execute(jobs, on_result, executor=executor, workers=workers)
    wall = time.perf_counter() - t0
    n = len(got)
    busy = sum(r["wall_time"] for r in got)
    k = 1 if executor == "serial" else workers
    stats = {"executor": executor, "workers": k, "jobs": n, "wall_s": wall, "jobs_per_s": n / wall,
             "job_s": busy / n, "overhead_per_job_s": (k * wall - busy) / n, "first_row_s": first[0],
             "failed": sum(r["status"] != "ok" for r in got)}
    return stats, sorted(got, key=lambda r: r["seed"])


def run_cli(scenario: Path, n: int, workers: int, duration: float) -> dict:
    from swarmsearch.bench.cli import run_bench

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        rc = run_bench([str(scenario)], seeds=n, duration=duration, executor="process", workers=workers,
                       out=Path(d) / "out", plots=False)
        wall = time.perf_counter() - t0
    return {"executor": "swarmsearch bench (process)", "workers": workers, "jobs": n, "wall_s": wall,
            "jobs_per_s": n / wall, "rc": rc}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--executors", default="serial,process,dask,ray")
    ap.add_argument("--cli", action="store_true", help="also time the swarmsearch bench command (process)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        scenario = Path(d) / "scale-room.toml"
        scenario.write_text(SCENARIO)
        jobs, _ = build_jobs([str(scenario)], seeds=args.jobs, duration=args.duration)
        results, reference = [], None
        for ex in args.executors.split(","):
            stats, got = run(ex, jobs, args.workers)
            plain = [_plain(r) for r in got]
            reference = plain if reference is None else reference
            stats["identical"] = plain == reference
            results.append(stats)
            print(f"{ex:>8}: {stats['jobs']} jobs in {stats['wall_s']:.1f} s, {stats['jobs_per_s']:.1f} jobs/s, "
                  f"job {stats['job_s'] * 1e3:.1f} ms, overhead {stats['overhead_per_job_s'] * 1e3:.1f} ms/job, "
                  f"first row {stats['first_row_s']:.1f} s, identical {stats['identical']}", file=sys.stderr)
        if args.cli:
            results.append(run_cli(scenario, args.jobs, args.workers, args.duration))
            print(f"     cli: {results[-1]['jobs_per_s']:.1f} jobs/s", file=sys.stderr)
    doc = {"jobs": args.jobs, "workers": args.workers, "duration": args.duration, "cpus": os.cpu_count(),
           "load_1min_at_end": os.getloadavg()[0], "python": platform.python_version(), "results": results}
    text = json.dumps(doc, indent=1)
    if args.out:
        args.out.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
