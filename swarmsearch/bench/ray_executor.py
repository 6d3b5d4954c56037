"""The ``ray`` executor: the jobs on a Ray cluster (token authentication as Ray 2.61 has it) or a local one,
with time limits and worker deaths handled as :mod:`swarmsearch.bench.executors` describes."""

from __future__ import annotations

import os
import sys
import time
from typing import Callable

from .executors import ExecutorError, failed_row, lost_row, timeout_row, _probe
from .jobs import Job, run_job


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


def run_ray(jobs: list[Job], on_result, workers: int | None, scheduler: str | None, retries: int,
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
