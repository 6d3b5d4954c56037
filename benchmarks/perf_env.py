"""Target 2: ``ParallelEnv.step`` against its PettingZoo peers (DSSE, MPE2), all in the same run.

The envs, each stepped with random actions drawn up front, episodes reset outside the timed loop:

- ``swarmsearch_radio``: 8 Lorenz robots in the 20 m square with a 5 m radio (``[comms] range = 5``,
  ``share_coverage``: the coverage patch of the observation is the team's knowledge, and the
  neighbour count is filled in), one substep per env step, coverage on;
- ``swarmsearch_radio_knowledge``: the same radio without shared coverage maps (team knowledge of
  targets and the neighbour count in the observation, no per-robot maps merged);
- ``swarmsearch_no_radio``: the same 8 robots without radio;
- ``dsse``: DSSE ``DroneSwarmSearch``, 8 drones on a 40 x 40 grid (the README's search setup: 4
  persons drifting from (15, 15), 300 steps an episode, drones placed by ``reset`` options; its
  persons and detections draw from Python's ``random``, which ``reset(seed=...)`` does not seed);
- ``mpe2``: MPE2 ``simple_spread_v4`` (``simple_spread_v3`` where an older mpe2 has only that), ``N = 8``, continuous actions, 25 steps an episode;
- ``vmas``: VMAS ``discovery`` (8 agents searching targets), one env on the CPU, through VMAS's own
  API (VMAS is built to batch thousands of envs; one env is the PettingZoo-like use).

A peer that is not installed (``pip install DSSE mpe2``, see ``benchmarks/README.md``) or fails is
reported under ``missing`` with its rate and ratios ``null``. The ratios are env steps per second of
the swarmsearch env over the peer's: ``radio_vs_dsse``, ``radio_vs_mpe2`` (shared maps),
``radio_knowledge_vs_dsse``, ``radio_knowledge_vs_mpe2``, ``no_radio_vs_mpe2``.

Usage: ``python benchmarks/perf_env.py [--steps 2000]``; ``--profile`` prints a pyinstrument profile
of the radio env of target 2a (``swarmsearch_radio_knowledge``; with ``--share-coverage`` the one
merging coverage maps) instead (needs ``pip install pyinstrument``): the call tree, then the top 10
functions by time of their own per env step. ``--parts`` prints instead what each part of that env's
step costs, measured by replacing one part at a time by its stored result (CPU seconds).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import time
from importlib import metadata

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import perf_common as pc  # noqa: E402
from gymnasium import spaces  # noqa: E402

import swarmsearch as ss  # noqa: E402

ROBOTS = 8
RADIO_RANGE = 5.0

#: The drones' start cells for DSSE's ``reset(options=...)``: a row across the grid, one every 5 cells.
DSSE_DRONES = [(2 + 5 * i, 5) for i in range(ROBOTS)]


#: The clock the rates are read on: ``time.perf_counter`` (wall seconds) or, with ``--clock cpu``,
#: ``time.process_time`` (this process's CPU seconds: time spent waiting for a core is not counted, so
#: A/B comparisons of one env scatter less on a shared machine). Ratios between *different* envs still
#: move under heavy load (caches are shared too): the radio env measured 1.56x DSSE by CPU seconds at
#: load 1.5 (1.57x by wall seconds) but 2.15x at load 12. Quote the targets from a quiet machine.
CLOCK = time.perf_counter


def _rate(env, steps: int, actions, options: dict | None = None) -> float:
    """Env steps per second of :data:`CLOCK` over ``steps`` steps (best of 3 blocks), resets not timed."""
    env.reset(seed=0, options=options)
    best = 0.0
    for _ in range(3):
        done, t0, k = 0.0, CLOCK(), 0
        while k < steps:
            a = actions(k)
            _, _, term, trunc, _ = env.step(a)
            k += 1
            if any(term.values()) or any(trunc.values()) or not env.agents:
                done += CLOCK() - t0
                env.reset(seed=k, options=options)
                t0 = CLOCK()
        done += CLOCK() - t0
        best = max(best, steps / done)
    return best


def _actions_for(env, steps: int, seed: int = 0, options: dict | None = None):
    """``k -> {agent: action}``: ``steps`` random actions per agent, drawn before any timing."""
    rng = np.random.default_rng(seed)
    env.reset(seed=0, options=options)
    table = {}
    for agent in env.possible_agents:
        space = env.action_space(agent)
        if isinstance(space, spaces.Discrete):
            table[agent] = rng.integers(space.start, space.start + space.n, size=steps)
        else:
            table[agent] = rng.uniform(space.low, space.high, size=(steps,) + space.shape).astype(space.dtype)
    return lambda k: {a: table[a][k] for a in env.agents}


def swarmsearch_env(radio: bool, max_cycles: int = 100_000, share_coverage: bool = True):
    """The 8-robot swarmsearch ParallelEnv: with the 5 m radio (merging coverage maps or not), or the
    same square without it."""
    scenario = (pc.radio_scenario(ROBOTS, comm_range=RADIO_RANGE, share_coverage=share_coverage) if radio
                else pc.square_scenario(ROBOTS))
    return ss.parallel_env(scenario=scenario, max_cycles=max_cycles, substeps=1)


def dsse_env():
    """``(env, reset options)`` for DSSE ``DroneSwarmSearch`` with 8 drones on a 40 x 40 grid."""
    with contextlib.redirect_stdout(io.StringIO()):  # DSSE prints its pre-render settings
        from DSSE import DroneSwarmSearch

        env = DroneSwarmSearch(grid_size=40, render_mode="ansi", render_grid=False, render_gradient=False,
                               vector=(1, 1), timestep_limit=300, person_amount=4, dispersion_inc=0.05,
                               person_initial_position=(15, 15), drone_amount=ROBOTS, drone_speed=10,
                               probability_of_detection=0.9, pre_render_time=0)
    options = {"drones_positions": DSSE_DRONES, "person_pod_multipliers": [0.1, 0.4, 0.5, 1.2],
               "vector": (0.3, 0.3)}
    return env, options


def mpe2_spread():
    """MPE2's ``simple_spread`` module: ``simple_spread_v4`` (mpe2 >= 1.2, which dropped v3), else
    ``simple_spread_v3`` (older releases). ImportError when mpe2 is missing or has neither."""
    import importlib

    for version in ("v4", "v3"):
        try:
            return importlib.import_module(f"mpe2.simple_spread_{version}")
        except ModuleNotFoundError as exc:
            if exc.name != f"mpe2.simple_spread_{version}":
                raise  # mpe2 itself, or one of its dependencies, is missing
    raise ImportError("mpe2 has neither simple_spread_v4 nor simple_spread_v3")


def mpe2_env():
    """``(env, None)`` for MPE2 ``simple_spread`` (v4, or v3 where only that is installed) with 8 agents
    and continuous actions."""
    return mpe2_spread().parallel_env(N=ROBOTS, max_cycles=25, continuous_actions=True), None


def vmas_rate(steps: int) -> float:
    """Env steps per second of VMAS ``discovery`` (8 agents searching targets, one env on the CPU,
    continuous actions), stepped through VMAS's own API (a list of per-agent action tensors), random
    actions drawn up front, best of 3 blocks."""
    import torch
    import vmas

    torch.set_num_threads(1)  # one core, like the other envs (and CPU seconds then count one thread)
    env = vmas.make_env(scenario="discovery", num_envs=1, device="cpu", continuous_actions=True,
                        n_agents=ROBOTS, max_steps=None, seed=0)
    env.reset(seed=0)
    gen = torch.Generator().manual_seed(0)
    table = [[torch.rand(1, 2, generator=gen) * 2 - 1 for _ in range(ROBOTS)] for _ in range(min(steps, 500))]
    best = 0.0
    for _ in range(3):
        t0 = CLOCK()
        for k in range(steps):
            env.step(table[k % len(table)])
        best = max(best, steps / (CLOCK() - t0))
    return best


PEERS = {
    "dsse": (dsse_env, "DSSE", f"DSSE DroneSwarmSearch {ROBOTS} drones 40x40, random discrete actions"),
    "mpe2": (mpe2_env, "mpe2", f"MPE2 simple_spread (v4, else v3) N={ROBOTS} continuous actions"),
}


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _profile(steps: int, share_coverage: bool = False) -> None:
    try:
        from pyinstrument import Profiler
    except ImportError:
        raise SystemExit("--profile needs pyinstrument: pip install pyinstrument") from None
    env = swarmsearch_env(radio=True, share_coverage=share_coverage)
    act = _actions_for(env, steps)
    env.reset(seed=0)
    for k in range(min(steps, 200)):  # warm up (compilation, first-call caches) outside the profile
        env.step(act(k))
    env.reset(seed=0)
    prof = Profiler(interval=0.0002)
    prof.start()
    for k in range(steps):
        env.step(act(k))
    prof.stop()
    print(prof.output_text(unicode=False, color=False))
    print(_top_functions(prof.last_session, steps))


def _parts(steps: int, share_coverage: bool = False, repeats: int = 5) -> dict:
    """CPU µs per env step of the radio env's step and of its parts: each part is replaced in turn by a
    stored result of it (the radio by no update, the observation then keeping its neighbour counts),
    and its cost is the step's time less the time without it (best of ``repeats`` interleaved runs)."""
    env = swarmsearch_env(radio=True, share_coverage=share_coverage)
    act = _actions_for(env, steps)
    table = [act(k) for k in range(steps)]
    env.reset(seed=0)
    for k in range(min(steps, 300)):  # compile and warm up
        env.step(table[k])
    sim = env.sim
    comms = type(sim.comms)
    counts = sim.comms.neighbor_counts.copy()
    stored = (env._obs.build(sim), env._action_arrays(table[0]), env._infos(False), env._observations())
    parts = {  # name: (object, attribute, replacement)
        "simulator_advance": (sim, "advance", lambda n, speed_scale=None, turn=None: None),
        "radio_update": (comms, "update", lambda self, positions, known: self._nothing),
        "action_arrays": (env, "_action_arrays", lambda actions: stored[1]),
        "observation_build": (env._obs, "build", lambda s: stored[0]),
        "infos": (env, "_infos", lambda last: stored[2]),
        "observation_dict": (env, "_observations", lambda: stored[3]),
    }

    def run() -> float:
        env.reset(seed=0)
        t0 = time.process_time()
        for k in range(steps):
            env.step(table[k])
        return 1e6 * (time.process_time() - t0) / steps

    saved_counts = comms.counts_for
    comms.counts_for = lambda self, positions: counts  # every run: the radio part then takes nothing else out
    try:
        whole, without = [], {name: [] for name in parts}
        for _ in range(repeats):
            whole.append(run())
            for name, (obj, attr, repl) in parts.items():
                own = obj.__dict__.get(attr) if isinstance(obj, type) else None
                setattr(obj, attr, repl)
                try:
                    without[name].append(run())
                finally:
                    if own is not None:
                        setattr(obj, attr, own)
                    else:
                        delattr(obj, attr)
    finally:
        comms.counts_for = saved_counts
    best = min(whole)
    out = {"steps": steps, "repeats": repeats, "share_coverage": share_coverage, "env_step_us": best}
    out.update({f"{name}_us": best - min(t) for name, t in without.items()})
    out["step_kernel_and_python_us"] = out["simulator_advance_us"] - out["radio_update_us"]
    out["rest_us"] = best - sum(out[f"{name}_us"] for name in parts if name != "radio_update")
    return out


