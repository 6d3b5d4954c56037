"""Targets found, who knows of them, hidden objects sensed, and concentric search (paper §§4–5).

Bookkeeping of one :class:`~swarmsearch.sim.simulator.Simulator`, all arrays with the batch axes (E, N, ...):

* a target is *found* in an env when a robot comes within its detection radius; that robot *knows*
  it, enters concentric search around it (unless ``on_found = "release"``) and the knowledge spreads
  over the communication graph (:mod:`swarmsearch.team.comms`);
* a *hidden* object is on nobody's map until sensed: a hidden VDP obstacle is sensed by a robot whose
  sensor reaches its rim (distance ≤ radius + sensor radius) and only then repels that robot; a hidden
  target is only ever found by a visit (its field never attracts);
* a target's field captures only robots that do not know it has been found, so a team goes on to the
  others;
* a robot in concentric search moves inside the disk of the search radius around its target, behind a
  virtual circular mirror, for ``dwell`` seconds (``dwell``), forever (``stay``) or not at all
  (``release``).
"""

from __future__ import annotations

import numpy as np

from . import search as tg
from ..schema.spec import Scenario

__all__ = ["Discovery"]


class Discovery:
    """Per-simulator discovery state.

    Args:
        scenario: the scenario (its targets, VDP obstacles and search table).
        n_envs, n_robots: E and N.
        sensor_radius: ``(N,)`` robot sensor radii [m].

    Attributes:
        found: ``(E, K)`` bool; ``found_time`` ``(E, K)`` [s], NaN until found.
        known: ``(E, N, K)`` bool, robot n knows target k has been found.
        sensed: ``(E, N, Ko)`` bool, robot n has sensed VDP obstacle o (always true for visible ones).
        all_known_time: ``(E, K)`` first time every robot knew of target k, NaN until then.
        searching: ``(E, N)`` bool; ``search_target`` ``(E, N)`` int; ``search_until`` ``(E, N)`` [s].
        events: list of ``{"time", "env", "robot", "target", "kind"}`` dicts, kinds ``found`` (first in
            its env), ``detect`` (a robot comes within radius of a target it did not know was found),
            ``search_end``, ``sensed`` (a hidden obstacle, index in ``target``), ``all_known``.
    """

    def __init__(self, scenario: Scenario, n_envs: int, n_robots: int, sensor_radius: np.ndarray):
        E, N = n_envs, n_robots
        self.search = scenario.search
        tgts, obs = scenario.targets, scenario.vdp_obstacles
        self.n_targets, self.n_obstacles = len(tgts), len(obs)
        self.n_shared = self.n_targets + self.n_obstacles
        objs = (*tgts, *obs)
        self.centres = np.array([o.position for o in objs], dtype=float).reshape(-1, 2)
        self.radii = np.array([o.radius for o in objs], dtype=float)
        self.influence = np.array([o.influence for o in objs], dtype=float)
        self.mu = np.array([o.mu for o in objs], dtype=float)
        # the field is scaled so that its whole limit cycle lies within the object's radius
        self.field_radii = np.array([r * tg.cycle_amplitude() / tg.cycle_max_radius(m)
                                     for r, m in zip(self.radii, self.mu)], dtype=float)
        self.stable = np.array([True] * len(tgts) + [False] * len(obs))
        self.has_field = np.array([o.field == "vdp" for o in objs], dtype=bool)
        self.blend = tuple(o.blend for o in objs)
        self.hidden = np.array([o.hidden for o in objs], dtype=bool)
        self.sensor_radius = np.asarray(sensor_radius, dtype=float)
        self.found = np.zeros((E, self.n_targets), dtype=bool)
        self.found_time = np.full((E, self.n_targets), np.nan)
        self.all_known_time = np.full((E, self.n_targets), np.nan)
        self.known = np.zeros((E, N, self.n_targets), dtype=bool)
        self.sensed = np.broadcast_to(~self.hidden[self.n_targets:], (E, N, self.n_obstacles)).copy()
        self.searching = np.zeros((E, N), dtype=bool)
        self.search_target = np.full((E, N), -1, dtype=np.int64)
        self.search_until = np.zeros((E, N))
        self.events: list[dict] = []

    # ------------------------------------------------------------------ per step, before the move
    def active(self) -> np.ndarray:
        """``(E, N, K + Ko)`` bool: which objects' fields act on which robot."""
        t_active = ~self.known & ~self.hidden[None, None, : self.n_targets]
        act = np.concatenate([t_active, self.sensed], axis=-1)
        return act & self.has_field

    def field_velocity(self, positions: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Velocities ``(E, N, 2)`` blended with the VDP fields in range (eqs. 13–17)."""
        if not self.has_field.any():
            return velocity
        return tg.field_velocity(positions, velocity, self.centres, self.field_radii, self.influence, self.mu,
                                 self.stable, self.active(), blend=self.blend)

    def confine(self, start: np.ndarray, end: np.ndarray):
        """Mirror-map searching robots inside their search disks.

        Returns:
            ``(end (E, N, 2), parity (E, N), offset (E, N))``.
        """
        parity = np.ones(end.shape[:2])
        offset = np.zeros(end.shape[:2])
        if not self.searching.any():
            return end, parity, offset
        # only robots inside their disk are mirrored (one pushed out by a wall walks back freely)
        centre_all = self.centres[np.maximum(self.search_target, 0)]
        inside = np.linalg.norm(start - centre_all, axis=-1) <= self.search.radius
        s = self.searching & inside
        if not s.any():
            return end, parity, offset
        centre = centre_all[s]
        radius = np.full(centre.shape[0], self.search.radius)
        e2, p, o = tg.reflect_in_disk(start[s], end[s], centre, radius)
        end = end.copy()
        end[s], parity[s], offset[s] = e2, p, o
        return end, parity, offset

    # ------------------------------------------------------------------ per step, after the move
    def observe(self, sim) -> None:
        """Detect, sense, start and end searches, spread knowledge; append events."""
        if self.n_shared == 0 and sim.comms.comm_range <= 0:
            return  # nothing to find and nobody to talk to (the graph stays empty)
        t = sim.time
        pos = sim.positions
        if self.search.on_found == "dwell":
            ended = self.searching & (self.search_until <= t + 1e-12)
            for e, n in zip(*np.nonzero(ended)):
                self._event(t, e, n, self.search_target[e, n], "search_end")
            self.searching &= ~ended
        if self.n_obstacles:
            obs = slice(self.n_targets, None)
            d = np.linalg.norm(pos[:, :, None, :] - self.centres[None, None, obs], axis=-1)
            newly = (d <= self.radii[None, None, obs] + self.sensor_radius[None, :, None]) & ~self.sensed
            for e, n, o in zip(*np.nonzero(newly)):
                self._event(t, e, n, o, "sensed")
            self.sensed |= newly
        if self.n_targets:
            within = tg.detect(pos, self.centres[: self.n_targets], self.radii[: self.n_targets])
            new = within & ~self.known
            if new.any():
                self._on_detect(t, new, pos)
        shared = np.concatenate([self.known, self.sensed], axis=-1)
        shared = sim.comms.update(pos, shared)
        self.known = shared[..., : self.n_targets]
        self.sensed = shared[..., self.n_targets:]
        if self.n_targets:
            everyone = self.known.all(axis=1) & np.isnan(self.all_known_time)
            for e, k in zip(*np.nonzero(everyone)):
                self.all_known_time[e, k] = t
                self._event(t, e, -1, k, "all_known")

    def _on_detect(self, t: float, new: np.ndarray, pos: np.ndarray) -> None:
        first_find = new.any(axis=1) & ~self.found
        for e, k in zip(*np.nonzero(first_find)):
            n = int(np.argmax(new[e, :, k]))
            self.found_time[e, k] = t
            self._event(t, e, n, k, "found")
        self.found |= new.any(axis=1)
        for e, n, k in zip(*np.nonzero(new)):
            self._event(t, e, n, k, "detect")
        self.known |= new
        if self.search.on_found == "release":
            return
        starts = new.any(axis=2) & ~self.searching
        if starts.any():
            d = np.linalg.norm(pos[:, :, None, :] - self.centres[None, None, : self.n_targets], axis=-1)
            d = np.where(new, d, np.inf)
            self.search_target = np.where(starts, d.argmin(axis=2), self.search_target)
            until = np.inf if self.search.on_found == "stay" else t + self.search.dwell
            self.search_until = np.where(starts, until, self.search_until)
            self.searching |= starts

    def _event(self, t: float, e, n, k, kind: str) -> None:
        self.events.append({"time": float(t), "env": int(e), "robot": int(n), "target": int(k), "kind": kind})
