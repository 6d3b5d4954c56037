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
            _dask(jobs, on_result, workers, scheduler, retries, limits)
        else:
            _ray(jobs, on_result, workers, scheduler, retries, limits, stop.arm)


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


def _dask(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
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


def _probe_ray(address: str, timeout: float = 5.0) -> None:
    """:func:`_probe` for a Ray address (``host:port`` or ``ray://host:port``)."""
    _probe(address, "ray executor: cannot reach cluster", timeout)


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


def _streamed(job: Job):
    """A job as a Ray generator task: ``None`` the moment it starts on its worker (its time limit's
    clock starts then), then its row."""
    yield None
    yield run_job(job)


def _ray(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
         limits: list | None = None, arm: Callable[[], None] | None = None) -> None:
    """Every job submitted at once, as a generator task (:func:`_streamed`) whose first item says it
    started; past its limit, a job's task is cancelled with ``force=True`` (its worker process ends).
    ``arm`` installs the bench's signal handlers again once ``ray.init`` has put Ray's own."""
    limits = limits or [None] * len(jobs)
    loopback = not scheduler and "ray" not in sys.modules
    saved = os.environ.get(_RAY_LOOPBACK)
    if loopback:  # a Ray of its own is one machine's: on loopback (Ray gives a node its network address otherwise)
        os.environ[_RAY_LOOPBACK] = "0"
    started = False
    try:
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
                except (ConnectionError, ValueError) as exc:  # refused; not an address ("Invalid address format")
                    raise ExecutorError(f"ray executor: cannot reach cluster {scheduler!r} ({exc})") from None
                if arm is not None:  # ray.init put a SIGTERM handler of its own (sys.exit(15)): ours again
                    arm()
        finally:
            if loopback:  # read by ray at its import and by the processes ray.init started: not kept
                if saved is None:
                    os.environ.pop(_RAY_LOOPBACK, None)
                else:
                    os.environ[_RAY_LOOPBACK] = saved
        _ray_run(ray, jobs, on_result, retries, limits)
    finally:
        if started:
            ray.shutdown()


def _ray_run(ray, jobs: list[Job], on_result, retries: int, limits: list) -> None:
    """The jobs on an initialised Ray: rows as they come, dead workers' jobs again, limits enforced."""
    lost = _ray_lost()
    remote = ray.remote(max_retries=0, num_cpus=1)(_streamed)  # the bench retries: it counts attempts
    tries = [0] * len(jobs)

    def submit(i: int):
        tries[i] += 1
        return remote.remote(jobs[i])

    refs = {submit(i): i for i in range(len(jobs))}
    deadline: dict = {}  # a started job's generator -> time.monotonic() past which it is stopped
    begun: set = set()  # the generators whose start was seen
    while refs:
        soon = min(deadline.values(), default=None)
        wait = None if soon is None else max(0.0, soon - time.monotonic())
        done, _ = ray.wait(list(refs), num_returns=1, timeout=wait)
        if done and len(refs) > 1:  # and all the others already finished
            more, _ = ray.wait([r for r in refs if r not in done], num_returns=len(refs) - 1, timeout=0)
            done = done + more
        now = time.monotonic()
        for ref in done:
            i = refs[ref]
            try:
                value = ray.get(next(ref))
            except lost as exc:
                del refs[ref]
                deadline.pop(ref, None)
                if tries[i] <= retries:
                    refs[submit(i)] = i
                    continue
                row = lost_row(jobs[i], tries[i], type(exc).__name__)
            except Exception as exc:  # the job's own error, or an unpicklable result
                del refs[ref]
                deadline.pop(ref, None)
                row = failed_row(jobs[i], f"{type(exc).__name__}: {exc}", tries[i])
            else:
                if ref not in begun:  # it started now: its clock too
                    begun.add(ref)
                    if limits[i] is not None:
                        deadline[ref] = now + limits[i]
                    continue
                del refs[ref]
                deadline.pop(ref, None)
                row = {**value, "attempts": tries[i]}
            on_result(row)
        for ref in [r for r, end in deadline.items() if end <= now and r in refs]:
            i = refs.pop(ref)
            del deadline[ref]
            ray.cancel(ref, force=True)  # ends the worker process running it
            on_result(timeout_row(jobs[i], limits[i], tries[i]))
