"""Scenario files: TOML -> validated, frozen :class:`~swarmsearch.schema.spec.Scenario`.

Loading reads the file with :mod:`tomllib` only (no code is ever executed), applies
overrides to the raw dict, converts every table (:mod:`swarmsearch.config.checks`)
and then runs the cross-table checks below: obstacles inside the arena, free space
left, robots and targets in free space, oscillator names, parameters, state lengths,
heading components and the step size against the integrator's stability limit.
Every problem is one line ``"<file>: <field>: <problem>"``; any problem fails the
whole load with one :class:`~swarmsearch.errors.ScenarioError`.

Packaged scenarios are the ``*.toml`` files of :data:`SCENARIO_DIR`; the directories
in ``SWARMSEARCH_SCENARIO_PATH`` (``os.pathsep``-separated) are searched first.
"""

from __future__ import annotations

import copy
import functools
import os
import pathlib
import tomllib
from typing import Any, Mapping

import numpy as np
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry import box

from ..errors import ScenarioError, SwarmsearchError, did_you_mean
from .checks import Checker, build_tables
from ..schema.spec import BASELINE_PLANNERS, Scenario

__all__ = [
    "SCENARIO_DIR",
    "SCENARIO_PATH_ENV",
    "apply_overrides",
    "load_scenario",
    "load_scenario_dict",
    "list_scenarios",
    "scenario_path",
    "validate_file",
]

#: Directory of the packaged scenarios.
SCENARIO_DIR: pathlib.Path = pathlib.Path(__file__).resolve().parents[2] / "scenarios"
#: Environment variable with extra scenario directories (searched before :data:`SCENARIO_DIR`).
SCENARIO_PATH_ENV = "SWARMSEARCH_SCENARIO_PATH"
#: Oscillators whose ``state`` is the state of one cell, repeated over the robots of the group.
CELL_SYSTEMS = ("hyperchaos",)
#: Parameters of a cell system that the scenario sets from ``count`` and ``[coupling]``.
_CELL_RESERVED = ("cells", "coupling", "strength", "graph")


# ------------------------------------------------------------------------------ registry


def _search_dirs() -> list[pathlib.Path]:
    extra = [pathlib.Path(p) for p in os.environ.get(SCENARIO_PATH_ENV, "").split(os.pathsep) if p]
    return [*extra, SCENARIO_DIR]


def list_scenarios() -> list[str]:
    """Names of the packaged scenarios (and those on ``SWARMSEARCH_SCENARIO_PATH``), sorted."""
    names = {p.stem for d in _search_dirs() if d.is_dir() for p in d.glob("*.toml") if p.is_file()}
    return sorted(names)


def scenario_path(name: str) -> pathlib.Path:
    """The file of a named scenario.

    Args:
        name: file stem, e.g. ``"fig2-lorenz"``.

    Raises:
        ScenarioError: no such scenario (with a did-you-mean hint).
    """
    for d in _search_dirs():
        p = d / f"{name}.toml"
        if p.is_file():
            return p
    msg = f"{name}: scenario: unknown scenario name{did_you_mean(name, list_scenarios())}"
    raise ScenarioError(msg, [msg])


def _display(path: pathlib.Path) -> str:
    try:
        return str(path.resolve().relative_to(pathlib.Path.cwd()))
    except ValueError:
        return str(path)


def _resolve(path_or_name: str | os.PathLike) -> tuple[pathlib.Path, str]:
    """``(path, how it is named in messages)``."""
    if not isinstance(path_or_name, str):
        return pathlib.Path(path_or_name), os.fspath(path_or_name)
    s = path_or_name
    looks_like_path = s.endswith(".toml") or "/" in s or os.sep in s
    if not looks_like_path:
        for d in _search_dirs():
            p = d / f"{s}.toml"
            if p.is_file():
                return p, _display(p)
        if not os.path.exists(s):
            scenario_path(s)  # raises the unknown-name error
    return pathlib.Path(s), s


# ------------------------------------------------------------------------------ loading


