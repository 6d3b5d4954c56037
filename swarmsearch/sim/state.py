"""The run-state: every array a step changes, batch axes (E envs, N robots) first, with its owners.

One :class:`State` holds a run: the robots' arrays that the compiled move updates, the oscillator
states of every group, and the per-run state of each owner that a step's phases advance (discovery,
radio, strategies, reports, odometry, patrol, the targets' motion), the random streams and the
clock. :meth:`State.take_rows` makes some envs those of another state (autoreset, selecting envs).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..targets.discovery import Discovery
from ..targets.motion import MotionState
from ..team.comms import CommsState
from ..team.drive import DriveState
from ..team.odometry import Odometry
from ..team.reports import PositionReports
from ..team.strategies import StrategyState
from ..world.idleness import Patrol
from .seeds import Seeds

__all__ = ["Clock", "State"]


@dataclass(eq=False)
class Clock:
    """A batch's clock: ``steps_done`` steps of ``dt`` since the batch's reset; env ``e`` was last reset
    at step ``reset_at[e]`` ``(E,)`` int."""

    dt: float
    steps_done: int
    reset_at: np.ndarray

    @property
    def time(self) -> float:
        """[s] since the batch's reset."""
        return self.steps_done * self.dt

    @property
    def env_steps(self) -> np.ndarray:
        """``(E,)`` int, steps of each env since it was last reset."""
        return self.steps_done - self.reset_at

    @property
    def env_time(self) -> np.ndarray:
        """``(E,)`` each env's own time [s], ``env_steps * dt``."""
        return self.env_steps * self.dt


