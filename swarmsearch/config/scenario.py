"""Scenario files: TOML -> validated, frozen :class:`~swarmsearch.schema.spec.Scenario`.

Loading reads the file with :mod:`tomllib` only (no code is ever executed), applies
overrides to the raw dict, validates every field against the schema
(:mod:`swarmsearch.schema.spec`) and then runs the checks of
:mod:`swarmsearch.config.checks` (rules relating fields, geometry, oscillators, step size).
Every problem is one line ``"<file>: <field>: <problem>"``; any problem fails the
whole load with one :class:`~swarmsearch.errors.ScenarioError`. Derived scenarios
(:func:`derive`: overrides of a built scenario, presets, benchmark and tuning variations)
go through the same validation.

Packaged scenarios are the ``*.toml`` files of :data:`SCENARIO_DIR`; the directories
in ``SWARMSEARCH_SCENARIO_PATH`` (``os.pathsep``-separated) are searched first.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import pathlib
import stat
import tomllib
from typing import Any, Mapping

import numpy as np

from .. import files as _files
from ..errors import ScenarioError, did_you_mean
from ..files import read_toml
from ..schema.spec import Scenario
from ..schema.spec import CELL_SYSTEMS
from .budget import limit
from .checks import check_partial, check_scenario

__all__ = [
    "SCENARIO_DIR",
    "SCENARIO_PATH_ENV",
    "apply_overrides",
    "derive",
    "load_scenario",
    "load_scenario_dict",
    "list_scenarios",
    "scenario_path",
    "validate_file",
    "CELL_SYSTEMS",
]

#: Directory of the packaged scenarios.
SCENARIO_DIR: pathlib.Path = pathlib.Path(__file__).resolve().parents[2] / "scenarios"
#: Environment variable with extra scenario directories (searched before :data:`SCENARIO_DIR`).
SCENARIO_PATH_ENV = "SWARMSEARCH_SCENARIO_PATH"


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
    """The tables of a scenario file, read by :func:`swarmsearch.files.read_toml` (the one reader of
    every file: a regular file, within ``SWARMSEARCH_MAX_FILE_BYTES``, nesting and integers bounded)."""
    def fail(field: str, message: str) -> ScenarioError:
        line = f"{file}: {field}: {message}"
        return ScenarioError(line, [line])

    return read_toml(path, file, fail, max_bytes=limit("file_bytes"))


#: Deepest nesting of tables and arrays in a scenario file.
MAX_DEPTH = _files.MAX_DEPTH
#: Largest integer magnitude in a scenario file (a 64-bit integer).
MAX_INT = _files.MAX_INT
_too_big = _files.too_big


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
    if not isinstance(path_or_name, (str, os.PathLike)):
        line = (f"scenario: expected a file path or a packaged scenario name, got "
                f"{type(path_or_name).__name__}")
        raise ScenarioError(line, [line])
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
        SwarmsearchError: ``source`` is not a non-empty string.
    """
    if not isinstance(source, str) or not source or "\x00" in source or len(source) > 4096:
        from ..errors import SwarmsearchError

        raise SwarmsearchError(f"source must be a non-empty string naming the data (at most 4096 characters), "
                               f"got {type(source).__name__}")
    default = "scenario" if source.startswith("<") else pathlib.Path(source).stem
    return _build(_plain(data), source, default, source=None if source == "<dict>" else source)


def validate_file(path: str | os.PathLike) -> list[str]:
    """Every problem of a scenario file, one line each; ``[]`` when it is valid."""
    try:
        load_scenario(path)
    except ScenarioError as e:
        return list(e.problems)
    return []


def derive(scenario: Scenario, **changes: Any) -> Scenario:
    """A scenario changed and validated like a loaded one.

    Args:
        scenario: the base.
        **changes: as the overrides of :func:`load_scenario` (``sim__duration=50.0``,
            ``comms={"range": 5.0}``, ``robots=(group, ...)``); values may be tables of the schema
            (:class:`~swarmsearch.schema.spec.RobotGroupSpec`, ...).

    Returns:
        The new frozen scenario, with the base's ``source``.

    Raises:
        ScenarioError: every problem of the result, named as in a file (``robots[0].count: ...``).
    """
    file = scenario.source or scenario.name
    data = apply_overrides(scenario.to_dict(), changes, file) if changes else scenario.to_dict()
    return _build(data, file, scenario.name, source=scenario.source)


def _build(data: Any, file: str, default_name: str, source: str | None) -> Scenario:
    from ..schema.problems import validate

    problems: list[str] = []
    if isinstance(data, Mapping):
        if "source" in data:
            problems.append(f"{file}: source: unknown key 'source' (set by the loader)")
            data = {k: v for k, v in data.items() if k != "source"}
        if "name" not in data:
            data = {**data, "name": default_name}
    scenario, found = validate(Scenario, data, file)
    problems += found
    def bad(field: str, message: str) -> None:
        problems.append(f"{file}: {field}: {message}")

    if scenario is None:
        check_partial(data, bad)  # the rules of the tables that are valid on their own
    elif not problems:
        check_scenario(scenario, bad)
    if problems:
        first, n = problems[0], len(problems)
        message = first if n == 1 else f"{first} (and {n - 1} more problem{'s' if n > 2 else ''})"
        raise ScenarioError(message, problems)
    return dataclasses.replace(scenario, source=source) if source is not None else scenario


# ------------------------------------------------------------------------------ overrides


#: The types :func:`_plain` copies as they are (immutable).
_ATOMS = (bool, int, float, str, type(None))


def _plain(value: Any) -> Any:
    """Deep copy with tuples as lists, numpy scalars as Python numbers and schema tables as dicts."""
    if type(value) in _ATOMS:  # the bulk of a large file (a polygon's coordinates): no further test
        return value
    if type(value) in (list, tuple):
        return [v if type(v) in _ATOMS else _plain(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        from ..schema.spec import table_dict

        return table_dict(value)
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
    """Merge ``src`` into ``dst`` key by key (:func:`_set`: ``None`` removes a key, tables merge) and
    return ``dst``."""
    for k, v in src.items():
        _set(dst, k, v)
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
    """Set ``container[key]`` (a dict's key, or a list's index up to its length, which appends) to
    ``value``: ``None`` removes the entry, and a table merges into a table already there."""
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


def scenario_description(name: str) -> str:
    """The ``description`` of a scenario file or packaged name, for ``swarmsearch list``: the file is
    read and checked against the schema (types, keys, ranges), not by the rules that need geometry or
    integration (``swarmsearch validate`` checks those too), so listing loads no simulator.

    Raises:
        ScenarioError: the file cannot be read, or does not follow the schema.
    """
    from ..schema.problems import validate

    path, file = _resolve(name)
    data = _read(path, file)
    if isinstance(data, Mapping) and "name" not in data:
        data = {**data, "name": path.stem}
    scenario, problems = validate(Scenario, data, file)
    if problems or scenario is None:
        problems = problems or [f"{file}: not a scenario"]
        raise ScenarioError(problems[0], problems)
    return scenario.description
