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

from .errors import IntegrationError, OscillatorError, ScenarioError, SwarmsearchError

# Public names resolved on first use, so that ``import swarmsearch`` stays light.
_LAZY = {
    "oscillators": ("swarmsearch.dynamics.oscillators", None),
    "lyapunov_spectrum": ("swarmsearch.dynamics.lyapunov", "lyapunov_spectrum"),
    "list_scenarios": ("swarmsearch.config.scenario", "list_scenarios"),
    "load_scenario": ("swarmsearch.config.scenario", "load_scenario"),
    "Simulator": ("swarmsearch.sim.simulator", "Simulator"),
    "Trajectory": ("swarmsearch.sim.recording", "Trajectory"),
    "vector_env": ("swarmsearch.environment.vector", "vector_env"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        mod = importlib.import_module(module)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'swarmsearch' has no attribute {name!r}")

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
    "vector_env",
]


def parallel_env(**kwargs):
    """The PettingZoo ``ParallelEnv`` of a scenario (see :mod:`swarmsearch.environment.parallel`)."""
    from .environment.parallel import parallel_env as _parallel_env

    return _parallel_env(**kwargs)


def env(**kwargs):
    """The PettingZoo AEC env of a scenario (``parallel_to_aec`` of :func:`parallel_env`)."""
    from .environment.parallel import env as _env

    return _env(**kwargs)
