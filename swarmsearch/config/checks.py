"""The checks of a scenario that its field types cannot express.

They run on every scenario the loader builds, loaded or derived
(:func:`swarmsearch.config.scenario.derive`), after the schema
(:mod:`swarmsearch.schema.spec`) has checked every field:

1. rules that relate fields (``unbounded`` against ``boundary`` / ``extent``, ``start`` against
   ``count``, ``influence >= radius``, heading components against the mode) and polygon validity;
2. once those hold: the geometry (obstacles inside the arena, free space left, robots, targets and
   VDP obstacles in free space), the oscillators (registered names, parameters, state lengths,
   heading components), the step size against each integrator's stability limit and the coupling
   edges;
3. before 2 (so that nothing big is built or integrated): the budgets (:func:`swarmsearch.config.budget.check_budget`:
   coordinates, steps, grid cells, robots x cells, sensor footprints, lawnmower rows, coupled cells,
   estimated memory against :data:`swarmsearch.config.budget.LIMITS`), the baseline planners' parameters and the bounds of
   oscillator parameters and states.

Every problem is reported through ``bad(field, message)``; nothing raises for bad input.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Callable

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry import box

from ..errors import SwarmsearchError, did_you_mean
from .budget import check_budget, limit, scenario_extent
from ..schema.spec import (BASELINE_PLANNERS, CELL_SYSTEMS, PATROL_PLANNERS, ArenaSpec, RobotGroupSpec, Scenario,
                           TargetSpec, VdpObstacleSpec)

__all__ = ["Report", "check_scenario", "check_rules", "check_partial", "check_semantics", "arena_rules",
           "group_rules", "object_rules", "PLANNER_PARAMS"]

#: ``bad(field, message)``: records one problem.
Report = Callable[[str, str], None]
#: Parameters of a cell system that the scenario sets from ``count`` and ``[coupling]``.
_CELL_RESERVED = ("cells", "coupling", "strength", "graph", "law", "width")


def check_scenario(sc: Scenario, bad: Report) -> None:
    """Every check of this module; the semantic ones only when the rules hold."""
    problems: list[str] = []

    def note(field: str, message: str) -> None:
        problems.append(field)
        bad(field, message)

    check_rules(sc, note)
    if not problems:
        check_semantics(sc, bad)


# ------------------------------------------------------------------------------ rules


def check_rules(sc: Scenario, bad: Report) -> None:
    """Rules relating fields, and the validity of every polygon."""
    arena_rules(sc.arena, bad)
    for i, g in enumerate(sc.robots):
        group_rules(i, g, bad)
        if g.radius != sc.robots[0].radius:
            bad(f"robots[{i}].radius", f"{g.radius:g} m differs from robots[0].radius = {sc.robots[0].radius:g} m "
                                       "(every group of a team has the same body radius)")
        if g.strategy is not None and g.strategy.dispersion > 0 and not sc.comms.range > 0:
            bad(f"robots[{i}].strategy.dispersion", "turns away from the robots in radio range: needs "
                                                   f"[comms] range > 0, got {sc.comms.range:g}")
        st = g.strategy
        if st is not None and st.sweep > 0:
            reach = st.sweep_radius + sc.sim.cell_size / math.sqrt(2.0)
            if not st.sweep_lookahead > reach:
                bad(f"robots[{i}].strategy.sweep_lookahead",
                    f"{st.sweep_lookahead:g} m must exceed sweep_radius + half a cell's diagonal ({reach:.3g} m), "
                    "else the robot's own trail counts as searched ground ahead")
    if sc.sim.collisions == "reflect" and sc.robots[0].radius <= 0:
        bad("sim.collisions", "'reflect' needs bodies: set robots.radius > 0")
    elif sc.sim.collisions == "reflect":
        for i, g in enumerate(sc.robots):
            if g.speed * sc.sim.dt > g.radius:
                bad(f"robots[{i}].speed", f"a step of speed * dt = {g.speed * sc.sim.dt:g} m is longer than the body "
                                          f"radius {g.radius:g} m: with collisions = 'reflect' bodies could pass "
                                          "through each other (lower speed or dt)")
    for key in ("targets", "vdp_obstacles"):
        for i, o in enumerate(getattr(sc, key)):
            object_rules(key, i, o, bad)
    patrol_rules(sc, bad)


def patrol_rules(sc: Scenario, bad: Report) -> None:
    """Patrol planners against ``[patrol]``, intruders against the horizon."""
    for i, g in enumerate(sc.robots):
        if g.oscillator in PATROL_PLANNERS and sc.patrol is None:
            bad(f"robots[{i}].oscillator", f"{g.oscillator} patrols the points of interest: needs a [patrol] table")
    duration = sc.sim.duration
    if sc.patrol is not None and sc.patrol.warmup >= duration:
        bad("patrol.warmup", f"{sc.patrol.warmup:g} s leaves nothing of the {duration:g} s run to measure")
    agents = 0
    for i, it in enumerate(sc.intruders):
        f = f"intruders[{i}]"
        if it.strategy != "agent" and it.dwell >= duration:
            bad(f"{f}.dwell", f"{it.dwell:g} s is not shorter than the run (sim.duration = {duration:g} s)")
        if it.strategy == "watching" and it.watch + it.dwell >= duration:
            bad(f"{f}.watch", f"watch + dwell = {it.watch + it.dwell:g} s is not shorter than the run "
                              f"(sim.duration = {duration:g} s)")
        agents += it.strategy == "agent"
    if agents > 1:
        bad("intruders", f"{agents} entries with strategy = 'agent': give one, with its count")


def check_partial(data: Any, bad: Report) -> None:
    """The rules of every table of a raw scenario whose own fields are valid.

    Used when other tables have type errors, so that a file reports every problem at once.
    """
    from ..schema.problems import validate
    from ..schema.spec import ArenaSpec, RobotGroupSpec, TargetSpec, VdpObstacleSpec

    if not isinstance(data, dict):
        return
    arena, problems = validate(ArenaSpec, data.get("arena", {}), "")
    if arena is not None:
        arena_rules(arena, bad)
    for key, fn, cls in (("robots", None, RobotGroupSpec), ("targets", object_rules, TargetSpec),
                         ("vdp_obstacles", object_rules, VdpObstacleSpec)):
        items = data.get(key)
        if not isinstance(items, list):
            continue
        for i, raw in enumerate(items):
            value, problems = validate(cls, raw, "")
            if value is None:
                continue
            if fn is None:
                group_rules(i, value, bad)
            else:
                fn(key, i, value, bad)


def arena_rules(a: ArenaSpec, bad: Report) -> None:
    """``unbounded`` against ``boundary`` / ``extent``, the extent's order, polygons, circle radii."""
    if a.unbounded:
        if a.boundary is not None:
            bad("arena.boundary", "not allowed when unbounded = true (use extent for the plot window)")
        if a.extent is None:
            bad("arena.extent", "required when unbounded = true: [[xmin, ymin], [xmax, ymax]]")
        else:
            lo, hi = a.extent
            if not (lo[0] < hi[0] and lo[1] < hi[1]):
                bad("arena.extent", f"needs xmin < xmax and ymin < ymax, got {list(lo)}, {list(hi)}")
    else:
        if a.extent is not None:
            bad("arena.extent", "only used when unbounded = true (a bounded arena is framed by its boundary)")
        if a.boundary is None:
            bad("arena.boundary", "required (a list of [x, y] points) unless unbounded = true")
        else:
            _polygon(a.boundary, "arena.boundary", bad)
    for i, p in enumerate(a.obstacles):
        _polygon(p, f"arena.obstacles[{i}]", bad)
    for i, (_, _, r) in enumerate(a.circles):
        if not r > 0:
            bad(f"arena.circles[{i}]", f"radius must be > 0, got {r!r}")


