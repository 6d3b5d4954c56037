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
  (``release``);
* targets may move (:mod:`swarmsearch.targets.motion`): :attr:`Discovery.positions` holds where every
  object is in each env (the simulator places the moving targets there every step), and a concentric
  search is centred where its target was when the robot found it (:attr:`Discovery.search_centre`), not
  where the target has gone since;
* imperfect sensors detect at a rate: ``detection_probability`` is the probability of a detection
  within one second in reach, so a robot in reach detects with probability ``1 - (1 - p) ** dt`` per
  step and the find rate does not depend on ``dt``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import search as tg
from .bent_kernels import bent_steps
from .search_kernels import detect_at
from .vdp import BLEND_CODES, FORM_CODES, SCALES
from ..schema.spec import Scenario

__all__ = ["Discovery"]


class Discovery:
    """Per-simulator discovery state.

    Args:
        scenario: the scenario (its targets, VDP obstacles and search table).
        n_envs, n_robots: E and N.
        sensor_radius: ``(N,)`` robot sensor radii [m].

    Attributes:
        found: ``(E, K)`` bool; ``found_time`` ``(E, K)`` [s], NaN until found; ``found_position``
            ``(E, K, 2)`` [m], where the target was when found (NaN until then).
        known: ``(E, N, K)`` bool, robot n knows target k has been found.
        sensed: ``(E, N, Ko)`` bool, robot n has sensed VDP obstacle o (always true for visible ones).
        all_known_time: ``(E, K)`` first time every robot knew of target k, NaN until then.
        searching: ``(E, N)`` bool; ``search_target`` ``(E, N)`` int; ``search_until`` ``(E, N)`` [s];
            ``search_centre`` ``(E, N, 2)`` [m], where the searched target was when found.
        centres: ``(K + Ko, 2)`` the objects' positions in the scenario (targets, then VDP obstacles);
        positions: ``(E, K + Ko, 2)`` where they are now in each env (moving targets move).
        sensed_time: ``(E, K + Ko)`` [s], targets then VDP obstacles: the first time a robot's sensor
            reached the object's rim (distance <= radius + sensor radius), NaN until then.
        absorbed_time: ``(E, K + Ko)`` [s]: the first time a robot the object's field acts on (a
            target not yet known to it, a visible or sensed obstacle) came within its influence
            radius, i.e. entered its Van der Pol field; NaN until then and for objects without a field.
        events: list of ``{"time", "env", "robot", "target", "kind"}`` dicts, kinds ``found`` (first in
            its env), ``detect`` (a robot comes within radius of a target it did not know was found),
            ``search_start``, ``search_end``, ``sensed`` (a hidden obstacle, index in ``target``),
            ``all_known``.
    """

    def __init__(self, scenario: Scenario, n_envs: int, n_robots: int, sensor_radius: np.ndarray,
                 detection_probability: np.ndarray | None = None, rng=None, dt: float = 1.0):
        E, N = n_envs, n_robots
        self.search = scenario.search
        tgts, obs = scenario.targets, scenario.vdp_obstacles
        self.n_targets, self.n_obstacles = len(tgts), len(obs)
        self.n_shared = self.n_targets + self.n_obstacles
        objs = (*tgts, *obs)
        self.centres = np.array([o.position for o in objs], dtype=float).reshape(-1, 2)
        self.positions = np.ascontiguousarray(np.broadcast_to(self.centres, (E,) + self.centres.shape)).copy()
        self.radii = np.array([o.radius for o in objs], dtype=float)
        self.influence = np.array([o.influence for o in objs], dtype=float)
        self.mu = np.array([o.mu for o in objs], dtype=float)
        # the field is scaled so that its whole limit cycle lies within the object's radius
        self.field_radii = np.array([r * tg.cycle_amplitude() / tg.cycle_max_radius(m)
                                     for r, m in zip(self.radii, self.mu)], dtype=float)
        self.stable = np.array([True] * len(tgts) + [False] * len(obs))
        self.has_field = np.array([o.field == "vdp" for o in objs], dtype=bool)
        self.blend = tuple(o.blend for o in objs)
        self._blend_codes = np.array([BLEND_CODES[m] for m in self.blend], dtype=np.int64)
        self._fields_on = bool(self.has_field.any())
        self._active_row = np.zeros(len(objs), dtype=bool)
        self.hidden = np.array([o.hidden for o in objs], dtype=bool)
        self.sensor_radius = np.asarray(sensor_radius, dtype=float)
        self.found = np.zeros((E, self.n_targets), dtype=bool)
        self.found_time = np.full((E, self.n_targets), np.nan)
        self.found_position = np.full((E, self.n_targets, 2), np.nan)
        self.all_known_time = np.full((E, self.n_targets), np.nan)
        # what the radio shares: known targets then sensed obstacles, one (E, N, K + Ko) array of
        # which ``known`` and ``sensed`` are views
        self._shared = np.zeros((E, N, self.n_shared), dtype=bool)
        self._shared[..., self.n_targets:] = ~self.hidden[self.n_targets:]
        self.known = self._shared[..., : self.n_targets]
        self.sensed = self._shared[..., self.n_targets:]
        self._new_t = np.zeros((E, N, self.n_targets), dtype=bool)
        self._new_o = np.zeros((E, N, self.n_obstacles), dtype=bool)
        self._ended = np.zeros((E, N), dtype=bool)
        self._everyone = np.zeros((E, self.n_targets), dtype=bool)
        self._counts = np.zeros(3, dtype=np.int64)
        self._dwell = self.search.on_found == "dwell"
        self._pending = E * self.n_targets  # (env, target) pairs not yet known to every robot
        self.searching = np.zeros((E, N), dtype=bool)
        self.search_target = np.full((E, N), -1, dtype=np.int64)
        self.search_until = np.zeros((E, N))
        self.search_centre = np.zeros((E, N, 2))
        self.events: list[dict] = []
        self.sensed_time = np.full((E, self.n_shared), np.nan)
        self.absorbed_time = np.full((E, self.n_shared), np.nan)
        self._reach = self.radii[None, :] + self.sensor_radius[:, None]  # (N, K + Ko)
        self._field_hidden = np.stack([self.has_field, self.hidden]).astype(np.uint8)  # (2, K + Ko)
        #: (N,) each robot's probability of a detection within one second in reach; (E, K) int,
        #: detections missed by chance; (E, N) int, the same per robot
        self.detection_probability = (np.ones(N) if detection_probability is None
                                      else np.asarray(detection_probability, dtype=float))
        #: (N,) the same per step of ``dt``: ``1 - (1 - p) ** dt``
        with np.errstate(divide="ignore"):  # p = 1: log1p(-1) = -inf, and the step probability is 1
            self.step_probability = -np.expm1(float(dt) * np.log1p(-self.detection_probability))
        self._imperfect = bool((self.detection_probability < 1.0).any())
        self._sense_rng = rng
        self.missed = np.zeros((E, self.n_targets), dtype=np.int64)
        self.missed_by_robot = np.zeros((E, N), dtype=np.int64)

    def take_rows(self, idx: np.ndarray, other: "Discovery") -> None:
        """Make envs ``idx`` ``(k,)`` the k envs of ``other`` (a discovery of the same scenario, same
        order): what is found and known, the searches, the event times; ``other``'s events join this
        one's with their env renumbered."""
        for name in ("found", "found_time", "all_known_time", "searching", "search_target", "search_until",
                     "search_centre", "positions", "found_position", "sensed_time", "absorbed_time", "missed", "missed_by_robot"):
            getattr(self, name)[idx] = getattr(other, name)
        if self.known.base is self._shared and self.sensed.base is self._shared:
            self._shared[idx] = other._shared
        else:
            self.known[idx], self.sensed[idx] = other.known, other.sensed
        self._pending = int(np.isnan(self.all_known_time).sum())
        self.events.extend({**ev, "env": int(idx[ev["env"]])} for ev in other.events)

    # ------------------------------------------------------------------ per step, before the move
    def bent_step(self, start: np.ndarray, theta: np.ndarray, speed: np.ndarray, scale: np.ndarray | None,
                  dt: float):
        """The steps of robots with headings ``theta`` ``(E, N)`` and speeds ``speed`` ``(N,)`` (times ``scale``
        ``(E, N)`` where given) from ``start`` ``(E, N, 2)`` for ``dt``,
        blended with the fields in range (those of targets the robot does not know are found, unless
        hidden, and of visible or sensed obstacles; eqs. 13–17) and mirror-mapped inside the search disk
        where the robot searches and is inside its disk, in one compiled call (:func:`~swarmsearch.targets.bent_kernels.bent_steps`).

        Returns:
            ``(delta (E, N, 2), parity (E, N), offset (E, N))``: the steps and the search mirror's heading map.
        """
        E, N = start.shape[:2]
        delta, parity, offset = np.empty((E, N, 2)), np.empty((E, N)), np.empty((E, N))
        bent_steps(start, theta, speed, theta if scale is None else scale, scale is not None, float(dt),
                   self.positions, self.field_radii, self.influence, self.mu, self.stable,
                   self._blend_codes, FORM_CODES["standard"], SCALES["full"], self.has_field, self.hidden, self.known,
                   self.sensed, self._fields_on, self.searching, self.search_centre, float(self.search.radius),
                   delta, parity, offset, self._active_row)
        return delta, parity, offset

    # ------------------------------------------------------------------ per step, after the move
    def place_targets(self, positions: np.ndarray) -> None:
        """Put the targets of every env where they are now: ``positions`` ``(E, K, 2)``."""
        self.positions[:, : self.n_targets] = positions

    def observe(self, sim) -> None:
        """Detect, sense, start and end searches, spread knowledge; append events.

        The distance tests of every robot and object run in one compiled call
        (:func:`_changes_kernel`); the bookkeeping in numpy happens only where something changed.
        """
        comms = sim.comms
        pos = sim.positions
        if self.n_shared == 0:
            if comms.comm_range > 0:  # nothing to share, but the graph is still needed
                comms.update(pos, self._shared)
            return
        t = sim.env_time  # (E,): each env's own clock (envs of a batch may have been reset apart)
        counts = self._counts
        _changes_kernel(np.ascontiguousarray(pos, dtype=np.float64), self.positions, self.radii, self.n_targets,
                        self.sensor_radius, self.known, self.sensed, self.searching, self.search_until,
                        self._dwell, t, self._new_t, self._new_o, self._ended, counts, self._reach, self.influence,
                        self._field_hidden, self.sensed_time, self.absorbed_time)
        if counts[0]:
            ended = self._ended
            for e, n in zip(*np.nonzero(ended)):
                self._event(t[e], e, n, self.search_target[e, n], "search_end")
            self.searching &= ~ended
        if counts[1]:
            newly = self._new_o
            for e, n, o in zip(*np.nonzero(newly)):
                self._event(t[e], e, n, o, "sensed")
            self.sensed |= newly
        if counts[2] and self._imperfect:
            counts[2] -= self._chance(self._new_t)
        if counts[2]:
            self._on_detect(t, self._new_t, pos)
        if self.known.base is self._shared and self.sensed.base is self._shared:
            shared = self._shared
        else:  # known or sensed replaced from outside: gather them again
            shared = np.concatenate([self.known, self.sensed], axis=-1)
        shared = comms.update(pos, shared)
        self._shared = shared
        self.known = shared[..., : self.n_targets]
        self.sensed = shared[..., self.n_targets:]
        if self.n_targets and self._pending:
            n_new = _everyone_kernel(self.known, self.all_known_time, self._everyone)
            if n_new:
                self._pending -= n_new
                for e, k in zip(*np.nonzero(self._everyone)):
                    self.all_known_time[e, k] = t[e]
                    self._event(t[e], e, -1, k, "all_known")

    def _chance(self, new: np.ndarray) -> int:
        """Imperfect sensing: each robot within reach of a target it does not know detects it with its
        per-step probability :attr:`step_probability` (one uniform per such (env, robot, target), from the
        sensing stream, in the order of the env); the others are removed from ``new`` ``(E, N, K)`` and counted in
        :attr:`missed` (per target) and :attr:`missed_by_robot`. Returns the number missed."""
        e, n, k = np.nonzero(new)
        p = self.step_probability[n]
        draw = p < 1.0
        if not draw.any():
            return 0
        e, n, k, p = e[draw], n[draw], k[draw], p[draw]
        rng = self._sense_rng
        u = rng.random_by_env(e) if hasattr(rng, "random_by_env") else rng.random(len(e))
        miss = u >= p
        new[e[miss], n[miss], k[miss]] = False
        np.add.at(self.missed, (e[miss], k[miss]), 1)
        np.add.at(self.missed_by_robot, (e[miss], n[miss]), 1)
        return int(miss.sum())

    def _on_detect(self, t: np.ndarray, new: np.ndarray, pos: np.ndarray) -> None:
        first_find = new.any(axis=1) & ~self.found
        for e, k in zip(*np.nonzero(first_find)):
            n = int(np.argmax(new[e, :, k]))
            self.found_time[e, k] = t[e]
            self.found_position[e, k] = self.positions[e, k]
            self._event(t[e], e, n, k, "found")
        self.found |= new.any(axis=1)
        for e, n, k in zip(*np.nonzero(new)):
            self._event(t[e], e, n, k, "detect")
        self.known |= new
        if self.search.on_found == "release":
            return
        starts = new.any(axis=2) & ~self.searching
        if starts.any():
            d = np.linalg.norm(pos[:, :, None, :] - self.positions[:, None, : self.n_targets], axis=-1)
            d = np.where(new, d, np.inf)
            self.search_target = np.where(starts, d.argmin(axis=2), self.search_target)
            where = np.take_along_axis(self.positions[:, : self.n_targets],
                                       np.maximum(self.search_target, 0)[..., None], axis=1)  # (E, N, 2)
            self.search_centre = np.where(starts[..., None], where, self.search_centre)
            until = np.inf if self.search.on_found == "stay" else (t + self.search.dwell)[:, None]
            self.search_until = np.where(starts, until, self.search_until)
            self.searching |= starts
            for e, n in zip(*np.nonzero(starts)):
                self._event(t[e], e, n, self.search_target[e, n], "search_start")

    def _event(self, t: float, e, n, k, kind: str) -> None:
        self.events.append({"time": float(t), "env": int(e), "robot": int(n), "target": int(k), "kind": kind})


