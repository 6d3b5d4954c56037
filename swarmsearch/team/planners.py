"""Heading controllers ("planners") behind one vectorised interface.

A controller owns the internal state of one robot group, shape ``(E, Ng, d)`` (E envs, Ng robots
of the group, d internal dimensions), advances it by one robot time step and reads a raw heading
angle ``(E, Ng)`` off it. The simulator turns the raw angle into the heading
``theta = sigma * gain * raw + phi`` with the robot's mirror parity ``(sigma, phi)``, so every
controller gets mirror mapping off walls for free.

Chaotic controllers integrate an oscillator (:mod:`swarmsearch.dynamics.oscillators`); the baselines are
``random_walk`` (Brownian heading), ``billiard`` (straight lines), ``levy`` (straight runs of
power-law length with uniformly random new headings) and ``lawnmower`` (a boustrophedon sweep of the
free space along rows ``2 × sensor radius`` apart, split between the robots of the group); the patrol
planners ``cyclic`` and ``chaotic_tour`` (:mod:`swarmsearch.team.patrol`) are built by
:func:`make_controller` too.

The baselines' per-step laws are compiled (:mod:`swarmsearch.team.planner_kernels`); their
controllers draw the random numbers from the given generator and pass them in. Each baseline names
its compiled planner code (``kind``) and parameter row (``params``), what a compiled step needs to run
it robot by robot.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, Mapping

import numpy as np
from shapely import prepare as shapely_prepare

from ..dynamics import integrate
from ..dynamics import oscillators as osc
from ..errors import ScenarioError
from ..schema.spec import RobotGroupSpec
from . import planner_kernels as pk
from ..dynamics.heading import HeadingMap

__all__ = ["Controller", "OscillatorController", "RandomWalk", "Billiard", "Levy", "Lawnmower",
           "lawnmower_rows", "make_controller", "planner_names"]


class Controller(ABC):
    """Interface of a group's heading generator."""

    #: Internal dimension d of the state array (E, Ng, d).
    state_dim: int
    #: Whether the raw heading is chaotic (used by reports).
    chaotic: bool = False
    #: Whether walls mirror-map the heading map (sigma, phi). A controller that plans its own path
    #: around walls (``lawnmower``) sets this to False and its heading is the raw heading.
    mirror: bool = True
    #: Whether :meth:`initial_state` draws only arrays whose first axis is the env axis, through
    #: ``random``, ``uniform`` and ``standard_normal`` (then a batch seeded per env draws it in one
    #: call on :class:`~swarmsearch.team.streams.EnvStreams`, each env's rows from its own stream).
    row_draws: bool = False
    #: Components of the state that are discrete (waypoint and target indices, read by truncation):
    #: a forecaster who knows the state to ±precision knows these exactly (:mod:`swarmsearch.sim.intruders`).
    exact_state: tuple[int, ...] = ()

    @abstractmethod
    def initial_state(self, rng: np.random.Generator, n_envs: int, count: int) -> np.ndarray:
        """Initial internal state ``(E, Ng, d)``."""

    @abstractmethod
    def advance(self, state: np.ndarray, dt: float, rng: np.random.Generator,
                coupling: Callable[[np.ndarray], np.ndarray] | None = None,
                positions: np.ndarray | None = None) -> np.ndarray:
        """State after one robot step of ``dt`` seconds.

        Args:
            state: ``(E, Ng, d)``.
            dt: robot time step [s].
            rng: the simulator's controller-noise stream.
            coupling: ``coupling(x) -> (E, Ng, d)`` adds a term to the derivative (live diffusive
                coupling across robots).
            positions: ``(E, Ng, 2)`` the group's robot positions after the step.
        """

    @abstractmethod
    def raw_heading(self, state: np.ndarray, positions: np.ndarray | None = None) -> np.ndarray:
        """Raw heading ``(E, Ng)`` radians; ``positions`` ``(E, Ng, 2)`` for position-aware planners."""