def group_rules(i: int, g: RobotGroupSpec, bad: Report) -> None:
    """``start`` against ``count``; heading components against the mode."""
    f, h = f"robots[{i}]", g.heading
    if isinstance(g.start, tuple) and len(g.start) != g.count:
        bad(f"{f}.start", f"has {len(g.start)} points but count = {g.count}")
    if g.drive is not None and (g.drive.wheel_base is None) != (g.drive.max_wheel_speed is None):
        bad(f"{f}.drive", "wheel_base and max_wheel_speed go together (give both or neither)")
    if h.index is not None and h.mode != "state":
        bad(f"{f}.heading.index", f"only used in mode 'state' (mode {h.mode!r} uses indices)")
    if h.indices is not None and h.mode == "state":
        bad(f"{f}.heading.indices", "only used in modes 'phase' and 'velocity' (mode 'state' uses index)")


def object_rules(key: str, i: int, o: TargetSpec | VdpObstacleSpec, bad: Report) -> None:
    """``influence >= radius``; a target's motion: a speed unless static, waypoints for a transit only."""
    if o.influence < o.radius:
        bad(f"{key}[{i}].influence", f"must be >= radius ({o.radius:g}), got {o.influence:g}")
    m = getattr(o, "motion", None)
    if m is None:
        return
    f = f"{key}[{i}].motion"
    if m.kind != "static" and not m.speed > 0:
        bad(f"{f}.speed", f"a {m.kind} target needs speed > 0, got {m.speed:g}")
    if m.kind == "static" and m.speed > 0:
        bad(f"{f}.speed", "a static target does not move (give a kind, or leave speed out)")
    if m.kind == "transit" and not m.waypoints:
        bad(f"{f}.waypoints", "a transit target needs at least one waypoint")
    if m.kind != "transit" and m.waypoints:
        bad(f"{f}.waypoints", f"only used with kind = 'transit', got kind = {m.kind!r}")