@njit(cache=True, error_model="numpy")
def _changes_kernel(pos, centres, radii, n_targets, sensor_radius, known, sensed, searching, search_until, dwell,
                    t, new_t, new_o, ended, counts, reach, influence, field_hidden, sensed_time, absorbed_time):
    """What changes at time ``t``, before any of it is applied.

    Args:
        pos: (E, N, 2) positions.
        centres, radii: (E, K + Ko, 2), each env's objects, and (K + Ko,), targets first.
        n_targets: K.
        sensor_radius: (N,).
        known: (E, N, K) bool; sensed: (E, N, Ko) bool.
        searching: (E, N) bool; search_until: (E, N) [s]; dwell: whether searches end.
        t: (E,) each env's time [s].
        new_t: (E, N, K) output, robot within the target's radius and not knowing it found.
        new_o: (E, N, Ko) output, hidden obstacle rim within the robot's sensor, not yet sensed.
        ended: (E, N) output, the robot's dwell is over.
        counts: (3,) int64 output, the number of True in ended, new_o and new_t.
        reach: (N, K + Ko) radius + sensor radius; influence: (K + Ko,) field radii.
        field_hidden: (2, K + Ko) uint8, whether each object has a field, whether it is hidden.
        sensed_time, absorbed_time: (E, K + Ko), set to the env's time where still NaN and a robot's sensor
            reaches the object / a robot the field acts on is within its influence radius.
    """
    n_envs, n_robots = pos.shape[0], pos.shape[1]
    n_obs = centres.shape[1] - n_targets
    n_end, n_obs_new, n_new = 0, 0, 0
    for e in range(n_envs):
        for n in range(n_robots):
            stop = dwell and searching[e, n] and search_until[e, n] <= t[e] + 1e-12
            ended[e, n] = stop
            n_end += stop
            px, py = pos[e, n, 0], pos[e, n, 1]
            for o in range(n_obs):
                c = n_targets + o
                dx = px - centres[e, c, 0]
                dy = py - centres[e, c, 1]
                d = math.sqrt(dx * dx + dy * dy)
                v = (not sensed[e, n, o]) and d <= radii[c] + sensor_radius[n]
                new_o[e, n, o] = v
                n_obs_new += v
                if d <= reach[n, c] and math.isnan(sensed_time[e, c]):
                    sensed_time[e, c] = t[e]
                if (field_hidden[0, c] and d <= influence[c] and (sensed[e, n, o] or v)
                        and math.isnan(absorbed_time[e, c])):
                    absorbed_time[e, c] = t[e]
            for k in range(n_targets):
                v = (not known[e, n, k]) and detect_at(px, py, centres[e, k, 0], centres[e, k, 1], radii[k])
                new_t[e, n, k] = v
                n_new += v
                if math.isnan(sensed_time[e, k]) or math.isnan(absorbed_time[e, k]):
                    dx = px - centres[e, k, 0]
                    dy = py - centres[e, k, 1]
                    d = math.sqrt(dx * dx + dy * dy)
                    if d <= reach[n, k] and math.isnan(sensed_time[e, k]):
                        sensed_time[e, k] = t[e]
                    if (field_hidden[0, k] and not field_hidden[1, k] and not known[e, n, k] and d <= influence[k]
                            and math.isnan(absorbed_time[e, k])):
                        absorbed_time[e, k] = t[e]
    counts[0], counts[1], counts[2] = n_end, n_obs_new, n_new


@njit(cache=True, error_model="numpy")
def _everyone_kernel(known, all_known_time, everyone):
    """``everyone[e, k]``: every robot knows target k and its time is not yet set; returns the count."""
    n_envs, n_robots, n_targets = known.shape
    total = 0
    for e in range(n_envs):
        for k in range(n_targets):
            v = math.isnan(all_known_time[e, k])
            if v:
                for n in range(n_robots):
                    if not known[e, n, k]:
                        v = False
                        break
            everyone[e, k] = v
            total += v
    return total
