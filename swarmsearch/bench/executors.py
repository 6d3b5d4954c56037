"""Executors: where the jobs run. All give the same rows, since a job's seed is its identity's.

* ``serial``: in this process, in order; jobs with a time limit (every ``policy:`` job, every job
  with ``job_timeout``) after them, in one supervised worker process (the ``process`` executor's
  machinery with one worker), so that a policy that hangs, exits or kills its process cannot end or
  hang the bench;
* ``process``: ``workers`` worker processes (default one per core), each a one-worker
  :class:`concurrent.futures.ProcessPoolExecutor` fed one job at a time, so the job of a worker that
  dies is known exactly: that worker alone is replaced and the job run again; each worker ends
  itself within a second of its driver's death (a watchdog thread, :func:`_watch_parent`), so a
  killed bench leaves no workers;
* ``dask``: a ``distributed`` cluster at ``scheduler`` (``tcp://host:port``), or a ``LocalCluster``
  of ``workers`` processes; the scheduler itself runs again a task whose worker died, at most
  ``distributed.scheduler.allowed-failures`` times (the bench sets it to ``retries`` on the clusters
  it starts), then the job is recorded as failed (``KilledWorker``);
* ``ray``: a Ray cluster at ``scheduler`` (``host:port`` of its head, ``ray.init(address=...)``; the
  driver's token, where the cluster has token authentication, is found where Ray looks for it:
  ``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH``, ``~/.ray/auth_token``; a refused one is one line), or
  a local one.

A job whose worker died (killed, crashed, out of memory, its node lost) is run again, at most
``retries`` times; after ``retries + 1`` deaths its row is ``failed``. Each row records its
``attempts`` (1 when it ran once). A job that fails in the simulation itself is not run again: it
would fail the same way (its row says why).

A job past its time limit (``job_timeout`` seconds, ``bench --job-timeout``; by default
:data:`DEFAULT_POLICY_TIMEOUT` for ``policy:`` jobs and none for the others) is stopped and its row is
``failed`` with the reason; it is not run again. The ``process`` and ``serial`` executors enforce it
(they kill its worker process); ``dask`` and ``ray`` do not yet (they queue every task at once).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterable

from ..errors import SwarmsearchError
from .jobs import COLUMNS, Job, run_job
from .policy import is_policy

__all__ = ["EXECUTORS", "DEFAULT_RETRIES", "DEFAULT_POLICY_TIMEOUT", "ExecutorError", "execute", "failed_row",
           "job_limit", "lost_row", "timeout_row"]

EXECUTORS = ("serial", "process", "dask", "ray")
#: How many times a job whose worker died is run again, unless ``--retries`` says.
DEFAULT_RETRIES = 2
#: Seconds a ``policy:`` job may run, unless ``--job-timeout`` says.
DEFAULT_POLICY_TIMEOUT = 600.0


def job_limit(job: Job, job_timeout: float | None) -> float | None:
    """The time limit of ``job`` [s]: ``job_timeout``, else :data:`DEFAULT_POLICY_TIMEOUT` for a policy,
    else none."""
    if job_timeout is not None:
        return float(job_timeout)
    return DEFAULT_POLICY_TIMEOUT if is_policy(job.planner) else None


class ExecutorError(SwarmsearchError):
    """An executor cannot be used (not installed, scheduler unreachable)."""


def failed_row(job: Job, error: str, attempts: int = 1) -> dict:
    """The row of a job that did not come back."""
    row = {c: None for c in COLUMNS}
    row.update(dict(zip(("scenario", "planner", "robots", "seed"), job.key)), body=job.body_name)
    row.update(status="failed", error=" ".join(error.split()), suite=job.suite, duration=job.duration,
               seed_value=job.seed, curve_t=[], curve=[], attempts=int(attempts))
    return row


def lost_row(job: Job, attempts: int, detail: str = "") -> dict:
    """The row of a job whose worker died on each of its ``attempts``."""
    times = "once" if attempts == 1 else f"{attempts} times"
    return failed_row(job, f"worker died {times} while running this job (killed or crashed)"
                      + (f": {detail}" if detail else ""), attempts)


def timeout_row(job: Job, limit: float, attempts: int = 1) -> dict:
    """The row of a job stopped at its time limit."""
    return failed_row(job, f"timed out: still running after {limit:g} s (--job-timeout), stopped", attempts)


def execute(jobs: Iterable[Job], on_result: Callable[[dict], None], executor: str = "process",
            workers: int | None = None, scheduler: str | None = None, retries: int = DEFAULT_RETRIES,
            job_timeout: float | None = None) -> None:
    """Run ``jobs``, calling ``on_result(row)`` in this process as each finishes.

    Args:
        jobs: the jobs.
        on_result: called once per job with its row (failed jobs included), ``row["attempts"]``
            the times it was started.
        executor: one of :data:`EXECUTORS`.
        workers: worker count (default: one per core; ignored by ``serial``).
        scheduler: address of a dask scheduler or a ray cluster (default: start a local one).
        retries: times a job whose worker died is run again (``>= 0``).
        job_timeout: seconds each job may run (default: :data:`DEFAULT_POLICY_TIMEOUT` for policies,
            no limit for the others); a job past it is stopped and its row failed.

    Raises:
        ExecutorError: unknown executor, missing package, unreachable scheduler.
    """
    jobs = list(jobs)
    if executor not in EXECUTORS:
        raise ExecutorError(f"unknown executor {executor!r}; expected one of {', '.join(EXECUTORS)}")
    if retries < 0:
        raise ExecutorError(f"retries: must be 0 or more, got {retries}")
    if job_timeout is not None and not 0 < job_timeout < float("inf"):
        raise ExecutorError(f"job_timeout: must be a positive number of seconds, got {job_timeout}")
    if not jobs:
        return
    limits = [job_limit(j, job_timeout) for j in jobs]
    if executor == "serial":
        for j, lim in zip(jobs, limits):
            if lim is None:  # in this process: as fast as it ever was
                on_result({**run_job(j), "attempts": 1})
        watched = [(j, lim) for j, lim in zip(jobs, limits) if lim is not None]
        if watched:  # in one supervised worker process
            _process([j for j, _ in watched], on_result, 1, retries, [lim for _, lim in watched])
    elif executor == "process":
        _process(jobs, on_result, workers or os.cpu_count() or 1, retries, limits)
    elif executor == "dask":
        _dask(jobs, on_result, workers, scheduler, retries, limits)
    else:
        _ray(jobs, on_result, workers, scheduler, retries, limits)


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


def _warm() -> None:
    """Run first by a new worker of a job with a time limit: its start-up (imports) ends with it."""


def _kill(pool: ProcessPoolExecutor) -> None:
    """Kill the worker processes of ``pool`` (its running job is then a ``BrokenProcessPool``)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            proc.kill()
        except (OSError, AttributeError):
            pass