def _polygon(points: tuple, field: str, bad: Report) -> None:
    poly = ShapelyPolygon(points)
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        what = "self-intersecting polygon" if "Self-intersection" in reason else "invalid polygon"
        bad(field, f"{what} ({reason})")
    elif poly.area <= 0.0:
        bad(field, "polygon has zero area")


# ------------------------------------------------------------------------------ semantics


def check_semantics(sc: Scenario, bad: Report) -> None:
    """Budgets, geometry, oscillators, step size and coupling (the rules must hold); nothing is built
    or integrated when a budget is exceeded."""
    over: list[str] = []

    def note(field: str, message: str) -> None:
        over.append(field)
        bad(field, message)

    check_budget(sc, note)
    _check_planner_params(sc, note)
    if over:
        return
    _check_geometry(sc, bad)
    _check_oscillators(sc, bad)
    _check_coupling(sc, bad)


#: The parameters of each baseline planner: ``name: (low, high, low_open)`` bounds of a number, or
#: ``None`` for a name (``chaotic_tour``'s ``source``: an oscillator of ``oscillators.names()``);
#: ``component`` is a whole number.
PLANNER_PARAMS: dict[str, dict[str, tuple[float, float, bool] | None]] = {
    "random_walk": {"diffusion": (0.0, 1e4, False)},
    "billiard": {},
    "levy": {"alpha": (0.0, 10.0, True), "t_min": (0.0, 1e4, True)},
    "lawnmower": {"spacing": (0.0, 1e6, True), "patience": (0.0, 1e4, True), "slack": (0.0, 1e6, False)},
    "cyclic": {"patience": (0.0, 1e4, True), "slack": (0.0, 1e6, False)},
    "chaotic_tour": {"source": None, "component": (0.0, 63.0, False), "time_scale": (0.0, 1e3, True),
                     "jitter": (0.0, 1e3, False), "patience": (0.0, 1e4, True), "slack": (0.0, 1e6, False),
                     "candidates": (0.0, 1e5, False)},
}


