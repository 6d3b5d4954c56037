"""The batched vector env against VMAS ``discovery`` and against the simulator's own step, same run.

Measured at one size, ``--envs`` sub-envs × 8 robots (default 512 × 8), one CPU thread for everyone
(``torch.set_num_threads(1)``; the env chunks of :mod:`swarmsearch.sim.threads` on one thread too):

- ``vector_radio``: :func:`swarmsearch.vector_env` of 8 Lorenz robots in the 20 m square with a 5 m
  radio merging coverage maps (the env of ``perf_env.py``'s ``swarmsearch_radio``), one substep per env
  step, observations ``(E, 8, 38)`` and rewards ``(E, 8)`` built every step, random actions drawn up
  front; episodes of ``--max-cycles`` steps (default 250, = ``--steps``), so each timed block holds
  one autoreset of every sub-env (all at the same step, the costliest pattern);
- ``vector_no_radio``: the same without the radio;
- ``sim_radio``, ``sim_no_radio``: ``Simulator.step`` of the same scenarios at the same size with the
  same action arrays (speed scale and turn rate, what the env hands the simulator) and nothing else:
  no observation, no reward, no reset;
- ``sim_radio_plain``: ``Simulator.step()`` without actions (the pure chaotic robots);
- ``vmas``: VMAS ``discovery`` with 8 agents, ``num_envs = E`` on the CPU, continuous actions, stepped
  through its own API (a list of per-agent ``(E, 2)`` action tensors drawn up front).

Rates are env steps per second of the whole batch (``batch_steps_per_s``) and agent-steps per second
(``× E × 8``), each the best of ``--repeats`` blocks of ``--steps`` steps (``--vmas-steps`` for VMAS);
the blocks are interleaved, one of each configuration per round, so that on a shared machine they all
meet the same spells of load. Ratios:
``vector_vs_vmas`` (radio env over VMAS, target >= 10), ``vector_vs_sim`` (radio env over the
simulator's step with actions, target >= 0.5), and the same for the env without radio.

``thread_scaling`` then gives the two vector envs' batch steps per second on 1, 2, ..., ``--max-threads``
threads (default every core; interleaved rounds, best block) and the speedup over one thread
(``benchmarks/perf_core.py``'s :func:`thread_scaling`), with ``spin_speedup``, what the machine gave
as many independent compiled loops at the time.

Usage: ``python benchmarks/perf_vector.py [--envs 512] [--steps 250] [--repeats 5] [--max-cycles 250]
[--vmas-steps 40] [--max-threads T] [--no-threads]``; ``--profile``
prints where one env step of the radio env spends its time (cProfile, top functions by own time).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import perf_common as pc  # noqa: E402
import perf_core  # noqa: E402

import swarmsearch as ss  # noqa: E402
from swarmsearch.sim import threads  # noqa: E402

ROBOTS = 8
RADIO_RANGE = 5.0


def scenario(radio: bool):
    return pc.radio_scenario(ROBOTS, comm_range=RADIO_RANGE) if radio else pc.square_scenario(ROBOTS)


def _block(step, steps: int, start: int) -> float:
    """Steps per second of one block of ``steps`` calls ``step(k)``, ``k`` from ``start``."""
    t0 = time.perf_counter()
    for k in range(start, start + steps):
        step(k)
    return steps / (time.perf_counter() - t0)


def _actions(n_envs: int, count: int = 64, seed: int = 0) -> np.ndarray:
    """``count`` random action batches ``(E, 8, 2)`` in the action box, cycled through."""
    rng = np.random.default_rng(seed)
    a = np.empty((count, n_envs, ROBOTS, 2), dtype=np.float32)
    a[..., 0] = rng.uniform(0.0, 1.0, size=a.shape[:-1])
    a[..., 1] = rng.uniform(-1.0, 1.0, size=a.shape[:-1])
    return a


def vector_stepper(radio: bool, n_envs: int, max_cycles: int):
    venv = ss.vector_env(scenario(radio), n_envs, seed=0, max_cycles=max_cycles)
    venv.reset()
    table = _actions(n_envs)
    venv.step(table[0])  # compile and warm
    return lambda k: venv.step(table[k % len(table)])


def sim_stepper(radio: bool, n_envs: int, actions: bool = True):
    sim = ss.Simulator(scenario(radio), n_envs=n_envs, seed=list(range(n_envs)))
    table = _actions(n_envs).astype(np.float64)
    speed = np.ascontiguousarray(table[..., 0])
    turn = np.ascontiguousarray(table[..., 1])
    sim.step(1)
    if not actions:
        return lambda k: sim.step(1)
    return lambda k: sim.step(1, speed_scale=speed[k % len(table)], turn=turn[k % len(table)])


def _counter(step):
    """``step(k)`` as a call without arguments, ``k`` counting up (the action table cycles)."""
    k = [0]

    def call() -> None:
        step(k[0])
        k[0] += 1

    return call


def vmas_stepper(n_envs: int):
    """VMAS ``discovery`` with ``n_envs`` envs (its episodes never end here)."""
    import torch
    import vmas

    env = vmas.make_env(scenario="discovery", num_envs=n_envs, device="cpu", continuous_actions=True,
                        n_agents=ROBOTS, max_steps=None, seed=0)
    env.reset(seed=0)
    gen = torch.Generator().manual_seed(0)
    table = [[torch.rand(n_envs, 2, generator=gen) * 2 - 1 for _ in range(ROBOTS)] for _ in range(32)]
    env.step(table[0])
    return lambda k: env.step(table[k % len(table)])


def _profile(n_envs: int, steps: int) -> None:
    import cProfile
    import pstats

    venv = ss.vector_env(scenario(True), n_envs, seed=0)
    venv.reset()
    table = _actions(n_envs)
    venv.step(table[0])
    prof = cProfile.Profile()
    prof.enable()
    for k in range(steps):
        venv.step(table[k % len(table)])
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(15)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--envs", type=int, default=512)
    p.add_argument("--steps", type=int, default=250)
    p.add_argument("--repeats", type=int, default=5, help="rounds of one block of each configuration")
    p.add_argument("--max-cycles", type=int, default=250)
    p.add_argument("--vmas-steps", type=int, default=40, help="steps per VMAS block (it is slow at this size)")
    p.add_argument("--profile", action="store_true")
    p.add_argument("--max-threads", type=int, default=None, help="thread counts 1..T (default: every core)")
    p.add_argument("--no-threads", action="store_true", help="skip the thread-scaling table")
    a = p.parse_args()
    threads.set_threads(1)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        torch = None
    if a.profile:
        _profile(a.envs, a.steps)
        return
    E = a.envs
    steppers = {
        "vector_radio": (vector_stepper(True, E, a.max_cycles), a.steps),
        "vector_no_radio": (vector_stepper(False, E, a.max_cycles), a.steps),
        "sim_radio": (sim_stepper(True, E), a.steps),
        "sim_no_radio": (sim_stepper(False, E), a.steps),
        "sim_radio_plain": (sim_stepper(True, E, actions=False), a.steps),
    }
    missing = {}
    try:
        steppers["vmas"] = (vmas_stepper(E), a.vmas_steps)
    except ImportError as e:
        missing["vmas"] = f"not installed ({e}); pip install vmas torch"
    # one block of each per round, round after round: on a shared machine every configuration meets
    # the same spells of load; the best block of each is its rate
    rates: dict[str, float | None] = {k: 0.0 for k in steppers}
    done = {k: 0 for k in steppers}
    for _ in range(a.repeats):
        for name, (step, steps) in steppers.items():
            rates[name] = max(rates[name], _block(step, steps, done[name]))
            done[name] += steps
    rates.setdefault("vmas", None)

    def ratio(x: str, y: str) -> float | None:
        return None if rates.get(y) is None else round(rates[x] / rates[y], 3)

    agents = E * ROBOTS
    out = {
        "machine": pc.machine(),
        "envs": E, "robots": ROBOTS, "steps": a.steps, "repeats": a.repeats, "max_cycles": a.max_cycles,
        "vmas_steps": a.vmas_steps,
        "torch_threads": None if torch is None else torch.get_num_threads(),
        "batch_steps_per_s": {k: None if v is None else round(v, 2) for k, v in rates.items()},
        "agent_steps_per_s": {k: None if v is None else round(v * agents) for k, v in rates.items()},
        "vector_vs_vmas": ratio("vector_radio", "vmas"),
        "vector_no_radio_vs_vmas": ratio("vector_no_radio", "vmas"),
        "vector_vs_sim": ratio("vector_radio", "sim_radio"),
        "vector_no_radio_vs_sim": ratio("vector_no_radio", "sim_no_radio"),
        "vector_vs_sim_plain": ratio("vector_radio", "sim_radio_plain"),
        "missing": missing,
    }
    if not a.no_threads:
        counts = perf_core.thread_counts(a.max_threads)
        out["thread_scaling"] = {name: perf_core.thread_scaling(_counter(steppers[name][0]), 1.0, counts)
                                 for name in ("vector_radio", "vector_no_radio")}
        out["spin_speedup"] = perf_core.spin_scaling(counts)
    threads.set_threads(None)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
