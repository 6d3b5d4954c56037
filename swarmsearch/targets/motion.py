"""Moving targets: how each target of a scenario moves, for every env at once, in one compiled call.

A target's ``motion`` (``[[targets]] motion``, :class:`~swarmsearch.schema.spec.MotionSpec`) is one of

* ``static``: it does not move (the paper's target; a scenario whose targets are all static has no
  motion at all, and runs bit for bit as before motion existed);
* ``random_walk``: at ``speed``, its heading diffusing, ``theta += turn_noise sqrt(dt) xi`` per step;
* ``levy``: straight flights at ``speed`` in uniformly random directions, of lengths ``l`` drawn from
  the Pareto density ``p(l) ~ l^-mu`` for ``l >= flight_min`` (``l = flight_min u^(-1/(mu-1))``);
* ``transit``: along the closed polyline ``position, waypoints..., position`` at ``speed``, looping
  (the legs lie in the free space: the loader checks them);
* ``evasive``: at ``speed``, straight away from the nearest robot within ``flee_radius``; a random walk
  otherwise.

A moving target is a point in the robots' free space (the centres' free space, shrunk by the body
radius). Every step but a transit's is mirror-mapped off the walls and obstacles by the robots' own
law (:func:`swarmsearch.world.mirror.bounce`), its heading mapped as a robot's (``theta -> 2a -
theta`` per bounce); an end point that the exact inside test puts outside is refused (the target
stays and turns back), so a target never leaves the arena nor enters an obstacle.

The random draws are counter-based: draw ``j`` of target ``m`` at step ``c`` of env ``e`` is a hash of
``(key[e], c, m, j)`` (SplitMix64), the key coming from a seed stream of the env's own
(:func:`swarmsearch.sim.seeds.motion_keys`). So an env's targets move the same whatever the batch
around it, and no other stream shifts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
from numba import njit

from ..schema.spec import MOTION_KINDS, TargetSpec
from ..world.angles import wrap
from ..world.inside import inside_at
from ..world.mirror import bounce

__all__ = ["MOTION_CODES", "MotionState", "MotionTable", "TargetMotion", "motion_table", "uniform"]

#: Code of each motion kind in :class:`MotionTable` ``code``.
MOTION_CODES: dict[str, int] = {name: i for i, name in enumerate(MOTION_KINDS)}
_STATIC, _WALK, _LEVY, _TRANSIT, _EVASIVE = (MOTION_CODES[k] for k in MOTION_KINDS)


class MotionTable(NamedTuple):
    """How each of the M targets moves: frozen, built once (:func:`motion_table`).

    Attributes:
        code: ``(M,)`` int, :data:`MOTION_CODES`; speed: ``(M,)`` [m/s]; noise: ``(M,)`` turn noise
            [rad/√s]; mu: ``(M,)`` Lévy exponent; flight_min: ``(M,)`` [m]; flee: ``(M,)`` flee radius [m].
        loop_start: ``(M + 1,)`` int, where each target's transit loop starts in ``loop``;
        loop: ``(L, 2)`` the loops' points (a transit's ``position, waypoints...``; nothing for the others).
        start: ``(M, 2)`` the targets' start positions.
    """

    code: np.ndarray
    speed: np.ndarray
    noise: np.ndarray
    mu: np.ndarray
    flight_min: np.ndarray
    flee: np.ndarray
    loop_start: np.ndarray
    loop: np.ndarray
    start: np.ndarray


def motion_table(targets: Sequence[TargetSpec]) -> MotionTable | None:
    """The :class:`MotionTable` of a scenario's targets; ``None`` when none of them moves."""
    motions = [t.motion for t in targets]
    if all(m is None or m.kind == "static" for m in motions):
        return None
    rows, loop, loop_start = [], [], [0]
    for t, m in zip(targets, motions):
        if m is None or m.kind == "static":
            rows.append((_STATIC, 0.0, 0.0, 2.0, 1.0, 1.0))
        else:
            rows.append((MOTION_CODES[m.kind], m.speed, m.turn_noise, m.mu, m.flight_min, m.flee_radius))
        if m is not None and m.kind == "transit":
            loop.extend([t.position, *m.waypoints])
        loop_start.append(len(loop))
    cols = np.array(rows, dtype=float).reshape(-1, 6)
    return MotionTable(code=cols[:, 0].astype(np.int64), speed=cols[:, 1].copy(), noise=cols[:, 2].copy(),
                       mu=cols[:, 3].copy(), flight_min=cols[:, 4].copy(), flee=cols[:, 5].copy(),
                       loop_start=np.array(loop_start, dtype=np.int64),
                       loop=np.array(loop, dtype=float).reshape(-1, 2),
                       start=np.array([t.position for t in targets], dtype=float).reshape(-1, 2))


