"""Typed field readers and the per-table builders of a scenario.

A :class:`Checker` walks a raw TOML dict, converts every field to the type the
frozen specs in :mod:`swarmsearch.schema.spec` expect and records every problem as one
line ``"<file>: <field>: <problem>"``. It never raises for bad input; the caller
turns the collected problems into one :class:`~swarmsearch.errors.ScenarioError`.

The cross-table checks (geometry, oscillators, step size) run afterwards, in
:mod:`swarmsearch.config.scenario`.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import shapely
from shapely.geometry import Polygon as ShapelyPolygon

from ..errors import did_you_mean
from ..schema.spec import (
    ArenaSpec,
    CommsSpec,
    CouplingSpec,
    HeadingSpec,
    RobotGroupSpec,
    SearchSpec,
    SimSpec,
    TargetSpec,
    VdpObstacleSpec,
)

__all__ = ["KEYS", "Checker", "build_tables"]

#: Accepted keys of every table; anything else is an error.
KEYS: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "arena", "sim", "robots", "targets", "vdp_obstacles",
         "search", "comms", "coupling"),
    "arena": ("boundary", "obstacles", "circles", "unbounded", "extent"),
    "sim": ("dt", "duration", "cell_size", "integrator", "max_bounces"),
    "robots": ("count", "oscillator", "params", "state", "state_jitter", "heading", "speed",
               "sensor_radius", "start", "planner_params", "coverage_bias", "bias_lookahead", "bias_angle"),
    "heading": ("mode", "index", "indices", "gain", "offset", "time_scale"),
    "targets": ("position", "radius", "influence", "hidden", "field", "mu", "blend"),
    "vdp_obstacles": ("position", "radius", "influence", "hidden", "field", "mu", "blend"),
    "search": ("radius", "dwell", "on_found"),
    "comms": ("range", "latency", "drop", "share_coverage"),
    "coupling": ("graph", "component", "strength"),
}

HEADING_MODES = ("state", "phase", "velocity")
FIELDS = ("vdp", "none")
ON_FOUND = ("stay", "dwell", "release")
BLENDS = ("rising", "edge", "force", "printed")
GRAPHS = ("path", "ring", "complete", "comms")
COMPONENTS = ("x", "y")


def type_name(value: Any) -> str:
    """TOML-flavoured name of a Python value's type (for messages)."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple)):
        return "array"
    if isinstance(value, Mapping):
        return "table"
    return type(value).__name__


def join(prefix: str, key: str | int) -> str:
    """Field path: ``join("robots[0]", "count") == "robots[0].count"``."""
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else key


