"""Layer 7 — simulation: the compiled step over all envs and robots, and the :class:`Simulator`."""

from .simulator import BACKENDS, Simulator, Trajectory, resolve_backend

__all__ = ["BACKENDS", "Simulator", "Trajectory", "resolve_backend"]