class OscillatorController(Controller):
    """A chaotic oscillator per robot; a coupled network (hyperchaos) spans the group's robots.

    Args:
        system: the oscillator. For a coupled network with ``L`` cells the group has ``L`` robots and
            robot ``j`` carries cell ``j``; the per-robot state is one cell (``cell_dim`` values).
        heading: the embedding.
        tableau: integrator tableau.
        time_scale: oscillator time per robot time.
        state: per-robot (per-cell) initial state, ``None`` for the system's default.
        jitter: half-width of a seeded uniform perturbation added per robot.
    """

    row_draws = True

    chaotic = True

    def __init__(self, system, heading: HeadingMap, tableau: integrate.Tableau, time_scale: float = 1.0,
                 state: np.ndarray | None = None, jitter: float = 0.0, cell_dim: int | None = None):
        self.system = system
        self.heading = heading
        self.tableau = tableau
        self.time_scale = float(time_scale)
        self.cell_dim = int(cell_dim or system.dim)
        self.cells = system.dim // self.cell_dim
        self.state_dim = self.cell_dim
        init = np.asarray(system.initial, dtype=float).reshape(self.cells, self.cell_dim)
        if state is not None:
            state = np.asarray(state, dtype=float)
            init = np.broadcast_to(state.reshape(-1)[-self.cell_dim:], init.shape).copy() if state.size == self.cell_dim \
                else state.reshape(self.cells, self.cell_dim)
            if self.cells > 1 and state.size == self.cell_dim:
                # distinct cells: the paper's start in cell 0, small deterministic offsets elsewhere
                init = init + 1e-3 * np.arange(self.cells)[:, None]
        self._init = init
        self.jitter = float(jitter)

    def initial_state(self, rng, n_envs, count):
        if self.cells > 1 and count != self.cells:
            raise ScenarioError(f"robots: a coupled network of {self.cells} cells needs {self.cells} robots, got {count}")
        base = np.broadcast_to(self._init if self.cells > 1 else self._init[0], (n_envs, count, self.cell_dim))
        x = np.array(base, dtype=float)
        if self.jitter > 0:
            x += rng.uniform(-self.jitter, self.jitter, size=x.shape)
        return x

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Oscillator derivative for group states ``(E, Ng, cell_dim)``."""
        if self.cells == 1:
            return self.system.deriv(x)
        e = x.shape[0]
        return self.system.deriv(x.reshape(e, -1)).reshape(x.shape)

    def advance(self, state, dt, rng, coupling=None, positions=None):
        h = dt * self.time_scale
        f = self.deriv if coupling is None else (lambda x: self.deriv(x) + coupling(x))
        return integrate.step(f, state, h, self.tableau)

    def raw_heading(self, state, positions=None):
        dx = self.deriv(state) if self.heading.mode == "velocity" else None
        return self.heading.raw(state, dx)


_NO_DRAWS = np.zeros((1, 1))
_NO_POSITIONS = np.zeros((1, 1, 2))
_NO_PLANS = np.zeros((1, 1, 2))
_NO_COUNTS = np.ones(1, dtype=np.int64)


def _rows(state: np.ndarray) -> np.ndarray:
    """A state of any leading shape ``(..., d)`` as a contiguous ``(R, 1, d)`` float array."""
    return np.ascontiguousarray(state, dtype=float).reshape(-1, 1, state.shape[-1])


class _Baseline(Controller):
    """A baseline planner whose per-robot step is a compiled law of :mod:`~swarmsearch.team.planner_kernels`."""

    row_draws = True

    #: Compiled planner code, a value of :data:`~swarmsearch.team.planner_kernels.PLANNER_KINDS`.
    kind: int

    @property
    def params(self) -> np.ndarray:
        """The planner's parameter row for the compiled laws, ``(P,)`` float."""
        return np.zeros(0)

    def raw_heading(self, state, positions=None):
        return state[..., 0]


class RandomWalk(_Baseline):
    """Brownian heading: d(raw) = sqrt(2 D) dW, rotational diffusion ``D`` [rad²/s] (default 1)."""

    state_dim = 1
    kind = pk.PLANNER_KINDS["random_walk"]

    def __init__(self, diffusion: float = 1.0):
        self.diffusion = float(diffusion)

    @property
    def params(self):
        return np.array([self.diffusion])

    def initial_state(self, rng, n_envs, count):
        return rng.uniform(-np.pi, np.pi, size=(n_envs, count, 1))

    def advance(self, state, dt, rng, coupling=None, positions=None):
        z = rng.standard_normal(state.shape)
        x = _rows(state)
        out = pk.advance_batch(self.kind, self.params, x, float(dt), z.reshape(x.shape[:2]), _NO_DRAWS,
                               _NO_POSITIONS, _NO_PLANS, _NO_COUNTS)
        return out.reshape(state.shape)


