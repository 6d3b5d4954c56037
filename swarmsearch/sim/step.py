"""One step: ``step(model, state, actions)`` runs the compiled kernel and the safety rule.

The kernel (:mod:`swarmsearch.sim.kernels`) moves, mirror-maps and marks every robot and advances the
compiled oscillator groups; the robots that bounced have their end points checked against the free
space here (the exact inside test needs the arena), are repaired by the safety rule where needed
(:func:`swarmsearch.world.reflect.repair`), then marked.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import SwarmsearchError
from ..world.reflect import repair
from .kernels import KERNELS, StepActions, StepOut, cover_bounced
from .model import Model
from .state import State

__all__ = ["StepActions", "StepOut", "new_out", "step"]


def new_out(model: Model, state: State) -> StepOut:
    """Fresh output arrays for one step of ``state``'s shape."""
    E, N = state.positions.shape[:2]
    return StepOut(pos=np.empty((E, N, 2)), sigma=np.empty((E, N)), phi=np.empty((E, N)), theta=np.empty((E, N)),
                   x=np.zeros_like(state.x),
                   nbs=np.empty((E, N), dtype=np.int64), travelled=np.empty((E, N)), contact=np.empty((E, N, 2)),
                   before=np.empty((E, N, 2)), flags=np.zeros(2 + model.groups.table.shape[0], dtype=np.int64))


def step(model: Model, state: State, actions: StepActions, inside: Callable[[np.ndarray], np.ndarray]) -> StepOut:
    """Advance ``state`` by one step of ``model.dt`` in place.

    Args:
        model: the static arrays.
        state: updated in place (its arrays are replaced by the step's fresh outputs).
        actions: speed factors, turn rates, a caller's step and concentric-search heading maps.
        inside: ``(B, 2) -> (B,)`` bool, the arena's exact free-space test (safety rule).

    Returns:
        The :class:`~swarmsearch.sim.kernels.StepOut` of the step (its flags say which compiled groups
        stayed finite).

    Raises:
        SwarmsearchError: a non-finite position or step (nothing is changed then).
    """
    out = new_out(model, state)
    KERNELS[model.kind](model.walls, model.grid, model.robots, model.groups, model.dt, model.max_bounces,
                        state.kernel_view(), actions, out)
    if out.flags[0]:
        raise SwarmsearchError("Arena.move: non-finite start or delta")
    if out.flags[1]:  # the safety rule for robots that bounced, then their coverage
        N = state.positions.shape[1]
        idx = np.flatnonzero(out.nbs.reshape(-1))
        flat_end, flat_trav = out.pos.reshape(-1, 2), out.travelled.reshape(-1)
        bad = idx[~inside(flat_end[idx])]
        if len(bad):
            repair(flat_end, flat_trav, bad, out.contact.reshape(-1, 2), out.before.reshape(-1, 2),
                   state.positions.reshape(-1, 2), float(model.walls.wf[0]), inside)
        e, n = np.divmod(idx, N)
        cover_bounced(e, n, model.grid, model.robots.r2, out.pos, out.travelled, state.path_length,
                      state.covered, state.visits, state.footprint, state.anchor)
    state.positions, state.sigma, state.phi, state.theta = out.pos, out.sigma, out.phi, out.theta
    return out
