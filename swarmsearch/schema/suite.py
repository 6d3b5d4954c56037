"""The benchmark suite schema: which scenarios, planners, team sizes and seeds a bench runs.

A suite file (``benchmarks/suites/NAME.toml``)::

    name = "paper"
    scenarios = ["fig6-lorenz-walls"]   # packaged names, or paths relative to the suite file
    planners = ["lorenz", "levy"]
    robots = [1, 4]
    seeds = 3
    duration = 120.0
    dt = 0.05
"""

from __future__ import annotations

from typing import Annotated, Optional

from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

from .base import Integer, Number, Text, spec

__all__ = ["Suite"]


def _non_empty(items: tuple) -> tuple:
    if not items:
        raise PydanticCustomError("too_few", "expected a non-empty list")
    return items


Name = Annotated[Text, Field(min_length=1)]
Names = Annotated[tuple[Name, ...], AfterValidator(_non_empty)]
TeamSizes = Annotated[tuple[Annotated[Integer, Field(ge=1)], ...], AfterValidator(_non_empty)]


@spec
class Suite:
    """A suite file.

    Attributes:
        name: suite name (default: the file stem).
        scenarios: packaged scenario names, or paths (relative to the suite file).
        planners: planner or preset names (``None``: each scenario's own controllers).
        robots: team sizes (``None``: each scenario's own team).
        seeds: seeds per configuration (``None``: the bench default).
        duration: simulated seconds (``None``: each scenario's ``[sim] duration``).
        description: free text.
        source: the file it came from (set by the loader).
        dt: step size applied to every scenario (``None``: each scenario's ``[sim] dt``), validated
            as there.
    """

    name: Name = Field(description="suite name", json_schema_extra={"doc_default": "the file stem"})
    scenarios: Names = Field(description="packaged scenario names, or paths relative to the suite file")
    planners: Optional[Names] = Field(None, description="planner or preset names",
                                      json_schema_extra={"doc_default": "each scenario's own"})
    robots: Optional[TeamSizes] = Field(None, description="team sizes",
                                        json_schema_extra={"doc_default": "each scenario's own"})
    seeds: Optional[Annotated[Integer, Field(ge=1)]] = Field(
        None, description="seeds per configuration", json_schema_extra={"doc_default": "3"})
    duration: Optional[Annotated[Number, Field(gt=0.0)]] = Field(
        None, description="simulated seconds per run", json_schema_extra={"doc_default": "each scenario's",
                                                                          "unit": "s"})
    description: Text = Field("", description="what the suite compares")
    source: Optional[str] = None
    dt: Optional[Annotated[Number, Field(gt=0.0)]] = Field(
        None, description="step size for every scenario (validated as there)",
        json_schema_extra={"doc_default": "each scenario's", "unit": "s"})
