"""Running compiled work over the envs on every core: the env axis cut into contiguous chunks, one a thread.

The batched step's kernels are compiled with ``nogil=True``: a call releases the interpreter lock for as
long as it runs, so T Python threads calling the same kernel on T disjoint env ranges run on T cores. The
caller's thread runs the first chunk and ``T - 1`` persistent worker threads (made on first use) the
others. A hand-off is a pair of semaphores; around it each side spins for a while (about a millisecond, in
compiled code without the interpreter lock) on a counter the other side sets, so that a thread which had
only just finished is not put to sleep and woken again between two steps: waking a sleeping thread costs
some 50 µs on a virtual machine, a spinning one about 14 µs. A second caller, on another thread, while the
workers serve one, runs its chunks in turn on its own thread. Each env's laws read and write only that env's rows and
its own random streams, so a chunked run gives the same bits as one call over every env, for any count
of threads; what the chunks report (counts, flags) is combined after they have all finished (sums and
minima, in no particular order and with the same result in any).

The thread count follows numba's (:func:`numba.get_num_threads`, ``NUMBA_NUM_THREADS`` by default: every
core), unless :func:`set_threads` has fixed one. Small batches run as a single call on the caller's
thread: below :data:`MIN_ROBOTS` robot-steps per chunk, handing a chunk to a thread costs more than it saves.
"""

from __future__ import annotations

import threading
import os
from typing import Callable, Sequence

__all__ = ["MIN_ROBOTS", "bounds", "n_threads", "run", "set_threads", "threads"]

#: The least robots (envs times robots per env) a chunk holds: a smaller batch is cut into fewer chunks,
#: down to a single call on the caller's thread (handing a chunk to a thread costs some 15 µs).
MIN_ROBOTS = 512

_fixed: int | None = None
#: Iterations (about a millisecond) a thread spins for the other side of a hand-off before it sleeps.
SPIN = 2_000_000

_workers: list["_Worker"] = []
_workers_pid = -1
_busy = threading.Lock()  # held by the caller whose chunks the workers run
_lock = threading.Lock()
_bounds: dict[tuple[int, int, int, int], tuple[tuple[int, int], ...]] = {}


def set_threads(count: int | None) -> None:
    """Fix the number of threads the chunked kernels use (``None``: follow :func:`numba.get_num_threads`).

    Args:
        count: a whole number >= 1, or ``None``.

    Raises:
        ValueError: ``count`` is not ``None`` nor a whole number >= 1.
    """
    global _fixed
    if count is not None and (isinstance(count, bool) or not isinstance(count, int) or count < 1):
        raise ValueError(f"threads must be a whole number >= 1 or None, got {count!r}")
    _fixed = count


def n_threads() -> int:
    """The number of threads chunked kernels use now: :func:`set_threads`'s, else numba's
    (:func:`numba.get_num_threads`, ``NUMBA_NUM_THREADS`` unless :func:`numba.set_num_threads` changed it)."""
    if _fixed is not None:
        return _fixed
    import numba

    return numba.get_num_threads()


class threads:
    """A context manager that fixes the thread count for a block (``with threads(2): ...``) and restores
    the setting it found."""

    def __init__(self, count: int | None) -> None:
        self.count = count

    def __enter__(self) -> "threads":
        self._before = _fixed
        set_threads(self.count)
        return self

    def __exit__(self, *exc) -> None:
        set_threads(self._before)


