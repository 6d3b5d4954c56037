"""The preset schema: a tuned chaotic planner, usable wherever a planner name is.

A preset file (``presets/NAME.toml``)::

    name = "lorenz-search"
    description = "..."
    [planner]
    oscillator = "lorenz"
    params = {}
    heading = { mode = "phase", gain = 1.126, time_scale = 0.0491 }
    coverage_bias = 10.0
    [comms]                        # optional: merged into the scenario's [comms]
    share_coverage = true

The planner fields are those of a ``[[robots]]`` group (:class:`~swarmsearch.schema.spec.RobotGroupSpec`),
with the same types and ranges.
"""

from __future__ import annotations

from typing import Any, Optional

from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError
from typing_extensions import TypedDict

from .base import Integer, Text, spec
from .spec import (
    BiasAngle,
    BiasLookahead,
    CommsRange,
    CoverageBias,
    HeadingSpec,
    OscillatorName,
    OscillatorParams,
    ShareCoverage,
    StateJitter,
    StrategySpec,
)

__all__ = ["PlannerSpec", "PresetComms", "Preset", "TeamSizes"]


def _increasing(sizes: tuple[int, ...]) -> tuple[int, ...]:
    if any(b <= a for a, b in zip(sizes, sizes[1:])):
        raise PydanticCustomError("increasing", "team sizes must be distinct and increasing, got {sizes}",
                                  {"sizes": list(sizes)})
    return sizes


class _OfPlanner:
    """A read-only attribute of a :class:`Preset`: its planner's attribute of the same name."""

    def __init__(self, doc: str) -> None:
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, preset: Any, owner: type | None = None) -> Any:
        return self if preset is None else getattr(preset.planner, self.name)


#: The team sizes a preset was tuned for.
TeamSizes = Annotated[tuple[Annotated[Integer, Field(ge=1)], ...], AfterValidator(_increasing)]


@spec
class PlannerSpec:
    """The ``[planner]`` table: the robot-group settings a preset sets on every group.

    Attributes:
        oscillator: the driving system.
        params: its parameters by name.
        heading: the embedding.
        state_jitter: per-robot perturbation of the system's default start (oscillator units; small,
            so that a conservative system keeps its energy shell).
        coverage_bias, bias_lookahead, bias_angle: the coverage-bias strategy.
        strategy: the team strategies (dispersion, territory, frontier; :mod:`swarmsearch.team.strategies`).
    """

    oscillator: OscillatorName
    params: OscillatorParams = Field(default_factory=dict)
    heading: HeadingSpec = Field(default_factory=HeadingSpec, description="the embedding")
    state_jitter: StateJitter = 1e-3
    coverage_bias: CoverageBias = 0.0
    bias_lookahead: BiasLookahead = 1.0
    bias_angle: BiasAngle = 0.8
    strategy: Optional[StrategySpec] = Field(None, description="team search strategies (as `[[robots]] strategy`)",
                                             json_schema_extra={"doc_default": "none"})


class PresetComms(TypedDict, total=False):
    """The optional ``[comms]`` table of a preset: entries merged into the scenario's ``[comms]``."""

    __pydantic_config__ = ConfigDict(extra="forbid")  # type: ignore[misc]

    range: CommsRange
    share_coverage: ShareCoverage


@spec
class Preset:
    """A tuned planner.

    Attributes:
        name: preset name (usable as a planner name).
        planner: the group settings.
        description: what it is and what was measured.
        comms: entries merged into the scenario's ``[comms]`` (``range``, ``share_coverage``).
        team_sizes: the team sizes it was tuned for (increasing; empty: not stated).
    """

    name: Text = Field(description="preset name, usable as a planner name",
                       json_schema_extra={"doc_default": "the file stem"})
    planner: PlannerSpec = Field(description="the robot-group settings")
    description: Text = Field("", description="what it is and what was measured")
    comms: PresetComms = Field(default_factory=dict, description="merged into the scenario's `[comms]`")
    team_sizes: TeamSizes = Field((), description="the team sizes it was tuned for (each >= 1, increasing); shown by `swarmsearch list`",
                                  json_schema_extra={"doc_default": "`[]` (not stated)"})

    @property
    def team_range(self) -> str:
        """The tuned team sizes in words: ``"4 robots"``, ``"4-32 robots (4, 8, 16, 32)"``, ``""`` if not stated."""
        s = self.team_sizes
        if not s:
            return ""
        if len(s) == 1:
            return f"{s[0]} robot{'s' if s[0] > 1 else ''}"
        return f"{s[0]}-{s[-1]} robots ({', '.join(map(str, s))})"

    oscillator = _OfPlanner("The driving system (str).")
    params = _OfPlanner("Its parameters (a mapping by name).")
    heading = _OfPlanner("The embedding (a :class:`~swarmsearch.schema.spec.HeadingSpec`).")
    state_jitter = _OfPlanner("Per-robot perturbation of the default start (float).")
    coverage_bias = _OfPlanner("Turn rate of the coverage bias [rad/s].")
    bias_lookahead = _OfPlanner("Probe distance of the coverage bias [m].")
    bias_angle = _OfPlanner("Probe half-angle of the coverage bias [rad].")
