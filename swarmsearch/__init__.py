"""swarmsearch: cooperative search by chaotic mobile robots.

>>> import swarmsearch as ss
>>> scenario = ss.load_scenario("fig6-lorenz-walls")
>>> sim = ss.Simulator(scenario, n_envs=4, seed=0)
>>> sim.step(1000)
>>> sim.coverage.shape
(4,)
"""

from __future__ import annotations

from importlib import metadata as _metadata

from . import oscillators
from .errors import IntegrationError, OscillatorError, ScenarioError, SwarmsearchError
from .lyapunov import lyapunov_spectrum
from .scenario import list_scenarios, load_scenario
from .sim import Simulator, Trajectory

try:
    __version__ = _metadata.version("swarmsearch")
except _metadata.PackageNotFoundError:  # pragma: no cover - running from a bare checkout
    __version__ = "0.0.0"

__all__ = [
    "IntegrationError",
    "OscillatorError",
    "ScenarioError",
    "Simulator",
    "SwarmsearchError",
    "Trajectory",
    "env",
    "list_scenarios",
    "load_scenario",
    "lyapunov_spectrum",
    "oscillators",
    "parallel_env",
]


def parallel_env(**kwargs):
    """The PettingZoo ``ParallelEnv`` of a scenario (see :mod:`swarmsearch.env`)."""
    from .env import parallel_env as _parallel_env

    return _parallel_env(**kwargs)


def env(**kwargs):
    """The PettingZoo AEC env of a scenario (``parallel_to_aec`` of :func:`parallel_env`)."""
    from .env import env as _env

    return _env(**kwargs)
