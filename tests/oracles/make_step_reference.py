"""Write ``step_reference.npz``: runs of the first landing's numpy step, the regression oracle of the
compiled step (``tests/test_compiled.py``).

It was produced by the numpy step of release 0.1.0 (commit 48dfce0, before the step was compiled
only), with that checkout first on the path:
``PYTHONPATH=<checkout of 48dfce0> python tests/oracles/make_step_reference.py``. Run against today's
package it writes what the compiled step gives (the test compares the two).
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np

import swarmsearch as ss

try:  # the layout of 0.1.0, then today's
    from swarmsearch.scenario import load_scenario_dict
except ImportError:  # pragma: no cover
    from swarmsearch.config.scenario import load_scenario_dict

OUT = pathlib.Path(__file__).with_name("step_reference.npz")
SCENARIOS = ["cluttered", "office", "fig10a-lorenz-target-obstacle", "fig11a-hamilton-target-obstacle", "fig2-lorenz"]
BOX = {"name": "box", "arena": {"boundary": [[0, 0], [1, 0], [1, 1], [0, 1]],
                                "obstacles": [[[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]]},
       "sim": {"dt": 0.1, "duration": 10.0, "cell_size": 0.1, "max_bounces": 2},
       "robots": [{"count": 16, "oscillator": "lorenz", "speed": 5.0, "sensor_radius": 0.05,
                   "state_jitter": 0.5, "start": "random"}]}


#: The figure scenarios as they were when the reference was written (the packaged ones have changed
#: since: their bridging time scales and targets); the other scenarios are the packaged ones.
FROZEN = pathlib.Path(__file__).with_name("scenarios")


def scenario(name: str):
    """The scenario ``name`` of the reference: its frozen copy where there is one, else the packaged one."""
    frozen = FROZEN / f"{name}.toml"
    return ss.load_scenario(str(frozen) if frozen.exists() else name)


def _sim(scenario, n_envs, seed):
    try:
        return ss.Simulator(scenario, n_envs, seed=seed, backend="numpy")
    except TypeError:  # pragma: no cover - no backend argument
        return ss.Simulator(scenario, n_envs, seed=seed)


def _record(out: dict, key: str, sim) -> None:
    out[f"{key}/positions"] = sim.positions
    out[f"{key}/phi"] = sim.phi
    out[f"{key}/sigma"] = sim.sigma
    out[f"{key}/path_length"] = sim.path_length
    out[f"{key}/visits"] = sim.visits
    out[f"{key}/covered"] = sim.covered
    out[f"{key}/bounces"] = sim.bounces
    out[f"{key}/found"] = sim.found
    out[f"{key}/n_events"] = np.array(len(sim.events))
    for g, x in enumerate(sim.states):
        out[f"{key}/state{g}"] = x


def runs() -> dict:
    out: dict = {}
    for name in SCENARIOS:
        sim = _sim(scenario(name), 2, 5)
        sim.step(2000)
        _record(out, name, sim)
    for integrator in ("rk4", "rk38", "heun"):
        sim = _sim(ss.load_scenario("open-square", sim__integrator=integrator), 3, 5)
        rng = np.random.default_rng(0)
        for _ in range(600):
            sim.step(speed_scale=rng.uniform(0, 1, (3, sim.n_robots)), turn=rng.uniform(-1, 1, (3, sim.n_robots)))
        _record(out, f"actions-{integrator}", sim)
    sim = _sim(load_scenario_dict(BOX), 4, 1)
    sim.step(40)
    _record(out, "box", sim)
    return out


if __name__ == "__main__":
    np.savez_compressed(sys.argv[1] if len(sys.argv) > 1 else OUT, **runs())