class Billiard(_Baseline):
    """Straight lines; only the mirror mapping turns the robot."""

    state_dim = 1
    kind = pk.PLANNER_KINDS["billiard"]

    def initial_state(self, rng, n_envs, count):
        return rng.uniform(-np.pi, np.pi, size=(n_envs, count, 1))

    def advance(self, state, dt, rng, coupling=None, positions=None):
        return state


class Levy(_Baseline):
    """Lévy flight: straight runs whose durations follow a Pareto law P(T > t) = (t/t_min)^(-alpha),
    each followed by a uniformly random new heading. State: (heading, time left in the run)."""

    state_dim = 2
    kind = pk.PLANNER_KINDS["levy"]

    def __init__(self, alpha: float = 1.5, t_min: float = 1.0):
        self.alpha, self.t_min = float(alpha), float(t_min)

    @property
    def params(self):
        return np.array([self.alpha, self.t_min])

    def _runs(self, rng, shape):
        return pk.levy_run_lengths(rng.random(shape), self.alpha, self.t_min)

    def initial_state(self, rng, n_envs, count):
        shape = (n_envs, count)
        return np.stack([rng.uniform(-np.pi, np.pi, shape), self._runs(rng, shape)], axis=-1)

    def advance(self, state, dt, rng, coupling=None, positions=None):
        shape = state.shape[:-1]
        new_heading = rng.uniform(-np.pi, np.pi, shape)
        u = rng.random(shape)
        x = _rows(state)
        out = pk.advance_batch(self.kind, self.params, x, float(dt), new_heading.reshape(x.shape[:2]),
                               u.reshape(x.shape[:2]), _NO_POSITIONS, _NO_PLANS, _NO_COUNTS)
        return out.reshape(state.shape)


def lawnmower_rows(free, bounds: tuple[float, float, float, float], spacing: float,
                   margin: float) -> list[np.ndarray]:
    """The free intervals of the sweep rows.

    Rows are horizontal lines evenly spread over the window, at most ``spacing`` apart and half a
    spacing in from its edges. Each row is cut by the free space shrunk by ``margin``.

    Args:
        free: shapely geometry of the free space.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the window.
        spacing: the largest distance between rows [m].
        margin: clearance kept from walls and obstacles [m].

    Returns:
        One ``(Mk, 2, 2)`` array per row (bottom to top) of its intervals ``[[x0, y], [x1, y]]``,
        sorted by x; ``Mk = 0`` where the row misses the free space.
    """
    import shapely

    x0, y0, x1, y1 = bounds
    n_rows = max(1, int(np.ceil((y1 - y0) / spacing - 1e-9)))
    ys = y0 + (np.arange(n_rows) + 0.5) * (y1 - y0) / n_rows
    inner = free.buffer(-margin) if margin > 0 else free
    rows = []
    for y in ys:
        cut = inner.intersection(shapely.LineString([(x0 - 1.0, y), (x1 + 1.0, y)]))
        parts = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "LineString" and g.length > 1e-9]
        segs = [np.sort(np.asarray(g.coords)[[0, -1], 0]) for g in parts]
        segs.sort(key=lambda a: a[0])
        rows.append(np.array([[[a, y], [b, y]] for a, b in segs], dtype=float).reshape(-1, 2, 2))
    return rows


