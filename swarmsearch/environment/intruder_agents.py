"""Learning intruders: the ``intruder_*`` agents of the envs (an ``[[intruders]]`` entry with ``strategy = "agent"``).

An intruder is a point that moves in the robots' free space and tries to stay ``dwell`` seconds at a
point of interest without being seen. Its state, with the env axis first (E envs, K intruders):

- ``positions`` ``(E, K, 2)`` [m]; ``clock`` ``(E, K)`` int, simulator steps it has dwelt so far;
- ``won`` ``(E, K)`` bool (it has won: its episode is over), ``caught`` ``(E, K)`` int, times detected.

**Motion.** Its action ``a`` in ``[-1, 1]²`` (clipped) is a velocity ``a × speed`` [m/s], held over the
env step; every simulator step of ``dt`` it moves by ``a × speed × dt`` with the robots' mirror law
(:meth:`swarmsearch.world.arena.Arena.move`: reflected off every wall); an end point outside
:meth:`~swarmsearch.world.arena.Arena.contains` is refused (it stays where it was), so it never leaves
the arena nor enters an obstacle. A point: no body, no contact with the robots.

**Points and radii.** The points of interest are the ``[patrol]`` points (``"cells"``, or no
``[patrol]`` table: the free coverage cells' centres). A robot ``n`` *reaches* an intruder within its
visit radius ``r_n`` (``patrol.radius``, else its sensor radius); an intruder *dwells* while it is
within the *zone radius* of some point: ``patrol.radius``, else the smallest sensor radius of the team.

**Rules**, checked after every simulator step, in this order:

1. *detected*: a dwelling intruder that some robot reaches is caught: reward ``caught`` (−1) to it,
   ``catch`` (+1) to every robot of its env; it **respawns** (a fresh start, see below) with its clock
   at 0 and plays on;
2. otherwise a dwelling intruder's clock counts one step, and one that is not dwelling restarts it at 0
   (the dwell must be unbroken, at any points);
3. *won*: an intruder whose clock reaches ``ceil(dwell / dt)`` steps wins: reward ``win`` (+1), it is
   terminated and stands still (its observation frozen, reward 0) until its env's episode ends.

With intruders, an episode also ends (``terminated``) once every intruder has won.

**Starts.** Uniform in the free space, at least twice the largest robot reach from every robot (the
first of 64 candidates per round that is; after 16 rounds, the farthest candidate). The draws come
from the stream ``SeedSequence(seed, spawn_key=(INTRUDER_STREAM, i, 0))`` of the episode's simulator
seed, ``i`` the entry's index in ``[[intruders]]`` (the record-based intruders of
:mod:`swarmsearch.sim.intruders` use other indices of that child; no other stream shifts), one stream
per env, so sub-env ``e`` of a vector env draws as a one-env env of its seed does.

**Observation** (float32, ``3 N + 6`` entries, N robots), :data:`OBSERVATION_LAYOUT`:

====================  =========  ===========================================================
entries               range      meaning
====================  =========  ===========================================================
``0:2``               [-1, 1]    own position, ``2 (x - lo) / (hi - lo) - 1`` over the arena's window
``2 : 2 + 3N``        [-1, 1]    N robot slots, nearest first: ``(dx, dy) / view_radius`` and 1 for
                                 a robot within ``view_radius``; zeros in the unused slots
``2 + 3N : 4 + 3N``   [-1, 1]    nearest point of interest, ``(dx, dy) / diagonal`` of the window
``4 + 3N``            {0, 1}     1 when there is a point of interest
``5 + 3N``            [0, 1]     dwell progress, ``clock / ceil(dwell / dt)``
====================  =========  ===========================================================

**Rewards** (:class:`IntruderRewardSpec`): ``win`` at its win, ``caught`` at each detection, plus an
optional shaping ``dwell × (progress gained)`` per step (0 by default; a dwell broken by leaving the
zones costs the progress back, one broken by a detection does not: that pays ``caught``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from numba import njit

from ..errors import SwarmsearchError
from ..schema.spec import IntruderSpec, Scenario
from ..sim.intruders import INTRUDER_STREAM
from ..sim.seeds import generator

__all__ = ["IntruderAgents", "IntruderRewardSpec", "OBSERVATION_LAYOUT", "agent_entry", "intruder_names"]

#: The observation's blocks: ``(name, entries per robot, fixed entries)`` in order.
OBSERVATION_LAYOUT = (("position", 0, 2), ("robots", 3, 0), ("point", 0, 2), ("has_point", 0, 1),
                      ("progress", 0, 1))

_CANDIDATES = 64
_ROUNDS = 16


def agent_entry(scenario: Scenario) -> tuple[int, IntruderSpec] | None:
    """``(index, entry)`` of the scenario's ``strategy = "agent"`` intruders, or ``None``."""
    for i, it in enumerate(scenario.intruders):
        if it.strategy == "agent":
            return i, it
    return None


