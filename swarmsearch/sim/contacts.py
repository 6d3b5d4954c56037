"""Robot–robot contact as the simulator runs it (``[sim] collisions = "reflect"``): the passes of the
compiled contact law (:mod:`swarmsearch.world.contact`) over a Verlet list of candidate pairs found by
the radio's cell list, and the separation of random start positions."""

from __future__ import annotations

import numpy as np

from ..errors import SwarmsearchError
from ..team.neighbors import disk_pairs, pair_capacity
from ..world.contact import resolve_contacts
from .model import Model
from .state import State

__all__ = ["CONTACT_PASSES", "START_PASSES", "ContactSolver"]

#: Passes of the contact law per step (each finds the touching pairs anew); they stop when none overlaps.
CONTACT_PASSES = 2000
#: Passes of the contact law that separate the bodies of random start positions.
START_PASSES = 2000


class ContactSolver:
    """The contact passes of one simulator.

    The candidate pairs are a Verlet list found by the radio's cell list: the pairs within
    ``2 r + m`` (``m``: ten steps of the fastest robot, at least ``r``) of where the robots were when it
    was found. A pair farther apart then cannot overlap before some robot has moved by ``m / 2`` from
    there, so the list is found again only when one has (by steps, pushes or positions set from outside).

    Args:
        model: the simulator's model (walls, drive limits, mirror flags).
        body_radius: r [m].
        max_step: the longest step a robot makes [m] (fastest speed times ``dt``).
        n_envs, n_robots: E and N.
    """

    def __init__(self, model: Model, body_radius: float, max_step: float, n_envs: int, n_robots: int):
        self.model = model
        self.radius = float(body_radius)
        self.margin = float(max(self.radius, 10.0 * max_step))
        self._counts = np.zeros((n_envs, n_robots), dtype=np.int64)
        self._capacity = min(pair_capacity(n_envs, n_robots), 4 * n_envs * n_robots + 16)
        self._verlet: tuple[np.ndarray | None, int] = (None, 0)
        self._reference: np.ndarray | None = None

    def resolve(self, state: State) -> None:
        """Bodies that touch are mirror-mapped off each other, pass after pass until none overlaps (at
        most :data:`CONTACT_PASSES`); ``state.contacts`` counts the pairs of the first pass (and
        ``state.robot_contacts`` them for each of their two robots) and ``state.contact_steps`` the robots
        in contact."""
        w, r = self.model.walls, self.radius
        touched = np.zeros(state.theta.shape, dtype=np.uint8)
        d = state.drive
        for k in range(CONTACT_PASSES):
            self._refresh(state.positions)
            pairs, n = self._verlet
            if n == 0:
                break
            done = resolve_contacts(w.walls, w.wi, w.wf, w.cell_start, w.cell_walls, r, pairs, n, state.positions,
                                    state.sigma, state.phi, state.theta, d.psi, self.model.drive.limited,
                                    self.model.robots.mirror, touched, state.contacts, state.robot_contacts,
                                    k == 0)
            if done == 0:
                break
        state.contact_steps += touched

    def _refresh(self, positions: np.ndarray) -> None:
        """Find the Verlet list again where some robot has moved by half the margin since it was found
        (or it was never found, or the batch changed shape)."""
        ref, m = self._reference, self.margin
        if ref is not None and ref.shape == positions.shape:
            moved = positions - ref
            if float(np.max(moved[..., 0] ** 2 + moved[..., 1] ** 2)) <= 0.25 * m * m:
                return
        if self._counts.shape != positions.shape[:2]:
            self._counts = np.zeros(positions.shape[:2], dtype=np.int64)
        pairs, n = disk_pairs(positions, 2.0 * self.radius + m, self._counts, self._capacity)
        self._capacity = max(self._capacity, pairs.shape[1])
        self._verlet, self._reference = (pairs, n), positions.copy()

    def separate(self, positions: np.ndarray) -> None:
        """Move the bodies of the start positions ``(E, N, 2)`` apart until none overlaps (the contact law
        with the headings left out), in place.

        Raises:
            SwarmsearchError: still overlapping after :data:`START_PASSES` passes.
        """
        E, N = positions.shape[:2]
        w, r = self.model.walls, self.radius
        counts = np.zeros((E, N), dtype=np.int64)
        dummy, none = np.zeros((E, N)), np.zeros((0, 0))
        touched, contacts = np.zeros((E, N), dtype=np.uint8), np.zeros(E, dtype=np.int64)
        per_robot = np.zeros((E, N), dtype=np.int64)  # not counted here
        for _ in range(START_PASSES):
            pairs, n = disk_pairs(positions, 2.0 * r, counts, pair_capacity(E, N))
            if n == 0 or resolve_contacts(w.walls, w.wi, w.wf, w.cell_start, w.cell_walls, r, pairs, n, positions,
                                          dummy, dummy, dummy, none, self.model.drive.limited,
                                          self.model.robots.mirror, touched, contacts, per_robot, False) == 0:
                return
        raise SwarmsearchError(f"robots: cannot place {N} bodies of radius {r:g} m without overlap "
                               f"(still overlapping after {START_PASSES} passes; fewer robots or a larger arena)")
