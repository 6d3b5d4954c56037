"""Executors: where the jobs run. All give the same rows, since a job's seed is its identity's.

* ``serial``: in this process, in order;
* ``process``: a :class:`concurrent.futures.ProcessPoolExecutor` (default one worker per core); a
  worker that dies breaks the pool, so the jobs then unfinished are rerun one pool each, and the one
  whose worker dies again is recorded as failed; each worker ends itself within a second of its
  driver's death (a watchdog thread, :func:`_watch_parent`), so a killed bench leaves no workers;
* ``dask``: a ``distributed`` cluster at ``scheduler``, or a ``LocalCluster`` of ``workers``
  processes; a job whose workers keep dying (``KilledWorker``) is recorded as failed;
* ``ray``: a Ray cluster at ``scheduler`` (``ray.init(address=...)``), or a local one.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterable

from ..errors import SwarmsearchError
from .jobs import COLUMNS, Job, run_job

__all__ = ["EXECUTORS", "ExecutorError", "execute", "failed_row"]

EXECUTORS = ("serial", "process", "dask", "ray")


class ExecutorError(SwarmsearchError):
    """An executor cannot be used (not installed, scheduler unreachable)."""


def failed_row(job: Job, error: str) -> dict:
    """The row of a job that did not come back (its worker died)."""
    row = {c: None for c in COLUMNS}
    row.update(dict(zip(("scenario", "planner", "robots", "seed"), job.key)), body=job.body_name)
    row.update(status="failed", error=" ".join(error.split()), suite=job.suite, duration=job.duration,
               seed_value=job.seed, curve_t=[], curve=[])
    return row


def execute(jobs: Iterable[Job], on_result: Callable[[dict], None], executor: str = "process",
            workers: int | None = None, scheduler: str | None = None) -> None:
    """Run ``jobs``, calling ``on_result(row)`` in this process as each finishes.

    Args:
        jobs: the jobs.
        on_result: called once per job with its row (failed jobs included).
        executor: one of :data:`EXECUTORS`.
        workers: worker count (default: one per core; ignored by ``serial``).
        scheduler: address of a dask scheduler or a ray cluster (default: start a local one).

    Raises:
        ExecutorError: unknown executor, missing package, unreachable scheduler.
    """
    jobs = list(jobs)
    if executor not in EXECUTORS:
        raise ExecutorError(f"unknown executor {executor!r}; expected one of {', '.join(EXECUTORS)}")
    if not jobs:
        return
    if executor == "serial":
        for j in jobs:
            on_result(run_job(j))
    elif executor == "process":
        _process(jobs, on_result, workers or os.cpu_count() or 1)
    elif executor == "dask":
        _dask(jobs, on_result, workers, scheduler)
    else:
        _ray(jobs, on_result, workers, scheduler)


def _watch_parent(parent: int, period: float = 0.5) -> None:
    """Pool-worker initializer: a daemon thread that ends this process when its parent ``parent``
    is gone (the driver killed with SIGKILL cannot shut its pool down, and the workers would wait on
    their queue for ever)."""
    import threading
    import time

    def watch() -> None:
        while True:
            time.sleep(period)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="swarmsearch-parent-watch", daemon=True).start()


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_watch_parent, initargs=(os.getpid(),))


def _process(jobs: list[Job], on_result, workers: int) -> None:
    broken = _run_pool(jobs, on_result, min(workers, len(jobs)))
    for job in broken:  # rerun each unfinished job alone: only the culprit dies again
        if _run_pool([job], on_result, 1):
            on_result(failed_row(job, "worker process died (killed or crashed) while running this job"))


def _run_pool(jobs: list[Job], on_result, workers: int) -> list[Job]:
    """Run in one pool; returns the jobs lost to a broken pool."""
    lost: list[Job] = []
    pool = _pool(workers)
    try:
        futures = {pool.submit(run_job, j): j for j in jobs}
        for f in as_completed(futures):
            try:
                row = f.result()
            except BrokenProcessPool:
                lost.append(futures[f])
                continue
            except Exception as exc:  # unpicklable result and the like
                row = failed_row(futures[f], f"{type(exc).__name__}: {exc}")
            on_result(row)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return lost


def _dask(jobs: list[Job], on_result, workers: int | None, scheduler: str | None) -> None:
    try:
        from distributed import Client, LocalCluster
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ExecutorError("dask executor: dask[distributed] is not installed (pip install 'dask[distributed]')") from None
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                   dashboard_address=None)
            client = Client(cluster)
    except OSError as exc:
        raise ExecutorError(f"dask executor: cannot reach scheduler {scheduler!r} ({exc})") from None
    try:
        futures = client.map(run_job, jobs, pure=False)
        index = {f.key: j for f, j in zip(futures, jobs)}
        for f in dask_completed(futures):
            try:
                row = f.result()
            except Exception as exc:  # KilledWorker, lost connection
                row = failed_row(index[f.key], f"{type(exc).__name__}: {exc}")
            on_result(row)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _ray(jobs: list[Job], on_result, workers: int | None, scheduler: str | None) -> None:
    try:
        import ray
    except ImportError:
        raise ExecutorError("ray executor: ray is not installed (pip install ray)") from None
    started = not ray.is_initialized()
    if started:
        ray.init(address=scheduler, num_cpus=None if scheduler else workers, include_dashboard=False,
                 log_to_driver=False)
    try:
        remote = ray.remote(max_retries=0)(run_job)
        refs = {remote.remote(j): j for j in jobs}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    row = ray.get(ref)
                except Exception as exc:  # worker crashed
                    row = failed_row(refs[ref], f"{type(exc).__name__}: {exc}")
                on_result(row)
    finally:
        if started:
            ray.shutdown()
