"""``swarmsearch bench``: arguments and the command.

Exit status: 0 every job ok, 1 some job failed (its row says why: an error, a dead worker, a time limit,
a policy's ``sys.exit``) or some job run left no row, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

from ..errors import SwarmsearchError, error_line, printable, slug
from ..flags import number_type
from typing import TYPE_CHECKING

from .defaults import DEFAULT_POLICY_TIMEOUT, DEFAULT_RETRIES, EXECUTORS

if TYPE_CHECKING:
    from .jobs import Job
    from .store import Journal

__all__ = ["add_arguments", "cmd_bench", "run_bench", "CSV_PERIOD"]

#: Seconds between rewrites of ``results.csv`` while a bench runs (the journal gets every row at once;
#: the table is rewritten from it at the end in any case).
CSV_PERIOD = 1.0


def _csv_of(kind, name: str):
    def parse(text: str):
        items = [s.strip() for s in text.split(",") if s.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"{name}: expected a comma-separated list")
        try:
            values = [kind(s) for s in items]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: not a list of {kind.__name__}: {text!r}") from None
        if kind is int and any(v < 1 for v in values):
            raise argparse.ArgumentTypeError(f"{name}: team sizes must be at least 1: {text!r}")
        return values
    return parse


def _pos(kind):
    return number_type(kind, positive=True)


_count = number_type(int, positive=False)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``bench`` sub-command's arguments."""
    p.add_argument("targets", nargs="+", metavar="SUITE|SCENARIO",
                   help="suite names (benchmarks/suites) or files, scenario names or files")
    p.add_argument("--planners", type=_csv_of(str, "--planners"), default=None, metavar="a,b",
                   help="planners for every robot group (default: the suite's, else the scenario's own); "
                        "policy:FILE.py:CALLABLE or policy:module:CALLABLE runs a policy on the env's observations")
    p.add_argument("--robots", type=_csv_of(int, "--robots"), default=None, metavar="1,4,8",
                   help="team sizes: the first group's settings with N robots started at random")
    p.add_argument("--seeds", type=_pos(int), default=None, metavar="N", help="seeds per configuration")
    p.add_argument("--duration", type=_pos(float), default=None, metavar="T", help="simulated seconds per run")
    p.add_argument("--executor", choices=EXECUTORS, default="process")
    p.add_argument("--scheduler", default=None, metavar="ADDR", help="dask scheduler / ray cluster address")
    p.add_argument("--workers", type=_pos(int), default=None, metavar="K", help="workers (default: one per core)")
    p.add_argument("--retries", type=_count, default=DEFAULT_RETRIES, metavar="N",
                   help=f"run a job whose worker died (killed, crashed) again at most N times, then record it "
                        f"as failed (default {DEFAULT_RETRIES}; on a dask cluster of your own, its scheduler's "
                        f"distributed.scheduler.allowed-failures rules)")
    p.add_argument("--job-timeout", type=_pos(float), default=None, metavar="SECONDS",
                   help=f"stop a job still running after SECONDS and record it as failed (default: "
                        f"{DEFAULT_POLICY_TIMEOUT:g} s for policy: planners, no limit for the others), on every executor")
    p.add_argument("--allow-code", action="store_true",
                   help="let a suite file name policy: planners, which run code (a policy given with --planners "
                        "is always allowed)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="results directory (default runs/bench-<name>)")
    p.add_argument("--resume", action="store_true", help="run only the jobs missing from DIR")
    p.add_argument("--max-jobs", type=_pos(int), default=None, metavar="N",
                   help="run at most N of the missing jobs now (finish later with --resume)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--replays", action="store_true",
                   help="also run the first seed of each scenario, planner and team size again, recorded, and write "
                        "its replay page under DIR/replays (linked from report.html; not for policy: planners)")
    p.add_argument("--quiet", action="store_true", help="no progress display (a bar on a terminal, else a line every 30 s)")


def cmd_bench(args) -> int:
    """The command function (see :func:`run_bench`)."""
    from .suite import SuiteError

    if args.scheduler and args.executor not in ("dask", "ray"):
        raise SuiteError("--scheduler: needs --executor dask or ray")
    return run_bench(args.targets, planners=args.planners, robots=args.robots, seeds=args.seeds,
                     duration=args.duration, executor=args.executor, scheduler=args.scheduler,
                     workers=args.workers, retries=args.retries, out=args.out, resume=args.resume,
                     max_jobs=args.max_jobs, job_timeout=args.job_timeout, allow_code=args.allow_code,
                     plots=not args.no_plots, progress=not args.quiet, replays=args.replays,
                     argv=sys.argv)


def _check_resumable(jobs: list[Job], rows: dict, out: Path) -> None:
    for j in jobs:
        r = rows.get(j.key)
        if r is None:
            continue
        if r.get("duration") != j.duration or r.get("seed_value") != j.seed or \
                (r.get("scenario_hash") is not None and r["scenario_hash"] != j.variant().hash):
            raise SwarmsearchError(f"{out}: row {'/'.join(map(str, j.key))} was made with other settings "
                                   f"(scenario, duration or suite); use another --out")


def run_bench(targets: list[str], *, planners=None, robots=None, seeds=None, duration=None,
              executor: str = "process", scheduler=None, workers=None, retries: int = DEFAULT_RETRIES,
              out: Path | None = None,
              resume: bool = False, max_jobs: int | None = None, plots: bool = True, progress: bool = False,
              job_timeout: float | None = None, allow_code: bool = False, replays: bool = False, argv=None) -> int:
    """Run a benchmark and write ``results.csv``, ``results.json``, ``report.md``, ``report.html`` and figures.

    ``job_timeout``: seconds a job may run (default :data:`~swarmsearch.bench.executors.DEFAULT_POLICY_TIMEOUT`
    for policies, none for the others); ``allow_code``: let suite files name ``policy:`` planners;
    ``replays``: write a replay page of each configuration's first seed (:mod:`.replays`).

    Returns:
        0 when every job is ok, 1 when some job failed or left no row.
    """
    from .store import Journal
    from .suite import SuiteError, build_jobs

    jobs, suites = build_jobs(list(targets), planners, robots, seeds, duration, allow_code=allow_code,
                              import_timeout=job_timeout)
    if not jobs:
        raise SuiteError("nothing to run")
    name = suites[0].name if suites else jobs[0].scenario.name
    out = Path(out) if out is not None else Path("runs") / f"bench-{slug(name)}"
    journal = Journal(out, resume)
    try:
        return _run(journal, out, jobs, suites, executor=executor, scheduler=scheduler, workers=workers,
                    retries=retries, max_jobs=max_jobs, plots=plots, progress=progress, argv=argv,
                    job_timeout=job_timeout, replays=replays)
    finally:
        journal.close()


def _run(journal: Journal, out: Path, jobs: list[Job], suites, *, executor, scheduler, workers, retries, max_jobs,
         plots: bool, progress: bool, argv, job_timeout=None, replays: bool = False) -> int:
    from .executors import execute
    from .progress import Progress
    from .store import write_csv

    _check_resumable(jobs, journal.rows, out)
    todo = [j for j in jobs if journal.rows.get(j.key, {}).get("status") != "ok"]
    if max_jobs is not None:
        todo = todo[:max_jobs]
    wanted = [j.key for j in jobs]
    shown = Progress(len(todo), bar=sys.stderr.isatty()) if progress and todo else None

    written = [float("-inf")]

    def finished(row: dict) -> None:
        journal.append(row)  # the durable record, every row
        now = time.monotonic()
        if now - written[0] >= CSV_PERIOD:  # the table for people, at most once a second (O(rows) a write)
            write_csv(out / "results.csv", [journal.rows[k] for k in wanted if k in journal.rows])
            written[0] = now
        if shown is not None:
            shown.update(row)

    try:
        execute(todo, finished, executor=executor, workers=workers, scheduler=scheduler, retries=retries,
                job_timeout=job_timeout)
    except KeyboardInterrupt:  # SIGTERM, SIGINT: the workers are stopped; the finished rows are kept
        write_csv(out / "results.csv", [journal.rows[k] for k in wanted if k in journal.rows])
        print(printable(f"bench: stopped with {sum(k in journal.rows for k in wanted)}/{len(wanted)} rows in "
                        f"{out / journal.NAME}; the same command with --resume runs the rest"), file=sys.stderr)
        raise
    finally:
        if shown is not None:
            shown.close()
    rows = [journal.rows[k] for k in wanted if k in journal.rows]
    write_csv(out / "results.csv", rows)
    _write_json(out / "results.json", rows, jobs, suites, executor, retries, argv)
    if replays:
        from .replays import write_replays

        write_replays(out, jobs, rows)
    from .report import write_report

    write_report(out, rows, jobs, suites, figures=plots)
    missing = len(wanted) - len(rows)
    failed = [r for r in rows if r.get("status") != "ok"]
    again = sum(int(r.get("attempts") or 1) > 1 for r in rows)
    print(printable(f"bench: {len(rows)}/{len(wanted)} rows in {out / 'results.csv'}")
          + (f", {len(failed)} failed" if failed else "")
          + (f", {again} retried after a worker died" if again else "")
          + (f", {missing} still to run (--resume)" if missing else ""))
    for r in failed[:5]:
        print(error_line(f"  failed: {'/'.join(str(r[k]) for k in ('scenario', 'planner', 'robots', 'seed'))}: "
                         f"{r['error']}"), file=sys.stderr)
    lost = [j for j in todo if j.key not in journal.rows]  # asked for now, yet no row: never exit 0 on them
    if lost:
        print(error_line(f"bench: error: {len(lost)} of the {len(todo)} jobs run now left no row (first: "
                         f"{'/'.join(map(str, lost[0].key))}); they run again with --resume"), file=sys.stderr)
    return 1 if failed or lost else 0


def _versions() -> dict:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for pkg in ("swarmsearch", "numpy", "scipy", "shapely", "networkx", "matplotlib", "dask", "distributed", "ray"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out


def _write_json(path: Path, rows: list[dict], jobs: list[Job], suites, executor: str, retries: int,
                argv) -> None:
    from .store import atomic_write, row_key

    scen = {}
    for j in jobs:
        scen.setdefault(j.name, {"hash": j.scenario.hash, "source": j.scenario.source,
                                          "variants": {}})
    runs = []
    for r in rows:
        r2 = {k: v for k, v in r.items() if k not in ("visits", "free")}
        runs.append(r2)
        if r.get("scenario_hash"):
            scen[r["scenario"]]["variants"][f"{r['planner']}/{r['robots']}"] = r["scenario_hash"]
    doc = {
        "suites": [{"name": s.name, "source": s.source, "description": s.description} for s in suites],
        "command": list(argv) if argv else None,
        "executor": executor,
        "retries": int(retries),
        "retried": sum(int(r.get("attempts") or 1) > 1 for r in rows),
        "versions": _versions(),
        "scenarios": scen,
        "seeds": {"/".join(map(str, row_key(r))): r.get("seed_value") for r in rows},
        "runs": runs,
    }
    atomic_write(path, json.dumps(doc, indent=1) + "\n")