@dataclass(eq=False)
class State:
    """The dynamic arrays of a simulator.

    Attributes:
        positions: ``(E, N, 2)`` [m]; theta: ``(E, N)`` headings [rad];
        sigma, phi: ``(E, N)`` the mirror parity of each robot's heading map ``theta = sigma g raw + phi``;
        x: ``(E, N, 4)`` oscillator states of the robots whose groups the kernel advances (zeros elsewhere);
        path_length: ``(E, N)`` [m]; bounces: ``(E, N)`` int;
        covered: ``(E, C)`` bool; visits: ``(E, C)`` int; footprint: ``(E, N, S)`` int, the cells under
            each robot's sensor (``-1`` for none), updated in place by the step;
        anchor: ``(E, N, 3)`` where each robot's footprint was last computed and the square of how far it
            may move before the footprint can change (``-1``: compute it next step);
        n_covered: ``(E,)`` int, covered cells (``covered.sum(axis=1)``, kept by the step);
        robot_maps: ``(E, N, C)`` bool, each robot's own coverage map, or ``(1, 1, 0)`` when no robot keeps one.
        wall_bounces: ``(E, R)`` int, reflections per env and reflecting object (the arena's
            ``wall_names``: the outer wall, each obstacle), counted by the step.
        drive: the limited robots' own headings, turn rates and speeds
            (:class:`~swarmsearch.team.drive.DriveState`; ``(0, 0)`` arrays when no robot is limited).
        contacts: ``(E,)`` int, robot-robot contacts resolved (``[sim] collisions = "reflect"``), one per
            touching pair and step; contact_steps: ``(E, N)`` int, steps each robot spent in contact;
            robot_contacts: ``(E, N)`` int, the contacts each robot was in (each contact counts for both).
        targets: where the moving targets are (:class:`~swarmsearch.targets.motion.MotionState`), ``None``
            when every target is static.
        oscillators: per robot group, ``(E, Ng, d)`` its controller's states (those of the groups the
            compiled move advances are views of ``x``, see :meth:`pack_oscillators`);
        packed: ``(group, robots)`` of those groups.
        discovery: targets found, known, searched (:class:`~swarmsearch.targets.discovery.Discovery`);
        comms: the radio (:class:`~swarmsearch.team.comms.CommsState`); strategy: the team strategies'
            state (``None`` without strategies); reports, reported: the position reports and the last
            ones ``(E, N, 2)``; odometry: the planners' position estimates; patrol: visits and idleness
            (``None`` without points of interest).
        noise_rng, sense_rng: the controllers' noise and the sensing streams; seeds: their roots
            (:class:`~swarmsearch.sim.seeds.Seeds`); clock: :class:`Clock`.
    """

    positions: np.ndarray
    theta: np.ndarray
    sigma: np.ndarray
    phi: np.ndarray
    x: np.ndarray
    path_length: np.ndarray
    bounces: np.ndarray
    covered: np.ndarray
    visits: np.ndarray
    footprint: np.ndarray
    anchor: np.ndarray
    n_covered: np.ndarray
    robot_maps: np.ndarray
    wall_bounces: np.ndarray
    drive: DriveState
    contacts: np.ndarray
    contact_steps: np.ndarray
    robot_contacts: np.ndarray
    targets: MotionState | None = None
    oscillators: list = field(default_factory=list)
    packed: tuple = ()
    discovery: Discovery | None = None
    comms: CommsState | None = None
    strategy: StrategyState | None = None
    reports: PositionReports | None = None
    reported: np.ndarray | None = None
    odometry: Odometry | None = None
    patrol: Patrol | None = None
    noise_rng: object = None
    sense_rng: object = None
    seeds: Seeds | None = None
    clock: Clock | None = None

    #: the arrays with the env axis first that :meth:`take_rows` copies (``robot_maps`` and ``drive`` aside)
    ROWS = ("positions", "theta", "sigma", "phi", "x", "path_length", "bounces", "covered", "visits", "footprint",
            "anchor", "n_covered", "wall_bounces", "contacts", "contact_steps", "robot_contacts")

    def take_rows(self, idx: np.ndarray, other: "State") -> None:
        """Make envs ``idx`` ``(k,)`` of this state the k envs of ``other`` (same order), in place."""
        for name in self.ROWS:
            getattr(self, name)[idx] = getattr(other, name)
        if self.robot_maps.shape[2]:
            self.robot_maps[idx] = other.robot_maps
        if self.drive.psi.shape[0]:
            for a, b in zip(self.drive, other.drive):
                a[idx] = b
        if self.targets is not None:
            self.targets.take_rows(idx, other.targets)
        self.pack_oscillators()
        for mine, theirs in zip(self.oscillators, other.oscillators):
            mine[idx] = theirs
        self.discovery.take_rows(idx, other.discovery)
        self.odometry.take_rows(idx, other.odometry)
        self.comms.take_rows(idx, other.comms)
        if self.patrol is not None:
            self.patrol.take_rows(idx, other.patrol)
        if self.strategy is not None:
            self.strategy.take_rows(idx, other.strategy)
        streams = [(self.noise_rng, other.noise_rng), (self.sense_rng, other.sense_rng)]
        if self.reports.on:
            streams.append((self.reports.rng, other.reports.rng))
            self.reported[idx] = other.reported
        for mine, theirs in streams:
            for j, e in enumerate(idx):
                mine.items[e] = theirs.items[j]
        self.seeds.take_rows(idx, other.seeds)
        self.clock.reset_at[idx] = self.clock.steps_done

    @property
    def env_time(self) -> np.ndarray:
        """``(E,)`` each env's own time [s] (:attr:`Clock.env_time`)."""
        return self.clock.env_time

    # ------------------------------------------------------------------ the packed oscillator states
    def pack_oscillators(self) -> None:
        """Make the packed groups' :attr:`oscillators` views of ``x`` (states set from outside since the
        last step are taken over first)."""
        for gi, sl in self.packed:
            osc = self.oscillators[gi]
            d = osc.shape[-1]
            if osc.base is not self.x:
                self.x[:, sl, :d] = osc
                self.oscillators[gi] = self.x[:, sl, :d]

    def adopt(self, x: np.ndarray) -> None:
        """Make ``x`` ``(E, N, 4)`` the packed state and the packed groups' states views of it."""
        self.x = x
        for gi, sl in self.packed:
            self.oscillators[gi] = x[:, sl, : self.oscillators[gi].shape[-1]]

    def __setstate__(self, values: dict) -> None:
        """A copy's (or an unpickled) packed groups' states are arrays of their own (copies keep no
        numpy views): make them views of its ``x`` again, or changes made to them before the copy's
        first step (a forecast's perturbation) would be lost."""
        self.__dict__.update(values)
        self.pack_oscillators()

    def kernel_view(self) -> tuple:
        """The tuple the step kernel reads (and updates in place where it says so)."""
        return (self.positions, self.theta, self.sigma, self.phi, self.x, self.covered, self.visits,
                self.footprint, self.anchor, self.bounces, self.path_length, self.n_covered, self.robot_maps,
                self.wall_bounces)
