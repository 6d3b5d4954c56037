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

from typing import Any, Mapping, Optional

from pydantic import ConfigDict, Field
from typing_extensions import TypedDict

from .base import Text, spec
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

__all__ = ["PlannerSpec", "PresetComms", "Preset"]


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
    """

    name: Text = Field(description="preset name, usable as a planner name",
                       json_schema_extra={"doc_default": "the file stem"})
    planner: PlannerSpec = Field(description="the robot-group settings")
    description: Text = Field("", description="what it is and what was measured")
    comms: PresetComms = Field(default_factory=dict, description="merged into the scenario's `[comms]`")

    @property
    def oscillator(self) -> str:
        """The driving system."""
        return self.planner.oscillator

    @property
    def params(self) -> Mapping[str, Any]:
        """Its parameters."""
        return self.planner.params

    @property
    def heading(self) -> HeadingSpec:
        """The embedding."""
        return self.planner.heading

    @property
    def state_jitter(self) -> float:
        """Per-robot perturbation of the default start."""
        return self.planner.state_jitter

    @property
    def coverage_bias(self) -> float:
        """Turn rate of the coverage bias."""
        return self.planner.coverage_bias

    @property
    def bias_lookahead(self) -> float:
        """Probe distance of the coverage bias."""
        return self.planner.bias_lookahead

    @property
    def bias_angle(self) -> float:
        """Probe half-angle of the coverage bias."""
        return self.planner.bias_angle