def _process(jobs: list[Job], on_result, workers: int, retries: int, limits: list | None = None) -> None:
    """``workers`` one-process pools, each running one job at a time: a pool that breaks lost the
    one job it ran, which goes back to the end of the queue (or fails after ``retries + 1`` tries).
    A job running past its limit (``limits[i]`` seconds, ``None``: none) has its worker killed and
    fails, without another try."""
    queue = deque(range(len(jobs)))
    tries = [0] * len(jobs)
    limits = limits or [None] * len(jobs)
    pools: list[ProcessPoolExecutor | None] = [None] * min(workers, len(jobs))
    running: dict = {}  # future -> (slot, job index)
    deadline: dict = {}  # future -> time.monotonic() past which it is stopped
    warming: dict = {}  # a new worker's warm-up future -> the job's future after it
    expired: set[int] = set()  # jobs whose worker was killed at their time limit

    def feed(slot: int) -> None:
        if not queue:
            return
        i = queue.popleft()
        warm = None
        if pools[slot] is None:
            pools[slot] = _pool(1)
            warm = pools[slot].submit(_warm) if limits[i] is not None else None
        tries[i] += 1
        f = pools[slot].submit(run_job, jobs[i])
        running[f] = (slot, i)
        if warm is not None:  # the clock starts once the new worker is up (its imports are not the job's)
            warming[warm] = f
        elif limits[i] is not None:  # the worker is up: the job starts now
            deadline[f] = time.monotonic() + limits[i]

    try:
        for slot in range(len(pools)):
            feed(slot)
        while running:
            soon = min((deadline[f] for f in running if f in deadline), default=None)
            done, _ = wait(list(running) + list(warming),
                           timeout=None if soon is None else max(0.0, soon - time.monotonic()),
                           return_when=FIRST_COMPLETED)
            now = time.monotonic()
            for w in [w for w in warming if w in done]:
                f = warming.pop(w)
                if f in running and not f.done():
                    deadline[f] = now + limits[running[f][1]]
            for f, (slot, i) in running.items():
                if f not in done and f in deadline and now >= deadline[f]:
                    del deadline[f]
                    expired.add(i)
                    _kill(pools[slot])  # its future ends as a BrokenProcessPool
            for f in [f for f in done if f in running]:
                slot, i = running.pop(f)
                deadline.pop(f, None)
                try:
                    row = {**f.result(), "attempts": tries[i]}
                except BrokenProcessPool:
                    pools[slot].shutdown(wait=True)
                    pools[slot] = None
                    if i in expired:
                        row = timeout_row(jobs[i], limits[i], tries[i])
                    elif tries[i] <= retries:
                        queue.append(i)
                        row = None
                    else:
                        row = lost_row(jobs[i], tries[i])
                except (Exception, SystemExit) as exc:  # unpicklable result and the like
                    row = failed_row(jobs[i], f"{type(exc).__name__}: {exc}", tries[i])
                if row is not None:
                    on_result(row)
                feed(slot)  # a job put back is taken at once when the queue was empty: no slot idles
    except BaseException:
        for p in pools:
            if p is not None:
                p.shutdown(wait=False, cancel_futures=True)
        raise
    for p in pools:
        if p is not None:
            p.shutdown(wait=True)


