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
3. before 2 (so that nothing big is built or integrated): the budgets (:func:`check_budget`:
   coordinates, steps, grid cells, robots x cells, sensor footprints, lawnmower rows, coupled cells,
   estimated memory against :data:`LIMITS`), the baseline planners' parameters and the bounds of
   oscillator parameters and states.

Every problem is reported through ``bad(field, message)``; nothing raises for bad input.
"""

from __future__ import annotations

import functools
from typing import Any, Callable

import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry import box

from ..errors import SwarmsearchError, did_you_mean
from ..schema.spec import BASELINE_PLANNERS, ArenaSpec, RobotGroupSpec, Scenario, TargetSpec, VdpObstacleSpec

__all__ = ["Report", "check_scenario", "check_rules", "check_partial", "check_semantics", "arena_rules",
           "group_rules", "object_rules", "CELL_SYSTEMS", "LIMITS", "limit", "check_budget", "estimate_bytes",
           "PLANNER_PARAMS", "check_run", "DISK_EDGES"]

#: ``bad(field, message)``: records one problem.
Report = Callable[[str, str], None]
#: Oscillators whose ``state`` is the state of one cell, repeated over the robots of the group.
CELL_SYSTEMS = ("hyperchaos",)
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
    """``influence >= radius``."""
    if o.influence < o.radius:
        bad(f"{key}[{i}].influence", f"must be >= radius ({o.radius:g}), got {o.influence:g}")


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


# ------------------------------------------------------------------------------ budgets

#: Documented limits of one scenario (``docs/scenario-format.md``, "Limits"). Each is overridden by the
#: environment variable ``SWARMSEARCH_MAX_<NAME>`` (upper case), e.g. ``SWARMSEARCH_MAX_MEMORY=64e9``.
LIMITS: dict[str, float] = {
    "coordinate": 1e6,      # |x|, |y| of every point [m]
    "steps": 1e8,           # duration / dt
    "robots": 10_000,       # robots in the team
    "cells": 1e8,           # coverage grid cells of the arena's bounding box
    "footprint": 1e6,       # grid cells under one sensor disk
    "coupled_cells": 32,    # cells of one coupled hyperchaos network (its Jacobian is checked for stability)
    "lawnmower_rows": 1e5,  # rows of a lawnmower sweep (extent / spacing)
    "param": 1e4,           # |oscillator parameter|, |planner parameter|
    "state": 1e4,           # |oscillator state component|
    "memory": 8e9,          # estimated bytes of one env's arrays and a run's recording
    "file_bytes": 4e6,      # size of a scenario file
    "edges": 1e5,           # wall edges of the arena (polygon sides; a circle or VDP disk is 64 of them)
    "bounces": 1e3,         # sim.max_bounces (the step's trace holds one entry per reflection)
    "vdp_mu": 100.0,        # mu of a VDP target or obstacle (its limit cycle is integrated at setup)
}

#: Sides of the polygon a disk (arena.circles, a VDP obstacle) becomes (shapely's buffer, 16 per quadrant).
DISK_EDGES = 64


def limit(name: str) -> float:
    """The limit ``name`` of :data:`LIMITS`, or the value of ``SWARMSEARCH_MAX_<NAME>``.

    Raises:
        SwarmsearchError: the environment variable is not a positive number.
    """
    import os

    var = f"SWARMSEARCH_MAX_{name.upper()}"
    text = os.environ.get(var)
    if text is None:
        return LIMITS[name]
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and np.isfinite(value)):
        raise SwarmsearchError(f"{var}: expected a positive number, got {text!r}")
    return value


def _points(sc: Scenario):
    """``(field, (x, y))`` of every point of the scenario."""
    a = sc.arena
    for key, pts in (("arena.boundary", a.boundary or ()), ("arena.extent", a.extent or ())):
        for p in pts:
            yield key, p
    for i, poly in enumerate(a.obstacles):
        for p in poly:
            yield f"arena.obstacles[{i}]", p
    for i, (cx, cy, r) in enumerate(a.circles):
        yield f"arena.circles[{i}]", (cx + r, cy + r)
    for i, g in enumerate(sc.robots):
        if isinstance(g.start, tuple):
            for k, p in enumerate(g.start):
                yield f"robots[{i}].start[{k}]", p
    for key in ("targets", "vdp_obstacles"):
        for i, o in enumerate(getattr(sc, key)):
            yield f"{key}[{i}].position", o.position


def estimate_bytes(sc: Scenario) -> dict[str, float]:
    """Estimated bytes of one env of ``sc``: ``grid`` (visits, coverage, masks: 24 B a cell), ``maps``
    (a coverage map per robot when maps are shared: 1 B a cell), ``footprints`` (the sensor disks'
    cell offsets, 16 B each), ``coupling`` (an ``N x N`` table, 8 B), ``recording`` (a bench run's
    per-step coverage and coarse cells, ``(steps + 1) x (N + 1) x 8`` B)."""
    x0, y0, x1, y1 = _extent(sc)
    cells = max(1.0, (x1 - x0) / sc.sim.cell_size) * max(1.0, (y1 - y0) / sc.sim.cell_size)
    n = float(sum(g.count for g in sc.robots))
    share = bool(getattr(sc.comms, "share_coverage", False)) if hasattr(sc, "comms") else False
    foot = sum(g.count * np.pi * (g.sensor_radius / sc.sim.cell_size + 1.0) ** 2 for g in sc.robots)
    steps = sc.sim.duration / sc.sim.dt
    return {"grid": 24.0 * cells, "maps": n * cells if share else 0.0, "footprints": 16.0 * foot,
            "coupling": 8.0 * n * n, "recording": 8.0 * (steps + 1.0) * (n + 1.0)}


def _extent(sc: Scenario) -> tuple[float, float, float, float]:
    a = sc.arena
    pts = np.asarray(a.extent if a.unbounded else a.boundary, dtype=float)
    return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_budget(sc: Scenario, bad: Report) -> None:
    """Refuse a scenario whose size is over :data:`LIMITS`, before anything is built: every message
    names the field, the estimate and the limit's environment variable."""
    lim = limit("coordinate")
    for field, p in _points(sc):
        if max(abs(p[0]), abs(p[1])) > lim:
            bad(field, f"{list(p)}: coordinates beyond +-{lim:g} m (SWARMSEARCH_MAX_COORDINATE)")
            return
    sim = sc.sim
    steps = sim.duration / sim.dt
    if steps > limit("steps"):
        bad("sim.duration", f"{sim.duration:g} s at dt = {sim.dt:g} s is {steps:.3g} steps, over the limit of "
                            f"{limit('steps'):g} (SWARMSEARCH_MAX_STEPS)")
    if sim.duration < sim.dt:
        bad("sim.duration", f"{sim.duration:g} s is shorter than one step (dt = {sim.dt:g} s)")
    if sim.max_bounces > limit("bounces"):
        bad("sim.max_bounces", f"{sim.max_bounces}, over the limit of {limit('bounces'):g} (SWARMSEARCH_MAX_BOUNCES)")
    a = sc.arena
    edges = len(a.boundary or ()) + sum(len(p) for p in a.obstacles) + DISK_EDGES * (len(a.circles) +
                                                                                    len(sc.vdp_obstacles))
    if edges > limit("edges"):
        bad("arena", f"{edges} wall edges (polygon sides, {DISK_EDGES} per disk), over the limit of "
                     f"{limit('edges'):g} (SWARMSEARCH_MAX_EDGES)")
    for key in ("targets", "vdp_obstacles"):
        for i, o in enumerate(getattr(sc, key)):
            if o.mu > limit("vdp_mu"):
                bad(f"{key}[{i}].mu", f"{o.mu:g}, over the limit of {limit('vdp_mu'):g} (SWARMSEARCH_MAX_VDP_MU; "
                                      "its limit cycle is integrated at setup with a step of 0.02 / mu)")
    n = sum(g.count for g in sc.robots)
    if n > limit("robots"):
        bad("robots.count", f"{n} robots, over the limit of {limit('robots'):g} (SWARMSEARCH_MAX_ROBOTS)")
    x0, y0, x1, y1 = _extent(sc)
    cells = max(1.0, (x1 - x0) / sim.cell_size) * max(1.0, (y1 - y0) / sim.cell_size)
    if cells > limit("cells"):
        bad("sim.cell_size", f"{sim.cell_size:g} m gives {cells:.3g} grid cells over the arena, over the limit "
                             f"of {limit('cells'):g} (SWARMSEARCH_MAX_CELLS)")
    for i, g in enumerate(sc.robots):
        f = f"robots[{i}]"
        foot = np.pi * (g.sensor_radius / sim.cell_size) ** 2
        if foot > limit("footprint"):
            bad(f"{f}.sensor_radius", f"{g.sensor_radius:g} m covers {foot:.3g} cells of {sim.cell_size:g} m, over "
                                      f"the limit of {limit('footprint'):g} (SWARMSEARCH_MAX_FOOTPRINT)")
        if g.oscillator in CELL_SYSTEMS:
            net = g.cells if g.cells > 1 else (g.count if sc.coupling.strength else 1)
            if net > limit("coupled_cells"):
                bad(f"{f}.{'cells' if g.cells > 1 else 'count'}",
                    f"a coupled {g.oscillator} network of {net} cells, over the limit of "
                    f"{limit('coupled_cells'):g} (SWARMSEARCH_MAX_COUPLED_CELLS)")
        for key, value in g.params.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) > limit("param"):
                bad(f"{f}.params.{key}", f"{value:g} is beyond +-{limit('param'):g} (SWARMSEARCH_MAX_PARAM)")
        if g.state is not None and max(abs(v) for v in g.state) > limit("state"):
            bad(f"{f}.state", f"components beyond +-{limit('state'):g} (SWARMSEARCH_MAX_STATE)")
        if g.state_jitter > limit("state"):
            bad(f"{f}.state_jitter", f"{g.state_jitter:g} is beyond {limit('state'):g} (SWARMSEARCH_MAX_STATE)")
    est = estimate_bytes(sc)
    total = sum(est.values())
    if total > limit("memory"):
        worst = max(est, key=est.get)
        field = {"grid": "sim.cell_size", "maps": "comms.share_coverage", "footprints": "robots.sensor_radius",
                 "coupling": "robots.count", "recording": "sim.duration"}[worst]
        bad(field, f"the run would need about {_gib(total)} ({worst} {_gib(est[worst])}), over the limit of "
                   f"{_gib(limit('memory'))} (SWARMSEARCH_MAX_MEMORY, bytes)")