def intruder_names(count: int) -> list[str]:
    """``["intruder_0", …]``."""
    return [f"intruder_{k}" for k in range(int(count))]


@dataclass(frozen=True)
class IntruderRewardSpec:
    """The intruders' reward terms (and the robots' share of a detection).

    Attributes:
        win: to an intruder at its win (+1).
        caught: to an intruder at each detection (−1).
        catch: to every robot of the env, per intruder detected (+1).
        dwell: shaping, per unit of dwell progress gained (0: none).
    """

    win: float = 1.0
    caught: float = -1.0
    catch: float = 1.0
    dwell: float = 0.0

    @classmethod
    def of(cls, value: "IntruderRewardSpec | dict | None") -> "IntruderRewardSpec":
        """The spec from itself, a dict of its fields, or ``None`` (the defaults)."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if not isinstance(value, dict):
            raise SwarmsearchError(f"intruder_reward must be a dict or an IntruderRewardSpec, got {type(value).__name__}")
        unknown = [k for k in value if k not in ("win", "caught", "catch", "dwell")]
        if unknown:
            raise SwarmsearchError(f"intruder_reward: unknown key {unknown[0]!r}; the keys are win, caught, catch, dwell")
        return cls(**value)

    def __post_init__(self):
        for name in ("win", "caught", "catch", "dwell"):
            value = getattr(self, name)
            try:
                ok = not isinstance(value, bool) and math.isfinite(float(value))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise SwarmsearchError(f"intruder_reward.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))


@njit(cache=True)
def _nearest_point(pos, pts, idx, d2):
    """For each of ``pos`` ``(B, 2)``: the index and squared distance of the nearest of ``pts`` ``(P, 2)``."""
    for b in range(pos.shape[0]):
        best, at = np.inf, -1
        x, y = pos[b, 0], pos[b, 1]
        for p in range(pts.shape[0]):
            dx, dy = pts[p, 0] - x, pts[p, 1] - y
            q = dx * dx + dy * dy
            if q < best:
                best, at = q, p
        idx[b], d2[b] = at, best


class IntruderAgents:
    """The K intruders of each of E envs: their state, their law and their observations.

    Args:
        sim: the simulator (its arena, grid, sensor radii, ``dt``, ``n_envs``).
        seeds: ``(E,)`` the simulator seed of each env's episode (the intruders' stream's root).
        rewards: the reward terms.

    Attributes:
        index, spec: the ``[[intruders]]`` entry; count: K; speed [m/s]; view_radius [m];
        dwell_steps: simulator steps of unbroken dwell that win; points: ``(P, 2)``; zone_r2: squared
            zone radius; reach_r2: ``(N,)`` squared visit radii of the robots.
        positions, clock, won, caught: the state (see the module).
        size: D_i, the observation's length; low, high: its bounds.
        step_rewards: ``(E, K)`` the rewards since :meth:`begin_step`; step_caught: ``(E, K)`` detections
            since then; step_won: ``(E, K)`` wins since then.
    """

    def __init__(self, sim, seeds, rewards: IntruderRewardSpec | None = None):
        entry = agent_entry(sim.scenario)
        if entry is None:
            raise SwarmsearchError("the scenario has no [[intruders]] entry with strategy = 'agent'")
        self.index, self.spec = entry
        self.rewards = IntruderRewardSpec() if rewards is None else rewards
        self.count = K = int(self.spec.count)
        self.speed = float(self.spec.speed)
        self.view_radius = float(self.spec.view_radius)
        self.dt = float(sim.dt)
        self.dwell_steps = max(1, math.ceil(float(self.spec.dwell) / self.dt - 1e-9))
        sensor = np.asarray(sim.sensor_radius, dtype=float)
        patrol = sim.scenario.patrol
        grid = sim.grid
        if patrol is None or isinstance(patrol.points, str):
            pts = grid.centres[grid.free_mask]
        else:
            pts = np.asarray(patrol.points, dtype=float)
        self.points = np.ascontiguousarray(pts, dtype=float).reshape(-1, 2)
        reach = sensor if patrol is None or patrol.radius is None else np.full(sensor.shape, float(patrol.radius))
        self.reach_r2 = reach * reach
        zone = float(sensor.min()) if patrol is None or patrol.radius is None else float(patrol.radius)
        self.zone_r2 = zone * zone
        self._clear2 = (2.0 * float(reach.max())) ** 2
        x0, y0, x1, y1 = sim.arena.bounds
        self._lo = np.array([x0, y0])
        self._span = np.maximum(np.array([x1 - x0, y1 - y0]), 1e-12)
        self._diag = float(max(np.hypot(*self._span), 1e-12))
        self.n_robots = N = int(sim.n_robots)
        self.size = 3 * N + 6
        self.low = np.zeros(self.size, np.float32)
        self.high = np.ones(self.size, np.float32)
        self.low[:2] = -1.0
        self.low[2:2 + 3 * N].reshape(N, 3)[:, :2] = -1.0
        self.low[2 + 3 * N:4 + 3 * N] = -1.0
        E = int(sim.n_envs)
        self.positions = np.zeros((E, K, 2))
        self.clock = np.zeros((E, K), dtype=np.int64)
        self.won = np.zeros((E, K), dtype=bool)
        self.caught = np.zeros((E, K), dtype=np.int64)
        self._rngs: list[np.random.Generator] = [None] * E  # type: ignore[list-item]
        self.begin_step()
        self.reset(sim, seeds)

    # ------------------------------------------------------------------ spaces
    def observation_space(self) -> spaces.Box:
        """The Box of one intruder's observation ``(D_i,)``."""
        return spaces.Box(self.low, self.high, dtype=np.float32)

    @staticmethod
    def action_space() -> spaces.Box:
        """The Box of one intruder's action: a velocity in units of its top speed, ``[-1, 1]²``."""
        return spaces.Box(-np.ones(2, np.float32), np.ones(2, np.float32), dtype=np.float32)

    # ------------------------------------------------------------------ episodes
    def rng(self, seed: int) -> np.random.Generator:
        """The intruders' generator of an env whose episode runs the simulator with ``seed``."""
        return generator(np.random.SeedSequence(int(seed), spawn_key=(INTRUDER_STREAM, self.index, 0)))

    def reset(self, sim, seeds) -> None:
        """Start every env's intruders (after ``sim`` was reset); ``seeds`` ``(E,)`` the episodes' seeds."""
        self.reset_rows(sim, np.arange(len(self._rngs)), seeds)

    def reset_rows(self, sim, idx, seeds) -> None:
        """Start the intruders of envs ``idx`` (after ``sim.reset_envs``); ``seeds``: their episode seeds."""
        idx = np.asarray(idx, dtype=np.int64).reshape(-1)
        seeds = list(seeds)
        if len(seeds) != len(idx):
            raise SwarmsearchError(f"intruders: {len(seeds)} seeds for {len(idx)} envs")
        robots = sim.positions
        for e, s in zip(idx.tolist(), seeds):
            self._rngs[e] = self.rng(s)
            self.positions[e] = self._starts(sim, e, robots[e], self.count)
        self.clock[idx] = 0
        self.won[idx] = False
        self.caught[idx] = 0

    def take_rows(self, idx, other: "IntruderAgents") -> None:
        """Copy envs ``idx`` of ``other`` (a fresh batch of ``len(idx)`` envs, row ``j`` for env ``idx[j]``)."""
        idx = np.asarray(idx, dtype=np.int64).reshape(-1)
        for name in ("positions", "clock", "won", "caught"):
            getattr(self, name)[idx] = getattr(other, name)[:len(idx)]
        for j, e in enumerate(idx.tolist()):
            self._rngs[e] = other._rngs[j]

    def _starts(self, sim, e: int, robots: np.ndarray, n: int) -> np.ndarray:
        """``n`` start points of env ``e``: free, at least twice the largest reach from every robot."""
        rng = self._rngs[e]
        out: list[np.ndarray] = []
        best, best_d = None, -1.0
        for _ in range(_ROUNDS):
            cand = sim.arena.sample_free(rng, _CANDIDATES)
            d2 = ((cand[:, None, :] - robots[None, :, :]) ** 2).sum(-1).min(axis=1) if len(robots) else \
                np.full(len(cand), np.inf)
            out.extend(cand[d2 >= self._clear2][:n - len(out)])
            if len(out) >= n:
                break
            j = int(np.argmax(d2))
            if d2[j] > best_d:
                best, best_d = cand[j], float(d2[j])
        while len(out) < n:
            out.append(best)
        return np.array(out[:n], dtype=float).reshape(n, 2)

    # ------------------------------------------------------------------ steps
    def begin_step(self) -> None:
        """Zero the per-step counts (call once before the substeps of an env step)."""
        shape = self.clock.shape
        self.step_rewards = np.zeros(shape)
        self.step_caught = np.zeros(shape, dtype=np.int64)
        self.step_won = np.zeros(shape, dtype=bool)

    def velocities(self, actions) -> np.ndarray:
        """``(E, K, 2)`` velocities [m/s] from actions ``(E, K, 2)`` (``None``: standing still), clipped.

        Raises:
            SwarmsearchError: another shape, or numbers that are not finite.
        """
        shape = self.positions.shape
        if actions is None:
            return np.zeros(shape)
        a = np.asarray(actions)
        if a.dtype.kind not in "biuf":
            raise SwarmsearchError(f"intruder actions must be real numbers, got dtype {a.dtype}")
        if a.shape != shape:
            raise SwarmsearchError(f"intruder actions must have shape {shape} (envs, intruders, (vx, vy)), "
                                   f"got {a.shape}")
        a = a.astype(float)
        if not np.isfinite(a).all():
            raise SwarmsearchError("intruder actions are not finite")
        return np.clip(a, -1.0, 1.0) * self.speed

    def substep(self, sim, velocity: np.ndarray) -> None:
        """Move every live intruder one simulator step with ``velocity`` ``(E, K, 2)`` and apply the rules
        against the robots' positions after their step."""
        E, K = self.clock.shape
        alive = ~self.won
        start = self.positions.reshape(E * K, 2)
        delta = (velocity * (self.dt * alive)[..., None]).reshape(E * K, 2)
        moving = np.flatnonzero((delta != 0.0).any(axis=1))
        if moving.size:
            s = np.ascontiguousarray(start[moving])
            end = sim.arena.move(s, np.ascontiguousarray(delta[moving]))[0]
            ok = sim.arena.contains_fast(end)
            end[~ok] = s[~ok]
            start[moving] = end
        pos = self.positions
        dwelling = self._nearest()[1].reshape(E, K) <= self.zone_r2
        robots = sim.positions  # (E, N, 2)
        d2 = ((pos[:, :, None, :] - robots[:, None, :, :]) ** 2).sum(-1)  # (E, K, N)
        seen = (d2 <= self.reach_r2[None, None, :]).any(-1)
        caught = alive & dwelling & seen
        before = self.clock.copy()
        self.clock = np.where(alive, np.where(dwelling & ~seen, self.clock + 1, 0), self.clock)  # a winner's stays
        won = alive & (self.clock >= self.dwell_steps)
        rw = self.rewards
        if rw.dwell != 0.0:
            gained = np.where(caught, 0, self.clock - before) / self.dwell_steps
            self.step_rewards += rw.dwell * np.where(alive, gained, 0.0)
        self.step_rewards += rw.caught * caught + rw.win * won
        self.step_caught += caught
        self.step_won |= won
        self.caught += caught
        self.won |= won
        if caught.any():
            for e, k in zip(*np.nonzero(caught)):
                self.positions[e, k] = self._starts(sim, int(e), robots[e], 1)[0]
                self.clock[e, k] = 0

    def robot_bonus(self) -> np.ndarray:
        """``(E,)`` the robots' reward of this step's detections (each robot of env e gets it)."""
        return self.rewards.catch * self.step_caught.sum(axis=1)

    # ------------------------------------------------------------------ observations
    def _nearest(self) -> tuple[np.ndarray, np.ndarray]:
        """``(index (E·K,), squared distance (E·K,))`` of each intruder's nearest point (``-1``, inf: none)."""
        pos = np.ascontiguousarray(self.positions.reshape(-1, 2))
        idx = np.empty(len(pos), dtype=np.int64)
        d2 = np.empty(len(pos))
        _nearest_point(pos, self.points, idx, d2)
        return idx, d2

    def observe(self, sim) -> np.ndarray:
        """``(E, K, D_i)`` float32 observations (layout in the module's notes)."""
        E, K = self.clock.shape
        N = self.n_robots
        pos = self.positions
        out = np.zeros((E, K, self.size))
        out[..., :2] = np.clip(2.0 * (pos - self._lo) / self._span - 1.0, -1.0, 1.0)
        if N:
            rel = sim.positions[:, None, :, :] - pos[:, :, None, :]  # (E, K, N, 2)
            d = np.hypot(rel[..., 0], rel[..., 1])
            visible = d <= self.view_radius
            order = np.argsort(np.where(visible, d, np.inf), axis=-1, kind="stable")
            rel = np.take_along_axis(rel, order[..., None], axis=2)
            vis = np.take_along_axis(visible, order, axis=2)
            slots = out[..., 2:2 + 3 * N].reshape(E, K, N, 3)
            slots[..., :2] = np.where(vis[..., None], np.clip(rel / self.view_radius, -1.0, 1.0), 0.0)
            slots[..., 2] = vis
        if len(self.points):
            idx = self._nearest()[0]
            rel = self.points[idx].reshape(E, K, 2) - pos
            out[..., 2 + 3 * N:4 + 3 * N] = np.clip(rel / self._diag, -1.0, 1.0)
            out[..., 4 + 3 * N] = 1.0
        out[..., 5 + 3 * N] = np.minimum(self.clock / self.dwell_steps, 1.0)
        return out.astype(np.float32)
