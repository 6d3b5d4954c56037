"""Planner presets: tuned settings of a chaotic planner, usable wherever a planner name is.

A preset is a small TOML file (``presets/NAME.toml``, or any path) written by ``swarmsearch tune``;
its schema is :class:`swarmsearch.schema.preset.Preset`::

    name = "lorenz-search"
    description = "..."            # with the measured figures
    [planner]
    oscillator = "lorenz"
    params = {}                    # oscillator parameters (system defaults when empty)
    heading = { mode = "state", index = 2, gain = 1.0, time_scale = 0.03 }
    coverage_bias = 0.0            # team strategy (swarmsearch.team.steering)
    strategy = { frontier = 5.0 }  # optional: team strategies (swarmsearch.team.strategies)
    (``team_sizes = [4, 8, 16, 32]`` at the top: the team sizes it was tuned for)
    [comms]                        # optional: merged into the scenario's [comms]
    share_coverage = true

``swarmsearch bench ... --planners lorenz-search`` and :func:`apply_preset` drive every robot group
with it; the heading, parameters and strategy come from the preset, the rest (speed, sensor, starts,
team size) from the scenario. The result is validated like a loaded scenario.
"""

from __future__ import annotations

import os
import pathlib
from typing import Any, Mapping

from ..errors import ScenarioError, SwarmsearchError, did_you_mean
from ..schema.preset import PlannerSpec, Preset
from ..schema.spec import Scenario, table_dict

__all__ = ["PRESET_DIR", "Preset", "PlannerSpec", "list_presets", "load_preset", "apply_preset", "preset_toml"]

#: Packaged presets.
PRESET_DIR = pathlib.Path(__file__).resolve().parents[2] / "presets"


def list_presets() -> list[str]:
    """Names of the packaged presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml")) if PRESET_DIR.is_dir() else []


def _path(name_or_path: str | os.PathLike) -> pathlib.Path:
    p = pathlib.Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    cand = PRESET_DIR / f"{name_or_path}.toml"
    if not cand.exists():
        raise ScenarioError(f"{name_or_path}: unknown preset{did_you_mean(str(name_or_path), list_presets())}")
    return cand


def load_preset(name_or_path: str | os.PathLike) -> Preset:
    """Read and validate a preset file.

    Raises:
        ScenarioError: one line ``<file>: <field>: <problem>`` per problem (``.problems``).
    """
    from ..files import read_toml
    from .budget import limit

    path = _path(name_or_path)
    f = str(path)

    def fail(field: str, message: str) -> ScenarioError:  # the scenario loader's checks: regular file, size
        return ScenarioError(f"{f}: {field}: {message}")

    data = read_toml(path, f, fail, what="a preset .toml file", max_bytes=limit("file_bytes"))
    from ..schema.problems import validate

    preset, problems = validate(Preset, {"name": path.stem, **data}, f)
    if preset is not None:
        _check_planner(preset.planner, "planner", lambda field, msg: problems.append(f"{f}: {field}: {msg}"))
    if problems:
        n = len(problems)
        more = f" (and {n - 1} more problem{'s' if n > 2 else ''})" if n > 1 else ""
        raise ScenarioError(problems[0] + more, problems)
    return preset


def _check_planner(planner: PlannerSpec, field: str, bad) -> None:
    from ..dynamics import oscillators as osc

    if planner.oscillator not in osc.names():
        bad(f"{field}.oscillator", f"unknown oscillator {planner.oscillator!r}"
                                   f"{did_you_mean(planner.oscillator, osc.names())}")
        return
    try:
        osc.make(planner.oscillator, **planner.params)
    except (SwarmsearchError, TypeError, ValueError) as exc:  # the oscillator's message names the parameter
        bad(f"{field}.params", str(exc))


def apply_preset(scenario: Scenario, preset: Preset) -> Scenario:
    """Every robot group of ``scenario`` driven by ``preset`` (see the module docstring).

    Raises:
        ScenarioError: the result is not a valid scenario (e.g. ``sim.dt`` too large for the
            preset's oscillator at its time scale).
    """
    from .scenario import derive

    planner = table_dict(preset.planner)
    groups = []
    for g in scenario.robots:
        d = table_dict(g)
        d.pop("state", None)
        d.pop("cells", None)  # the cells of a hyperchaos robot belong to its oscillator, not the preset's
        d.update(planner, planner_params={}, state_jitter=preset.state_jitter if g.count > 1 else 0.0)
        groups.append(d)
    changes: dict[str, Any] = {"robots": groups}
    if preset.comms:
        changes["comms"] = dict(preset.comms)
    return derive(scenario, **changes)


def _escaped(text: str, keep: str) -> str:
    """``text`` with the control characters a TOML string may not hold (all but those in ``keep``)
    written as ``\\uXXXX`` escapes (a scenario name with an ANSI escape in a preset's description)."""
    return "".join(f"\\u{ord(c):04x}" if (ord(c) < 0x20 or ord(c) == 0x7F) and c not in keep else c for c in text)


def preset_toml(preset: Preset) -> str:
    """The TOML text of a preset (what :func:`load_preset` reads)."""
    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return '"' + _escaped(str(v).replace("\\", "\\\\").replace('"', '\\"'), "") + '"'

    def table(d: Mapping[str, Any]) -> str:
        return "{ " + ", ".join(f"{k} = {value(v)}" for k, v in d.items() if v is not None) + " }" if d else "{}"

    p = table_dict(preset.planner)
    lines = [f"name = {value(preset.name)}",
             'description = """' + _escaped(preset.description.replace("\\", "\\\\").replace('"""', "'''"),
                                               "\n\t") + '"""']
    if preset.team_sizes:
        lines.append(f"team_sizes = {value(list(preset.team_sizes))}")
    lines += ["", "[planner]",
             f"oscillator = {value(p.pop('oscillator'))}", f"params = {table(p.pop('params'))}",
             f"heading = {table(p.pop('heading'))}"]
    lines += [f"{k} = {table(v) if isinstance(v, Mapping) else value(v)}" for k, v in p.items()]
    if preset.comms:
        lines += ["", "[comms]"] + [f"{k} = {value(v)}" for k, v in preset.comms.items()]
    return "\n".join(lines) + "\n"
