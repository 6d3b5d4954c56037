"""Compiling what a run calls before it runs, on two cores where the machine has them.

On a cold numba cache, building a simulator and stepping it compiles every kernel they call, one
after another, for half a minute or more: the radio (the first observation of the targets at t = 0
exchanges what the robots know), the move of each oscillator family, the coupled networks, the
contact solver. Most of that is numba's typing, single-threaded Python, and the kernels of the move
do not depend on those of the radio and of the phases after the move (:mod:`swarmsearch.sim.step`).
So :func:`warm` hands the simulator's build and the phases after the move to a second Python process
(the scenario sent over a pipe), which writes their kernels to numba's disk cache, while this process
compiles the phases up to the move on a start that skips the first observation
(``init(..., observe=False)``). When both are done, a simulator built here and stepped once loads the
helper's kernels from the cache and compiles anything the helper missed. What is compiled is only
cached: a run after :func:`warm` is the run a warm cache gives, bit for bit.

Nothing depends on the helper: if it cannot start, fails or runs past ``timeout``, this process
compiles what is left itself.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["Warmed", "spare_core", "warm"]


@dataclass(frozen=True)
class Warmed:
    """What :func:`warm` did.

    Attributes:
        seconds: its wall time.
        helper: the helper process's exit status (0: it compiled its share), ``None`` where none ran
            (one core, or ``helper=False``), ``-9`` where it was stopped after the timeout.
    """

    seconds: float
    helper: int | None


def spare_core() -> bool:
    """Whether this process may run on more than one core (its CPU affinity, else the CPU count)."""
    try:
        return len(os.sched_getaffinity(0)) > 1
    except AttributeError:  # no sched_getaffinity (macOS, Windows)
        return (os.cpu_count() or 1) > 1


def warm(scenario, n_envs: int = 1, seed: int | None = None, helper: bool | None = None,
         timeout: float = 300.0) -> Warmed:
    """Compile (or load from numba's cache) every kernel that ``Simulator(scenario, n_envs, seed)`` and
    one step of it call.

    Args:
        scenario: a checked :class:`~swarmsearch.config.scenario.Scenario`.
        n_envs, seed: as the simulator to be run will have them (the kernels' array types follow them).
        helper: build and step the phases after the move in a second process (``None``: where
            :func:`spare_core`).
        timeout: the most seconds to wait for the helper.

    Returns:
        A :class:`Warmed`.
    """
    from .init import init
    from .move import move
    from .seeds import make_seeds
    from .setup import build_setup
    from .simulator import Simulator
    from .step import _pack, before_move, new_work

    t0 = time.perf_counter()
    proc = _start_helper((scenario, n_envs, seed)) if (spare_core() if helper is None else helper) else None
    setup = build_setup(scenario)
    state = init(setup, make_seeds(seed, n_envs), n_envs, observe=False)
    work = new_work(setup, state)
    actions = before_move(setup, state, work, None, None)
    move(setup.model, state, actions, work.scratch, setup.arena.contains_fast, setup.kernel,
         work.pack or _pack(setup, work))
    status = None if proc is None else _wait(proc, timeout)
    Simulator(scenario, n_envs, seed).step(1)  # everything: the helper's kernels load from the cache
    return Warmed(seconds=time.perf_counter() - t0, helper=status)


def _start_helper(job: tuple) -> subprocess.Popen | None:
    """The helper process, reading ``job``'s pickle from its stdin (``None`` where it cannot start)."""
    package_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ)  # this swarmsearch, and the numba cache folder of this process
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    for threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[threads] = "1"  # one core: idle BLAS threads that spin would take this process's core
    try:  # a scenario with a user's oscillator class may not pickle: then no helper
        blob = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL)
        proc = subprocess.Popen([sys.executable, "-c", "from swarmsearch.sim.warm import _helper; _helper()"],
                                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        return None
    try:
        proc.stdin.write(blob)
        proc.stdin.close()
    except OSError:  # it died before it read the job (a broken interpreter, no memory)
        proc.kill()
        proc.wait()
        return None
    return proc


def _wait(proc: subprocess.Popen, timeout: float) -> int:
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return -9


def _helper() -> None:
    """The helper's body: build the simulator read from stdin, then one pass of the phases after the move."""
    from .simulator import Simulator
    from .step import after_move

    scenario, n_envs, seed = pickle.loads(sys.stdin.buffer.read())
    sim = Simulator(scenario, n_envs, seed)
    setup, state, work = sim.setup, sim.state, sim._work
    flags = work.scratch.flags  # as a move leaves them when every compiled group stayed finite
    flags[:3], flags[3:] = 0, 1
    after_move(setup, state, work, np.array(state.x, copy=True))
