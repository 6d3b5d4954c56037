"""The state: every array a step changes, with the batch axes (E envs, N robots) first."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..targets.motion import MotionState
from ..team.drive import DriveState

__all__ = ["State"]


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

    def kernel_view(self) -> tuple:
        """The tuple the step kernel reads (and updates in place where it says so)."""
        return (self.positions, self.theta, self.sigma, self.phi, self.x, self.covered, self.visits,
                self.footprint, self.anchor, self.bounces, self.path_length, self.n_covered, self.robot_maps,
                self.wall_bounces)