class Lawnmower(_Baseline):
    """Boustrophedon sweep: rows ``spacing`` apart (default 2 × sensor radius) over the free space,
    alternately left to right and right to left; a row cut by obstacles is swept interval by interval.

    The rows are split into contiguous blocks, one per robot of the group (robots beyond the number
    of rows share the blocks). Within a block the intervals are chained greedily: from the end of one
    to the nearest end of another in straight-line sight. Each robot heads straight for its next waypoint (the ends of its
    intervals), then sweeps its block back in reverse, and so on. A waypoint not reached within
    ``patience × distance / speed + slack`` seconds (blocked by an obstacle, or held by a target
    field) is skipped. Walls do not mirror-map the heading (``mirror = False``): the heading is the
    bearing of the waypoint. State per robot: (waypoint index, time on this leg, time allowed).

    Args:
        arena: the :class:`~swarmsearch.world.arena.Arena`.
        sensor_radius: r [m]; sets the default spacing 2 r and the wall clearance r / 2.
        speed: v [m/s].
        spacing: row spacing [m] (default 2 r).
        patience: factor on the straight travel time of a leg before it is given up.
        slack: seconds added to the time allowed for a leg.
    """

    state_dim = 3
    exact_state = (0,)  # the waypoint index
    mirror = False
    kind = pk.PLANNER_KINDS["lawnmower"]

    def __init__(self, arena, sensor_radius: float = 0.25, speed: float = 1.0, spacing: float | None = None,
                 patience: float = 2.0, slack: float = 5.0):
        self.speed = float(speed)
        self.spacing = float(2.0 * sensor_radius if spacing is None else spacing)
        if not self.spacing > 0 or not patience > 0 or slack < 0:
            raise ScenarioError("robots.planner_params: lawnmower needs spacing > 0, patience > 0, slack >= 0")
        self.patience, self.slack = float(patience), float(slack)
        rows = lawnmower_rows(arena.free, arena.bounds, self.spacing, 0.5 * float(sensor_radius))
        self._rows = [r if k % 2 == 0 else r[::-1, ::-1] for k, r in enumerate(rows)]
        if not any(len(r) for r in self._rows):  # free space too thin for the clearance: sweep its middle
            self._rows = lawnmower_rows(arena.free, arena.bounds, self.spacing, 0.0)
        self._free = arena.free.buffer(1e-6)
        shapely_prepare(self._free)
        x0, y0, x1, y1 = arena.bounds
        self._first_budget = self.patience * float(np.hypot(x1 - x0, y1 - y0)) / self.speed + self.slack
        self._plan: np.ndarray | None = None
        self._count: np.ndarray | None = None

    @property
    def params(self):
        return np.array([self.speed, self.patience, self.slack])

    @property
    def plans(self) -> np.ndarray:
        """``(Ng, W, 2)`` every robot's waypoints, padded with its last one (built by
        :meth:`initial_state`)."""
        if self._plan is None:
            raise RuntimeError("lawnmower: no plan before initial_state")
        return self._plan

    @property
    def counts(self) -> np.ndarray:
        """``(Ng,)`` int64 length of each robot's waypoint cycle."""
        if self._count is None:
            raise RuntimeError("lawnmower: no plan before initial_state")
        return self._count

    def _order(self, segs: list[np.ndarray]) -> np.ndarray:
        """Waypoints ``(W, 2)`` through the intervals ``segs`` (each ``(2, 2)``, in sweep order): from
        the end of one interval to the nearest free end of another that it can see in a straight line
        (falling back to the nearest), so a row cut by an obstacle is finished region by region."""
        import shapely

        if not segs:
            return np.zeros((0, 2))
        todo = list(range(1, len(segs)))
        out = [segs[0][0], segs[0][1]]
        p = segs[0][1]
        while todo:
            ends = np.array([[segs[i][0], segs[i][1]] for i in todo])            # (T, 2, 2)
            d = np.linalg.norm(ends - p, axis=-1)                               # (T, 2)
            order = np.argsort(d, axis=None)[:8]
            pick = int(order[0])
            for o in order:
                k, e = divmod(int(o), 2)
                if d[k, e] < 1e-9 or self._free.covers(shapely.LineString([p, ends[k, e]])):
                    pick = int(o)
                    break
            k, e = divmod(pick, 2)
            seg = ends[k] if e == 0 else ends[k][::-1]
            out += [seg[0], seg[1]]
            p = seg[1]
            todo.pop(k)
        return np.array(out)

    def _build(self, count: int) -> None:
        blocks = np.array_split(np.arange(len(self._rows)), min(count, len(self._rows)))
        plans = []
        for b in blocks:
            p = self._order([seg for k in b for seg in self._rows[k]])
            if len(p) == 0:
                p = self._order([seg for r in self._rows for seg in r])
            plans.append(np.concatenate([p, p[::-1]]) if len(p) > 1 else p)
        plans = [plans[j % len(plans)] for j in range(count)]
        width = max(len(p) for p in plans)
        self._count = np.array([len(p) for p in plans], dtype=np.int64)
        self._plan = np.stack([np.concatenate([p, np.repeat(p[-1:], width - len(p), 0)]) for p in plans])

    def waypoints(self, robot: int, count: int) -> np.ndarray:
        """The waypoint cycle ``(W, 2)`` of robot ``robot`` of a group of ``count``."""
        if self._plan is None or len(self._count) != count:
            self._build(count)
        return self._plan[robot, : self._count[robot]].copy()

    def initial_state(self, rng, n_envs, count):
        self._build(count)
        x = np.zeros((n_envs, count, 3))
        x[..., 2] = self._first_budget
        return x

    def _checked(self, state: np.ndarray) -> np.ndarray:
        """``state`` as a contiguous ``(E, Ng, 3)`` float array with a plan for each of its robots."""
        if state.ndim != 3 or state.shape[-1] != 3 or state.shape[1] > len(self.counts):
            raise ValueError(f"lawnmower: state of shape {state.shape} does not fit a plan of "
                             f"{len(self.counts)} robots")
        return np.ascontiguousarray(state, dtype=float)

    def _positions(self, state: np.ndarray, positions: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(positions, state.shape[:-1] + (2,)), dtype=float)

    def advance(self, state, dt, rng, coupling=None, positions=None):
        if positions is None:
            raise ValueError("lawnmower needs the robots' positions")
        x = self._checked(state)
        return pk.advance_batch(self.kind, self.params, x, float(dt), _NO_DRAWS, _NO_DRAWS,
                                self._positions(x, positions), self.plans, self.counts)

    def raw_heading(self, state, positions=None):
        if positions is None:
            return np.zeros(state.shape[:-1])
        x = self._checked(state)
        return pk.raw_heading_batch(self.kind, x, self._positions(x, positions), self.plans)


