"""Planner presets: tuned settings of a chaotic planner, usable wherever a planner name is.

A preset is a small TOML file (``presets/NAME.toml``, or any path) written by ``swarmsearch tune``::

    name = "lorenz-search"
    description = "..."            # with the measured figures
    [planner]
    oscillator = "lorenz"
    params = {}                    # oscillator parameters (system defaults when empty)
    heading = { mode = "state", index = 2, gain = 1.0, time_scale = 0.03 }
    coverage_bias = 0.0            # team strategy (swarmsearch.team.steering)
    [comms]                        # optional: merged into the scenario's [comms]
    share_coverage = true

``swarmsearch bench ... --planners lorenz-search`` and :func:`apply_preset` drive every robot group
with it; the heading, parameters and strategy come from the preset, the rest (speed, sensor, starts,
team size) from the scenario.
"""

from __future__ import annotations

import math
import os
import pathlib
import tomllib
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

from ..errors import ScenarioError, did_you_mean
from ..schema.spec import HeadingSpec, Scenario

__all__ = ["PRESET_DIR", "Preset", "list_presets", "load_preset", "apply_preset", "preset_toml"]

#: Packaged presets.
PRESET_DIR = pathlib.Path(__file__).resolve().parents[2] / "presets"

_HEADING_KEYS = ("mode", "index", "indices", "gain", "offset", "time_scale")
_PLANNER_KEYS = ("oscillator", "params", "heading", "state_jitter", "coverage_bias", "bias_lookahead", "bias_angle")
_COMMS_KEYS = ("range", "share_coverage")


@dataclass(frozen=True)
class Preset:
    """A tuned planner.

    Attributes:
        name: preset name (usable as a planner name).
        description: what it is and what was measured.
        oscillator: the driving system.
        params: its parameters by name.
        heading: the embedding.
        state_jitter: per-robot perturbation of the system's default start (oscillator units; small,
            so that a conservative system keeps its energy shell).
        coverage_bias, bias_lookahead, bias_angle: the coverage-bias strategy.
        comms: entries merged into the scenario's ``[comms]`` (``range``, ``share_coverage``).
    """

    name: str
    oscillator: str
    description: str = ""
    params: Mapping[str, float] = field(default_factory=dict)
    heading: HeadingSpec = field(default_factory=HeadingSpec)
    state_jitter: float = 1e-3
    coverage_bias: float = 0.0
    bias_lookahead: float = 1.0
    bias_angle: float = 0.8
    comms: Mapping[str, Any] = field(default_factory=dict)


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
        ScenarioError: ``<file>: <field>: <problem>``.
    """
    path = _path(name_or_path)
    f = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{f}: file: not found") from None
    except (UnicodeDecodeError, IsADirectoryError):
        raise ScenarioError(f"{f}: file: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{f}: syntax: {exc}") from None

    def bad(where: str, what: str):
        raise ScenarioError(f"{f}: {where}: {what}")

    def table(value: Any, where: str, allowed: tuple[str, ...], required: bool = False) -> dict:
        if value is None and not required:
            return {}
        if not isinstance(value, dict):
            bad(where, "required table" if required else "must be a table")
        for key in value:
            if key not in allowed:
                bad(f"{where}.{key}" if where else key, f"unknown key{did_you_mean(key, allowed)}")
        return value

    table(data, "", ("name", "description", "planner", "comms"), required=True)
    planner = table(data.get("planner"), "planner", _PLANNER_KEYS, required=True)
    heading = table(planner.get("heading"), "planner.heading", _HEADING_KEYS)
    comms = table(data.get("comms"), "comms", _COMMS_KEYS)
    from ..team.heading import HEADING_MODES

    if heading.get("mode", "state") not in HEADING_MODES:
        bad("planner.heading.mode", f"unknown mode {heading['mode']!r}; expected one of {', '.join(HEADING_MODES)}")
    for key in ("gain", "offset", "time_scale"):
        v = heading.get(key, 1.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            bad(f"planner.heading.{key}", f"must be a finite number, got {v!r}")
    from ..dynamics import oscillators as osc

    name = planner.get("oscillator")
    if name not in osc.names():
        bad("planner.oscillator", f"unknown oscillator {name!r}{did_you_mean(str(name), osc.names())}")
    params = planner.get("params", {})
    try:
        osc.make(name, **params)
    except Exception as exc:  # the oscillator's own message names the parameter
        bad("planner.params", str(exc))
    numbers = {k: planner.get(k, d) for k, d in (("state_jitter", 1e-3), ("coverage_bias", 0.0),
                                                  ("bias_lookahead", 1.0), ("bias_angle", 0.8))}
    for k, v in numbers.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            bad(f"planner.{k}", f"must be a finite number >= 0, got {v!r}")
    hs = dict(heading)
    if "indices" in hs:
        hs["indices"] = tuple(hs["indices"])
    try:
        hspec = HeadingSpec(**hs)
    except TypeError as exc:
        bad("planner.heading", str(exc))
    if not (isinstance(hspec.time_scale, (int, float)) and hspec.time_scale > 0):
        bad("planner.heading.time_scale", "must be > 0")
    return Preset(name=str(data.get("name", path.stem)), oscillator=name, description=str(data.get("description", "")),
                  params=dict(params), heading=hspec, comms=dict(comms),
                  **{k: float(v) for k, v in numbers.items()})


def apply_preset(scenario: Scenario, preset: Preset) -> Scenario:
    """Every robot group of ``scenario`` driven by ``preset`` (see the module docstring)."""
    groups = tuple(replace(g, oscillator=preset.oscillator, params=dict(preset.params), state=None,
                           state_jitter=preset.state_jitter if g.count > 1 else 0.0,
                           heading=preset.heading, planner_params={}, coverage_bias=preset.coverage_bias,
                           bias_lookahead=preset.bias_lookahead, bias_angle=preset.bias_angle)
                   for g in scenario.robots)
    comms = replace(scenario.comms, **preset.comms) if preset.comms else scenario.comms
    return replace(scenario, robots=groups, comms=comms)


def preset_toml(preset: Preset) -> str:
    """The TOML text of a preset (what :func:`load_preset` reads)."""
    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'

    def table(d: Mapping[str, Any]) -> str:
        return "{ " + ", ".join(f"{k} = {value(v)}" for k, v in d.items() if v is not None) + " }" if d else "{}"

    h = {k: getattr(preset.heading, k) for k in _HEADING_KEYS if getattr(preset.heading, k) is not None}
    lines = [f"name = {value(preset.name)}",
             'description = """' + preset.description.replace('"""', "'''") + '"""', "", "[planner]",
             f"oscillator = {value(preset.oscillator)}", f"params = {table(preset.params)}",
             f"heading = {table(h)}", f"state_jitter = {value(preset.state_jitter)}",
             f"coverage_bias = {value(preset.coverage_bias)}",
             f"bias_lookahead = {value(preset.bias_lookahead)}", f"bias_angle = {value(preset.bias_angle)}"]
    if preset.comms:
        lines += ["", "[comms]"] + [f"{k} = {value(v)}" for k, v in preset.comms.items()]
    return "\n".join(lines) + "\n"