@dataclass(eq=False)
class MotionState:
    """Where the targets of every env are, with the batch axis first.

    Attributes:
        positions: ``(E, M, 2)`` [m]; heading: ``(E, M)`` [rad]; flight: ``(E, M)`` what is left of a
            Lévy flight [m]; leg: ``(E, M)`` int, the transit loop point a target heads for;
        travelled: ``(E, M)`` path length [m]; bounces: ``(E, M)`` int, reflections off walls;
        steps: ``(E,)`` int, steps taken (the draws' counter); keys: ``(E,)`` uint64, the draws' keys.
    """

    positions: np.ndarray
    heading: np.ndarray
    flight: np.ndarray
    leg: np.ndarray
    travelled: np.ndarray
    bounces: np.ndarray
    steps: np.ndarray
    keys: np.ndarray

    ROWS = ("positions", "heading", "flight", "leg", "travelled", "bounces", "steps", "keys")

    def take_rows(self, idx: np.ndarray, other: "MotionState") -> None:
        """Make envs ``idx`` ``(k,)`` of this state the k envs of ``other`` (same order), in place."""
        for name in self.ROWS:
            getattr(self, name)[idx] = getattr(other, name)


class TargetMotion:
    """The targets' motion: its table and the walls it moves within (static); the per-run arrays are a
    :class:`MotionState` (``Simulator.state.targets``).

    Args:
        table: :func:`motion_table`; walls: the robots' packed walls
            (:class:`~swarmsearch.world.mirror.PackedWalls`); free: the exact inside test's walls
            (:class:`~swarmsearch.world.inside.PackedFree`); max_bounces: reflections per step.
    """

    def __init__(self, table: MotionTable, walls, free, max_bounces: int):
        self.table, self.walls, self.free, self.max_bounces = table, walls, free, int(max_bounces)
        self._trace = np.zeros(5)

    def start(self, keys: np.ndarray) -> MotionState:
        """A fresh state for ``len(keys)`` envs, each from the targets' start positions; the first
        headings (and Lévy flights) are the draws of step 0."""
        E, M = len(keys), len(self.table.code)
        st = MotionState(positions=np.ascontiguousarray(np.broadcast_to(self.table.start, (E, M, 2))).copy(),
                         heading=np.zeros((E, M)), flight=np.zeros((E, M)), leg=np.ones((E, M), dtype=np.int64),
                         travelled=np.zeros((E, M)), bounces=np.zeros((E, M), dtype=np.int64),
                         steps=np.zeros(E, dtype=np.int64), keys=np.asarray(keys, dtype=np.uint64).copy())
        t = self.table
        _start_kernel(t.code, t.flight_min, t.mu, t.loop_start, t.loop, st.positions, st.heading, st.flight, st.leg,
                      st.keys)
        return st

    def step(self, st: MotionState, robots: np.ndarray, dt: float) -> None:
        """Move every env's targets in ``st`` by one step of ``dt``; ``robots`` ``(E, N, 2)`` (what evaders flee)."""
        t, w, f = self.table, self.walls, self.free
        _step_kernel(t.code, t.speed, t.noise, t.mu, t.flight_min, t.flee, t.loop_start, t.loop,
                     w.walls, w.wi, w.wf, w.cell_start, w.cell_walls, w.clear, f.edges, f.params, self.max_bounces,
                     np.ascontiguousarray(robots, dtype=float), float(dt), st.positions, st.heading, st.flight,
                     st.leg, st.travelled, st.bounces, st.steps, st.keys, self._trace)


# ------------------------------------------------------------------------------ draws

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TARGET = np.uint64(0xD1B54A32D192ED03)
_SLOT = np.uint64(0x8CB92BA72F3D8DD7)