def _check_planner_params(sc: Scenario, bad: Report) -> None:
    """Unknown keys and values out of range of the baseline planners' ``planner_params``; other
    oscillators take none."""
    for i, g in enumerate(sc.robots):
        f = f"robots[{i}].planner_params"
        known = PLANNER_PARAMS.get(g.oscillator)
        if known is None:
            if g.planner_params:
                bad(f, f"{g.oscillator} takes no planner parameters (its knobs are params and heading)")
            continue
        for key, value in g.planner_params.items():
            if key not in known:
                names = ", ".join(known) or "none"
                bad(f"{f}.{key}", f"unknown parameter of {g.oscillator}{did_you_mean(key, known)} (it takes: {names})")
                continue
            if known[key] is None:
                from ..dynamics import oscillators as osc

                names = list(osc.names())
                if not isinstance(value, str) or value not in names:
                    bad(f"{f}.{key}", f"unknown oscillator {value!r}{did_you_mean(str(value), names)} "
                                      f"(one of {', '.join(names)})")
                continue
            lo, hi, open_low = known[key]
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value) \
                and (value > lo if open_low else value >= lo) and value <= hi
            if not ok:
                bad(f"{f}.{key}", f"{value!r}: expected a number {'>' if open_low else '>='} {lo:g} and <= {hi:g}")
            elif key in ("component", "candidates") and not float(value).is_integer():
                bad(f"{f}.{key}", f"{value!r}: expected a whole number")
        if g.oscillator == "chaotic_tour":
            _check_tour_source(g, f, bad)
            k = g.planner_params.get("candidates", 0)
            if sc.patrol is not None and not isinstance(sc.patrol.points, str) and isinstance(k, (int, float)) \
                    and not isinstance(k, bool) and np.isfinite(k) and k > len(sc.patrol.points) - 1:
                bad(f"{f}.candidates", f"{k!r}: more than the {len(sc.patrol.points) - 1} points other than the "
                                       "current one (0: all of them)")
        if g.oscillator == "lawnmower" and "spacing" in g.planner_params and not bad_value(g.planner_params["spacing"]):
            x0, y0, x1, y1 = scenario_extent(sc)
            rows = max(x1 - x0, y1 - y0) / float(g.planner_params["spacing"])
            if rows > limit("lawnmower_rows"):
                bad(f"{f}.spacing", f"{g.planner_params['spacing']:g} m gives {rows:.3g} sweep rows, over the limit "
                                    f"of {limit('lawnmower_rows'):g} (SWARMSEARCH_MAX_LAWNMOWER_ROWS)")


def _check_tour_source(g: RobotGroupSpec, f: str, bad: Report) -> None:
    """``chaotic_tour``'s ``component`` exists in its ``source``."""
    from ..dynamics import oscillators as osc

    source = g.planner_params.get("source", "lorenz")
    comp = g.planner_params.get("component", 0)
    number = isinstance(comp, (int, float)) and not isinstance(comp, bool) and np.isfinite(comp)
    if not isinstance(source, str) or source not in osc.names() or not number or not float(comp).is_integer():
        return
    dim = osc.make(source).dim
    if int(comp) >= dim:
        bad(f"{f}.component", f"{comp!r}: {source} has {dim} components (0..{dim - 1})")


def bad_value(v: Any) -> bool:
    return not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0)