def check_run(sc: Scenario, n_envs: int, samples: int = 0, flag: str = "--envs") -> None:
    """Refuse ``n_envs`` envs of ``sc`` (and a recording of ``samples`` samples) whose arrays would
    exceed the memory limit, before anything is built.

    The estimate is ``n_envs`` times one env's arrays (:func:`estimate_bytes` without the bench
    recording, plus 512 B of state per robot) and the trajectory: per sample and env, positions,
    headings and coverage (``3 N + 1`` floats) and the found flags of the K targets and obstacles.

    Raises:
        SwarmsearchError: naming ``flag``, the estimate and ``SWARMSEARCH_MAX_MEMORY``.
    """
    est = estimate_bytes(sc)
    n = sum(g.count for g in sc.robots)
    k = len(sc.targets) + len(sc.vdp_obstacles)
    per_env = est["grid"] + est["maps"] + est["footprints"] + est["coupling"] + 512.0 * n
    total = float(n_envs) * (per_env + float(samples) * 8.0 * (3 * n + 1 + k))
    if total > limit("memory"):
        raise SwarmsearchError(f"{flag}: {n_envs} envs of {sc.name or 'the scenario'} would need about {_gib(total)}, "
                               f"over the limit of {_gib(limit('memory'))} (SWARMSEARCH_MAX_MEMORY, bytes)")