def _top_functions(session, steps: int, n: int = 10) -> str:
    """The ``n`` Python functions of the project with the most time of their own per env step.

    A function's own time is its lines plus the library code (numpy, builtins) it calls directly or
    through other library code, without the project functions it calls; ``total`` includes those.
    """
    root = session.root_frame()
    own: dict[tuple[str, str], float] = {}
    inclusive: dict[tuple[str, str], float] = {}

    def app_children(frame):
        """The nearest descendants of ``frame`` that are application code."""
        for child in frame.children:
            if child.is_synthetic:
                continue
            if child.is_application_code:
                yield child
            else:
                yield from app_children(child)

    def walk(frame, stack: frozenset) -> None:
        name = (f"{frame.class_name}.{frame.function}" if frame.class_name else frame.function,
                f"{frame.file_path_short}:{frame.line_no}")
        children = list(app_children(frame))
        own[name] = own.get(name, 0.0) + frame.time - sum(c.time for c in children)
        if name not in stack:  # a recursive call's time is already in its outer call
            inclusive[name] = inclusive.get(name, 0.0) + frame.time
        for child in children:
            walk(child, stack | {name})

    for top in [root] if root.is_application_code else app_children(root):
        walk(top, frozenset())
    total = root.time
    lines = [f"top {n} functions by own time (own lines + library calls), {steps} env steps, "
             f"{1e6 * total / steps:.1f} us per step under the profiler",
             f"{'own %':>7} {'own us/step':>11} {'total %':>8}  function"]
    for name, t in sorted(own.items(), key=lambda kv: -kv[1])[:n]:
        lines.append(f"{100 * t / total:6.1f}% {1e6 * t / steps:11.2f} {100 * inclusive[name] / total:7.1f}%  "
                     f"{name[0]}  {name[1]}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--profile", action="store_true", help="pyinstrument profile of the radio env (target 2a)")
    ap.add_argument("--parts", action="store_true",
                    help="CPU us per env step of the radio env (target 2a) and of each part of its step")
    ap.add_argument("--share-coverage", action="store_true",
                    help="with --profile or --parts: the radio env that merges coverage maps instead")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time the envs by wall seconds (default) or by this process's CPU seconds (A/B runs on a shared "
                         "machine; ratios between envs still move under heavy load)")
    a = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if a.clock == "cpu" else time.perf_counter
    if a.profile:
        _profile(a.steps, a.share_coverage)
        return
    if a.parts:
        load = os.getloadavg()[0]
        parts = _parts(a.steps, a.share_coverage)
        print(json.dumps({"machine": pc.machine(), "load_average_1min": {"before": load, "after": os.getloadavg()[0]},
                          **parts}, indent=1))
        return
    load_before = os.getloadavg()[0]  # ratios between envs hold on a quiet machine only: reported with the load
    rates: dict[str, float | None] = {}
    envs = {"swarmsearch_radio": f"swarmsearch {ROBOTS} robots, 20 m square, {RADIO_RANGE:g} m radio, shared coverage",
            "swarmsearch_radio_knowledge": f"swarmsearch {ROBOTS} robots, 20 m square, {RADIO_RANGE:g} m radio",
            "swarmsearch_no_radio": f"swarmsearch {ROBOTS} robots, 20 m square, no radio"}
    for name, radio, share in (("swarmsearch_radio", True, True), ("swarmsearch_radio_knowledge", True, False),
                               ("swarmsearch_no_radio", False, False)):
        env = swarmsearch_env(radio, share_coverage=share)
        rates[name] = _rate(env, a.steps, _actions_for(env, a.steps))
    missing: dict[str, str] = {}
    for name, (make, dist, what) in PEERS.items():
        envs[name] = what
        try:
            env, options = make()
            if name == "mpe2":  # name the simple_spread version that ran
                envs[name] = f"MPE2 {env.metadata['name']} N={ROBOTS} continuous actions"
            with contextlib.redirect_stdout(io.StringIO()):
                rates[name] = _rate(env, a.steps, _actions_for(env, a.steps, options=options), options)
        except ImportError as e:
            rates[name] = None
            missing[name] = f"not installed ({e}); pip install {dist}"
        except Exception as e:  # a peer that breaks on this Python/numpy is reported, not fatal
            rates[name] = None
            missing[name] = f"failed: {type(e).__name__}: {e}"

    envs["vmas"] = f"VMAS discovery {ROBOTS} agents, 1 env on the CPU, its own batched API"
    try:
        rates["vmas"] = vmas_rate(a.steps)
    except ImportError as e:
        rates["vmas"] = None
        missing["vmas"] = f"not installed ({e}); pip install vmas"
    except Exception as e:  # reported, not fatal
        rates["vmas"] = None
        missing["vmas"] = f"failed: {type(e).__name__}: {e}"

    def ratio(ours: str, peer: str) -> float | None:
        return rates[ours] / rates[peer] if rates[ours] and rates[peer] else None

    out = {"machine": pc.machine(), "steps": a.steps, "clock": a.clock,
           "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]},
           "versions": {d: _version(d) for d in ("swarmsearch", "pettingzoo", "DSSE", "mpe2", "vmas", "torch")},
           "envs": envs}
    for name, rate in rates.items():
        out[f"{name}_env_steps_per_s"] = rate
    out["radio_vs_dsse"] = ratio("swarmsearch_radio", "dsse")
    out["radio_vs_mpe2"] = ratio("swarmsearch_radio", "mpe2")
    out["radio_knowledge_vs_dsse"] = ratio("swarmsearch_radio_knowledge", "dsse")
    out["radio_knowledge_vs_mpe2"] = ratio("swarmsearch_radio_knowledge", "mpe2")
    out["radio_knowledge_vs_vmas"] = ratio("swarmsearch_radio_knowledge", "vmas")
    out["no_radio_vs_mpe2"] = ratio("swarmsearch_no_radio", "mpe2")
    out["missing"] = missing
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
