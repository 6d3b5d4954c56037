"""Patrol planners: the team goes from point of interest to point of interest by free-space shortest paths.

Both planners route over :class:`~swarmsearch.team.tour.Routes` (the visibility graph of the free
space) and head straight for their current waypoint (``mirror = False``, like the lawnmower). They
differ in how the next point is chosen when a robot reaches its point:

* ``cyclic``: the fixed tour of :func:`~swarmsearch.team.tour.tour_order`, the robots spread evenly
  along it. A robot cannot wait (its speed is the scenario's), so the spacing is made by the choice
  of first stops: at its first step each env's group reads where its robots are, and robot ``j``
  takes the stop ``s_j`` that brings its phase on the tour, ``arc(s_j) - length(start_j, s_j)``
  (metres at a common speed), nearest to robot 0's phase plus ``j / Ng`` of the tour's length, robot
  0's stop chosen so that the phases miss their slots least; then each follows the tour. Deterministic.
* ``chaotic_tour``: the chaotic waypoint patrol (Martins-Filho & Macau 2007; Curiac & Volosencu
  2012). Each robot integrates its own orbit of the oscillator ``source`` (default ``lorenz``; any
  name of :func:`swarmsearch.dynamics.oscillators.names`), started at the system's initial state plus
  a seeded uniform jitter of half-width ``jitter``, at ``time_scale`` oscillator time units per
  second. When the robot reaches its point, component ``component`` of its orbit is read as a symbol:
  the orbit's range is cut at the quantiles of that component on the attractor (a reference run of
  64 orbits over 60 time units after a transient of 30, at setup), into ``P - 1`` regions that the orbit visits equally often, and region ``s``
  names the point ``s`` among the ``P - 1`` points other than the current one (so it never stays).
  The first point of a robot is read the same way from ``P`` regions. With ``candidates = k`` (``1 <=
  k <= P - 1``; 0, the default, is all ``P - 1``) the symbol picks among the ``k`` points the team
  has left idle longest (the team shares its arrivals: every robot of the group keeps the time since
  each point was last reached by one of them), read from ``k`` regions: the chaos keeps the choice
  unpredictable, the memory keeps the idleness near a tour's.

State per robot, ``(E, Ng, 4 + ds [+ P])``: (current waypoint node, target point, time on this leg, time
allowed for it, then the source's ``ds`` state values for ``chaotic_tour``, then with ``candidates``
the ``P`` seconds since the team last reached each point). Node ``k < P`` is point
``k``, node ``P + u`` a reflex vertex (:attr:`~swarmsearch.team.tour.Routes.nodes`); ``-1``: route from
the robot's position (at the start, and after a leg took longer than ``patience × length / v +
slack`` seconds, e.g. pushed off its way by a target field). A waypoint counts as reached within
``0.5001 v dt`` (the step is ``v dt`` long). The per-step law is numpy over ``(E, Ng)``; only robots
that reach a waypoint (a few per step) look their next hop up (memoised) in Python.
"""

from __future__ import annotations

import functools

import numpy as np

from ..dynamics import integrate
from ..dynamics import oscillators as osc
from ..errors import ScenarioError, did_you_mean
from .planners import Controller
from .tour import Routes, tour_order

__all__ = ["ChaoticTour", "Cyclic", "PatrolPlanner", "symbol_edges"]


@functools.lru_cache(maxsize=32)
def _attractor_samples(source: str, component: int) -> np.ndarray:
    """Sorted samples of one component of ``source``'s default system on its attractor (setup only)."""
    system = osc.make(source)
    tableau = integrate.get_tableau("rk4")
    rng = np.random.default_rng(12345)  # a fixed reference, the same for every scenario
    x = np.asarray(system.initial, dtype=float)[None, None, :] + rng.uniform(-0.05, 0.05, (64, 1, system.dim))
    out = []
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(4500):  # 30 time units of transient, then 60 sampled every 0.06
            x = integrate.step(system.deriv, x, 0.02, tableau)
            if k >= 1500 and k % 3 == 0:
                out.append(x[:, 0, component].copy())
    s = np.concatenate(out)
    s = s[np.isfinite(s)]
    if s.size < 1000:
        raise ScenarioError(f"robots.planner_params.source: the {source} orbit does not stay finite")
    return np.sort(s)


def symbol_edges(source: str, component: int, regions: int) -> np.ndarray:
    """The ``regions - 1`` cuts of component ``component`` of ``source``'s orbit into ``regions``
    equally visited regions (quantiles on the attractor); region ``s`` is ``searchsorted(edges, x)``."""
    if regions <= 1:
        return np.zeros(0)
    return np.quantile(_attractor_samples(source, component), np.arange(1, regions) / regions)


