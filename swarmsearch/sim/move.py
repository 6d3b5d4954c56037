"""The robots' move: ``move(model, state, actions, ...)`` runs the compiled kernel and the safety rule.

The kernel (:mod:`swarmsearch.sim.kernels`) moves, mirror-maps and marks every robot and advances the
compiled oscillator groups; the robots that bounced have their end points checked against the free
space here (the exact inside test needs the arena), are repaired by the safety rule where needed
(:func:`swarmsearch.world.reflect.repair`), then marked.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..compiled import BoundKernel
from ..errors import SwarmsearchError
from ..world.reflect import repair
from .kernels import KERNELS, Scratch, StepActions, StepOut, cover_bounced
from .model import Model
from .pack import StepPack, step_pack
from .state import State

__all__ = ["BoundKernel", "Scratch", "StepActions", "StepOut", "new_out", "move", "new_scratch"]


def new_out(state: State) -> StepOut:
    """Fresh arrays for the state one step writes."""
    E, N = state.positions.shape[:2]
    sigma, phi, theta = np.empty((E, N)), np.empty((E, N)), np.empty((E, N))
    # the kernel writes the oscillator rows of the robots it advances (the others' rows are unused)
    return StepOut(pos=np.empty((E, N, 2)), sigma=sigma, phi=phi, theta=theta, x=np.empty_like(state.x))


def new_scratch(model: Model, n_envs: int) -> Scratch:
    """The work arrays of a step, made once and reused."""
    E, N = n_envs, model.n_robots
    drive = bool(model.drive.on[0])
    return Scratch(nbs=np.zeros((E, N), dtype=np.int64), travelled=np.zeros((E, N)), contact=np.zeros((E, N, 2)),
                   before=np.zeros((E, N, 2)), pending=np.zeros((E, N), dtype=np.uint8),
                   flags=np.zeros(3 + model.groups.table.shape[0], dtype=np.int64), step=np.zeros((E, N, 2)),
                   pre=np.zeros((E, N)), psin=np.zeros((E, N) if drive else (0, 0)),
                   stages=np.zeros((max(model.groups.b.shape[0], 1), 4)), lanes=np.zeros((2, 4, N)),
                   trace=np.zeros(6 + model.max_bounces),
                   slots=np.zeros(model.grid.offsets.shape[0] ** 2, dtype=np.int64),
                   box=np.tile([np.inf, -np.inf, np.inf, -np.inf], (E, N, 1)))


def move(model: Model, state: State, actions: StepActions, scratch: Scratch,
         inside: Callable[[np.ndarray], np.ndarray], kernel: BoundKernel | None = None,
         pack: StepPack | None = None) -> StepOut:
    """Advance ``state`` by one step of ``model.dt`` in place.

    Args:
        model: the static arrays.
        state: updated in place (positions, headings and heading maps are replaced by fresh arrays).
        actions: speed factors, turn rates, a caller's step and concentric-search heading maps.
        scratch: work arrays from :func:`new_scratch`; after the call, ``scratch.flags`` say which
            compiled groups stayed finite (``flags[3 + g]``; ``flags[2]`` counts those that did not).
        inside: ``(B, 2) -> (B,)`` bool, the arena's exact free-space test (safety rule).
        kernel: the model's kernel bound by :class:`BoundKernel` (``None``: dispatched each call).
        pack: :func:`~swarmsearch.sim.pack.step_pack` of ``model`` and ``scratch`` (``None``: made for this call).

    Returns:
        The :class:`~swarmsearch.sim.kernels.StepOut` of the step (the new oscillator states in ``x``).

    Raises:
        SwarmsearchError: a non-finite position or step (nothing is changed then).
    """
    out = new_out(state)
    if pack is None:
        pack = step_pack(model, scratch)
    (KERNELS[model.kind] if kernel is None else kernel.call)(pack, model.dt, model.max_bounces, state.kernel_view(), actions, out, state.drive)
    if scratch.flags[0]:
        raise SwarmsearchError("Arena.move: non-finite start or delta")
    if scratch.flags[1]:  # the safety rule for robots that bounced out of certain free space, then their coverage
        N = state.positions.shape[1]
        idx = np.flatnonzero(scratch.pending.reshape(-1))
        flat_end, flat_trav = out.pos.reshape(-1, 2), scratch.travelled.reshape(-1)
        bad = idx[~inside(flat_end[idx])]
        if len(bad):
            repair(flat_end, flat_trav, bad, scratch.contact.reshape(-1, 2), scratch.before.reshape(-1, 2),
                   state.positions.reshape(-1, 2), float(model.walls.wf[0]), inside)
        e, n = np.divmod(idx, N)
        cover_bounced(e, n, model.grid, model.robots.r2, out.pos, scratch.travelled, state.kernel_view())
    state.positions, state.sigma, state.phi, state.theta = out.pos, out.sigma, out.phi, out.theta
    return out