def _read(path: pathlib.Path, file: str) -> dict:
    def fail(field: str, message: str) -> ScenarioError:
        line = f"{file}: {field}: {message}"
        return ScenarioError(line, [line])

    if path.is_dir():
        raise fail("file", "is a directory, expected a .toml file")
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        raise fail("file", "no such file") from None
    except OSError as e:
        raise fail("file", f"cannot be read ({e.strerror or e})") from None
    if b"\x00" in blob:
        raise fail("file", "not a text file (binary content)")
    try:
        text = blob.decode("utf-8")
    except UnicodeDecodeError as e:
        raise fail("file", f"not UTF-8 text (byte 0x{blob[e.start]:02x} at offset {e.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise fail("syntax", f"TOML syntax error: {e}") from None


def load_scenario(path_or_name: str | os.PathLike, **overrides: Any) -> Scenario:
    """Load, override and validate a scenario.

    Args:
        path_or_name: a ``.toml`` file, or the name of a packaged scenario
            (:func:`list_scenarios`).
        **overrides: changes to the raw TOML before validation. Keys are paths joined
            by double underscores (``sim__duration=50.0``, ``robots__0__count=4``); a
            dict value is merged into the table it names (``sim={"dt": 0.02}``); ``None``
            removes the key (its default applies).

    Returns:
        The frozen, validated scenario; ``source`` is the file.

    Raises:
        ScenarioError: one line for the first problem, ``.problems`` for all of them.
    """
    path, file = _resolve(path_or_name)
    data = _read(path, file)
    if overrides:
        data = apply_overrides(data, overrides, file)
    return _build(data, file, path.stem, source=str(path))


def load_scenario_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a scenario given as a (TOML-shaped) dict.

    Args:
        data: the tables, as :func:`tomllib.loads` would return them.
        source: how the data is named in messages (and its default ``name``).

    Returns:
        The frozen, validated scenario.

    Raises:
        ScenarioError: see :func:`load_scenario`.
    """
    default = "scenario" if source.startswith("<") else pathlib.Path(source).stem
    return _build(_plain(data), source, default, source=None if source == "<dict>" else source)


def validate_file(path: str | os.PathLike) -> list[str]:
    """Every problem of a scenario file, one line each; ``[]`` when it is valid."""
    try:
        load_scenario(path)
    except ScenarioError as e:
        return list(e.problems)
    return []


def _build(data: Any, file: str, default_name: str, source: str | None) -> Scenario:
    c = Checker(file)
    kwargs = build_tables(c, data, default_name)
    if not c.problems:
        _check_semantics(c, kwargs)
    if c.problems:
        first, n = c.problems[0], len(c.problems)
        message = first if n == 1 else f"{first} (and {n - 1} more problem{'s' if n > 2 else ''})"
        raise ScenarioError(message, c.problems)
    return Scenario(**kwargs, source=source)


# ------------------------------------------------------------------------------ overrides


def _plain(value: Any) -> Any:
    """Deep copy with tuples as lists and numpy scalars as Python numbers."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return copy.copy(value)


def _merge(dst: dict, src: Mapping) -> dict:
    for k, v in src.items():
        if v is None:
            dst.pop(k, None)
        elif isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge(dst[k], v)
        else:
            dst[k] = v
    return dst


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any], file: str) -> dict:
    """Apply ``key__path=value`` overrides to a copy of a raw scenario dict.

    Args:
        data: the raw TOML dict.
        overrides: see :func:`load_scenario`.
        file: for messages.

    Returns:
        The changed copy (unknown keys are left for validation to report).

    Raises:
        ScenarioError: a path that walks through a value that is not a table or array,
            or names an array entry that does not exist.
    """
    out = _plain(data)
    problems = []
    for key, value in overrides.items():
        parts = key.split("__")
        field = parts[0]
        cur: Any = out
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(cur, list):
                if not part.isdigit() or int(part) > len(cur) or (int(part) == len(cur) and not last):
                    have = f"{len(cur)} entries (0..{len(cur) - 1})" if cur else "no entries"
                    problems.append(f"{file}: {field}[{part}]: override {key!r}: {field} has {have}")
                    break
                idx, field = int(part), f"{field}[{part}]"
                if last:
                    _set(cur, idx, _plain(value))
                else:
                    cur = cur[idx]
                continue
            if depth:
                field = f"{field}.{part}"
            if not isinstance(cur, dict):
                problems.append(f"{file}: {field}: override {key!r}: cannot set a key inside a "
                                f"value that is not a table")
                break
            if last:
                _set(cur, part, _plain(value))
            else:
                nxt = parts[depth + 1]
                cur = cur.setdefault(part, [] if nxt.isdigit() else {})
    if problems:
        raise ScenarioError(problems[0], problems)
    return out