class PatrolPlanner(Controller):
    """Shared routing of the patrol planners (see the module).

    Args:
        arena: the :class:`~swarmsearch.world.arena.Arena` (its ``free`` space of the robots' centres).
        points: ``(P, 2)`` the points of interest.
        speed: v [m/s].
        patience: factor on a leg's straight travel time before the robot re-routes from where it is.
        slack: seconds added to the time allowed for a leg.
    """

    mirror = False
    row_draws = True
    #: the planner's registry name
    name = "patrol"
    #: source state values after the four routing values
    source_dim = 0
    #: the waypoint node and the target point are indices
    exact_state = (0, 1)

    def __init__(self, arena, points: np.ndarray, speed: float = 1.0, patience: float = 2.0, slack: float = 5.0):
        if not patience > 0 or not slack >= 0:
            raise ScenarioError(f"robots.planner_params: {self.name} needs patience > 0, slack >= 0")
        self.speed, self.patience, self.slack = float(speed), float(patience), float(slack)
        self.routes = Routes(arena.free, points)
        self.n_points = self.routes.n_points
        self.state_dim = 4 + self.source_dim

    # ------------------------------------------------------------------ to override
    def _first_targets(self, state: np.ndarray) -> np.ndarray:
        """``(E, Ng)`` int, each robot's first point."""
        raise NotImplementedError

    def _next_targets(self, current: np.ndarray, state_rows: np.ndarray) -> np.ndarray:
        """``(M,)`` int, the next points of robots at their points ``current`` ``(M,)`` (state rows ``(M, d)``)."""
        raise NotImplementedError

    def _advance_own(self, state: np.ndarray, dt: float) -> None:
        """Advance the planner's own part of ``state`` (in place)."""

    def _on_arrivals(self, state: np.ndarray, arrived: np.ndarray, points: np.ndarray) -> None:
        """Robots ``arrived`` ``(E, Ng)`` bool reached their points ``points`` ``(E, Ng)`` (``state`` in place)."""

    def _start(self, state: np.ndarray, positions: np.ndarray, envs: np.ndarray) -> None:
        """At the first step of envs ``envs`` ``(E,)`` bool, with the robots at ``positions`` (``state`` in place)."""

    def _choose(self, state: np.ndarray, arrived: np.ndarray, targets: np.ndarray) -> None:
        """The next points of the robots ``arrived`` ``(E, Ng)``, written into ``targets`` ``(E, Ng)``."""
        targets[arrived] = self._next_targets(targets[arrived], state[arrived])

    # ------------------------------------------------------------------ the law
    def _allowed(self, d: np.ndarray) -> np.ndarray:
        if self.speed <= 0:
            return np.full(np.shape(d), np.inf)
        return self.patience * d / self.speed + self.slack

    def _waypoints(self, state: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """``(E, Ng, 2)`` the current waypoints (routing from the position where the node is -1)."""
        w = state[..., 0].astype(np.int64)
        wp = self.routes.nodes[np.maximum(w, 0)]
        for e, j in zip(*np.nonzero(w < 0)):
            wp[e, j] = self.routes.nodes[self.routes.hop_from(positions[e, j], int(state[e, j, 1]))]
        return wp

    def advance(self, state, dt, rng, coupling=None, positions=None):
        if positions is None:
            raise ValueError(f"{self.name} needs the robots' positions")
        pos = np.broadcast_to(positions, state.shape[:-1] + (2,))
        x = np.array(state, dtype=float)
        fresh = np.isinf(x[..., 3]).all(axis=1)  # envs whose robots have not moved yet (the first step)
        if fresh.any():
            self._start(x, pos, fresh)
        self._advance_own(x, float(dt))
        x[..., 2] += dt
        w = x[..., 0].astype(np.int64)
        t = x[..., 1].astype(np.int64)
        wp = self.routes.nodes[np.maximum(w, 0)]
        dist = np.hypot(wp[..., 0] - pos[..., 0], wp[..., 1] - pos[..., 1])
        reached = (w >= 0) & (dist <= 0.5001 * self.speed * dt)
        lost = ~reached & ((w < 0) | (x[..., 2] > x[..., 3]))
        if not (reached.any() or lost.any()):
            return x
        visited = reached & (w == t)
        if visited.any():
            self._on_arrivals(x, visited, t)
            self._choose(x, visited, t)
            x[..., 1] = t
        routes = self.routes
        for e, j in zip(*np.nonzero(reached | lost)):
            if reached[e, j]:
                nxt = routes.hop(int(w[e, j]), int(t[e, j]))
            else:
                nxt = routes.hop_from(pos[e, j], int(t[e, j]))
            x[e, j, 0] = nxt
            x[e, j, 2] = 0.0
            x[e, j, 3] = self._allowed(float(np.hypot(*(routes.nodes[nxt] - pos[e, j]))))
        return x

    def raw_heading(self, state, positions=None):
        if positions is None:
            return np.zeros(state.shape[:-1])
        pos = np.broadcast_to(positions, state.shape[:-1] + (2,))
        wp = self._waypoints(state, pos)
        return np.arctan2(wp[..., 1] - pos[..., 1], wp[..., 0] - pos[..., 0])

    def initial_state(self, rng, n_envs, count):
        x = np.zeros((n_envs, count, self.state_dim))
        self._init_own(rng, x)
        x[..., 0] = -1.0
        x[..., 1] = self._first_targets(x)
        x[..., 3] = np.inf
        return x

    def _init_own(self, rng, x: np.ndarray) -> None:
        """Fill the planner's own part of a new state ``x`` (in place)."""


class Cyclic(PatrolPlanner):
    """The fixed tour, robots spread evenly along it (see the module).

    Attributes:
        order: ``(P,)`` the tour's points in order; arcs: ``(P,)`` the arc position [m] of each stop;
        length: the tour's length [m].
    """

    name = "cyclic"

    def __init__(self, arena, points, speed: float = 1.0, patience: float = 2.0, slack: float = 5.0):
        super().__init__(arena, points, speed, patience, slack)
        r = self.routes
        P = self.n_points
        lengths = r.lengths() if P <= 400 else None
        self.order = tour_order(lengths, r.points)
        nxt = np.roll(self.order, -1)
        legs = np.array([lengths[a, b] if lengths is not None else r.length(int(a), int(b))
                         for a, b in zip(self.order, nxt)]) if P > 1 else np.zeros(1)
        if not np.isfinite(legs).all():
            raise ScenarioError("patrol.points: no free-space path along the tour")
        self.arcs = np.concatenate([[0.0], np.cumsum(legs)[:-1]])
        self.length = float(legs.sum())
        self._next = np.empty(P, dtype=np.int64)
        self._next[self.order] = nxt

    def _first_targets(self, state):
        count = state.shape[1]
        offsets = np.arange(count) / count * self.length
        gap = np.abs(self.arcs[None, :] - offsets[:, None])
        if self.length > 0:
            gap = np.minimum(gap, self.length - gap)      # along the closed tour
        first = self.order[np.argmin(gap, axis=1)]         # the stop nearest to each offset
        return np.broadcast_to(first, state.shape[:2])

    def _start(self, state, positions, envs):
        for e in np.nonzero(envs)[0]:
            state[e, :, 1] = self.spaced_stops(positions[e])

    def spaced_stops(self, starts: np.ndarray) -> np.ndarray:
        """``(Ng,)`` the first stops of robots at ``starts`` ``(Ng, 2)`` that spread their phases on the
        tour evenly: for each stop of robot 0, robot ``j`` takes the stop whose phase ``arc - length`` is
        nearest to robot 0's plus ``j / Ng`` of the tour; the choice whose phases miss their slots least
        (the stops are discrete: the spacing is as even as the legs allow)."""
        L = self.length
        arc = np.empty(self.n_points)
        arc[self.order] = self.arcs
        reach = np.array([[self.routes.length_from(p, k) for k in range(self.n_points)] for p in starts])  # (Ng, P)
        reach = np.where(np.isfinite(reach), reach, 1e300)
        n = len(starts)
        if L <= 0 or n == 1:
            return np.full(n, int(np.argmin(reach[0])), dtype=np.int64)
        best, best_cost = None, np.inf
        for s0 in range(self.n_points):  # robot 0's stop, then each other robot's nearest phase to its slot
            phase0 = arc[s0] - reach[0, s0]
            stops, miss_total = [s0], 0.0
            for j in range(1, n):
                miss = np.abs((arc - reach[j] - (phase0 + j / n * L) + 0.5 * L) % L - 0.5 * L)
                k = int(np.argmin(miss + 1e-9 * reach[j]))  # ties: the nearer stop
                stops.append(k)
                miss_total += miss[k]
            cost = miss_total + 1e-6 * max(reach[j, k] for j, k in enumerate(stops))  # ties: the sooner start
            if cost < best_cost:
                best, best_cost = stops, cost
        return np.array(best, dtype=np.int64)



    def _next_targets(self, current, state_rows):
        return self._next[current]


class ChaoticTour(PatrolPlanner):
    """The chaotic waypoint patrol (see the module).

    Args:
        source: the oscillator whose orbit names the points (a name of ``oscillators.names()``).
        component: the component read as a symbol.
        time_scale: oscillator time per robot second.
        jitter: half-width of the seeded uniform perturbation of each robot's start state.
    """

    name = "chaotic_tour"
    chaotic = True

    def __init__(self, arena, points, speed: float = 1.0, source: str = "lorenz", component: int = 0,
                 time_scale: float = 1.0, jitter: float = 0.01, patience: float = 2.0, slack: float = 5.0,
                 candidates: int = 0):
        names = osc.names()
        if not isinstance(source, str) or source not in names:
            raise ScenarioError(f"robots.planner_params.source: unknown oscillator {source!r}"
                                f"{did_you_mean(str(source), names)} (one of {', '.join(names)})")
        self.system = osc.make(source)
        if not (isinstance(component, (int, np.integer)) or float(component).is_integer()) \
                or not 0 <= int(component) < self.system.dim:
            raise ScenarioError(f"robots.planner_params.component: {component!r} is not a component of {source} "
                                f"(0..{self.system.dim - 1})")
        if not time_scale > 0 or not jitter >= 0:
            raise ScenarioError("robots.planner_params: chaotic_tour needs time_scale > 0, jitter >= 0")
        self.source_dim = self.system.dim
        super().__init__(arena, points, speed, patience, slack)
        self.source, self.component = source, int(component)
        self.time_scale, self.jitter = float(time_scale), float(jitter)
        self.tableau = integrate.get_tableau("rk4")
        P = self.n_points
        if not (float(candidates).is_integer() and 0 <= int(candidates) <= max(P - 1, 0)):
            raise ScenarioError(f"robots.planner_params.candidates: {candidates!r} must be a whole number in "
                                f"0..{max(P - 1, 0)} (the points other than the current one; 0: all)")
        #: how many of the idlest other points the symbol chooses from (P - 1: any of them)
        self.candidates = int(candidates) or max(P - 1, 1)
        self.memory = bool(candidates) and P > 1
        if self.memory:
            self.state_dim += P
        #: cuts into `candidates` regions (the next point, the current one left out); into P (the first point)
        self.edges = symbol_edges(source, self.component, self.candidates)
        self.all_edges = symbol_edges(source, self.component, max(P - 1, 1))
        self.first_edges = symbol_edges(source, self.component, P)

    def _source(self, x: np.ndarray) -> np.ndarray:
        return x[..., 4:4 + self.source_dim]

    def _idle(self, x: np.ndarray) -> np.ndarray:
        return x[..., 4 + self.source_dim:]

    def _init_own(self, rng, x):
        base = np.broadcast_to(np.asarray(self.system.initial, dtype=float), x.shape[:2] + (self.source_dim,))
        src = np.array(base)
        if self.jitter > 0:
            src += rng.uniform(-self.jitter, self.jitter, size=src.shape)
        x[..., 4:4 + self.source_dim] = src  # the idleness memory (if any) starts at 0: the start is a visit

    def _advance_own(self, x, dt):
        d = self.source_dim
        x[..., 4:4 + d] = integrate.step(self.system.deriv, np.ascontiguousarray(x[..., 4:4 + d]),
                                         dt * self.time_scale, self.tableau)
        if self.memory:
            self._idle(x)[...] += dt

    def _on_arrivals(self, x, arrived, points):
        if self.memory:  # every robot of the env's group learns that the point was reached
            for e, j in zip(*np.nonzero(arrived)):
                x[e, :, 4 + self.source_dim + points[e, j]] = 0.0

    def _choose(self, x, arrived, targets):
        if not self.memory:
            return super()._choose(x, arrived, targets)
        # robot by robot (a few per step): the points other robots of the env head for are taken
        s = self.symbols(x)
        for e, j in zip(*np.nonzero(arrived)):
            idle = np.array(self._idle(x[e, j]))
            idle[targets[e]] = -np.inf  # its own point and the others' points
            idlest = np.argsort(-idle, kind="stable")[: self.candidates]
            free = int(np.isfinite(idle[idlest]).sum())
            if free:
                targets[e, j] = idlest[min(int(s[e, j]) * free // self.candidates, free - 1)]
            else:  # every other point is taken: the plain symbol
                targets[e, j] = self._next_targets(targets[e, j:j + 1], x[e, j:j + 1])[0]

    def symbols(self, state: np.ndarray) -> np.ndarray:
        """``(...)`` the region (0..P-2) of each robot's source state in ``state`` ``(..., d)``."""
        return np.searchsorted(self.edges, self._source(state)[..., self.component])

    def _first_targets(self, state):
        return np.searchsorted(self.first_edges, self._source(state)[..., self.component])

    def _next_targets(self, current, state_rows):
        if self.n_points == 1:
            return current
        if self.memory:  # the plain symbol over all P - 1 other points
            s = np.searchsorted(self.all_edges, self._source(state_rows)[..., self.component])
        else:
            s = self.symbols(state_rows)
        return s + (s >= current)
