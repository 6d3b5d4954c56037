"""The benchmark suite schema: which scenarios, planners, team sizes and seeds a bench runs.

A suite file (``benchmarks/suites/NAME.toml``)::

    name = "paper"
    scenarios = ["fig6-lorenz-walls"]   # packaged names, or paths relative to the suite file
    planners = ["lorenz", "levy"]
    robots = [1, 4]
    seeds = 3
    duration = 120.0
    dt = 0.05

    [[bodies]]                          # optional: every run once per body variant
    name = "ideal"                      # no other key: the scenario's own robots
    [[bodies]]
    name = "diff-drive"
    radius = 0.1
    collisions = "reflect"
    drive = { max_turn_rate = 2.84, max_speed = 0.22, wheel_base = 0.16, max_wheel_speed = 0.26 }
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

from .base import Integer, Number, Text, spec
from .spec import DriveSpec

__all__ = ["BodyVariant", "Suite"]


def _non_empty(items: tuple) -> tuple:
    if not items:
        raise PydanticCustomError("too_few", "expected a non-empty list")
    return items


Name = Annotated[Text, Field(min_length=1)]
Names = Annotated[tuple[Name, ...], AfterValidator(_non_empty)]
TeamSizes = Annotated[tuple[Annotated[Integer, Field(ge=1)], ...], AfterValidator(_non_empty)]


@spec
class BodyVariant:
    """A body variant of a suite: what every robot group of every run is given (``None``: as the
    scenario, or the planner, has it).

    Attributes:
        name: the variant's name (the rows' ``body`` column; planners are shown as ``planner[name]``).
        radius, drive, detection_probability, report_noise, speed, odometry_noise: set on every robot group
            (``[[robots]]``).
        collisions: ``[sim] collisions``.
    """

    name: Annotated[Text, Field(min_length=1, pattern=r"^[A-Za-z0-9_.+-]+$")] = Field(
        description="variant name (letters, digits, `_.+-`)")
    radius: Optional[Annotated[Number, Field(ge=0.0)]] = Field(
        None, description="body radius of every group", json_schema_extra={"unit": "m", "doc_default": "the scenario's"})
    drive: Optional[DriveSpec] = Field(None, description="drive limits of every group",
                                       json_schema_extra={"doc_default": "the scenario's"})
    detection_probability: Optional[Annotated[Number, Field(gt=0.0, le=1.0)]] = Field(
        None, description="detection probability (within one second in reach) of every group",
        json_schema_extra={"doc_default": "the scenario's"})
    report_noise: Optional[Annotated[Number, Field(ge=0.0)]] = Field(
        None, description="position-report noise of every group", json_schema_extra={"unit": "m", "doc_default": "the scenario's"})
    speed: Optional[Annotated[Number, Field(gt=0.0)]] = Field(
        None, description="speed of every group", json_schema_extra={"unit": "m/s", "doc_default": "the scenario's"})
    odometry_noise: Optional[Annotated[Number, Field(ge=0.0, le=10.0)]] = Field(
        None, description="drift of the position estimate of every group's position-using planner",
        json_schema_extra={"unit": "m/m", "doc_default": "the scenario's"})
    collisions: Optional[Literal["none", "reflect"]] = Field(
        None, description="`[sim] collisions`", json_schema_extra={"doc_default": "the scenario's"})


def _distinct(items: tuple) -> tuple:
    items = _non_empty(items)
    names = [b.name for b in items]
    for k, n in enumerate(names):
        if n in names[:k]:
            raise PydanticCustomError("duplicate", "body variant '{name}' is named twice", {"name": n})
    return items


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
        durations: simulated seconds per team size, one per entry of ``robots`` (``None``: ``duration``).
        description: free text.
        source: the file it came from (set by the loader).
        dt: step size applied to every scenario (``None``: each scenario's ``[sim] dt``), validated
            as there.
        bodies: body variants (:class:`BodyVariant`): every run once per variant (``None``: the
            scenarios' own robots only).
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
    durations: Optional[Annotated[tuple[Annotated[Number, Field(gt=0.0)], ...], AfterValidator(_non_empty)]] = Field(
        None, description="simulated seconds per team size, one per entry of `robots` (instead of `duration`; "
                          "`--duration` and `--robots` on the command line override them)",
        json_schema_extra={"doc_default": "`duration`", "unit": "s"})
    description: Text = Field("", description="what the suite compares")
    source: Optional[str] = None
    dt: Optional[Annotated[Number, Field(gt=0.0)]] = Field(
        None, description="step size for every scenario (validated as there)",
        json_schema_extra={"doc_default": "each scenario's", "unit": "s"})
    bodies: Optional[Annotated[tuple[BodyVariant, ...], AfterValidator(_distinct)]] = Field(
        None, description="body variants `[[bodies]]` (below): every run once per variant",
        json_schema_extra={"doc_default": "the scenarios' own robots"})
