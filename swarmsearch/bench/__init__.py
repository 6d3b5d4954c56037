"""Benchmark harness: suites, jobs, metrics, executors, the results journal, reports and figures.

``swarmsearch bench`` is :func:`swarmsearch.bench.cli.cmd_bench`; :func:`run_bench` does the same from
Python. Submodules import their heavy dependencies (matplotlib, dask, ray) only when used.
"""

from __future__ import annotations

from .cli import run_bench
from .jobs import COLUMNS, Job, derive_seed, run_job, with_planner, with_robots
from .suite import Suite, build_jobs, list_suites, load_suite

__all__ = ["run_bench", "COLUMNS", "Job", "derive_seed", "run_job", "with_planner", "with_robots", "Suite",
           "build_jobs", "list_suites", "load_suite"]
