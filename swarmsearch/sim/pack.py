"""The step's static arguments in one compiled object, unboxed once per call instead of array by array.

Calling compiled code from Python costs about as much per array argument as a robot's whole step
in a small team: the step reads some 35 arrays that never change between steps (the model's walls,
free-space test, grid, robot and group tables, drive limits, and the reused scratch arrays). A
:class:`StepPack` holds them (the same buffers, no copies) as one numba struct, so the kernel takes one
argument for all of them. It is made once per simulator reset by :func:`step_pack`, whose constructor
is compiled once and cached on disk like every kernel.
"""

from __future__ import annotations

from numba import njit, types
from numba.core.extending import overload
from numba.experimental import structref

from .kernels import Scratch
from .model import Model

__all__ = ["StepPack", "step_pack"]


@structref.register
class StepPackType(types.StructRef):
    """The numba type of a :class:`StepPack` (fields typed by what they hold)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class StepPack(structref.StructRefProxy):
    """The step's static arguments: ``walls``, ``free``, ``grid``, ``robots``, ``groups``, ``drive`` (of the
    :class:`~swarmsearch.sim.model.Model`) and ``scratch`` (:class:`~swarmsearch.sim.kernels.Scratch`),
    for compiled code only (it does not pickle: a copy of a simulator makes its own)."""

    def __reduce__(self):
        raise TypeError("a StepPack is not copied; build one for the copy with step_pack(model, scratch)")


structref.define_boxing(StepPackType, StepPack)


def _new_pack(walls, free, grid, robots, groups, drive, scratch):  # typed and built by its overload
    raise NotImplementedError


@overload(_new_pack)
def _new_pack_typed(walls, free, grid, robots, groups, drive, scratch):
    pack_type = StepPackType([("walls", walls), ("free", free), ("grid", grid), ("robots", robots),
                              ("groups", groups), ("drive", drive), ("scratch", scratch)])

    def impl(walls, free, grid, robots, groups, drive, scratch):
        pack = structref.new(pack_type)
        pack.walls, pack.free, pack.grid, pack.robots = walls, free, grid, robots
        pack.groups, pack.drive, pack.scratch = groups, drive, scratch
        return pack

    return impl


@njit(cache=True)
def _make(walls, free, grid, robots, groups, drive, scratch):
    return _new_pack(walls, free, grid, robots, groups, drive, scratch)


def step_pack(model: Model, scratch: Scratch) -> StepPack:
    """The :class:`StepPack` of a model and a simulator's scratch arrays (they are shared, not copied:
    what the kernel writes to the scratch is seen in ``scratch``)."""
    return _make(model.walls, model.free, model.grid, model.robots, model.groups, model.drive, scratch)
