"""The tables of the jobs beyond static search: how targets move, the points a team patrols, and the
intruders who test the patrol (``[[targets]] motion``, ``[patrol]``, ``[[intruders]]``).

Frozen, strict pydantic dataclasses like the rest of the schema (:mod:`swarmsearch.schema.spec`
builds the scenario from them); the rules relating them to the arena and the run live in
:mod:`swarmsearch.config.checks`.
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import Field

from .base import Integer, Number, Point, at_least, is_array, is_text, one_of, spec, unit

__all__ = ["INTRUDER_STRATEGIES", "MOTION_KINDS", "IntruderSpec", "MotionSpec", "PatrolSpec"]

#: ``targets.motion.kind`` values.
MOTION_KINDS: tuple[str, ...] = ("static", "random_walk", "levy", "transit", "evasive")
#: ``intruders.strategy`` values, from least to most informed (``agent``: a learning agent of the env).
INTRUDER_STRATEGIES: tuple[str, ...] = ("random", "watching", "predicting", "agent")

_unit, _at_least = unit, at_least


@spec
class MotionSpec:
    """How a target moves (``kind = "static"``: it does not, the paper's target).

    A moving target is a point in the robots' free space: it is mirror-mapped off walls and obstacles
    by the robots' law, so it never leaves the arena nor enters an obstacle. Its random draws come
    from a stream of its own (:mod:`swarmsearch.targets.motion`).

    Attributes:
        kind: ``static``, ``random_walk`` (heading diffusion ``turn_noise``), ``levy`` (straight
            flights of Lévy-distributed length, exponent ``mu``, at least ``flight_min``), ``transit``
            (the loop start, ``waypoints``..., back to the start, at ``speed``), ``evasive`` (straight
            away from the nearest robot within ``flee_radius``, a random walk otherwise).
        speed: [m/s]; turn_noise: [rad/√s]; mu: Lévy exponent of the flight lengths, in (1, 3];
        flight_min: shortest flight [m]; waypoints: ``[[x, y], ...]`` [m]; flee_radius: [m].
    """

    kind: Literal["static", "random_walk", "levy", "transit", "evasive"] = Field(
        "static", description="`static`, `random_walk`, `levy`, `transit` or `evasive`")
    speed: Number = Field(0.0, ge=0.0, le=1e3, description="speed of a moving target; > 0 unless static",
                          json_schema_extra=_unit("m/s"))
    turn_noise: Number = Field(1.0, ge=0.0, le=1e3, description="random_walk and evasive: heading diffusion "
                                                               "(the heading's std after 1 s)",
                               json_schema_extra=_unit("rad/sqrt(s)"))
    mu: Number = Field(2.0, gt=1.0, le=3.0, description="levy: exponent of the flight-length density "
                                                      "`p(l) ~ l^-mu`, `l >= flight_min`")
    flight_min: Number = Field(1.0, gt=0.0, le=1e6, description="levy: shortest flight",
                               json_schema_extra=_unit("m"))
    waypoints: tuple[Point, ...] = Field((), description="transit: the points visited after `position`, in "
                                                         "order, then back to `position`; each leg in free space",
                                         json_schema_extra=_unit("m"))
    flee_radius: Number = Field(3.0, gt=0.0, le=1e6, description="evasive: flees the nearest robot within it",
                                json_schema_extra=_unit("m"))


PatrolPoints = one_of({"cells": (Literal["cells"], is_text),
                       "points": (Annotated[tuple[Point, ...], _at_least(1, "needs at least one point")], is_array)},
                      "expected \"cells\" or a list of [x, y] points", "`\"cells\"` or array of `[x, y]`")


@spec
class PatrolSpec:
    """Points of interest a team patrols, and how idleness is measured (:mod:`swarmsearch.world.idleness`).

    Attributes:
        points: ``[[x, y], ...]`` in the free space, or ``"cells"``: the centre of every free coverage cell.
        radius: a point is visited when a robot's centre is within it [m] (``None``: each robot's
            sensor radius).
        warmup: the first seconds, left out of the idleness metrics [s].
    """

    points: PatrolPoints = Field(description="`[[x, y], ...]` in the free space, or `\"cells\"` (every free "
                                             "coverage cell's centre)", json_schema_extra=_unit("m"))
    radius: Optional[Number] = Field(None, gt=0.0, le=1e6, description="visit radius around a point",
                                     json_schema_extra={"unit": "m", "doc_default": "the sensor radius"})
    warmup: Number = Field(0.0, ge=0.0, description="seconds left out of the metrics",
                           json_schema_extra=_unit("s"))


@spec
class IntruderSpec:
    """Intruders who strike at the patrol points and need ``dwell`` seconds there undetected
    (:mod:`swarmsearch.sim.intruders`).

    Attributes:
        strategy: ``random`` (a random point and time), ``watching`` (watches for ``watch`` seconds,
            strikes where its record says is safest), ``predicting`` (forecasts the team from its state
            known up to ``precision``), ``agent`` (``count`` learning agents of the PettingZoo env).
        dwell: penetration time [s]; attempts: attempts evaluated per run; watch: [s]; precision:
            absolute error of each known state component.
    """

    strategy: Literal["random", "watching", "predicting", "agent"] = Field(
        description="`random`, `watching`, `predicting` or `agent`")
    dwell: Number = Field(15.0, gt=0.0, description="penetration time: undetected this long, the intruder wins",
                          json_schema_extra=_unit("s"))
    attempts: Integer = Field(100, ge=1, le=100_000, description="attempts evaluated per run")
    watch: Number = Field(100.0, gt=0.0, description="watching: how long it watches before it strikes",
                          json_schema_extra=_unit("s"))
    precision: Number = Field(1e-3, gt=0.0, le=1e3, description="predicting: error of every state component "
                                                               "it knows")
    count: Integer = Field(1, ge=1, le=64, description="agent: intruder agents in the env")
    view_radius: Number = Field(5.0, gt=0.0, le=1e6, description="agent: how far it sees robots",
                                json_schema_extra=_unit("m"))
    speed: Number = Field(1.0, gt=0.0, le=1e3, description="agent: its top speed", json_schema_extra=_unit("m/s"))
