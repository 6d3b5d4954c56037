"""swarmsearch: cooperative search by chaotic mobile robots.

>>> import swarmsearch as ss
>>> scenario = ss.load_scenario("fig6-lorenz-walls")
>>> sim = ss.Simulator(scenario, n_envs=4, seed=0)
>>> sim.step(1000)
>>> sim.coverage.shape
(4,)
"""

from __future__ import annotations

import os as _os
from importlib import metadata as _metadata
from typing import TYPE_CHECKING


def _numba_cache_dir(package: str, environ) -> str | None:
    """Where numba's disk cache must go for the package folder ``package``: ``None`` (numba's own
    choice, ``__pycache__`` beside each module) when ``NUMBA_CACHE_DIR`` is set or ``package`` is
    writable, else ``$XDG_CACHE_HOME/swarmsearch/numba`` (``~/.cache/swarmsearch/numba``)."""
    if environ.get("NUMBA_CACHE_DIR") or _os.access(package, _os.W_OK):
        return None
    base = environ.get("XDG_CACHE_HOME", "")
    if not _os.path.isabs(base):  # unset, empty or relative: the XDG default
        base = _os.path.join(_os.path.expanduser("~"), ".cache")
    return _os.path.join(base, "swarmsearch", "numba")


def _place_numba_cache() -> None:
    """A read-only install (a system site-packages) caches its compiled kernels in the user's cache:
    set before numba is imported (numba reads ``NUMBA_CACHE_DIR`` then), inherited by worker processes."""
    where = _numba_cache_dir(_os.path.dirname(_os.path.abspath(__file__)), _os.environ)
    if where is not None:
        _os.environ["NUMBA_CACHE_DIR"] = where
        import sys

        numba = sys.modules.get("numba")  # imported before swarmsearch: told too
        if numba is not None:
            numba.config.CACHE_DIR = where


_place_numba_cache()

if TYPE_CHECKING:  # the real names and signatures, for type checkers (resolved lazily below)
    from .environment.parallel import env, parallel_env
    from .config.scenario import load_scenario, load_scenario_dict
    from .environment.vector import vector_env

from .errors import IntegrationError, OscillatorError, ScenarioError, SwarmsearchError

# Public names resolved on first use, so that ``import swarmsearch`` stays light.
_LAZY = {
    "oscillators": ("swarmsearch.dynamics.oscillators", None),
    "lyapunov_spectrum": ("swarmsearch.dynamics.lyapunov", "lyapunov_spectrum"),
    "list_scenarios": ("swarmsearch.config.scenario", "list_scenarios"),
    "load_scenario": ("swarmsearch.config.scenario", "load_scenario"),
    "load_scenario_dict": ("swarmsearch.config.scenario", "load_scenario_dict"),
    "Simulator": ("swarmsearch.sim.simulator", "Simulator"),
    "Trajectory": ("swarmsearch.sim.recording", "Trajectory"),
    "vector_env": ("swarmsearch.environment.vector", "vector_env"),
    # the env factories themselves (their real signatures for help() and inspect): ss.parallel_env("office")
    "parallel_env": ("swarmsearch.environment.parallel", "parallel_env"),
    "env": ("swarmsearch.environment.parallel", "env"),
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
    "load_scenario_dict",
    "lyapunov_spectrum",
    "oscillators",
    "parallel_env",
    "vector_env",
]

