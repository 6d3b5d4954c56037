"""The budgets of a scenario: what it will cost (grid cells, robots x cells for maps, sensor
footprints, coupled cells, the run's recording) estimated before anything is built, against the
documented :data:`LIMITS` (``docs/scenario-format.md``, "Limits"; each overridable by
``SWARMSEARCH_MAX_<NAME>``). :func:`check_budget` reports through ``bad(field, message)`` like the
other checks (:mod:`swarmsearch.config.checks`); :func:`check_run` raises for a run's ``--envs``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import SwarmsearchError
from ..limits import CEILINGS, LIMITS, limit
from ..schema.spec import CELL_SYSTEMS, Scenario

__all__ = ["CEILINGS", "DISK_EDGES", "LIMITS", "check_budget", "check_run", "estimate_bytes", "limit", "scenario_extent"]

#: ``bad(field, message)``: records one problem.
Report = Callable[[str, str], None]


#: Sides of the polygon a disk (arena.circles, a VDP obstacle) becomes (shapely's buffer, 16 per quadrant).
DISK_EDGES = 64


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
    for i, t in enumerate(sc.targets):
        for k, p in enumerate(t.motion.waypoints if t.motion is not None else ()):
            yield f"targets[{i}].motion.waypoints[{k}]", p
    if sc.patrol is not None and not isinstance(sc.patrol.points, str):
        for k, p in enumerate(sc.patrol.points):
            yield f"patrol.points[{k}]", p


def estimate_bytes(sc: Scenario) -> dict[str, float]:
    """Estimated bytes of one env of ``sc``: ``grid`` (visits, coverage, masks: 24 B a cell), ``maps``
    (a coverage map per robot when maps are shared: 1 B a cell), ``footprints`` (the sensor disks'
    cell offsets, 16 B each), ``coupling`` (an ``N x N`` table, 8 B), ``recording`` (a bench run's
    per-step coverage and coarse cells, ``(steps + 1) x (N + 1) x 8`` B)."""
    x0, y0, x1, y1 = scenario_extent(sc)
    cells = max(1.0, (x1 - x0) / sc.sim.cell_size) * max(1.0, (y1 - y0) / sc.sim.cell_size)
    n = float(sum(g.count for g in sc.robots))
    share = bool(getattr(sc.comms, "share_coverage", False)) if hasattr(sc, "comms") else False
    foot = sum(g.count * np.pi * _square(g.sensor_radius / sc.sim.cell_size + 1.0) for g in sc.robots)
    steps = sc.sim.duration / sc.sim.dt
    facts = max(1.0, float(len(sc.targets) + len(sc.vdp_obstacles)))
    queue = (float(sc.comms.latency) + 2.0) * n * facts if sc.comms.range > 0 else 0.0
    return {"grid": 24.0 * cells, "maps": n * cells if share else 0.0, "footprints": 16.0 * foot,
            "coupling": 8.0 * n * n, "comms": queue, "recording": 8.0 * (steps + 1.0) * (n + 1.0)}


def _square(x: float) -> float:
    """``x * x`` (``inf`` past the float range, where ``x ** 2`` raises OverflowError)."""
    return float(x) * float(x)


def scenario_extent(sc: Scenario) -> tuple[float, float, float, float]:
    a = sc.arena
    pts = np.asarray(a.extent if a.unbounded else a.boundary, dtype=float)
    return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_budget(sc: Scenario, bad: Report) -> None:
    """Refuse a scenario whose size is over :data:`LIMITS`, before anything is built: every message
    names the field, the estimate and the limit's environment variable. The memory limit is checked
    on what one env allocates (not a recording: :func:`check_run` checks that for ``run`` and
    ``bench``, which record)."""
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
    for i, t in enumerate(sc.targets):
        if t.motion is not None and len(t.motion.waypoints) > limit("waypoints"):
            bad(f"targets[{i}].motion.waypoints", f"{len(t.motion.waypoints)} waypoints, over the limit of "
                                                  f"{limit('waypoints'):g} (SWARMSEARCH_MAX_WAYPOINTS)")
    if sc.patrol is not None:
        n_points = None
        if isinstance(sc.patrol.points, str):
            x0, y0, x1, y1 = scenario_extent(sc)
            n_points = max(1.0, (x1 - x0) / sim.cell_size) * max(1.0, (y1 - y0) / sim.cell_size)
        else:
            n_points = len(sc.patrol.points)
        if n_points > limit("patrol_points"):
            bad("patrol.points", f"{n_points:.3g} points of interest, over the limit of {limit('patrol_points'):g} "
                                 "(SWARMSEARCH_MAX_PATROL_POINTS)")
    n = sum(g.count for g in sc.robots)
    if n > limit("robots"):
        bad("robots.count", f"{n} robots, over the limit of {limit('robots'):g} (SWARMSEARCH_MAX_ROBOTS)")
        return  # the estimates below scale with n
    if sc.comms.latency > limit("latency"):
        bad("comms.latency", f"{sc.comms.latency} steps, over the limit of {limit('latency'):g} "
                             "(SWARMSEARCH_MAX_LATENCY)")
    x0, y0, x1, y1 = scenario_extent(sc)
    cells = max(1.0, (x1 - x0) / sim.cell_size) * max(1.0, (y1 - y0) / sim.cell_size)
    if cells > limit("cells"):
        bad("sim.cell_size", f"{sim.cell_size:g} m gives {cells:.3g} grid cells over the arena, over the limit "
                             f"of {limit('cells'):g} (SWARMSEARCH_MAX_CELLS)")
    for i, g in enumerate(sc.robots):
        f = f"robots[{i}]"
        foot = np.pi * _square(g.sensor_radius / sim.cell_size)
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
    del est["recording"]  # what loading, stepping and the envs allocate; run and bench check their recording
    total = sum(est.values())
    if total > limit("memory"):
        worst = max(est, key=est.get)
        field = {"grid": "sim.cell_size", "maps": "comms.share_coverage", "footprints": "robots.sensor_radius",
                 "coupling": "robots.count", "comms": "comms.latency"}[worst]
        bad(field, f"one env would need about {_gib(total)} ({worst} {_gib(est[worst])}), over the limit of "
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
    per_env = est["grid"] + est["maps"] + est["footprints"] + est["coupling"] + est["comms"] + 512.0 * n
    total = float(n_envs) * (per_env + float(samples) * 8.0 * (3 * n + 1 + k))
    if total > limit("memory"):
        raise SwarmsearchError(f"{flag}: {n_envs} envs of {sc.name or 'the scenario'} would need about {_gib(total)}, "
                               f"over the limit of {_gib(limit('memory'))} (SWARMSEARCH_MAX_MEMORY, bytes)")
