"""Target 2: ``ParallelEnv.step`` against PettingZoo MPE2 ``simple_spread`` (N = 8), same run.

The swarmsearch env: 8 Lorenz robots in the 20 m square (one substep per env step, coverage on,
no communication), random actions drawn up front. The peer: ``mpe2.simple_spread_v3`` with
``N = 8`` and continuous actions (``pettingzoo.mpe`` when mpe2 is missing). Episodes are
truncated by ``max_cycles`` and reset outside the timed loop.

The swarmsearch env is measured on both simulator backends (``SWARMSEARCH_BACKEND``; numba when it
is installed); ``ratio`` is the numba backend's when there is one, ``ratio_numpy`` the numpy one's.

Usage: ``python benchmarks/perf_env.py [--steps 2000]``; ``--profile`` prints a pyinstrument
profile of the swarmsearch env instead (on the backend ``SWARMSEARCH_BACKEND`` names).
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

import swarmsearch as ss  # noqa: E402


def _rate(env, steps: int, actions) -> float:
    """Env steps per second over ``steps`` steps (best of 3 blocks), resets not timed."""
    env.reset(seed=0)
    best = 0.0
    for _ in range(3):
        done, t0, k = 0.0, time.perf_counter(), 0
        while k < steps:
            a = actions(k)
            _, _, term, trunc, _ = env.step(a)
            k += 1
            if any(term.values()) or any(trunc.values()) or not env.agents:
                done += time.perf_counter() - t0
                env.reset(seed=k)
                t0 = time.perf_counter()
        done += time.perf_counter() - t0
        best = max(best, steps / done)
    return best


def swarmsearch_env(max_cycles: int = 100_000, backend: str | None = None):
    """The 8-robot swarmsearch ParallelEnv of this benchmark (``backend``: the simulator's, by
    ``SWARMSEARCH_BACKEND``; ``None`` leaves the variable as it is)."""
    if backend is not None:
        os.environ["SWARMSEARCH_BACKEND"] = backend
    return ss.parallel_env(scenario=pc.square_scenario(8), max_cycles=max_cycles, substeps=1)


def mpe_env():
    """``(env, which)`` for MPE ``simple_spread`` with 8 agents."""
    try:
        from mpe2 import simple_spread_v3
        which = "mpe2"
    except ImportError:  # pragma: no cover - depends on the installation
        from pettingzoo.mpe import simple_spread_v3
        which = "pettingzoo.mpe"
    return simple_spread_v3.parallel_env(N=8, max_cycles=25, continuous_actions=True), which


def _actions_for(env, steps: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    env.reset(seed=0)
    agents = list(env.possible_agents)
    spaces = {a: env.action_space(a) for a in agents}
    table = {a: rng.uniform(spaces[a].low, spaces[a].high, size=(steps,) + spaces[a].shape).astype(spaces[a].dtype)
             for a in agents}
    return lambda k: {a: table[a][k] for a in env.agents}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    ours = swarmsearch_env()
    act = _actions_for(ours, a.steps)
    if a.profile:
        from pyinstrument import Profiler

        ours.reset(seed=0)
        prof = Profiler(interval=0.0002)
        prof.start()
        for k in range(a.steps):
            ours.step(act(k))
        prof.stop()
        print(prof.output_text(unicode=False, color=False))
        return
    from swarmsearch.sim import resolve_backend

    backends = ["numpy"] + (["numba"] if resolve_backend("auto") == "numba" else [])
    rates = {}
    for backend in backends:
        env = swarmsearch_env(backend=backend)
        rates[backend] = _rate(env, a.steps, _actions_for(env, a.steps))
    mpe, which = mpe_env()
    peer_rate = _rate(mpe, a.steps, _actions_for(mpe, a.steps))
    out = {"machine": pc.machine(), "peer": f"{which} simple_spread_v3 N=8 continuous"}
    for backend, rate in rates.items():
        out[f"swarmsearch_{backend}_env_steps_per_s"] = rate
    out["mpe_env_steps_per_s"] = peer_rate
    out["ratio_numpy"] = rates["numpy"] / peer_rate
    out["ratio"] = rates[backends[-1]] / peer_rate
    print(json.dumps(out, indent=1))

if __name__ == "__main__":
    main()
