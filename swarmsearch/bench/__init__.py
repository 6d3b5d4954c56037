"""Benchmark harness: suites, jobs, metrics, executors, the results journal, reports and figures.

``swarmsearch bench`` is :func:`swarmsearch.bench.cli.cmd_bench`; :func:`run_bench` does the same from
Python. The names below are imported when first used (so that building the command line, or
``swarmsearch list``, loads no simulator); submodules import their heavy dependencies (matplotlib,
dask, ray) only when used.
"""

from __future__ import annotations

import importlib

#: where each public name lives
_NAMES = {"run_bench": "cli", "COLUMNS": "jobs", "Job": "jobs", "derive_seed": "jobs", "run_job": "jobs",
          "with_planner": "jobs", "with_robots": "jobs", "Suite": "suite", "build_jobs": "suite",
          "list_suites": "suite", "load_suite": "suite"}

__all__ = list(_NAMES)


def __getattr__(name: str):
    module = _NAMES.get(name)
    if module is None:
        raise AttributeError(f"module 'swarmsearch.bench' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_NAMES))
