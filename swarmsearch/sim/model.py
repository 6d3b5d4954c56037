"""The model: everything a step reads and never writes, built once from a validated scenario.

A :class:`Model` holds flat arrays only (walls, coverage grid, per-robot constants, the compiled
oscillator groups and the Runge–Kutta tableau), grouped into small named tuples that the compiled
step takes as they are. It is built by :func:`build_model` from the simulator's setup objects
(arena, coverage grid, controllers) through their public interfaces.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from ..dynamics import integrate
from ..team.drive import DriveTable
from ..team.planners import Controller, OscillatorController
from ..world.arena import Arena
from ..world.cover import PackedGrid
from ..world.coverage import CoverageGrid
from ..world.inside import PackedFree
from ..world.mirror import PackedWalls
from ..dynamics.oscillators.base import pack
from ..dynamics.rk import is_classical_rk4
from ..errors import OscillatorError
from ..dynamics.heading import MODE_CODES
from .kernels import STATE_DIM

__all__ = ["GroupTable", "Model", "RobotTable", "build_model", "compiled_kind"]


class RobotTable(NamedTuple):
    """Per-robot constants, each ``(N,)``.

    Attributes:
        speed: [m/s]; gain: heading gain ``g``; r2: squared sensor radius [m²];
        mirror: uint8, 1 where walls mirror-map the heading map ``(sigma, phi)``;
        group: int, the robot's compiled oscillator group (row of :class:`GroupTable`), ``-1`` where
            its controller is advanced outside the kernel.
    """

    speed: np.ndarray
    gain: np.ndarray
    r2: np.ndarray
    mirror: np.ndarray
    group: np.ndarray


class GroupTable(NamedTuple):
    """The compiled oscillator groups and the tableau.

    Attributes:
        table: ``(G, 8)`` int: family code, state dimension, heading mode, state index, plane i, plane j,
            first robot, one past the last robot.
        params: ``(G, P)`` float, each group's flat parameter row.
        h: ``(G,)`` oscillator step ``time_scale * dt``.
        A: ``(s, s)``; b: ``(s,)``: the explicit Runge–Kutta tableau.
        rk4: 1 for the classical RK4 pattern (the unrolled path), else 0.
    """

    table: np.ndarray
    params: np.ndarray
    h: np.ndarray
    A: np.ndarray
    b: np.ndarray
    rk4: int


@dataclass(frozen=True, eq=False)
class Model:
    """What a step reads: static, typed, built once.

    Attributes:
        dt: robot time step [s]; max_bounces: reflections resolved per step.
        n_robots: N; walls: :class:`~swarmsearch.world.mirror.PackedWalls`; free: the free-space test
        (:class:`~swarmsearch.world.inside.PackedFree`);
        grid: :class:`~swarmsearch.world.cover.PackedGrid`; robots: :class:`RobotTable`;
        groups: :class:`GroupTable`; kind: the one oscillator kind of every compiled group (the kernel
        is specialised for it) or ``-1`` for a mix; compiled: ``(Gall,)`` bool per robot group of the
        scenario, advanced by the kernel; all_compiled: every group is; drive: the robots' drive limits
        (:class:`~swarmsearch.team.drive.DriveTable`).
    """

    dt: float
    max_bounces: int
    n_robots: int
    walls: PackedWalls
    free: PackedFree
    grid: PackedGrid
    robots: RobotTable
    groups: GroupTable
    kind: int
    compiled: tuple[bool, ...]
    all_compiled: bool
    drive: DriveTable


def compiled_kind(controller: Controller, live_coupling: bool) -> tuple[int, np.ndarray] | None:
    """The kernel's ``(family code, parameter row)`` for a controller, ``None`` where the kernel cannot
    advance it (baselines, coupled networks, user systems: they step through their own ``advance``)."""
    if type(controller) is not OscillatorController or controller.cells != 1 or live_coupling:
        return None
    try:
        return pack(controller.system)
    except OscillatorError:
        return None


def build_model(*, dt: float, max_bounces: int, arena: Arena, grid: CoverageGrid, tableau: integrate.Tableau,
                controllers: Sequence[Controller], group_slices: Sequence[slice], live: Sequence[bool],
                speed: np.ndarray, gain: np.ndarray, sensor_radius: np.ndarray, mirror: np.ndarray,
                drive: DriveTable) -> Model:
    """Pack the setup objects of a simulator into a :class:`Model`.

    Args:
        dt, max_bounces: from the scenario's ``[sim]``.
        arena, grid, tableau: the built world and integrator.
        controllers, group_slices: each robot group's controller and robots.
        live: per group, whether it couples over the live communication graph.
        speed, gain, sensor_radius: ``(N,)``; mirror: ``(N,)`` bool.
        drive: the drive limits (:func:`swarmsearch.team.drive.build_drive`).
    """
    n = len(speed)
    # writable copies (the tableau's own arrays are read-only): an unpickled model's arrays are
    # writable, and a read-only array is another type to numba, so the kernel would compile again
    A = np.array(tableau.a, dtype=float)
    b = np.array(tableau.b, dtype=float)
    rk4 = int(is_classical_rk4(A, b))
    group = np.full(n, -1, dtype=np.int64)
    rows, pars, steps, compiled = [], [], [], []
    for ctrl, sl, is_live in zip(controllers, group_slices, live):
        packed = compiled_kind(ctrl, is_live)
        compiled.append(packed is not None)
        if packed is None:
            continue
        kind, params = packed
        group[sl] = len(rows)
        h = ctrl.heading
        rows.append([kind, ctrl.cell_dim, MODE_CODES[h.mode], h.index, h.plane[0], h.plane[1], sl.start, sl.stop])
        pars.append(list(params))
        steps.append(dt * ctrl.time_scale)
    kinds = {r[0] for r in rows}
    width = max([len(p) for p in pars] + [1])
    groups = GroupTable(
        table=np.array(rows, dtype=np.int64).reshape(-1, 8),
        params=np.array([list(p) + [0.0] * (width - len(p)) for p in pars], dtype=float).reshape(-1, width),
        h=np.array(steps, dtype=float), A=A, b=b, rk4=rk4)
    robots = RobotTable(speed=np.ascontiguousarray(speed, dtype=float), gain=np.ascontiguousarray(gain, dtype=float),
                        r2=np.ascontiguousarray(np.asarray(sensor_radius, dtype=float) ** 2),
                        mirror=np.ascontiguousarray(mirror, dtype=np.uint8), group=group)
    assert all(len(p) <= width for p in pars) and STATE_DIM >= max([r[1] for r in rows] + [0])
    return Model(dt=float(dt), max_bounces=int(max_bounces), n_robots=n, walls=arena.wall_set.packed(),
                 free=arena.packed_free(),
                 grid=grid.packed(), robots=robots, groups=groups, kind=kinds.pop() if len(kinds) == 1 else -1,
                 compiled=tuple(compiled), all_compiled=all(compiled), drive=drive)