def _suspicious(keys: list[str], dask_scheduler=None) -> dict:
    """Run on a dask scheduler: the deaths of a worker each task of ``keys`` has seen."""
    return {k: dask_scheduler.tasks[k].suspicious for k in keys if k in dask_scheduler.tasks}


def _allowed_failures(dask_scheduler=None) -> int:
    return int(dask_scheduler.allowed_failures)


def _dask(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
          limits: list | None = None) -> None:  # limits: not enforced on dask (every task is queued at once)
    try:
        import dask
        from distributed import Client, LocalCluster
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ExecutorError("dask executor: dask[distributed] is not installed (pip install 'dask[distributed]')") from None
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
                cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                       dashboard_address=None)
            client = Client(cluster)
    except OSError as exc:
        raise ExecutorError(f"dask executor: cannot reach scheduler {scheduler!r} ({exc})") from None
    try:
        if scheduler:
            allowed = client.run_on_scheduler(_allowed_failures)
            if allowed != retries:
                print(f"swarmsearch: note: the dask scheduler at {scheduler} runs a job again at most {allowed} "
                      f"times after its worker died (distributed.scheduler.allowed-failures), not --retries "
                      f"{retries}", file=sys.stderr)
        futures = client.map(run_job, jobs, pure=False)
        index = {f.key: j for f, j in zip(futures, jobs)}
        for batch in dask_completed(futures).batches():
            deaths = client.run_on_scheduler(_suspicious, [f.key for f in batch])
            for f in batch:
                died = int(deaths.get(f.key, 0))
                try:
                    row = {**f.result(), "attempts": died + 1}
                except Exception as exc:  # KilledWorker (its workers kept dying), lost connection
                    job = index[f.key]
                    if type(exc).__name__ == "KilledWorker":
                        row = lost_row(job, died, type(exc).__name__)
                    else:
                        row = failed_row(job, f"{type(exc).__name__}: {exc}", died + 1)
                on_result(row)
                f.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _probe_ray(address: str, timeout: float = 5.0) -> None:
    """Fail at once on a ``host:port`` (or ``ray://host:port``) nobody listens on: ``ray.init`` would
    retry for minutes."""
    import socket

    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return  # "auto" and other forms: left to ray
    try:
        socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        raise ExecutorError(f"ray executor: cannot reach cluster {address!r} ({exc.strerror or exc})") from None


