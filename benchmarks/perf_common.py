"""Scenarios and timing helpers shared by the ``benchmarks/perf_*.py`` scripts.

Run from the repository root; every script prints one JSON object on stdout.
"""

from __future__ import annotations

import os
import platform
import time
from typing import Callable

import numpy as np

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

__all__ = ["square_scenario", "radio_scenario", "obstacle_scenario", "best_rate", "machine"]


def _robots(count: int, sensor_radius: float = 0.25) -> list[dict]:
    return [{"count": int(count), "oscillator": "lorenz",
             "params": {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0},
             "state": [0.10, 0.265, 0.27], "state_jitter": 0.5,
             "heading": {"mode": "state", "index": 2}, "speed": 1.0,
             "sensor_radius": sensor_radius, "start": "random"}]


def _square_data(robots: int, side: float, cell_size: float, dt: float) -> dict:
    return {"name": "perf-square",
            "arena": {"boundary": [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]},
            "sim": {"dt": dt, "duration": 10.0, "cell_size": cell_size},
            "robots": _robots(robots)}


def square_scenario(robots: int, side: float = 20.0, comm_range: float = 0.0, cell_size: float = 0.5,
                    dt: float = 0.01) -> ss.Scenario:
    """Lorenz robots in an empty square of ``side`` metres (4 walls)."""
    data = _square_data(robots, side, cell_size, dt)
    if comm_range > 0:
        data["comms"] = {"range": comm_range}
    return load_scenario_dict(data)


def radio_scenario(robots: int, comm_range: float = 5.0, side: float = 20.0, share_coverage: bool = True,
                   cell_size: float = 0.5, dt: float = 0.01) -> ss.Scenario:
    """The square of :func:`square_scenario` with a radio of ``comm_range`` metres (``[comms] range``).

    With ``share_coverage`` the robots in radio contact merge their coverage maps every step, so the
    observation's coverage patch is the team's knowledge; the neighbour count is in it either way.
    """
    data = _square_data(robots, side, cell_size, dt)
    data["name"] = "perf-radio"
    data["comms"] = {"range": float(comm_range), "share_coverage": bool(share_coverage)}
    return load_scenario_dict(data)


def obstacle_scenario(robots: int, n_edges: int, side: float = 40.0, cell_size: float = 0.5) -> ss.Scenario:
    """The square with ``(n_edges - 4) / 4`` small square obstacles on a regular lattice."""
    n_obs = max(0, (n_edges - 4) // 4)
    k = int(np.ceil(np.sqrt(max(n_obs, 1))))
    pitch = side / (k + 1)
    half = 0.2 * pitch
    obstacles = []
    for idx in range(n_obs):
        cx, cy = pitch * (1 + idx % k), pitch * (1 + idx // k)
        obstacles.append([[cx - half, cy - half], [cx + half, cy - half],
                          [cx + half, cy + half], [cx - half, cy + half]])
    data = {"name": "perf-obstacles",
            "arena": {"boundary": [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]],
                      "obstacles": obstacles},
            "sim": {"dt": 0.01, "duration": 10.0, "cell_size": cell_size},
            "robots": _robots(robots)}
    return load_scenario_dict(data)


def best_rate(fn: Callable[[], None], work: float, repeats: int = 5, min_time: float = 0.3) -> float:
    """Best of ``repeats`` rates ``work / seconds`` of ``fn`` (each repeat runs ``fn`` until ``min_time``)."""
    best = 0.0
    for _ in range(repeats):
        calls, t0 = 0, time.perf_counter()
        while True:
            fn()
            calls += 1
            dt = time.perf_counter() - t0
            if dt >= min_time:
                break
        best = max(best, calls * work / dt)
    return best


def machine() -> dict:
    """A short description of the machine the figures come from."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__}