def _set(container: Any, key: Any, value: Any) -> None:
    if isinstance(container, list):
        if value is None:
            if key < len(container):
                del container[key]
        elif key == len(container):
            container.append(value)
        elif isinstance(value, dict) and isinstance(container[key], dict):
            _merge(container[key], value)
        else:
            container[key] = value
    elif value is None:
        container.pop(key, None)
    elif isinstance(value, dict) and isinstance(container.get(key), dict):
        _merge(container[key], value)
    else:
        container[key] = value


# ------------------------------------------------------------------------------ semantics


def _check_semantics(c: Checker, kw: dict[str, Any]) -> None:
    _check_geometry(c, kw)
    _check_oscillators(c, kw)
    _check_coupling(c, kw)


def _check_geometry(c: Checker, kw: dict[str, Any]) -> None:
    from ..world.arena import free_space

    arena, sim = kw["arena"], kw["sim"]
    outer = (box(*arena.extent[0], *arena.extent[1]) if arena.unbounded
             else ShapelyPolygon(arena.boundary))
    bounded = not arena.unbounded
    obstacles = [ShapelyPolygon(p) for p in arena.obstacles]
    circles = [ShapelyPoint(cx, cy).buffer(r) for cx, cy, r in arena.circles]
    vdp = kw.get("vdp_obstacles", ())
    disks = [ShapelyPoint(*o.position).buffer(o.radius) for o in vdp]
    if bounded:
        for i, o in enumerate(obstacles):
            if not o.within(outer):
                c.bad(f"arena.obstacles[{i}]", "not inside arena.boundary")
        for i, o in enumerate(circles):
            if not o.within(outer):
                c.bad(f"arena.circles[{i}]", "disk not inside arena.boundary")
    free = free_space(arena, tuple((*o.position, o.radius) for o in vdp))
    if free.is_empty or free.area <= 0.0:
        c.bad("arena", "the obstacles leave no free space")
        return
    x0, y0, x1, y1 = outer.bounds
    if sim.cell_size > min(x1 - x0, y1 - y0):
        c.bad("sim.cell_size", f"{sim.cell_size:g} m is larger than the arena "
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

    for i, g in enumerate(kw.get("robots", ())):
        if isinstance(g.start, tuple):
            for k, p in enumerate(g.start):
                bad = where(p, with_disks=True)
                if bad is None and bounded and not free.contains(ShapelyPoint(p)):
                    bad = "not in the free space"
                if bad:
                    c.bad(f"robots[{i}].start[{k}]", f"start point {list(p)} is {bad}")
    for i, t in enumerate(kw.get("targets", ())):
        bad = where(t.position, with_disks=True)
        if bad:
            c.bad(f"targets[{i}].position", f"{list(t.position)} is {bad}")
    for i, o in enumerate(vdp):
        bad = where(o.position, with_disks=False)
        if bad:
            c.bad(f"vdp_obstacles[{i}].position", f"{list(o.position)} is {bad}")


def _check_oscillators(c: Checker, kw: dict[str, Any]) -> None:
    from ..dynamics import oscillators as osc
    from ..dynamics.integrate import get_tableau

    sim, coupling = kw["sim"], kw["coupling"]
    try:
        get_tableau(sim.integrator)
        tableau_ok = True
    except SwarmsearchError as e:
        c.bad("sim.integrator", str(e))
        tableau_ok = False
    known = list(osc.names())
    for i, g in enumerate(kw.get("robots", ())):
        f = f"robots[{i}]"
        if g.oscillator in BASELINE_PLANNERS:
            for key in ("params", "state"):
                if getattr(g, key):
                    c.bad(f"{f}.{key}", f"not used by the baseline planner {g.oscillator!r} "
                                        f"(use planner_params)")
            continue
        if g.oscillator not in known:
            hint = did_you_mean(g.oscillator, [*known, *BASELINE_PLANNERS])
            c.bad(f"{f}.oscillator", f"unknown oscillator {g.oscillator!r}{hint}")
            continue
        params = dict(g.params)
        cells = g.oscillator in CELL_SYSTEMS
        if cells:
            taken = [k for k in _CELL_RESERVED if k in params]
            if taken:
                c.bad(f"{f}.params", f"{', '.join(taken)}: set by count and the [coupling] table")
                continue
            graph = coupling.graph
            params.update(cells=g.count, coupling=coupling.component, strength=coupling.strength,
                          graph="complete" if graph == "comms" else
                          (graph if isinstance(graph, str) or _edges_fit(graph, g.count) else "path"))
        try:
            system = osc.make(g.oscillator, **params)
        except (SwarmsearchError, TypeError, ValueError) as e:
            c.bad(f"{f}.params", str(e))
            continue
        dim = system.dim // g.count if cells else system.dim
        what = f"one {g.oscillator} cell" if cells else f"the {g.oscillator} state"
        x0 = None
        if g.state is not None:
            if len(g.state) != dim:
                c.bad(f"{f}.state", f"has {len(g.state)} numbers, expected {dim} ({what})")
                continue
            x0 = np.tile(np.asarray(g.state, dtype=float), g.count if cells else 1)
        h = g.heading
        comps = [("index", h.index)] if h.index is not None else []
        comps += [(f"indices[{k}]", j) for k, j in enumerate(h.indices or ())]
        for name, j in comps:
            if j >= dim:
                c.bad(f"{f}.heading.{name}", f"component {j} does not exist: {what} has {dim} "
                                             f"components (0..{dim - 1})")
        if tableau_ok:
            _check_step(c, f, system, sim, h.time_scale, x0)


def _edges_fit(edges: tuple[tuple[int, int], ...], n: int) -> bool:
    return all(i < n and j < n for i, j in edges)


def _check_step(c: Checker, f: str, system: Any, sim: Any, time_scale: float,
                x0: np.ndarray | None) -> None:
    key = (system, sim.integrator, None if x0 is None else tuple(x0.tolist()))
    try:
        hash(key)
        compute = _stable_dt
    except TypeError:
        compute = _stable_dt.__wrapped__
    try:
        limit = compute(*key)
    except SwarmsearchError as e:
        c.bad(f"{f}.state", str(e))
        return
    step = sim.dt * time_scale
    if step > limit:
        scaled = f" (x heading.time_scale {time_scale:g} = {step:g})" if time_scale != 1.0 else ""
        c.bad("sim.dt", f"{sim.dt:g} s{scaled} is too large for {f}: {system.name} with "
                        f"{sim.integrator} stays stable only below about {limit:.3g}")


@functools.lru_cache(maxsize=256)
def _stable_dt(system: Any, integrator: str, x0: tuple[float, ...] | None) -> float:
    from ..dynamics.integrate import get_tableau, max_stable_dt

    return float(max_stable_dt(system, get_tableau(integrator),
                               x0=None if x0 is None else np.asarray(x0)))


def _check_coupling(c: Checker, kw: dict[str, Any]) -> None:
    graph = kw["coupling"].graph
    if isinstance(graph, str):
        return
    for g in kw.get("robots", ()):
        if g.oscillator in CELL_SYSTEMS:
            for k, (i, j) in enumerate(graph):
                if max(i, j) >= g.count:
                    c.bad(f"coupling.graph[{k}]", f"edge [{i}, {j}] names a robot outside the "
                                                  f"{g.count}-robot {g.oscillator} group (0..{g.count - 1})")
