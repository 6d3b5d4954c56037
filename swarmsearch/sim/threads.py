"""Running compiled work over the envs on every core: the env axis cut into contiguous chunks, one a thread.

The batched step's kernels are compiled with ``nogil=True``: a call releases the interpreter lock for as
long as it runs, so T Python threads calling the same kernel on T disjoint env ranges run on T cores. The
caller's thread runs the first chunk and a small persistent pool (:class:`concurrent.futures.ThreadPoolExecutor`,
``T - 1`` workers, made on first use) the others. Each env's laws read and write only that env's rows and
its own random streams, so a chunked run gives the same bits as one call over every env, for any count
of threads; what the chunks report (counts, flags) is combined after they have all finished (sums and
minima, in no particular order and with the same result in any).

The thread count follows numba's (:func:`numba.get_num_threads`, ``NUMBA_NUM_THREADS`` by default: every
core), unless :func:`set_threads` has fixed one. Small batches run as a single call on the caller's
thread: below :data:`MIN_ROBOTS` robot-steps per chunk, handing a chunk to a thread costs more than it saves.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Callable, Sequence

__all__ = ["MIN_ROBOTS", "bounds", "n_threads", "run", "set_threads", "threads"]

#: The least robots (envs times robots per env) a chunk holds: a smaller batch is cut into fewer chunks,
#: down to a single call on the caller's thread (handing a chunk to a thread costs some 10-20 µs).
MIN_ROBOTS = 512

_fixed: int | None = None
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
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


def _executor(workers: int) -> ThreadPoolExecutor:
    """The persistent pool, with at least ``workers`` threads (grown by replacing it)."""
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < workers:
            old = _pool
            _pool, _pool_size = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="swarmsearch-env"), workers
            if old is not None:
                old.shutdown(wait=False)
        return _pool


def run(fn: Callable, calls: Sequence[tuple]) -> list:
    """``fn(*calls[i])`` for every chunk ``i``, the first on this thread, the others on the pool, and wait
    for all of them (an exception of any is raised after every chunk has finished).

    ``fn`` should release the interpreter lock (a numba function compiled with ``nogil=True``) and the
    chunks should write disjoint arrays, or the threads gain nothing.

    Returns:
        ``[fn(*calls[0]), fn(*calls[1]), ...]``, in the order of ``calls``.
    """
    if len(calls) == 1:
        return [fn(*calls[0])]
    pool = _executor(len(calls) - 1)
    futures = [pool.submit(fn, *args) for args in calls[1:]]
    try:
        first = fn(*calls[0])
    except BaseException:
        wait(futures)
        raise
    return [first] + [f.result() for f in futures]
