"""The setup: everything a scenario builds once and no step changes, frozen.

:func:`build_setup` turns a validated scenario into a :class:`Setup`: the arena and its free space,
the coverage grid, each robot group's controller and coupling, the team strategies, the targets'
motion, the patrol's points, the per-robot constants, and the compiled step's arrays
(:class:`~swarmsearch.sim.model.Model`). Every run of the scenario (:func:`swarmsearch.sim.init.init`,
:func:`swarmsearch.sim.step.step`) reads it; envs reset apart and copies share it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..compiled import BoundKernel
from ..dynamics import integrate
from ..schema.spec import Scenario
from ..targets.motion import TargetMotion, motion_table
from ..team.drive import build_drive
from ..team.planners import Controller, make_controller
from ..team.strategies import Strategies
from ..world.arena import Arena
from ..world.coverage import CoverageGrid
from ..world.idleness import PatrolTable, patrol_table
from .coupling import LiveCoupling, compiled_network, coupled_system
from .kernels import kernel_for
from .model import Model, build_model

__all__ = ["RobotParams", "Setup", "build_setup"]


class RobotParams(NamedTuple):
    """The scenario's per-robot constants, each ``(N,)`` float (robots in group order).

    Attributes:
        speed [m/s]; gain: heading gain ``g``; offset: the heading map's start offset ``phi`` [rad];
        sensor_radius [m]; report_noise: standard deviation of position reports [m];
        detection_probability: per second in reach; odometry_noise: drift of the position estimates;
        bias_gain, bias_lookahead, bias_angle: the coverage-bias steering (``coverage_bias`` ...).
    """

    speed: np.ndarray
    gain: np.ndarray
    offset: np.ndarray
    sensor_radius: np.ndarray
    report_noise: np.ndarray
    detection_probability: np.ndarray
    odometry_noise: np.ndarray
    bias_gain: np.ndarray
    bias_lookahead: np.ndarray
    bias_angle: np.ndarray


@dataclass(frozen=True, eq=False)
class Setup:
    """What a scenario builds once (see the module docstring).

    Attributes:
        scenario: the validated scenario; dt: robot time step [s]; tableau: the integrator.
        arena: the :class:`~swarmsearch.world.arena.Arena`; body_radius: the team's body radius [m].
        group_slices: each robot group's robots; n_robots: N; robots: :class:`RobotParams`.
        grid: the :class:`~swarmsearch.world.coverage.CoverageGrid`.
        controllers: each group's :class:`~swarmsearch.team.planners.Controller`; live_coupling: each
            group's coupling over the live radio graph (or ``None``); networks: each group's compiled
            coupled network (or ``None``).
        model: the compiled step's arrays; kernel: its compiled step, bound on the first call.
        strategies: the team strategies; motion: the targets' motion (``None``: all static);
        patrol: the patrol's points of interest (``None``: none).
        collide: robots reflect off one another; keep_maps: robots keep coverage maps of their own;
        biased: some robot steers by coverage bias.
    """

    scenario: Scenario
    dt: float
    tableau: integrate.Tableau
    arena: Arena
    body_radius: float
    group_slices: tuple[slice, ...]
    n_robots: int
    robots: RobotParams
    grid: CoverageGrid
    controllers: tuple[Controller, ...]
    live_coupling: tuple[LiveCoupling | None, ...]
    networks: tuple
    model: Model
    kernel: BoundKernel
    strategies: Strategies
    motion: TargetMotion | None
    patrol: PatrolTable | None
    collide: bool
    keep_maps: bool
    biased: bool

    @property
    def compiled_groups(self) -> tuple[tuple[int, slice], ...]:
        """``(group, robots)`` of each group the compiled step advances."""
        return tuple((gi, sl) for gi, sl in enumerate(self.group_slices) if self.model.compiled[gi])


def _per_robot(groups, value) -> np.ndarray:
    """``(N,)`` float: ``value(group)`` repeated over each group's robots."""
    return np.concatenate([np.full(g.count, value(g), float) for g in groups])


def build_setup(scenario: Scenario) -> Setup:
    """Build everything a run of ``scenario`` reads and never writes."""
    groups = scenario.robots
    dt = float(scenario.sim.dt)
    tableau = integrate.get_tableau(scenario.sim.integrator)
    disks = tuple((o.position[0], o.position[1], o.radius) for o in scenario.vdp_obstacles)
    body_radius = float(max(g.radius for g in groups))
    arena = Arena.from_spec(scenario.arena, extra_disks=disks, body_radius=body_radius)
    slices, start = [], 0
    for g in groups:
        slices.append(slice(start, start + g.count))
        start += g.count
    robots = RobotParams(
        speed=_per_robot(groups, lambda g: g.speed), gain=_per_robot(groups, lambda g: g.heading.gain),
        offset=_per_robot(groups, lambda g: g.heading.offset), sensor_radius=_per_robot(groups, lambda g: g.sensor_radius),
        report_noise=_per_robot(groups, lambda g: g.report_noise),
        detection_probability=_per_robot(groups, lambda g: g.detection_probability),
        odometry_noise=_per_robot(groups, lambda g: g.odometry_noise),
        bias_gain=_per_robot(groups, lambda g: g.coverage_bias), bias_lookahead=_per_robot(groups, lambda g: g.bias_lookahead),
        bias_angle=_per_robot(groups, lambda g: g.bias_angle))
    grid = CoverageGrid(arena.space, arena.bounds, scenario.sim.cell_size, float(robots.sensor_radius.max()))
    patrol = scenario.patrol  # the patrol planners' points of interest ("cells": the free cells' centres)
    points = None if patrol is None else (grid.centres[grid.free_mask] if isinstance(patrol.points, str)
                                          else np.asarray(patrol.points, dtype=float))
    controllers, live = [], []
    for g in groups:
        system, coupling = coupled_system(scenario.coupling, g)
        controllers.append(make_controller(g, tableau, system, arena=arena, points=points))
        live.append(coupling)
    mirror = np.concatenate([np.full(g.count, c.mirror) for g, c in zip(groups, controllers)])
    model = build_model(dt=dt, max_bounces=int(scenario.sim.max_bounces), arena=arena, grid=grid, tableau=tableau,
                        controllers=controllers, group_slices=slices, live=[lv is not None for lv in live],
                        speed=robots.speed, gain=robots.gain, sensor_radius=robots.sensor_radius, mirror=mirror,
                        drive=build_drive([g.drive for g in groups], [g.count for g in groups]))
    strategies = Strategies(groups, grid, model.walls, scenario.comms.range, dt)
    table = motion_table(scenario.targets)
    motion = None if table is None else TargetMotion(table, model.walls, model.free, scenario.sim.max_bounces)
    biased = bool(robots.bias_gain.any())
    return Setup(scenario=scenario, dt=dt, tableau=tableau, arena=arena, body_radius=body_radius,
                 group_slices=tuple(slices), n_robots=start, robots=robots, grid=grid, controllers=tuple(controllers),
                 live_coupling=tuple(live), networks=tuple(compiled_network(c) for c in controllers), model=model,
                 kernel=BoundKernel(kernel_for(model.kind, model.groups.rk4)), strategies=strategies, motion=motion,
                 patrol=patrol_table(scenario, grid, robots.sensor_radius), collide=scenario.sim.collisions == "reflect",
                 keep_maps=bool(scenario.comms.share_coverage or biased or strategies.needs_maps), biased=biased)
