"""Layer 7 — simulation: the model, the state, the compiled step over all envs and robots, and the
:class:`Simulator` (seeding, reset, recording)."""

from .backend import BACKENDS, resolve_backend
from .recording import Trajectory
from .simulator import Simulator

__all__ = ["BACKENDS", "Simulator", "Trajectory", "resolve_backend"]
