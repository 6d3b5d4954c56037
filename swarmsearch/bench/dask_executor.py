"""The ``dask`` executor: the jobs on a ``distributed`` cluster, its own ``LocalCluster`` or one at an address,
with time limits and worker deaths handled as :mod:`swarmsearch.bench.executors` describes."""

from __future__ import annotations

import os
import sys
import time

from ..errors import error_line
from .executors import ExecutorError, failed_row, lost_row, timeout_row, _probe
from .jobs import Job, run_job


def _suspicious(keys: list[str], dask_scheduler=None) -> dict:
    """Run on a dask scheduler: the deaths of a worker each task of ``keys`` has seen."""
    return {k: dask_scheduler.tasks[k].suspicious for k in keys if k in dask_scheduler.tasks}


def _allowed_failures(dask_scheduler=None) -> int:
    return int(dask_scheduler.allowed_failures)


def _executing(dask_worker=None) -> list:
    """Run on a dask worker: the keys of the tasks it is running now (not those waiting in its queue)."""
    return [k for k, ts in list(dask_worker.state.tasks.items()) if ts.state in ("executing", "long-running")]


def _poll_period(limits: list) -> float:
    """Seconds between two looks at what the workers run: a tenth of the shortest limit, 0.1 to 1 s."""
    return min(1.0, max(0.1, min(lim for lim in limits if lim is not None) / 10))


def run_dask(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
          limits: list | None = None) -> None:
    """Every job queued at once; a job with a time limit is clocked from when a worker is seen running it
    (every :func:`_poll_period` seconds), and past it its task is cancelled and its worker process ended
    (:func:`_dask_restart`; a thread cannot be stopped otherwise)."""
    try:
        import dask
        from distributed import Client, LocalCluster
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ExecutorError("dask executor: dask[distributed] is not installed (pip install 'dask[distributed]')") from None
    limits = limits or [None] * len(jobs)
    cluster = client = None
    try:
        try:
            if scheduler:
                _probe(scheduler, "dask executor: cannot reach scheduler")
                client = Client(scheduler, timeout="20s")
            else:
                # one task at a time on each one-thread worker: a task it holds is one it runs (so that a
                # worker ended at a job's time limit takes no other job down with it)
                with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                                      "distributed.scheduler.worker-saturation": 1.0}):
                    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                           dashboard_address=None)
                client = Client(cluster)
        except (OSError, ValueError, TypeError) as exc:  # refused, timed out; not an address ("missing port")
            raise ExecutorError(f"dask executor: cannot reach scheduler {scheduler!r} ({exc})") from None
        if scheduler:
            allowed = client.run_on_scheduler(_allowed_failures)
            if allowed != retries:
                print(f"swarmsearch: note: the dask scheduler at {scheduler} runs a job again at most {allowed} "
                      f"times after its worker died (distributed.scheduler.allowed-failures), not --retries "
                      f"{retries}", file=sys.stderr)
        if any(lim is not None for lim in limits):
            client.register_plugin(_dask_importer())
        futures = client.map(run_job, jobs, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        by_key = {f.key: f for f in futures}
        watched = {f.key for f, lim in zip(futures, limits) if lim is not None}  # limited and not yet back
        started: dict = {}  # key -> (time.monotonic() when first seen running, worker address)
        stopped: set = set()  # keys cancelled at their limit (reported already)
        period = _poll_period(limits) if watched else None
        pending = dask_completed(futures)
        while not pending.is_empty():
            batch = pending.next_batch(block=not watched)
            batch = [f for f in batch if f.key not in stopped]
            if batch:
                deaths = client.run_on_scheduler(_suspicious, [f.key for f in batch])
                for f in batch:
                    died = int(deaths.get(f.key, 0))
                    job = jobs[index[f.key]]
                    watched.discard(f.key)
                    try:
                        row = {**f.result(), "attempts": died + 1}
                    except Exception as exc:  # KilledWorker (its workers kept dying), lost connection
                        if type(exc).__name__ == "KilledWorker":
                            row = lost_row(job, died, type(exc).__name__)
                        else:
                            row = failed_row(job, f"{type(exc).__name__}: {exc}", died + 1)
                    on_result(row)
                    f.release()
            elif watched:
                time.sleep(period)
            if watched:
                for key in _dask_expired(client, watched, started, {k: limits[index[k]] for k in watched}):
                    f, (_, address) = by_key[key], started[key]
                    stopped.add(key)
                    watched.discard(key)
                    client.run_on_scheduler(_hold_worker, address)  # not given the next job at the cancel
                    f.cancel()
                    _dask_restart(client, address)
                    deaths = client.run_on_scheduler(_suspicious, [key])
                    on_result(timeout_row(jobs[index[key]], limits[index[key]], int(deaths.get(key, 0)) + 1))
    finally:
        if client is not None:
            client.close(timeout=10)
        if cluster is not None:
            cluster.close(timeout=20)


def _dask_expired(client, watched: set, started: dict, limits: dict) -> list:
    """The keys of ``watched`` past their limit: ``started`` gets the keys seen running for the first time."""
    now = time.monotonic()
    running = client.run(_executing, on_error="return")
    for address, keys in running.items():
        if isinstance(keys, BaseException):
            continue
        for key in keys:
            if key in watched and key not in started:
                started[key] = (now, address)
            elif key in started and started[key][1] != address:  # run again elsewhere (its worker died)
                started[key] = (now, address)
    return [k for k in watched if k in started and now - started[k][0] >= limits[k]]


def _hold_worker(address: str, dask_scheduler=None) -> None:
    """Run on a dask scheduler: take the worker at ``address`` off the workers it sends tasks to, as for a
    paused worker (the worker itself is not told: its memory monitor would resume it)."""
    dask_scheduler.handle_worker_status_change("paused", address, stimulus_id=f"swarmsearch-timeout-{time.time()}")


def _dask_importer():
    """A dask worker plugin that imports the jobs' modules as each worker starts, a restarted one too:
    a job's clock then counts the job, not the imports."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class ImportJobs(WorkerPlugin):
        name = "swarmsearch-import-jobs"

        def setup(self, worker) -> None:
            import importlib

            importlib.import_module("swarmsearch.bench.jobs")

    return ImportJobs()


async def _end_worker() -> None:
    """Run on a dask worker's event loop: end its process at once (a thread running a task cannot be
    stopped). A coroutine, so that ``Client.run(..., wait=False)`` takes it."""
    os._exit(1)


def _dask_restart(client, address: str) -> None:
    """End the dask worker process at ``address``, whose thread still runs a cancelled task; its nanny
    starts a new one (a worker started without a nanny is gone for good)."""
    try:
        client.run(_end_worker, workers=[address], wait=False)
    except Exception as exc:  # the worker gone meanwhile
        print(error_line(f"swarmsearch: note: dask worker {address} could not be stopped ({type(exc).__name__}: "
                         f"{exc}); it may still run a job past its --job-timeout"), file=sys.stderr)