@njit(cache=True, inline="always")
def _mix(z):
    """The SplitMix64 finaliser (a bijection of uint64 with full avalanche)."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def uniform(key, counter, target, slot):
    """Draw ``slot`` of ``target`` at step ``counter`` under ``key``: a uniform in ``(0, 1)``."""
    z = _mix(key + np.uint64(counter) * _GOLDEN)
    z = _mix(z ^ (np.uint64(target) * _TARGET + np.uint64(slot) * _SLOT))
    return (float(z >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def _normal(key, counter, target):
    """A standard normal (Box–Muller of draws 0 and 1)."""
    u1 = uniform(key, counter, target, 0)
    u2 = uniform(key, counter, target, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True, inline="always")
def _new_flight(key, counter, target, flight_min, mu):
    """A Lévy flight: ``(heading, length)`` from draws 2 and 3."""
    heading = 2.0 * math.pi * uniform(key, counter, target, 2) - math.pi
    return heading, flight_min * uniform(key, counter, target, 3) ** (-1.0 / (mu - 1.0))


# ------------------------------------------------------------------------------ kernels


@njit(cache=True, error_model="numpy")
def _start_kernel(code, flight_min, mu, loop_start, loop, pos, heading, flight, leg, keys):
    """Step-0 headings: uniform (random walk, evader), a first flight (Lévy), toward the first waypoint
    (transit)."""
    for e in range(pos.shape[0]):
        for m in range(pos.shape[1]):
            c = code[m]
            if c == _WALK or c == _EVASIVE:
                heading[e, m] = 2.0 * math.pi * uniform(keys[e], 0, m, 2) - math.pi
            elif c == _LEVY:
                heading[e, m], flight[e, m] = _new_flight(keys[e], 0, m, flight_min[m], mu[m])
            elif c == _TRANSIT:
                nxt = loop_start[m] + 1
                heading[e, m] = math.atan2(loop[nxt, 1] - pos[e, m, 1], loop[nxt, 0] - pos[e, m, 0])


@njit(cache=True, error_model="numpy")
def _step_kernel(code, speed, noise, mu, flight_min, flee, loop_start, loop, walls, wi, wf, cell_start, cell_walls,
                 clear, edges, params, max_bounces, robots, dt, pos, heading, flight, leg, travelled, bounces, steps,
                 keys, trace):
    """One step of every moving target of every env, in place.

    Args:
        code, speed, noise, mu, flight_min, flee, loop_start, loop: the :class:`MotionTable` columns.
        walls ... clear: :class:`~swarmsearch.world.mirror.PackedWalls`; edges, params:
            :class:`~swarmsearch.world.inside.PackedFree`; max_bounces: reflections per step.
        robots: ``(E, N, 2)`` robot positions; dt [s].
        pos ``(E, M, 2)``, heading, flight, travelled ``(E, M)``, leg, bounces ``(E, M)`` int,
        steps ``(E,)`` int, keys ``(E,)`` uint64: the :class:`MotionState`, updated.
        trace: ``(5,)`` scratch of :func:`~swarmsearch.world.mirror.bounce`.
    """
    E, M = pos.shape[0], pos.shape[1]
    N = robots.shape[1]
    sqdt = math.sqrt(dt)
    for e in range(E):
        counter = steps[e] + 1
        key = keys[e]
        for m in range(M):
            c = code[m]
            if c == _STATIC:
                continue
            px, py = pos[e, m, 0], pos[e, m, 1]
            step = speed[m] * dt
            if c == _TRANSIT:
                first, count = loop_start[m], loop_start[m + 1] - loop_start[m]
                left = step
                j = leg[e, m]
                for _ in range(4 * count + 4):  # legs shorter than a step are passed within it
                    qx, qy = loop[first + j, 0], loop[first + j, 1]
                    d = math.hypot(qx - px, qy - py)
                    if d > left:
                        heading[e, m] = math.atan2(qy - py, qx - px)
                        px, py = px + left * (qx - px) / d, py + left * (qy - py) / d
                        left = 0.0
                        break
                    px, py = qx, qy
                    left -= d
                    j = (j + 1) % count
                leg[e, m] = j
                pos[e, m, 0], pos[e, m, 1] = px, py
                travelled[e, m] += step - left
                continue
            th = heading[e, m]
            fleeing = False
            if c == _EVASIVE:
                best = flee[m] * flee[m]
                bx, by = 0.0, 0.0
                for n in range(N):
                    dx, dy = px - robots[e, n, 0], py - robots[e, n, 1]
                    d2 = dx * dx + dy * dy
                    if d2 < best and d2 > 0.0:
                        best, bx, by = d2, dx, dy
                        fleeing = True
                if fleeing:
                    th = math.atan2(by, bx)
            if (c == _WALK or c == _EVASIVE) and not fleeing:
                th = th + noise[m] * sqdt * _normal(key, counter, m)
            elif c == _LEVY and flight[e, m] <= 0.0:
                th, flight[e, m] = _new_flight(key, counter, m, flight_min[m], mu[m])
            rx, ry = step * math.cos(th), step * math.sin(th)
            ex, ey, trav, par, off, nb = bounce(walls, wi, wf, cell_start, cell_walls, clear, px, py, rx, ry,
                                                max_bounces, trace)
            if inside_at(edges, params, ex, ey) == 0:  # refused: stay, and turn back
                ex, ey, trav, par, off, nb = px, py, 0.0, 1.0, math.pi, 0
            th = par * th + off
            heading[e, m] = wrap(th)
            pos[e, m, 0], pos[e, m, 1] = ex, ey
            travelled[e, m] += trav
            bounces[e, m] += nb
            if c == _LEVY:
                flight[e, m] -= trav
        steps[e] = counter
