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
``failed`` with the reason; it is not run again. Every executor enforces it, the clock starting when the
job starts on its worker (not while it waits in a queue): ``serial`` and ``process`` kill its worker
process; ``dask`` cancels its task and restarts its worker through the worker's nanny; ``ray`` cancels
its task with ``force=True``, which ends the worker process running it.

While jobs run, SIGTERM and SIGINT stop the bench in order (:class:`Stopped`, :func:`stop_on_signals`):
the executor's workers, and the dask or Ray cluster it started itself, are shut down before the
signal's exception leaves :func:`execute`; every row that came back is already in the caller's hands.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterable, Iterator

from ..errors import SwarmsearchError, error_line
from .defaults import DEFAULT_POLICY_TIMEOUT, DEFAULT_RETRIES, EXECUTORS
from .jobs import COLUMNS, Job, run_job
from .policy import is_policy

__all__ = ["EXECUTORS", "DEFAULT_RETRIES", "DEFAULT_POLICY_TIMEOUT", "ExecutorError", "Stopped", "execute",
           "failed_row", "job_limit", "lost_row", "stop_on_signals", "timeout_row"]



def job_limit(job: Job, job_timeout: float | None) -> float | None:
    """The time limit of ``job`` [s]: ``job_timeout``, else :data:`DEFAULT_POLICY_TIMEOUT` for a policy,
    else none."""
    if job_timeout is not None:
        return float(job_timeout)
    return DEFAULT_POLICY_TIMEOUT if is_policy(job.planner) else None


class ExecutorError(SwarmsearchError):
    """An executor cannot be used (not installed, scheduler unreachable)."""


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGINT reached the bench while its jobs ran; raised once the executor's workers and the
    cluster it started are shut down.

    Attributes:
        signum: the signal's number.
        exit_code: the conventional exit status, ``128 + signum`` (130 for SIGINT, 143 for SIGTERM).
    """

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = int(signum)
        self.exit_code = 128 + self.signum


#: The signals that stop a bench in order.
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class _SignalStop:
    """The handlers of :func:`stop_on_signals`: the first signal raises :class:`Stopped` in the main
    thread; later ones, which arrive while the workers are being shut down, are ignored (the shutdown is
    not cut short)."""

    def __init__(self) -> None:
        self.saved: dict = {}
        self.caught: int | None = None

    def arm(self) -> None:
        """Install (or install again, after a library such as Ray put its own) the handlers."""
        if threading.current_thread() is not threading.main_thread():
            return  # signals reach the main thread only: a bench driven from a thread keeps Python's
        for sig in STOP_SIGNALS:
            previous = signal.signal(sig, self._handle)
            self.saved.setdefault(sig, previous)

    def _handle(self, signum: int, frame) -> None:
        if self.caught is not None:
            return
        self.caught = signum
        raise Stopped(signum)

    def disarm(self) -> None:
        for sig, previous in self.saved.items():
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        self.saved.clear()


@contextmanager
def stop_on_signals() -> Iterator[_SignalStop]:
    """While inside, SIGTERM and SIGINT raise :class:`Stopped` (a ``KeyboardInterrupt``) in the main
    thread, so that the ``finally`` blocks that shut workers and clusters down run; the previous handlers
    are put back on leaving. Yields the handlers (``.arm()`` installs them again)."""
    stop = _SignalStop()
    stop.arm()
    try:
        yield stop
    except KeyboardInterrupt as exc:  # a library's own (Ray's wait turns any into a bare one): ours again
        if stop.caught is not None and not isinstance(exc, Stopped):
            raise Stopped(stop.caught) from None
        raise
    finally:
        stop.disarm()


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
    with stop_on_signals() as stop:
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
            from .dask_executor import run_dask

            run_dask(jobs, on_result, workers, scheduler, retries, limits)
        else:
            from .ray_executor import run_ray

            run_ray(jobs, on_result, workers, scheduler, retries, limits, stop.arm)


def _watch_parent(parent: int, period: float = 0.5) -> None:
    """Pool-worker initializer: a daemon thread that ends this process when its parent ``parent``
    is gone (the driver killed with SIGKILL cannot shut its pool down, and the workers would wait on
    their queue for ever)."""
    def watch() -> None:
        while True:
            time.sleep(period)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="swarmsearch-parent-watch", daemon=True).start()
    # Ctrl-C reaches the whole process group: the driver stops its workers, a job is not failed by it
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
    except BaseException:  # Stopped (SIGTERM, SIGINT) and the like: no worker outlives the bench
        for p in pools:
            if p is not None:
                _kill(p)
                p.shutdown(wait=False, cancel_futures=True)
        raise
    for p in pools:
        if p is not None:
            p.shutdown(wait=True)


def _probe(address: str, what: str, timeout: float = 5.0) -> None:
    """Fail at once, ``what`` and the address in one line, on a ``host:port`` (after any ``scheme://``)
    nobody listens on: ``ray.init`` would retry for minutes, a dask ``Client`` for its whole timeout."""
    import socket

    host, sep, port = address.partition("://")[2 if "://" in address else 0].rpartition(":")
    if not sep or not port.isdigit():
        return  # "auto", a scheduler file and other forms: left to the library
    try:
        socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=timeout).close()
    except (OSError, ValueError, OverflowError) as exc:
        raise ExecutorError(f"{what} {address!r} ({getattr(exc, 'strerror', None) or exc})") from None