def _check_geometry(sc: Scenario, bad: Report) -> None:
    from ..world.arena import free_space

    arena, sim = sc.arena, sc.sim
    outer = (box(*arena.extent[0], *arena.extent[1]) if arena.unbounded
             else ShapelyPolygon(arena.boundary))
    bounded = not arena.unbounded
    obstacles = [ShapelyPolygon(p) for p in arena.obstacles]
    circles = [ShapelyPoint(cx, cy).buffer(r) for cx, cy, r in arena.circles]
    vdp = sc.vdp_obstacles
    disks = [ShapelyPoint(*o.position).buffer(o.radius) for o in vdp]
    if bounded:
        for i, o in enumerate(obstacles):
            if not o.within(outer):
                bad(f"arena.obstacles[{i}]", "not inside arena.boundary")
        for i, o in enumerate(circles):
            if not o.within(outer):
                bad(f"arena.circles[{i}]", "disk not inside arena.boundary")
    free = free_space(arena, tuple((*o.position, o.radius) for o in vdp))
    if free.is_empty or free.area <= 0.0:
        bad("arena", "the obstacles leave no free space")
        return
    x0, y0, x1, y1 = outer.bounds
    if sim.cell_size > min(x1 - x0, y1 - y0):
        bad("sim.cell_size", f"{sim.cell_size:g} m is larger than the arena "
                             f"({x1 - x0:g} m x {y1 - y0:g} m)")

    def where(p: tuple[float, float], *, with_disks: bool) -> str | None:
        pt = ShapelyPoint(p)
        if bounded and not outer.contains(pt):
            return "outside the arena"
        for name, geoms in (("arena.obstacles", obstacles), ("arena.circles", circles),
                            ("vdp_obstacles", disks if with_disks else [])):
            for i, g in enumerate(geoms):
                if g.intersects(pt):
                    return f"inside {name}[{i}]"
        return None

    body = float(sc.robots[0].radius)
    centres = None
    if body > 0:
        from ..world.arena import centre_space

        centres = centre_space(arena, tuple((*o.position, o.radius) for o in vdp), body)[0]
        if centres.is_empty or centres.area <= 0.0:
            bad("robots[0].radius", f"a body of radius {body:g} m does not fit in the arena")
            centres = None
    for i, g in enumerate(sc.robots):
        if isinstance(g.start, tuple):
            for k, p in enumerate(g.start):
                problem = where(p, with_disks=True)
                if problem is None and bounded and not free.contains(ShapelyPoint(p)):
                    problem = "not in the free space"
                if problem is None and centres is not None and not centres.intersects(ShapelyPoint(p)):
                    problem = f"closer than the body radius {body:g} m to a wall or obstacle"
                if problem:
                    bad(f"robots[{i}].start[{k}]", f"start point {list(p)} is {problem}")
    for i, t in enumerate(sc.targets):
        problem = where(t.position, with_disks=True)
        if problem:
            bad(f"targets[{i}].position", f"{list(t.position)} is {problem}")
    for i, o in enumerate(vdp):
        problem = where(o.position, with_disks=False)
        if problem:
            bad(f"vdp_obstacles[{i}].position", f"{list(o.position)} is {problem}")
    moving = centres if centres is not None else (free if bounded else None)
    for i, t in enumerate(sc.targets):
        m = t.motion
        if m is None or m.kind == "static" or moving is None:
            continue
        f = f"targets[{i}]"
        if where(t.position, with_disks=True) is None and not moving.intersects(ShapelyPoint(t.position)):
            bad(f"{f}.position", f"{list(t.position)}: a moving target starts in the robots' free space "
                                 "(farther than the body radius from walls and obstacles)")
        loop = (t.position, *m.waypoints, t.position)
        for k, p in enumerate(m.waypoints):
            if not moving.intersects(ShapelyPoint(p)):
                bad(f"{f}.motion.waypoints[{k}]", f"{list(p)} is not in the robots' free space")
        for k in range(len(loop) - 1):
            leg = LineString([loop[k], loop[k + 1]])
            if m.waypoints and leg.length > 0 and not moving.buffer(1e-9).contains(leg):
                bad(f"{f}.motion.waypoints", f"the leg {list(loop[k])} -> {list(loop[k + 1])} crosses a wall or "
                                             "obstacle (add a waypoint around it)")
                break
    if sc.patrol is not None and not isinstance(sc.patrol.points, str):
        for k, p in enumerate(sc.patrol.points):
            problem = where(p, with_disks=True)
            if problem:
                bad(f"patrol.points[{k}]", f"{list(p)} is {problem}")


