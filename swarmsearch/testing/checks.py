"""Checks a user runs on an environment or a scenario file; each raises ``AssertionError`` on failure.

- :func:`check_env`: PettingZoo's ``parallel_api_test`` and the AEC ``api_test`` (through
  ``parallel_to_aec``), then a multi-step determinism check (same seed ⇒ identical observations,
  rewards and infos; different seeds ⇒ a different run where the scenario draws anything at random)
  and the invariants below along seeded random-action rollouts.
- :func:`check_scenario`: validate a file, run the batched simulator with the invariants, then
  :func:`check_env`.

Invariants: every robot inside the free space (``Arena.contains``), finite positions, observations
finite and inside the observation space, coverage (the set of covered cells) never shrinking, found
targets never forgotten.
"""

from __future__ import annotations

import contextlib
import io
import os
import warnings
from typing import Any

import numpy as np

__all__ = ["check_determinism", "check_env", "check_scenario", "check_simulator_invariants"]


def _fail(where: str, message: str) -> AssertionError:
    return AssertionError(f"{where}: {message}")


def _name(env) -> str:
    return getattr(getattr(env, "scenario", None), "name", type(env).__name__)


def check_simulator_invariants(sim, previous_covered: np.ndarray | None = None,
                               previous_found: np.ndarray | None = None, where: str = "simulator") -> None:
    """Assert the invariants of a simulator's current state.

    Args:
        sim: a :class:`~swarmsearch.sim.simulator.Simulator`.
        previous_covered: ``(E, n_cells)`` covered cells at an earlier step (``None``: not checked).
        previous_found: ``(E, K)`` found targets at an earlier step (``None``: not checked).
        where: label used in the messages.

    Raises:
        AssertionError: naming the env, robot and time of the first violation.
    """
    pos = sim.positions
    if not np.isfinite(pos).all():
        e, n = np.argwhere(~np.isfinite(pos).all(axis=-1))[0]
        raise _fail(where, f"robot {n} of env {e} has a non-finite position at t={sim.time:g} s")
    inside = sim.arena.contains(pos)
    if not inside.all():
        e, n = np.argwhere(~inside)[0]
        raise _fail(where, f"robot {n} of env {e} left the free space at t={sim.time:g} s: {pos[e, n].tolist()}")
    if previous_covered is not None and (previous_covered & ~sim.covered).any():
        e = int(np.argwhere((previous_covered & ~sim.covered).any(axis=1))[0, 0])
        raise _fail(where, f"coverage decreased in env {e} at t={sim.time:g} s")
    if previous_found is not None and (previous_found & ~sim.found).any():
        raise _fail(where, f"a found target was lost at t={sim.time:g} s")


def _seed_matters(scenario) -> bool:
    """Whether anything in the scenario is drawn from the generator."""
    from ..schema.spec import BASELINE_PLANNERS

    groups = scenario.robots
    return (any(isinstance(g.start, str) or g.state_jitter > 0 or g.oscillator in BASELINE_PLANNERS for g in groups)
            or scenario.comms.drop > 0)


def _rollout(env, seed: int, n_steps: int, neutral: bool) -> list[tuple]:
    """Step a parallel env from ``reset(seed)``, checking invariants; the record of every step."""
    where = f"{_name(env)} (seed {seed})"
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    record = [(obs, None, infos)]
    sim = getattr(env, "sim", None)
    covered = None if sim is None else sim.covered.copy()
    found = None if sim is None else sim.found
    for step in range(n_steps):
        if not env.agents:
            break
        _check_observations(env, obs, f"{where}, step {step}")
        if neutral:
            actions = {}
        else:
            actions = {}
            for a in env.agents:
                space = env.action_space(a)
                actions[a] = rng.uniform(space.low, space.high).astype(space.dtype)
        obs, rewards, terms, truncs, infos = env.step(actions)
        for name, d in (("reward", rewards), ("termination", terms), ("truncation", truncs)):
            if set(d) != set(obs):
                raise _fail(where, f"step {step}: {name} keys {sorted(d)} differ from observation keys {sorted(obs)}")
        if not all(np.isfinite(r) for r in rewards.values()):
            raise _fail(where, f"step {step}: non-finite reward {rewards}")
        if sim is not None:
            check_simulator_invariants(sim, covered, found, where=f"{where}, step {step}")
            covered, found = sim.covered.copy(), sim.found
        record.append((obs, rewards, infos))
    _check_observations(env, obs, f"{where}, last step")
    return record


def _check_observations(env, obs: dict, where: str) -> None:
    for agent, o in obs.items():
        arr = np.asarray(o)
        if not np.isfinite(arr).all():
            raise _fail(where, f"observation of {agent} is not finite: {arr.tolist()}")
        space = env.observation_space(agent)
        if not space.contains(arr):
            bad = np.flatnonzero((arr < space.low) | (arr > space.high)) if arr.shape == space.shape else []
            raise _fail(where, f"observation of {agent} is outside its space (entries {list(bad)}, "
                               f"dtype {arr.dtype}, shape {arr.shape})")


def _same(a: tuple, b: tuple) -> str | None:
    """The first difference between two step records, or ``None``."""
    (oa, ra, ia), (ob, rb, ib) = a, b
    if set(oa) != set(ob):
        return f"agents differ: {sorted(oa)} vs {sorted(ob)}"
    for agent in oa:
        x, y = np.asarray(oa[agent]), np.asarray(ob[agent])
        if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
            return f"observation of {agent} differs"
    if ra != rb:
        return f"rewards differ: {ra} vs {rb}"
    if ia != ib:
        return f"infos differ: {ia} vs {ib}"
    return None