#: The parameters of each baseline planner: ``name: (low, high, low_open)`` bounds.
PLANNER_PARAMS: dict[str, dict[str, tuple[float, float, bool]]] = {
    "random_walk": {"diffusion": (0.0, 1e4, False)},
    "billiard": {},
    "levy": {"alpha": (0.0, 10.0, True), "t_min": (0.0, 1e4, True)},
    "lawnmower": {"spacing": (0.0, 1e6, True), "patience": (0.0, 1e4, True), "slack": (0.0, 1e6, False)},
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
            lo, hi, open_low = known[key]
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value) \
                and (value > lo if open_low else value >= lo) and value <= hi
            if not ok:
                bad(f"{f}.{key}", f"{value!r}: expected a number {'>' if open_low else '>='} {lo:g} and <= {hi:g}")
        if g.oscillator == "lawnmower" and "spacing" in g.planner_params and not bad_value(g.planner_params["spacing"]):
            x0, y0, x1, y1 = _extent(sc)
            rows = max(x1 - x0, y1 - y0) / float(g.planner_params["spacing"])
            if rows > limit("lawnmower_rows"):
                bad(f"{f}.spacing", f"{g.planner_params['spacing']:g} m gives {rows:.3g} sweep rows, over the limit "
                                    f"of {limit('lawnmower_rows'):g} (SWARMSEARCH_MAX_LAWNMOWER_ROWS)")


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