class Checker:
    """Collects problems while converting raw values.

    Args:
        file: how the source is named in messages.
    """

    def __init__(self, file: str):
        self.file = file
        self.problems: list[str] = []

    def bad(self, field: str, message: str) -> None:
        """Record one problem."""
        self.problems.append(f"{self.file}: {field or '<top>'}: {message}")

    # -- containers ---------------------------------------------------------------------------

    def table(self, value: Any, field: str, kind: str) -> dict | None:
        """A table whose keys are checked against ``KEYS[kind]``; ``None`` if not a table."""
        if not isinstance(value, Mapping):
            self.bad(field, f"expected a table, got {type_name(value)}")
            return None
        allowed = KEYS[kind]
        for key in value:
            if key not in allowed:
                hint = did_you_mean(key, allowed)
                self.bad(join(field, str(key)), f"unknown key {key!r}{hint}")
        return dict(value)

    def tables(self, value: Any, field: str, kind: str) -> list[dict | None]:
        """An array of tables (``[[robots]]``)."""
        if not isinstance(value, (list, tuple)):
            self.bad(field, f"expected an array of tables, got {type_name(value)}")
            return []
        return [self.table(v, join(field, i), kind) for i, v in enumerate(value)]

    # -- scalars ------------------------------------------------------------------------------

    def number(self, value: Any, field: str, *, gt: float | None = None, ge: float | None = None,
               lt: float | None = None, integer: bool = False) -> Any:
        """A finite number (int accepted for float; bool never), or ``None`` if bad."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            want = "an integer" if integer else "a number"
            self.bad(field, f"expected {want}, got {type_name(value)} {value!r}")
            return None
        if integer and not isinstance(value, int):
            self.bad(field, f"expected an integer, got float {value!r}")
            return None
        if not math.isfinite(value):
            self.bad(field, f"must be finite, got {value!r}")
            return None
        if gt is not None and not value > gt:
            self.bad(field, f"must be > {gt:g}, got {value!r}")
            return None
        if ge is not None and not value >= ge:
            self.bad(field, f"must be >= {ge:g}, got {value!r}")
            return None
        if lt is not None and not value < lt:
            self.bad(field, f"must be < {lt:g}, got {value!r}")
            return None
        return value if integer else float(value)

    def get_number(self, tbl: dict, key: str, prefix: str, default: Any, **kw: Any) -> Any:
        """``tbl[key]`` checked by :meth:`number`, ``default`` when absent or bad."""
        if key not in tbl:
            return default
        v = self.number(tbl[key], join(prefix, key), **kw)
        return default if v is None else v

    def get_bool(self, tbl: dict, key: str, prefix: str, default: bool) -> bool:
        """A boolean field."""
        if key not in tbl:
            return default
        if not isinstance(tbl[key], bool):
            self.bad(join(prefix, key), f"expected a boolean, got {type_name(tbl[key])} {tbl[key]!r}")
            return default
        return tbl[key]

    def get_str(self, tbl: dict, key: str, prefix: str, default: str,
                choices: Iterable[str] | None = None) -> str:
        """A string field, optionally one of ``choices``."""
        if key not in tbl:
            return default
        v = tbl[key]
        if not isinstance(v, str):
            self.bad(join(prefix, key), f"expected a string, got {type_name(v)} {v!r}")
            return default
        if choices is not None and v not in choices:
            opts = ", ".join(repr(c) for c in choices)
            self.bad(join(prefix, key), f"unknown value {v!r}{did_you_mean(v, choices)}; choose one of {opts}")
            return default
        return v

    # -- geometry -----------------------------------------------------------------------------

    def numbers(self, value: Any, field: str, length: int | None = None) -> tuple[float, ...] | None:
        """An array of finite numbers (of ``length`` if given)."""
        if not isinstance(value, (list, tuple)):
            self.bad(field, f"expected an array of numbers, got {type_name(value)} {value!r}")
            return None
        if length is not None and len(value) != length:
            self.bad(field, f"expected {length} numbers, got {len(value)}")
            return None
        out = [self.number(v, join(field, i)) for i, v in enumerate(value)]
        return None if any(v is None for v in out) else tuple(out)

    def point(self, value: Any, field: str) -> tuple[float, float] | None:
        """``[x, y]``."""
        return self.numbers(value, field, 2)

    def polygon(self, value: Any, field: str) -> tuple[tuple[float, float], ...] | None:
        """At least 3 ``[x, y]`` points forming a valid (simple, non-degenerate) polygon."""
        if not isinstance(value, (list, tuple)):
            self.bad(field, f"expected an array of [x, y] points, got {type_name(value)}")
            return None
        if len(value) < 3:
            self.bad(field, f"a polygon needs at least 3 points, got {len(value)}")
            return None
        pts = [self.point(p, join(field, i)) for i, p in enumerate(value)]
        if any(p is None for p in pts):
            return None
        poly = ShapelyPolygon(pts)
        if not poly.is_valid:
            reason = shapely.is_valid_reason(poly)
            what = "self-intersecting polygon" if "Self-intersection" in reason else "invalid polygon"
            self.bad(field, f"{what} ({reason})")
            return None
        if poly.area <= 0.0:
            self.bad(field, "polygon has zero area")
            return None
        return tuple(pts)


def _arena(c: Checker, raw: dict) -> ArenaSpec:
    t = c.table(raw, "arena", "arena") or {}
    unbounded = c.get_bool(t, "unbounded", "arena", False)
    boundary = extent = None
    if unbounded:
        if "boundary" in t:
            c.bad("arena.boundary", "not allowed when unbounded = true (use extent for the plot window)")
        if "extent" not in t:
            c.bad("arena.extent", "required when unbounded = true: [[xmin, ymin], [xmax, ymax]]")
        else:
            extent = _extent(c, t["extent"])
    else:
        if "extent" in t:
            c.bad("arena.extent", "only used when unbounded = true (a bounded arena is framed by its boundary)")
        if "boundary" not in t:
            c.bad("arena.boundary", "required (a list of [x, y] points) unless unbounded = true")
        else:
            boundary = c.polygon(t["boundary"], "arena.boundary")
    obstacles: list = []
    if "obstacles" in t:
        if not isinstance(t["obstacles"], (list, tuple)):
            c.bad("arena.obstacles", f"expected an array of polygons, got {type_name(t['obstacles'])}")
        else:
            obstacles = [c.polygon(p, f"arena.obstacles[{i}]") for i, p in enumerate(t["obstacles"])]
    circles: list = []
    if "circles" in t:
        if not isinstance(t["circles"], (list, tuple)):
            c.bad("arena.circles", f"expected an array of [cx, cy, r], got {type_name(t['circles'])}")
        else:
            for i, v in enumerate(t["circles"]):
                circ = c.numbers(v, f"arena.circles[{i}]", 3)
                if circ is not None and not circ[2] > 0:
                    c.bad(f"arena.circles[{i}]", f"radius must be > 0, got {circ[2]!r}")
                    circ = None
                circles.append(circ)
    return ArenaSpec(boundary=boundary, obstacles=tuple(obstacles), circles=tuple(circles),
                     unbounded=unbounded, extent=extent)


def _extent(c: Checker, value: Any):
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        c.bad("arena.extent", "expected [[xmin, ymin], [xmax, ymax]]")
        return None
    lo, hi = c.point(value[0], "arena.extent[0]"), c.point(value[1], "arena.extent[1]")
    if lo is None or hi is None:
        return None
    if not (lo[0] < hi[0] and lo[1] < hi[1]):
        c.bad("arena.extent", f"needs xmin < xmax and ymin < ymax, got {list(lo)}, {list(hi)}")
        return None
    return (lo, hi)


def _sim(c: Checker, raw: dict) -> SimSpec:
    t = c.table(raw, "sim", "sim") or {}
    d = SimSpec()
    integrator = d.integrator
    if "integrator" in t:
        integrator = c.get_str(t, "integrator", "sim", d.integrator)
    return SimSpec(
        dt=c.get_number(t, "dt", "sim", d.dt, gt=0.0),
        duration=c.get_number(t, "duration", "sim", d.duration, gt=0.0),
        cell_size=c.get_number(t, "cell_size", "sim", d.cell_size, gt=0.0),
        integrator=integrator,
        max_bounces=c.get_number(t, "max_bounces", "sim", d.max_bounces, ge=1, integer=True),
    )


def _params(c: Checker, value: Any, field: str) -> dict:
    if not isinstance(value, Mapping):
        c.bad(field, f"expected a table of numbers, got {type_name(value)}")
        return {}
    out = {}
    for k, v in value.items():
        if isinstance(v, (list, tuple)):
            nums = c.numbers(v, join(field, k))
            if nums is not None:
                out[k] = nums
        else:
            num = c.number(v, join(field, k))
            if num is not None:
                out[k] = v if isinstance(v, int) and not isinstance(v, bool) else num
    return out


def _heading(c: Checker, value: Any, field: str) -> HeadingSpec:
    t = c.table(value, field, "heading") or {}
    d = HeadingSpec()
    mode = c.get_str(t, "mode", field, d.mode, HEADING_MODES)
    index = c.get_number(t, "index", field, None, ge=0, integer=True)
    indices = None
    if "indices" in t:
        v = t["indices"]
        f = join(field, "indices")
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            c.bad(f, f"expected two component indices [i, j], got {v!r}")
        else:
            pair = [c.number(x, join(f, i), ge=0, integer=True) for i, x in enumerate(v)]
            if None not in pair:
                if pair[0] == pair[1]:
                    c.bad(f, f"the two indices must differ, got {pair}")
                else:
                    indices = (pair[0], pair[1])
    if "index" in t and mode != "state":
        c.bad(join(field, "index"), f"only used in mode 'state' (mode {mode!r} uses indices)")
    if "indices" in t and mode == "state":
        c.bad(join(field, "indices"), "only used in modes 'phase' and 'velocity' (mode 'state' uses index)")
    return HeadingSpec(
        mode=mode, index=index, indices=indices,
        gain=c.get_number(t, "gain", field, d.gain),
        offset=c.get_number(t, "offset", field, d.offset),
        time_scale=c.get_number(t, "time_scale", field, d.time_scale, gt=0.0),
    )


def _robot(c: Checker, t: dict, field: str) -> RobotGroupSpec:
    d = RobotGroupSpec()
    count = c.get_number(t, "count", field, d.count, ge=1, integer=True)
    state = None
    if "state" in t:
        state = c.numbers(t["state"], join(field, "state"))
    start: Any = d.start
    if "start" in t:
        v, f = t["start"], join(field, "start")
        if isinstance(v, str):
            if v != "random":
                c.bad(f, f"expected \"random\" or a list of [x, y] points, got {v!r}")
        elif isinstance(v, (list, tuple)):
            pts = [c.point(p, join(f, i)) for i, p in enumerate(v)]
            if len(pts) != count:
                c.bad(f, f"has {len(pts)} points but count = {count}")
            if None not in pts:
                start = tuple(pts)
        else:
            c.bad(f, f"expected \"random\" or a list of [x, y] points, got {type_name(v)}")
    return RobotGroupSpec(
        count=count,
        oscillator=c.get_str(t, "oscillator", field, d.oscillator),
        params=_params(c, t["params"], join(field, "params")) if "params" in t else {},
        state=state,
        state_jitter=c.get_number(t, "state_jitter", field, d.state_jitter, ge=0.0),
        heading=_heading(c, t["heading"], join(field, "heading")) if "heading" in t else HeadingSpec(),
        speed=c.get_number(t, "speed", field, d.speed, ge=0.0),
        sensor_radius=c.get_number(t, "sensor_radius", field, d.sensor_radius, gt=0.0),
        start=start,
        planner_params=(_params(c, t["planner_params"], join(field, "planner_params"))
                        if "planner_params" in t else {}),
        coverage_bias=c.get_number(t, "coverage_bias", field, d.coverage_bias, ge=0.0),
        bias_lookahead=c.get_number(t, "bias_lookahead", field, d.bias_lookahead, gt=0.0),
        bias_angle=c.get_number(t, "bias_angle", field, d.bias_angle, gt=0.0, lt=3.1416),
    )


def _object(c: Checker, t: dict, field: str, cls: type) -> Any:
    d = cls(position=(0.0, 0.0))
    position = None
    if "position" not in t:
        c.bad(join(field, "position"), "required: [x, y]")
    else:
        position = c.point(t["position"], join(field, "position"))
    radius = c.get_number(t, "radius", field, d.radius, gt=0.0)
    influence = c.get_number(t, "influence", field, d.influence, gt=0.0)
    if "influence" in t or "radius" in t:
        if influence < radius:
            c.bad(join(field, "influence"), f"must be >= radius ({radius:g}), got {influence:g}")
    return cls(
        position=position if position is not None else (math.nan, math.nan),
        radius=radius, influence=influence,
        hidden=c.get_bool(t, "hidden", field, d.hidden),
        field=c.get_str(t, "field", field, d.field, FIELDS),
        mu=c.get_number(t, "mu", field, d.mu, gt=0.0),
        blend=c.get_str(t, "blend", field, d.blend, BLENDS),
    )


def _search(c: Checker, raw: dict) -> SearchSpec:
    t = c.table(raw, "search", "search") or {}
    d = SearchSpec()
    return SearchSpec(
        radius=c.get_number(t, "radius", "search", d.radius, gt=0.0),
        dwell=c.get_number(t, "dwell", "search", d.dwell, ge=0.0),
        on_found=c.get_str(t, "on_found", "search", d.on_found, ON_FOUND),
    )


def _comms(c: Checker, raw: dict) -> CommsSpec:
    t = c.table(raw, "comms", "comms") or {}
    d = CommsSpec()
    return CommsSpec(
        range=c.get_number(t, "range", "comms", d.range, ge=0.0),
        latency=c.get_number(t, "latency", "comms", d.latency, ge=0, integer=True),
        drop=c.get_number(t, "drop", "comms", d.drop, ge=0.0, lt=1.0),
        share_coverage=c.get_bool(t, "share_coverage", "comms", d.share_coverage),
    )


def _coupling(c: Checker, raw: dict) -> CouplingSpec:
    t = c.table(raw, "coupling", "coupling") or {}
    d = CouplingSpec()
    graph: Any = d.graph
    if "graph" in t:
        v = t["graph"]
        if isinstance(v, str):
            graph = c.get_str(t, "graph", "coupling", d.graph, GRAPHS)
        elif isinstance(v, (list, tuple)):
            edges = []
            for i, e in enumerate(v):
                f = f"coupling.graph[{i}]"
                if not isinstance(e, (list, tuple)) or len(e) != 2:
                    c.bad(f, f"expected an edge [i, j] of two robot indices, got {e!r}")
                    continue
                pair = [c.number(x, join(f, k), ge=0, integer=True) for k, x in enumerate(e)]
                if None in pair:
                    continue
                if pair[0] == pair[1]:
                    c.bad(f, f"an edge joins two different robots, got {pair}")
                    continue
                edges.append((pair[0], pair[1]))
            graph = tuple(edges)
        else:
            c.bad("coupling.graph", f"expected one of {list(GRAPHS)} or a list of [i, j] edges, "
                                    f"got {type_name(v)}")
    return CouplingSpec(
        graph=graph,
        component=c.get_str(t, "component", "coupling", d.component, COMPONENTS),
        strength=c.get_number(t, "strength", "coupling", d.strength, ge=0.0),
    )


def build_tables(c: Checker, data: Mapping[str, Any], default_name: str) -> dict[str, Any]:
    """Convert every table of a raw scenario dict.

    Args:
        c: collects the problems.
        data: the parsed TOML.
        default_name: ``name`` when the file gives none.

    Returns:
        Keyword arguments of :class:`~swarmsearch.schema.spec.Scenario` (without ``source``).
    """
    top = c.table(data, "", "") or {}
    out: dict[str, Any] = {
        "name": c.get_str(top, "name", "", default_name),
        "description": c.get_str(top, "description", "", ""),
        "arena": _arena(c, top.get("arena", {})),
        "sim": _sim(c, top.get("sim", {})),
    }
    if "robots" in top:
        groups = c.tables(top["robots"], "robots", "robots")
        if isinstance(top["robots"], (list, tuple)) and not groups:
            c.bad("robots", "needs at least one [[robots]] group")
        out["robots"] = tuple(_robot(c, g or {}, f"robots[{i}]") for i, g in enumerate(groups))
    for key, cls in (("targets", TargetSpec), ("vdp_obstacles", VdpObstacleSpec)):
        if key in top:
            out[key] = tuple(_object(c, t or {}, f"{key}[{i}]", cls)
                             for i, t in enumerate(c.tables(top[key], key, key)))
    out["search"] = _search(c, top.get("search", {}))
    out["comms"] = _comms(c, top.get("comms", {}))
    out["coupling"] = _coupling(c, top.get("coupling", {}))
    return out