def bounds(n_envs: int, robots_per_env: int, count: int | None = None) -> tuple[tuple[int, int], ...]:
    """The env chunks ``((lo, hi), ...)`` of a batch: contiguous, in order, covering ``0 .. n_envs - 1``,
    sizes differing by at most one env.

    Args:
        n_envs: E; robots_per_env: N (the work of an env).
        count: threads to cut for (``None``: :func:`n_threads`).

    Returns:
        At most ``count`` chunks, each of at least :data:`MIN_ROBOTS` robots (at least one env): a single
        chunk ``((0, E),)`` for a small batch.
    """
    if n_envs < 2 or n_envs * robots_per_env < 2 * MIN_ROBOTS:
        return ((0, n_envs),)
    key = (n_envs, robots_per_env, n_threads() if count is None else count, MIN_ROBOTS)
    cut = _bounds.get(key)
    if cut is None:
        t = min(key[2], n_envs, (n_envs * robots_per_env) // MIN_ROBOTS)
        q, r = divmod(n_envs, t)
        ends = [0]
        for i in range(t):
            ends.append(ends[-1] + q + (1 if i < r else 0))
        cut = _bounds[key] = tuple((ends[i], ends[i + 1]) for i in range(t))
    return cut


class _Worker:
    """A persistent thread that runs one posted call at a time (see the module docstring)."""

    def __init__(self, index: int) -> None:
        import numpy as np

        self.posted = np.zeros(1, dtype=np.int64)  # calls posted so far, set by the caller
        self.finished = np.zeros(1, dtype=np.int64)  # calls finished so far, set by this thread
        self.go, self.done = threading.Semaphore(0), threading.Semaphore(0)
        self.count = 0
        self.job: tuple | None = None
        self.outcome: tuple = (None, None)
        threading.Thread(target=self._loop, name=f"swarmsearch-env-{index}", daemon=True).start()

    def _loop(self) -> None:
        spin = _spin_kernel()
        seen = 0
        while True:
            spin(self.posted, seen + 1, SPIN)  # a hint only: the semaphore is the hand-off
            self.go.acquire()
            seen += 1
            fn, args = self.job
            try:
                self.outcome = (fn(*args), None)
            except BaseException as e:  # handed to the caller, which raises it
                self.outcome = (None, e)
            self.job = None
            self.done.release()  # before the counter: a caller that sees it finds the semaphore released
            self.finished[0] = seen

    def post(self, fn: Callable, args: tuple) -> None:
        self.job = (fn, args)
        self.count += 1
        self.go.release()  # before the counter, as above
        self.posted[0] = self.count

    def wait(self) -> tuple:
        """``(result, exception)`` of the call posted last."""
        _spin_kernel()(self.finished, self.count, SPIN)
        self.done.acquire()
        return self.outcome


def _spin_kernel():
    """The compiled spin: ``spin(counter, value, limit)`` waits (at most ``limit`` iterations, without the
    interpreter lock) until ``counter[0] == value``; returns whether it saw it."""
    global _SPIN_KERNEL
    if _SPIN_KERNEL is None:
        from numba import njit, types
        from numba.extending import intrinsic

        @intrinsic
        def barrier(typingctx):
            """A compiler barrier (an empty instruction that may touch memory): the counter is read anew
            on each iteration, not once before the loop."""
            from llvmlite import ir

            def codegen(context, builder, signature, args):
                builder.call(ir.InlineAsm(ir.FunctionType(ir.VoidType(), []), "", "~{memory}", side_effect=True), [])
                return context.get_dummy_value()

            return types.void(), codegen

        @njit(cache=True, nogil=True)
        def spin(counter, value, limit):
            for _ in range(limit):
                if counter[0] == value:
                    return True
                barrier()
            return counter[0] == value

        _SPIN_KERNEL = spin
    return _SPIN_KERNEL


_SPIN_KERNEL = None


def _pool(workers: int) -> list[_Worker]:
    """The persistent workers, at least ``workers`` of them (made anew in a forked child, which has none
    of its parent's threads)."""
    global _workers, _workers_pid
    with _lock:
        if _workers_pid != os.getpid():
            _workers, _workers_pid = [], os.getpid()
        while len(_workers) < workers:
            _workers.append(_Worker(len(_workers)))
        return _workers


def run(fn: Callable, calls: Sequence[tuple]) -> list:
    """``fn(*calls[i])`` for every chunk ``i``, the first on this thread, the others on the workers, and wait
    for all of them (an exception of any is raised after every chunk has finished).

    ``fn`` should release the interpreter lock (a numba function compiled with ``nogil=True``) and the
    chunks should write disjoint arrays, or the threads gain nothing.

    Returns:
        ``[fn(*calls[0]), fn(*calls[1]), ...]``, in the order of ``calls``.
    """
    if len(calls) == 1:
        return [fn(*calls[0])]
    if not _busy.acquire(blocking=False):  # the workers serve another caller now: these chunks in turn, here
        return [fn(*args) for args in calls]
    try:
        return _run_on_workers(fn, calls)
    finally:
        _busy.release()


def _run_on_workers(fn: Callable, calls: Sequence[tuple]) -> list:
    workers = _pool(len(calls) - 1)
    for w, args in zip(workers, calls[1:]):
        w.post(fn, args)
    error = None
    try:
        first = fn(*calls[0])
    except BaseException as e:
        first, error = None, e
    results = [first]
    for w in workers[:len(calls) - 1]:
        value, failed = w.wait()
        results.append(value)
        error = error or failed
    if error is not None:
        raise error
    return results
