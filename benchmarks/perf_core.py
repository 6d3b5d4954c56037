"""The batched core against two hand-written numba loops of the same laws, in one run.

64 envs x 64 Lorenz robots in a 20 m square, coverage on, no communication. Prints JSON with the
robot-steps per second of ``Simulator.step`` and of the loops of ``benchmarks/yardstick_numba.py``:
``yardstick`` (marks the sensor disk, as the simulator does) and ``cell_loop`` (marks only the cell
under each robot, the least a coverage step can do), and the ratios ``ratio_yardstick``,
``ratio_cell_loop``.

``thread_scaling`` is the step's rate on 1, 2, ..., ``--max-threads`` threads (env chunks,
:mod:`swarmsearch.sim.threads`; default every core), measured in interleaved rounds (one block of each
count per round, best block kept), with ``speedup`` over one thread; ``spin_speedup`` is the same for a
compiled loop that shares nothing (what the machine gives T threads at that moment: on a shared machine,
less than T); ``simd_speedup`` the same for a SIMD multiply-add loop (near 1 where the logical cores share
one core's vector units); ``independent_speedup`` that of T simulators that share nothing, each stepped on a
thread of its own (the ceiling of the chunked step on this machine); ``handoff_us`` the median time of
handing an empty call to the pool's thread and waiting for it, against one call alone.

Usage: ``python benchmarks/perf_core.py [--envs 64] [--robots 64] [--steps 50] [--max-threads T]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import time  # noqa: E402

import numpy as np  # noqa: E402
import perf_common as pc  # noqa: E402

import swarmsearch as ss  # noqa: E402
from swarmsearch.sim import threads  # noqa: E402


def core_rate(n_envs: int, n_robots: int, steps: int) -> float:
    """Robot-steps per second of ``Simulator.step(steps)`` (best of 5)."""
    sim = ss.Simulator(pc.square_scenario(n_robots), n_envs, seed=0)
    sim.step(5)
    return pc.best_rate(lambda: sim.step(steps), steps * n_envs * n_robots)


def thread_scaling(step, work: float, counts: list[int], rounds: int = 5, min_time: float = 0.3) -> dict:
    """Rates of ``step()`` (``work`` per call) on each thread count, in interleaved rounds (best block).

    Returns:
        ``{"rates": {T: rate}, "speedup": {T: rate / rate at 1}}``.
    """
    rates = {t: 0.0 for t in counts}
    for _ in range(rounds):
        for t in counts:
            with threads.threads(t):
                step()  # the chunks' packs are made outside the timed block
                rates[t] = max(rates[t], pc.best_rate(step, work, repeats=1, min_time=min_time))
    return {"rates": {t: round(r) for t, r in rates.items()},
            "speedup": {t: round(rates[t] / rates[counts[0]], 3) for t in counts}}


def spin_scaling(counts: list[int], rounds: int = 5) -> dict:
    """Speedup of T threads each running a compiled loop of its own (no shared data): the ceiling the
    machine offers now."""
    from numba import njit

    @njit(nogil=True, cache=False)
    def spin(a, n):
        s = 0.0
        for i in range(n):
            s += np.sin(i * 1e-3)
        a[0] = s

    bufs = [np.zeros(1) for _ in range(max(counts))]
    spin(bufs[0], 10)
    n = 200_000
    best = {t: 0.0 for t in counts}
    for _ in range(rounds):
        for t in counts:
            t0 = time.perf_counter()
            for _ in range(5):
                threads.run(spin, [(bufs[i], n) for i in range(t)])
            best[t] = max(best[t], 5 * t / (time.perf_counter() - t0))
    return {t: round(best[t] / best[counts[0]], 3) for t in counts}


def independent_speedup(n_envs: int, n_robots: int, steps: int, counts: list[int], rounds: int = 5) -> dict:
    """Speedup of T simulators that share nothing (``n_envs / T`` envs each, one thread each, stepped at once)
    over one simulator of ``n_envs`` envs on one thread: the same work, not cut by swarmsearch at all.
    What the machine gives T threads for this step's own work (its memory traffic and SIMD arithmetic), the
    ceiling of the chunked step."""
    import threading

    work = n_envs * n_robots * steps
    best = {t: 0.0 for t in counts}
    sims = {t: [ss.Simulator(pc.square_scenario(n_robots), max(1, n_envs // t), seed=i) for i in range(t)]
            for t in counts}
    for t in counts:
        for s in sims[t]:
            s.step(5)
    with threads.threads(1):  # each simulator's step in one call
        for _ in range(rounds):
            for t in counts:
                workers = [threading.Thread(target=s.step, args=(steps,)) for s in sims[t]]
                t0 = time.perf_counter()
                for w in workers:
                    w.start()
                for w in workers:
                    w.join()
                best[t] = max(best[t], work / (time.perf_counter() - t0))
    return {t: round(best[t] / best[counts[0]], 3) for t in counts}


def simd_speedup(counts: list[int], rounds: int = 5) -> dict:
    """Speedup of T threads each running a SIMD multiply-add loop over an array in L1 of its own: where two
    logical cores share one core's vector units (a virtual machine's vCPUs on one physical core's two
    hardware threads), this stays near 1 while :func:`spin_scaling` (a latency-bound loop) nears T."""
    from numba import njit

    @njit(nogil=True, cache=False)
    def fma(a, n):
        for _ in range(n):
            for i in range(a.shape[0]):
                a[i] = a[i] * 0.999999 + 1e-7

    bufs = [np.ones(2048) for _ in range(max(counts))]
    fma(bufs[0], 1)
    best = {t: 0.0 for t in counts}
    for _ in range(rounds):
        for t in counts:
            t0 = time.perf_counter()
            threads.run(fma, [(bufs[i], 20_000) for i in range(t)])
            best[t] = max(best[t], t / (time.perf_counter() - t0))
    return {t: round(best[t] / best[counts[0]], 3) for t in counts}


def handoff_us(rounds: int = 2000) -> dict:
    """Median microseconds of :func:`swarmsearch.sim.threads.run` of two empty compiled calls (one on the
    pool's thread) and of one such call alone: what handing a chunk to another thread and waiting for it
    costs, the floor under a chunked step's time."""
    import statistics

    from numba import njit

    @njit(nogil=True, cache=False)
    def nothing(a):
        a[0] += 1.0

    bufs = [np.zeros(1), np.zeros(1)]
    nothing(bufs[0])
    out = {}
    for name, calls in (("one_call", [(bufs[0],)]), ("two_threads", [(bufs[0],), (bufs[1],)])):
        times = []
        for _ in range(rounds):
            t0 = time.perf_counter()
            threads.run(nothing, calls)
            times.append(time.perf_counter() - t0)
        out[name] = round(statistics.median(times) * 1e6, 1)
    return out


def thread_counts(limit: int | None) -> list[int]:
    """1, 2, ..., ``limit`` (default: numba's thread count, ``NUMBA_NUM_THREADS``)."""
    import numba

    return list(range(1, (limit or numba.config.NUMBA_NUM_THREADS) + 1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--robots", type=int, default=64)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--no-yardstick", action="store_true", help="skip the numba loops")
    ap.add_argument("--max-threads", type=int, default=None, help="thread counts 1..T (default: every core)")
    a = ap.parse_args()
    out = {"machine": pc.machine(), "envs": a.envs, "robots": a.robots}
    ours = out["simulator_robot_steps_per_s"] = core_rate(a.envs, a.robots, a.steps)
    counts = thread_counts(a.max_threads)
    sim = ss.Simulator(pc.square_scenario(a.robots), a.envs, seed=0)
    sim.step(5)
    out["thread_scaling"] = thread_scaling(lambda: sim.step(a.steps), a.steps * a.envs * a.robots, counts)
    out["spin_speedup"] = spin_scaling(counts)
    out["simd_speedup"] = simd_speedup(counts)
    out["handoff_us"] = handoff_us()
    out["independent_speedup"] = independent_speedup(a.envs, a.robots, a.steps, counts)
    if not a.no_yardstick:
        import yardstick_numba

        y = out["yardstick_robot_steps_per_s"] = yardstick_numba.rate(a.envs, a.robots)
        c = out["cell_loop_robot_steps_per_s"] = yardstick_numba.rate_cell(a.envs, a.robots)
        out["ratio_yardstick"] = ours / y
        out["ratio_cell_loop"] = ours / c
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