def _check_oscillators(sc: Scenario, bad: Report) -> None:
    from ..dynamics import oscillators as osc
    from ..dynamics.integrate import get_tableau

    sim, coupling = sc.sim, sc.coupling
    try:
        get_tableau(sim.integrator)
        tableau_ok = True
    except SwarmsearchError as e:
        bad("sim.integrator", str(e))
        tableau_ok = False
    known = list(osc.names())
    for i, g in enumerate(sc.robots):
        f = f"robots[{i}]"
        if g.oscillator in BASELINE_PLANNERS:
            for key in ("params", "state"):
                if getattr(g, key):
                    bad(f"{f}.{key}", f"not used by the baseline planner {g.oscillator!r} (use planner_params)")
            continue
        if g.oscillator not in known:
            hint = did_you_mean(g.oscillator, [*known, *BASELINE_PLANNERS])
            bad(f"{f}.oscillator", f"unknown oscillator {g.oscillator!r}{hint}")
            continue
        params = dict(g.params)
        cells = g.oscillator in CELL_SYSTEMS
        n_cells = g.cells if cells and g.cells > 1 else g.count
        if g.cells > 1 and not cells:
            bad(f"{f}.cells", f"{g.cells}: only {', '.join(CELL_SYSTEMS)} robots carry several cells")
            continue
        if cells and g.cells > 1 and coupling.graph == "comms":
            bad("coupling.graph", f"comms couples robots; robots[{i}] carries its own {g.cells}-cell network "
                                  "(cells > 1): use path, ring, complete or edges between its cells")
            continue
        if cells:
            taken = [k for k in _CELL_RESERVED if k in params]
            if taken:
                bad(f"{f}.params", f"{', '.join(taken)}: set by count and the [coupling] table")
                continue
            graph = coupling.graph
            params.update(cells=n_cells, coupling=coupling.component, strength=coupling.strength,
                          law=coupling.law, width=coupling.width, graph="complete" if graph == "comms" else
                          (graph if isinstance(graph, str) or _edges_fit(graph, n_cells) else "path"))
        try:
            system = osc.make(g.oscillator, **params)
        except (SwarmsearchError, TypeError, ValueError) as e:
            bad(f"{f}.params", str(e))
            continue
        dim = system.dim // n_cells if cells else system.dim
        what = f"one {g.oscillator} cell" if cells else f"the {g.oscillator} state"
        heading_dim = system.dim if cells and g.cells > 1 else dim
        x0 = None
        if g.state is not None:
            if len(g.state) != dim:
                bad(f"{f}.state", f"has {len(g.state)} numbers, expected {dim} ({what})")
                continue
            x0 = np.tile(np.asarray(g.state, dtype=float), n_cells if cells else 1)
        h = g.heading
        comps = [("index", h.index)] if h.index is not None else []
        comps += [(f"indices[{k}]", j) for k, j in enumerate(h.indices or ())]
        if heading_dim != dim:
            what = f"the robot's {g.cells}-cell {g.oscillator} network"
        for name, j in comps:
            if j >= heading_dim:
                bad(f"{f}.heading.{name}", f"component {j} does not exist: {what} has {heading_dim} "
                                           f"components (0..{heading_dim - 1})")
        if tableau_ok:
            _check_step(bad, f, system, sim, h.time_scale, x0)