def check_determinism(env, n_steps: int = 200, seed: int = 0) -> None:
    """Same seed ⇒ bit-identical observations, rewards and infos over ``n_steps``; a different seed
    ⇒ a different run (random actions from the seed; and neutral actions too when the scenario draws
    from its generator).

    Raises:
        AssertionError: at the first step where two runs that should agree differ, or when two seeds
            give the same run.
    """
    where = f"{_name(env)}: determinism"
    scenario = getattr(env, "scenario", None)
    for neutral in (False, True) if scenario is not None else (False,):
        kind = "neutral actions" if neutral else "random actions"
        first = _rollout(env, seed, n_steps, neutral)
        second = _rollout(env, seed, n_steps, neutral)
        if len(first) != len(second):
            raise _fail(where, f"{kind}: the same seed {seed} ran {len(first) - 1} and {len(second) - 1} steps")
        for step, (a, b) in enumerate(zip(first, second)):
            diff = _same(a, b)
            if diff:
                raise _fail(where, f"{kind}: same seed {seed}, step {step}: {diff}")
        if neutral and not _seed_matters(scenario):
            continue  # nothing is drawn at random: every seed gives the same neutral run
        other = _rollout(env, seed + 1, n_steps, neutral)
        if len(other) == len(first) and all(_same(a, b) is None for a, b in zip(first, other)):
            raise _fail(where, f"{kind}: seeds {seed} and {seed + 1} gave identical runs over {len(first) - 1} steps")


def check_env(env_or_scenario: Any, n_steps: int = 200, seed: int = 0, **env_kwargs: Any) -> None:
    """PettingZoo API tests, determinism and invariants of an environment.

    Args:
        env_or_scenario: a :class:`~swarmsearch.environment.parallel.SwarmSearchParallelEnv` (or any PettingZoo
            ``ParallelEnv``), a Scenario, a packaged scenario name or a ``.toml`` path.
        n_steps: env steps per test run (``max_cycles`` of the API tests).
        seed: base seed of the determinism runs.
        **env_kwargs: passed to :func:`swarmsearch.environment.parallel_env` when a scenario is given
            (``substeps``, overrides such as ``sim__dt=0.05``, ...).

    Raises:
        AssertionError: with the scenario name and the failing check.
    """
    from pettingzoo import ParallelEnv
    from pettingzoo.test import api_test, parallel_api_test
    from pettingzoo.utils.conversions import parallel_to_aec

    from ..environment.parallel import parallel_env

    n_steps = int(n_steps)
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    if isinstance(env_or_scenario, ParallelEnv):
        env = env_or_scenario
    else:
        if not isinstance(env_or_scenario, (str, os.PathLike)) and not hasattr(env_or_scenario, "robots"):
            raise TypeError(f"check_env needs a ParallelEnv or a scenario, got {type(env_or_scenario).__name__}")
        env = parallel_env(env_or_scenario, max_cycles=n_steps, seed=seed, **env_kwargs)
    where = _name(env)
    saved = getattr(env, "max_cycles", None)
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            # an unbounded arena's position entries are open on purpose
            warnings.filterwarnings("ignore", message="Agent's m.* observation space value is -?infinity")
            try:
                parallel_api_test(env, num_cycles=n_steps)
            except AssertionError as e:
                raise _fail(where, f"parallel_api_test: {e}") from e
            env.max_cycles = n_steps
            try:
                api_test(parallel_to_aec(env), num_cycles=n_steps)
            except AssertionError as e:
                raise _fail(where, f"api_test (parallel_to_aec): {e}") from e
        env.max_cycles = n_steps
        check_determinism(env, n_steps=n_steps, seed=seed)
    finally:
        if saved is not None:
            env.max_cycles = saved


def check_scenario(path: str | os.PathLike, n_steps: int = 200, seed: int = 0, n_envs: int = 2,
                   **overrides: Any) -> None:
    """Validate a scenario file, run the simulator with invariant checks, and :func:`check_env` it.

    Args:
        path: a ``.toml`` file (or a packaged scenario name).
        n_steps: simulator steps of the invariant run, and env steps of :func:`check_env`.
        seed: seed of the runs.
        n_envs: environments of the invariant run.
        **overrides: scenario overrides (``sim__dt=0.05``) applied for the runs.

    Raises:
        AssertionError: every validation problem (one per line), or the first failing check.
    """
    from ..errors import SwarmsearchError
    from ..config.scenario import load_scenario, validate_file
    from ..sim.simulator import Simulator

    label = os.fspath(path)
    problems = validate_file(path)
    if problems:
        raise AssertionError(f"{label}: invalid scenario\n" + "\n".join(problems))
    try:
        scenario = load_scenario(path, **overrides)
        sim = Simulator(scenario, n_envs=n_envs, seed=seed)
        where = f"{label}: simulator"
        check_simulator_invariants(sim, where=where)
        for step in range(int(n_steps)):
            covered, found = sim.covered.copy(), sim.found
            sim.step()
            check_simulator_invariants(sim, covered, found, where=f"{where}, step {step}")
    except SwarmsearchError as e:
        raise AssertionError(f"{label}: {e}") from e
    check_env(scenario, n_steps=n_steps, seed=seed)