_BASELINES: Mapping[str, type[Controller]] = {"random_walk": RandomWalk, "billiard": Billiard, "levy": Levy,
                                              "lawnmower": Lawnmower}


#: The patrol planners (:mod:`swarmsearch.team.patrol`), built with the points of interest.
_PATROL = ("cyclic", "chaotic_tour")


def planner_names() -> list[str]:
    """Every name a robot group may use: the oscillators, the baselines and the patrol planners."""
    return sorted(set(osc.names()) | set(_BASELINES) | set(_PATROL))


def make_controller(group: RobotGroupSpec, tableau: integrate.Tableau, coupling_system=None, *,
                    arena=None, points: np.ndarray | None = None) -> Controller:
    """The controller of a robot group.

    Args:
        group: the group's specification.
        tableau: integrator tableau for oscillators.
        coupling_system: an already built coupled network for this group (hyperchaos), else ``None``.
        arena: the :class:`~swarmsearch.world.arena.Arena`, needed by planners that plan over the free space
            (``lawnmower``, ``cyclic``, ``chaotic_tour``).
        points: ``(P, 2)`` the points of interest of ``[patrol]``, needed by the patrol planners
            (``cyclic``, ``chaotic_tour``: :mod:`swarmsearch.team.patrol`).

    Raises:
        ScenarioError: bad planner parameters, or a planner without the arena or points it needs.
    """
    name = group.oscillator
    if name in _PATROL:
        if arena is None or points is None:
            raise ScenarioError(f"robots.oscillator: {name} needs the arena and the patrol points "
                                "(make_controller(..., arena=..., points=...))")
        from .patrol import ChaoticTour, Cyclic

        try:
            return {"cyclic": Cyclic, "chaotic_tour": ChaoticTour}[name](arena, points, group.speed,
                                                                         **dict(group.planner_params))
        except TypeError as exc:
            raise ScenarioError(f"robots.planner_params: {exc}") from None
    if name == "lawnmower":
        if arena is None:
            raise ScenarioError("robots.oscillator: lawnmower needs the arena (make_controller(..., arena=...))")
        try:
            return Lawnmower(arena, group.sensor_radius, group.speed, **dict(group.planner_params))
        except TypeError as exc:
            raise ScenarioError(f"robots.planner_params: {exc}") from None
    if name in _BASELINES:
        try:
            return _BASELINES[name](**dict(group.planner_params))
        except TypeError as exc:
            raise ScenarioError(f"robots.planner_params: {exc}") from None
    system = coupling_system if coupling_system is not None else osc.make(name, **dict(group.params))
    own_network = name == "hyperchaos" and group.cells > 1  # the paper's robot: the whole network per robot
    cell_dim = system.dim if own_network or name != "hyperchaos" else 3
    cell_proto = system
    hmap = HeadingMap.for_system(cell_proto, group.heading.mode, group.heading.index, group.heading.indices,
                                 cell_dim=cell_dim)
    state = None if group.state is None else np.asarray(group.state, dtype=float)
    if own_network and state is not None and state.size == 3:
        # one cell's start for every cell, cell j offset by 1e-3 j (identical cells would stay synchronised)
        state = (state[None, :] + 1e-3 * np.arange(group.cells)[:, None]).reshape(-1)
    return OscillatorController(system, hmap, tableau, group.heading.time_scale, state, group.state_jitter,
                                cell_dim=cell_dim)
