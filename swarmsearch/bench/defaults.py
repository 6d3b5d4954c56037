"""The bench's defaults, in a module of their own so that building the command line imports nothing else."""

from __future__ import annotations

__all__ = ["DEFAULT_POLICY_TIMEOUT", "DEFAULT_RETRIES", "EXECUTORS"]

#: Where the jobs run (:mod:`swarmsearch.bench.executors`).
EXECUTORS = ("serial", "process", "dask", "ray")
#: How many times a job whose worker died is run again, unless ``--retries`` says.
DEFAULT_RETRIES = 2
#: Seconds a ``policy:`` job may run, unless ``--job-timeout`` says.
DEFAULT_POLICY_TIMEOUT = 600.0
