"""The robots' move: ``move(model, state, actions, ...)`` runs the compiled kernel and the safety rule.

The kernel (:mod:`swarmsearch.sim.kernels`) moves, mirror-maps and marks every robot and advances the
compiled oscillator groups; the robots that bounced have their end points checked against the free
space here (the exact inside test needs the arena), are repaired by the safety rule where needed
(:func:`swarmsearch.world.reflect.repair`), then marked.

A large batch runs in env chunks on several threads (:mod:`swarmsearch.sim.threads`): each chunk is one
kernel call on views ``[lo:hi]`` of every per-env array, with per-call work arrays of its own
(:class:`Chunks`); the chunks' flags are combined after (the same bits as one call, for any count of
threads).
"""

from __future__ import annotations

import weakref
from typing import Callable

import numpy as np

from ..compiled import BoundKernel
from ..errors import SwarmsearchError
from ..world.reflect import repair
from .kernels import Scratch, StepActions, StepOut, cover_bounced, kernel_for
from .model import Model
from .pack import StepPack, step_pack
from .state import State
from . import threads

__all__ = ["BoundKernel", "Chunks", "Scratch", "StepActions", "StepOut", "new_out", "move", "new_scratch"]

#: The fields of :class:`Scratch` a call uses as its own work space (each chunk gets its own); the other
#: fields have the env axis first (each chunk gets its rows).
PER_CALL = ("flags", "stages", "lanes", "trace", "slots")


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


def _rows(a: np.ndarray, lo: int, hi: int, n_envs: int) -> np.ndarray:
    """Rows ``lo:hi`` of an array with the env axis first; a placeholder (an unused ``(1, 1, 0)`` map, the
    ``(0, 0)`` drive arrays) as it is."""
    return a[lo:hi] if a.shape[0] == n_envs else a


class Chunks:
    """The env chunks of one simulator's step: per chunk its rows of the scratch arrays, its own work
    arrays, its :class:`~swarmsearch.sim.pack.StepPack`; the actions and drive state cut last (reused
    while the caller passes the same objects).

    Attributes:
        bounds: ``((lo, hi), ...)`` the chunks (:func:`swarmsearch.sim.threads.bounds`).
        flags: ``(T, 3 + G)`` int, each chunk's ``scratch.flags``.
        packs: ``(T,)`` the chunks' packs.
    """

    def __init__(self, model: Model, scratch: Scratch, bounds: tuple[tuple[int, int], ...]) -> None:
        E = scratch.nbs.shape[0]
        self.bounds, self.n_envs, self.scratch_flags = bounds, E, scratch.flags
        self.flags = np.zeros((len(bounds), scratch.flags.shape[0]), dtype=np.int64)
        self.packs = []
        for i, (lo, hi) in enumerate(bounds):
            own = {name: np.zeros_like(getattr(scratch, name)) for name in PER_CALL}
            own["flags"] = self.flags[i]
            fields = {name: own[name] if name in own else _rows(getattr(scratch, name), lo, hi, E)
                      for name in Scratch._fields}
            self.packs.append(step_pack(model, Scratch(**fields)))
        self._actions = self._act_rows = self._drive = self._drive_rows = None

    def actions(self, actions: StepActions) -> list[StepActions]:
        """Each chunk's rows of ``actions`` (``flags`` shared)."""
        if actions is not self._actions:
            E = self.n_envs
            self._act_rows = [StepActions(actions.flags, *(_rows(a, lo, hi, E) for a in actions[1:]))
                              for lo, hi in self.bounds]
            self._actions = actions
        return self._act_rows

    def drive(self, drive) -> list:
        """Each chunk's rows of the drive state (the ``(0, 0)`` arrays of a team without limits as they are)."""
        if drive is not self._drive:
            E = self.n_envs
            self._drive_rows = [type(drive)(*(_rows(a, lo, hi, E) for a in drive)) for lo, hi in self.bounds]
            self._drive = drive
        return self._drive_rows

    def combine(self, flags: np.ndarray) -> None:
        """The chunks' flags into ``flags`` ``(3 + G,)``: non-finite if any chunk's was, robots pending and
        groups that did not stay finite summed, a group finite where it stayed so in every chunk."""
        rows = self.flags
        flags[0] = rows[:, 0].max()
        flags[1:3] = rows[:, 1:3].sum(axis=0)
        flags[3:] = rows[:, 3:].min(axis=0)


_chunks: "weakref.WeakKeyDictionary[StepPack, Chunks]" = weakref.WeakKeyDictionary()


def chunks_of(model: Model, scratch: Scratch, pack: StepPack) -> Chunks | None:
    """The :class:`Chunks` of a step for the current thread count (made once per pack and count), or
    ``None`` where the batch runs as one call."""
    E, N = scratch.nbs.shape
    bounds = threads.bounds(E, N)
    if len(bounds) < 2:
        return None
    c = _chunks.get(pack)
    if c is None or c.bounds != bounds or c.scratch_flags is not scratch.flags:
        c = _chunks[pack] = Chunks(model, scratch, bounds)
    return c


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
        SwarmsearchError: a non-finite position or step (nothing is changed then in a single call; run in
            chunks, the envs of the other chunks may have moved).
    """
    out = new_out(state)
    if pack is None:
        pack = step_pack(model, scratch)
    call = kernel_for(model.kind, model.groups.rk4) if kernel is None else kernel.call
    # a small batch in one call; a large one in chunks once the kernel is bound (its first call compiles
    # or loads it, on this thread)
    parts = None if scratch.nbs.size < 2 * threads.MIN_ROBOTS or (kernel is not None and call == kernel.__call__) \
        else chunks_of(model, scratch, pack)
    if parts is None:
        call(pack, model.dt, model.max_bounces, state.kernel_view(), actions, out, state.drive)
    else:
        _run(call, parts, model, state, actions, out)
        parts.combine(scratch.flags)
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


def _run(call, parts: Chunks, model: Model, state: State, actions: StepActions, out: StepOut) -> None:
    """One kernel call per chunk, on views of its rows, on the threads of :mod:`swarmsearch.sim.threads`."""
    E, dt, mb = parts.n_envs, model.dt, model.max_bounces
    view = state.kernel_view()
    acts, drives = parts.actions(actions), parts.drive(state.drive)
    calls = []
    for i, (lo, hi) in enumerate(parts.bounds):
        calls.append((parts.packs[i], dt, mb, tuple(_rows(a, lo, hi, E) for a in view), acts[i],
                      StepOut(*(a[lo:hi] for a in out)), drives[i]))
    threads.run(call, calls)