def _check_repulsion(sc: Scenario, bad: Report) -> None:
    """A repulsive coupling must stay weak enough to keep the cells on their attractor
    (:data:`~swarmsearch.dynamics.oscillators.coupled.MAX_REPULSION`; the live graph counts as complete)."""
    from ..dynamics.oscillators.coupled import MAX_REPULSION, graph_edges, repulsion_bound

    c = sc.coupling
    for g in sc.robots:
        if g.oscillator not in CELL_SYSTEMS:
            continue
        n = g.cells if g.cells > 1 else g.count
        graph = "complete" if c.graph == "comms" else (c.graph if isinstance(c.graph, str) else
                                                       [tuple(e) for e in c.graph if max(e) < n])
        edges = graph_edges(graph, n)
        degree = int(np.bincount(edges.ravel(), minlength=n).max()) if len(edges) else 0
        bound = repulsion_bound(c.strength, c.width, degree)
        if bound > MAX_REPULSION:
            bad("coupling.strength", f"{c.strength:g} with width {c.width:g} on a graph of degree {degree} bounds the "
                                     f"repulsive term by {bound:.3g} > {MAX_REPULSION:g}: it would push the cells off "
                                     f"their attractor (lower strength or width)")
            return


def _edges_fit(edges: tuple[tuple[int, int], ...], n: int) -> bool:
    return all(i < n and j < n for i, j in edges)


def _check_step(bad: Report, f: str, system: Any, sim: Any, time_scale: float, x0: np.ndarray | None) -> None:
    from ..dynamics.integrate import get_tableau

    step = sim.dt * time_scale
    try:  # the Jacobian at the start bounds the limit from above: a cheap verdict before any integration
        x = np.asarray(system.initial if x0 is None else x0, dtype=float)
        with np.errstate(all="ignore"):
            rho0 = float(np.max(np.abs(np.linalg.eigvals(system.jacobian(x)))))
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        rho0 = float("inf")
    if not np.isfinite(rho0):
        bad(f"{f}.state", f"{system.name}: the Jacobian at the start is not finite (parameters or state too large)")
        return
    upper = get_tableau(sim.integrator).real_stability_limit / max(rho0, 1e-6)
    if step > upper:
        scaled = f" (x heading.time_scale {time_scale:g} = {step:g})" if time_scale != 1.0 else ""
        bad("sim.dt", f"{sim.dt:g} s{scaled} is too large for {f}: {system.name} with "
                      f"{sim.integrator} stays stable only below about {upper:.3g}")
        return
    if rho0 > 2e3:  # the reference run of the stability estimate would take over 8e5 steps
        bad(f"{f}.params", f"{system.name} is too stiff to check (Jacobian spectral radius {rho0:.3g} /s at the "
                           "start); lower its parameters or state")
        return
    key = (system, sim.integrator, None if x0 is None else tuple(x0.tolist()))
    try:
        hash(key)
        compute = _stable_dt
    except TypeError:
        compute = _stable_dt.__wrapped__
    try:
        limit = compute(*key)
    except SwarmsearchError as e:
        bad(f"{f}.state", str(e))
        return
    step = sim.dt * time_scale
    if step > limit:
        scaled = f" (x heading.time_scale {time_scale:g} = {step:g})" if time_scale != 1.0 else ""
        bad("sim.dt", f"{sim.dt:g} s{scaled} is too large for {f}: {system.name} with "
                      f"{sim.integrator} stays stable only below about {limit:.3g}")


@functools.lru_cache(maxsize=256)
def _stable_dt(system: Any, integrator: str, x0: tuple[float, ...] | None) -> float:
    from ..dynamics.integrate import get_tableau, max_stable_dt

    return float(max_stable_dt(system, get_tableau(integrator), x0=None if x0 is None else np.asarray(x0)))


def _check_coupling(sc: Scenario, bad: Report) -> None:
    graph = sc.coupling.graph
    if sc.coupling.law == "repulsive":
        _check_repulsion(sc, bad)
    if isinstance(graph, str):
        return
    for g in sc.robots:
        if g.oscillator in CELL_SYSTEMS:
            n, what = (g.cells, "cell") if g.cells > 1 else (g.count, "robot")
            for k, (i, j) in enumerate(graph):
                if max(i, j) >= n:
                    bad(f"coupling.graph[{k}]", f"edge [{i}, {j}] names a {what} outside the "
                                                f"{n}-{what} {g.oscillator} " + ("network" if g.cells > 1 else "group")
                                                + f" (0..{n - 1})")