#: Ray reads it at import: "0" puts a local Ray's node on 127.0.0.1 (and refuses other nodes).
_RAY_LOOPBACK = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _ray_lost() -> tuple[type, ...]:
    """Ray's errors for a task whose worker process or node went away."""
    import ray.exceptions as rx

    return (rx.WorkerCrashedError, rx.NodeDiedError, rx.LocalRayletDiedError, rx.OutOfMemoryError,
            rx.ObjectLostError)


def _ray_token_source() -> str:
    """Where this process's Ray reads its token (Ray's order): ``RAY_AUTH_TOKEN``, else the file
    ``RAY_AUTH_TOKEN_PATH`` names, else ``~/.ray/auth_token``."""
    if os.environ.get("RAY_AUTH_TOKEN"):
        return "RAY_AUTH_TOKEN"
    if os.environ.get("RAY_AUTH_TOKEN_PATH"):
        return f"RAY_AUTH_TOKEN_PATH={os.environ['RAY_AUTH_TOKEN_PATH']}"
    return "~/.ray/auth_token"


def _ray_token_error(scheduler: str | None, exc: Exception) -> str:
    """One line for a cluster that refused this driver's token (or its lack of one)."""
    text = str(exc)
    if "InvalidAuthToken" in text:
        why = "the token is not the cluster's"
    elif "RAY_AUTH_TOKEN_PATH is set" in text:
        why = "RAY_AUTH_TOKEN_PATH names no readable token"
    else:
        why = "no token, or the cluster has token authentication disabled"
    return (f"ray executor: cluster {scheduler!r} refused this driver ({why}; token looked for in "
            f"{_ray_token_source()}): put the head's token (`ray get-auth-token` there) in ~/.ray/auth_token "
            f"or a file named by RAY_AUTH_TOKEN_PATH")


def _ray(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
         limits: list | None = None) -> None:  # limits: not enforced on ray (every task is queued at once)
    loopback = not scheduler and "ray" not in sys.modules
    saved = os.environ.get(_RAY_LOOPBACK)
    if loopback:  # a Ray of its own is one machine's: on loopback (Ray gives a node its network address otherwise)
        os.environ[_RAY_LOOPBACK] = "0"
    try:
        try:
            import ray
        except ImportError:
            raise ExecutorError("ray executor: ray is not installed (pip install ray)") from None
        started = not ray.is_initialized()
        if started:
            try:
                if scheduler:
                    _probe_ray(scheduler)
                    ray.init(address=scheduler, log_to_driver=False)
                else:
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            except ray.exceptions.AuthenticationError as exc:  # a ConnectionError too: caught first
                raise ExecutorError(_ray_token_error(scheduler, exc)) from None
            except ConnectionError as exc:
                raise ExecutorError(f"ray executor: cannot reach cluster {scheduler!r} ({exc})") from None
    finally:
        if loopback:  # read by ray at its import and by the processes ray.init started: not kept
            if saved is None:
                os.environ.pop(_RAY_LOOPBACK, None)
            else:
                os.environ[_RAY_LOOPBACK] = saved
    lost = _ray_lost()
    try:
        remote = ray.remote(max_retries=0, num_cpus=1)(run_job)  # the bench retries: it counts attempts
        tries = [0] * len(jobs)

        def submit(i: int):
            tries[i] += 1
            return remote.remote(jobs[i])

        refs = {submit(i): i for i in range(len(jobs))}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            if len(refs) > 1:  # and all the others already finished
                more, _ = ray.wait([r for r in refs if r not in done], num_returns=len(refs) - 1, timeout=0)
                done = done + more
            for ref in done:
                i = refs.pop(ref)
                try:
                    row = {**ray.get(ref), "attempts": tries[i]}
                except lost as exc:
                    if tries[i] <= retries:
                        refs[submit(i)] = i
                        continue
                    row = lost_row(jobs[i], tries[i], type(exc).__name__)
                except Exception as exc:
                    row = failed_row(jobs[i], f"{type(exc).__name__}: {exc}", tries[i])
                on_result(row)
    finally:
        if started:
            ray.shutdown()
