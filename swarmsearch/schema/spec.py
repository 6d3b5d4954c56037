"""The scenario schema: one frozen, strict table type per TOML table.

These pydantic dataclasses are what :func:`swarmsearch.load_scenario` returns and what
:class:`swarmsearch.Simulator` consumes. Each field carries its type, default, range and
description; the field tables of ``docs/scenario-format.md`` are generated from them
(``python -m swarmsearch.config.doc_tables``). Constructing a table checks its fields; the
checks that need geometry or the oscillator registry (polygon validity, free space, step size)
and the rules that relate several fields run in :mod:`swarmsearch.config.checks` on every
scenario the loader builds or derives.

Units: metres, seconds, radians.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Annotated, Any, Literal, Mapping, Optional

from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

from .base import Bool, Integer, Number, Numbers, Point, Polygon, Text, at_least, is_array, is_text, one_of, spec, unit
from .patrol import INTRUDER_STRATEGIES, MOTION_KINDS, IntruderSpec, MotionSpec, PatrolSpec

#: Non-chaotic baseline controllers a robot group may name instead of an oscillator.
BASELINE_PLANNERS: tuple[str, ...] = ("random_walk", "levy", "billiard", "lawnmower", "cyclic", "chaotic_tour")
#: Oscillators whose ``state`` is the state of one cell, repeated over the robots of the group.
CELL_SYSTEMS: tuple[str, ...] = ("hyperchaos",)
#: ``heading.mode`` values.
HEADING_MODES: tuple[str, ...] = ("state", "phase", "velocity")
#: ``field`` values of targets and VDP obstacles.
FIELDS: tuple[str, ...] = ("vdp", "none")
#: ``blend`` values of targets and VDP obstacles.
BLENDS: tuple[str, ...] = ("rising", "edge", "force", "printed")
#: ``search.on_found`` values.
ON_FOUND: tuple[str, ...] = ("stay", "dwell", "release")
#: Named ``coupling.graph`` values.
GRAPHS: tuple[str, ...] = ("path", "ring", "complete", "comms")
#: ``coupling.component`` values.
COMPONENTS: tuple[str, ...] = ("x", "y")
#: Planners that patrol the points of interest of ``[patrol]`` (they need it).
PATROL_PLANNERS: tuple[str, ...] = ("cyclic", "chaotic_tour")

__all__ = ["CELL_SYSTEMS",
    "BASELINE_PLANNERS",
    "ArenaSpec",
    "SimSpec",
    "HeadingSpec",
    "RobotGroupSpec",
    "DriveSpec",
    "StrategySpec",
    "TargetSpec",
    "MotionSpec",
    "PatrolSpec",
    "IntruderSpec",
    "MOTION_KINDS",
    "INTRUDER_STRATEGIES",
    "PATROL_PLANNERS",
    "VdpObstacleSpec",
    "SearchSpec",
    "CommsSpec",
    "CouplingSpec",
    "Scenario",
]


def _distinct(message: str):
    def check(pair: tuple[int, int]) -> tuple[int, int]:
        if pair[0] == pair[1]:
            raise PydanticCustomError("distinct", message + ", got {pair}", {"pair": list(pair)})
        return pair

    return AfterValidator(check)


_at_least, _unit = at_least, unit


#: A component index of an oscillator state.
Index = Annotated[Integer, Field(ge=0)]
#: ``[i, j]``: two different component indices.
IndexPair = Annotated[tuple[Index, Index], _distinct("the two indices must differ")]
#: ``[i, j]``: an edge between two different robots of a group.
Edge = Annotated[tuple[Index, Index], _distinct("an edge joins two different robots")]
#: A parameter value: an integer, a number or an array of numbers (``nscroll``'s ``m``, ``c``).
ParamValue = one_of({"integer": (Integer, lambda v: isinstance(v, int) and not isinstance(v, bool)),
                     "array": (Numbers, is_array),
                     "number": (Number, lambda v: True)}, "expected a number or an array of numbers",
                    "number or array of numbers")
#: Named parameters.
Params = dict[Text, ParamValue]
#: A planner parameter: a number, an array of numbers, or a name (``chaotic_tour``'s ``source``).
PlannerParamValue = one_of({"integer": (Integer, lambda v: isinstance(v, int) and not isinstance(v, bool)),
                            "array": (Numbers, is_array),
                            "name": (Text, is_text),
                            "number": (Number, lambda v: True)}, "expected a number, an array of numbers or a name",
                           "number, array of numbers or string")
#: Named planner parameters.
PlannerParams = dict[Text, PlannerParamValue]
PolygonAtLeast3 = Annotated[Polygon, _at_least(3, "a polygon needs at least 3 points")]


@spec
class ArenaSpec:
    """The world: an outer wall polygon with obstacles, or an unbounded plane.

    Attributes:
        boundary: outer wall polygon, counter-clockwise or not, ``None`` when unbounded.
        obstacles: polygons removed from the free space.
        circles: disk obstacles ``(cx, cy, r)``.
        unbounded: the paper's free-plane figures; no outer wall.
        extent: ``((xmin, ymin), (xmax, ymax))``: the window that the coverage grid and
            plots use when unbounded (required then).
    """

    boundary: Optional[PolygonAtLeast3] = Field(
        None, description="outer wall: required unless `unbounded = true`, not allowed then; simple "
                          "and of non-zero area", json_schema_extra=_unit("m"))
    obstacles: tuple[PolygonAtLeast3, ...] = Field(
        (), description="polygons removed from the free space; simple, non-zero area, inside `boundary` "
                        "(touching the wall from inside is fine)", json_schema_extra=_unit("m"))
    circles: tuple[tuple[Number, Number, Number], ...] = Field(
        (), description="disk obstacles `[cx, cy, r]`, `r > 0`, inside `boundary`",
        json_schema_extra=_unit("m"))
    unbounded: Bool = Field(False, description="the free plane of the paper's figures 2-4: no outer wall")
    extent: Optional[tuple[Point, Point]] = Field(
        None, description="`[[xmin, ymin], [xmax, ymax]]`: the window of the coverage grid and the plots; "
                          "required when `unbounded = true`, not allowed otherwise; `xmin < xmax`, "
                          "`ymin < ymax`", json_schema_extra=_unit("m"))


@spec
class SimSpec:
    """Time stepping and the coverage grid.

    Attributes:
        dt: step size of robot time [s].
        duration: default horizon of ``swarmsearch run`` [s].
        cell_size: side of a coverage grid cell [m].
        integrator: tableau name for the oscillators (``rk4``, ``heun``, ``euler``, ...).
        max_bounces: reflections resolved within one step before the robot is stopped
            at its last contact point.
        collisions: ``none`` | ``reflect``: whether bodies that touch are mirror-mapped off each other.
    """

    dt: Number = Field(0.01, gt=0.0, description="step of robot time; checked against the stability "
                                                 "limit of every oscillator with the integrator",
                       json_schema_extra=_unit("s"))
    duration: Number = Field(100.0, gt=0.0, description="horizon of `swarmsearch run`; steps = "
                                                        "round(duration / dt)", json_schema_extra=_unit("s"))
    cell_size: Number = Field(0.5, gt=0.0, description="side of a coverage grid cell; not larger than the "
                                                       "arena", json_schema_extra=_unit("m"))
    integrator: Text = Field("rk4", description="a tableau of `swarmsearch.dynamics.integrate.TABLEAUX` "
                                                "(`euler`, `heun`, `midpoint`, `ralston`, `rk3`, `rk38`, `rk4`)")
    max_bounces: Integer = Field(8, ge=1, description="reflections resolved within one step before the "
                                                      "robot stops at its last contact point")
    collisions: Literal["none", "reflect"] = Field(
        "none", description="robot-robot contact: `none` (bodies pass through each other) or `reflect` (bodies "
                            "that touch are mirror-mapped off each other; needs `robots.radius > 0`)")

    @property
    def steps(self) -> int:
        """Number of steps in ``duration``."""
        return int(round(self.duration / self.dt))


@spec
class HeadingSpec:
    """The embedding of the oscillator into the robot heading (DESIGN §2, eqs. 7–10).

    ``mode = "state"``: theta = sigma * gain * x[index] + offset.
    ``mode = "phase"``: theta = sigma * gain * atan2(x[j], x[i]) + offset, ``(i, j) = indices``.
    ``mode = "velocity"``: theta = sigma * gain * atan2(dx[j], dx[i]) + offset.

    Attributes:
        mode: ``state`` | ``phase`` | ``velocity``.
        index: component for ``state`` mode; ``None`` means the system's default.
        indices: ``(i, j)`` for ``phase`` / ``velocity``; ``None`` means the system's default plane.
        gain: g.
        offset: initial phi [rad].
        time_scale: oscillator time per robot time (dt_osc = time_scale * dt).
    """

    mode: Literal["state", "phase", "velocity"] = Field(
        "state", description="`state`: raw = x[index]; `phase`: raw = atan2(x[j], x[i]); "
                             "`velocity`: raw = atan2(dx[j], dx[i])")
    index: Optional[Index] = Field(
        None, description="component for mode `state` (default: the system's heading component); below "
                          "the state dimension (the cell's for hyperchaos); only in mode `state`",
        json_schema_extra={"doc_default": "the system's"})
    indices: Optional[IndexPair] = Field(
        None, description="`[i, j]` for modes `phase` and `velocity` (default: the system's plane); "
                          "below the dimension; not in mode `state`",
        json_schema_extra={"doc_default": "the system's"})
    gain: Number = Field(1.0, description="g")
    offset: Number = Field(0.0, description="initial phi", json_schema_extra=_unit("rad"))
    time_scale: Number = Field(1.0, gt=0.0, description="oscillator time per robot time; multiplies `dt` "
                                                        "in the step-size check")


#: Fields shared by a robot group and a planner preset.
StateJitter = Annotated[Number, Field(ge=0.0, description="half-width of the seeded uniform perturbation "
                                                          "each robot adds to `state`")]
CoverageBias = Annotated[Number, Field(ge=0.0, description="turn rate toward uncovered cells of the robot's "
                                                           "coverage map (merged over the radio when "
                                                           "`[comms] share_coverage`); 0 disables it",
                                       json_schema_extra=_unit("rad/s"))]
BiasLookahead = Annotated[Number, Field(gt=0.0, description="how far ahead the coverage map is probed",
                                        json_schema_extra=_unit("m"))]
BiasAngle = Annotated[Number, Field(gt=0.0, lt=3.1416, description="half-angle between the left and right "
                                                                   "probes", json_schema_extra=_unit("rad"))]
OscillatorName = Annotated[Text, Field(description="a name of `swarmsearch.dynamics.oscillators.names()` "
                                                   "or a baseline planner (`random_walk`, `levy`, "
                                                   "`billiard`, `lawnmower`, `cyclic`, `chaotic_tour`)")]
OscillatorParams = Annotated[Params, Field(description="oscillator parameters by name (the system's "
                                                       "defaults when empty), accepted by "
                                                       "`oscillators.make`; not for a baseline planner")]
@spec
class DriveSpec:
    """Drive limits of a two-wheeled robot (eq. 1 with bounded inputs); every field optional.

    The chaotic heading becomes a reference that the robot's own heading follows at a bounded angular
    velocity; the speed is bounded, and the wheel speeds ``v +- omega wheel_base / 2`` stay within
    ``max_wheel_speed`` (the robot slows down to turn where it must).

    Attributes:
        max_turn_rate: bound of the angular velocity [rad/s] (``None``: no bound of its own).
        max_speed: bound of the forward speed [m/s].
        wheel_base: distance between the wheels [m] (with ``max_wheel_speed``).
        max_wheel_speed: bound of each wheel's speed [m/s] (with ``wheel_base``).
    """

    max_turn_rate: Optional[Number] = Field(None, gt=0.0, description="bound of the angular velocity",
                                            json_schema_extra={"unit": "rad/s", "doc_default": "none"})
    max_speed: Optional[Number] = Field(None, gt=0.0, description="bound of the forward speed",
                                        json_schema_extra={"unit": "m/s", "doc_default": "none"})
    wheel_base: Optional[Number] = Field(None, gt=0.0, description="distance between the wheels; with "
                                                                   "`max_wheel_speed`",
                                         json_schema_extra={"unit": "m", "doc_default": "none"})
    max_wheel_speed: Optional[Number] = Field(None, gt=0.0, description="bound of each wheel's speed "
                                                                        "`v +- omega wheel_base / 2`; with "
                                                                        "`wheel_base`",
                                              json_schema_extra={"unit": "m/s", "doc_default": "none"})


def _gain(description: str):
    """The field of a strategy's gain: a turn rate [rad/s], at least 0, by default 0 (the rule off)."""
    return Field(0.0, ge=0.0, description=description, json_schema_extra=_unit("rad/s"))


@spec
class StrategySpec:
    """Team search strategies of a robot group (:mod:`swarmsearch.team.strategies`); every gain 0 (off) by
    default. Each adds a turn rate to the heading offset phi, as ``coverage_bias`` does, so the chaotic
    oscillator still drives the heading.

    Attributes:
        dispersion: turn rate [rad/s] away from the robots in radio range (``[comms] range``), weighted
            by ``1 - d / range``.
        territory: turn rate [rad/s] that keeps the robot in the part of the map closer to itself than to
            any known team position (its Voronoi cell), probed ``territory_lookahead`` ahead.
        territory_lookahead: probe distance of the territory rule [m].
        frontier: turn rate [rad/s] toward the nearest uncovered free cell of the robot's coverage map
            within ``frontier_radius`` when its probes (``bias_lookahead``, ``bias_angle``) see none.
        frontier_radius: how far the frontier (and the sweep's unsearched ground) is looked for [m].
        sweep: turn rate [rad/s] of the coverage-bias rule on unsearched ground (no covered cell within
            ``sweep_radius`` of a probe); where the probes see none, toward the nearest unsearched cell within
            ``frontier_radius``, and where there is none, the rule on uncovered cells. Meant in place of
            ``coverage_bias``, so that sweeps lie about a search radius apart first and the gaps between them
            are covered after.
        sweep_radius: the search radius of the sweep's probes [m] (about a target's detection reach).
        sweep_lookahead: how far ahead the sweep probes for unsearched ground [m]; more than ``sweep_radius``
            plus half a cell's diagonal, else the robot's own trail counts as searched ground ahead.
    """

    dispersion: Number = _gain("turn rate away from the robots in radio range (weight `1 - d / range`); needs "
                               "`[comms] range > 0`")
    territory: Number = _gain("turn rate that keeps the robot in its Voronoi cell among the known team positions")
    territory_lookahead: Number = Field(2.0, gt=0.0, description="probe distance of the territory rule",
                                        json_schema_extra=_unit("m"))
    frontier: Number = _gain("turn rate toward the nearest uncovered cell of the robot's map when its coverage "
                             "probes see none")
    frontier_radius: Number = Field(5.0, gt=0.0, description="how far the frontier (and the sweep's unsearched "
                                                                 "ground) is looked for",
                                    json_schema_extra=_unit("m"))
    sweep: Number = _gain("coverage-bias turn rate toward unsearched ground (no covered cell within "
                          "`sweep_radius` of a probe), else toward the nearest unsearched cell within "
                          "`frontier_radius`, else toward uncovered cells; in place of `coverage_bias`")
    sweep_radius: Number = Field(0.5, ge=0.0, description="search radius of the sweep's probes",
                                 json_schema_extra=_unit("m"))
    sweep_lookahead: Number = Field(1.0, gt=0.0, description="how far ahead the sweep probes for unsearched "
                                                             "ground (more than `sweep_radius` plus half a cell's "
                                                             "diagonal, else its own trail is searched ground)",
                                    json_schema_extra=_unit("m"))


Start = one_of({"name": (Literal["random"], is_text), "points": (tuple[Point, ...], is_array)},
               'expected "random" or a list of [x, y] points', '`"random"` or array of points')


@spec
class RobotGroupSpec:
    """One group of identical robots.

    Attributes:
        count: robots in the group.
        oscillator: registered system name (``swarmsearch.dynamics.oscillators.names()``) or a
            planner name (``random_walk``, ``levy``, ``billiard``, ``lawnmower``).
        params: oscillator parameters by name.
        state: initial oscillator state of every robot in the group (``None``: the
            system's default); with ``state_jitter > 0`` each robot adds a seeded
            uniform perturbation of that half-width.
        state_jitter: half-width of the per-robot perturbation of ``state``.
        heading: the embedding.
        speed: v [m/s].
        sensor_radius: coverage and detection footprint [m].
        start: list of ``count`` start points, or ``"random"`` (seeded, in free space).
        planner_params: extra parameters of a baseline planner.
        coverage_bias: team strategy "bias away from covered ground": a turn rate [rad/s] added to
            the heading offset phi toward uncovered cells of the robot's own coverage map (merged
            over the communication graph when ``[comms] share_coverage``); 0 disables it.
        bias_lookahead: how far ahead the map is probed [m].
        bias_angle: half-angle between the left and right probes [rad].
        cells: hyperchaos only: the n-double-scroll cells each robot carries. ``1`` (the framework's
            extension): one cell per robot, the group's cells coupled across robots by ``[coupling]``;
            ``2`` or more (the paper's robot, eq. 10): a network of that many cells inside every robot,
            coupled among themselves by ``[coupling]``, the heading read from the network's state.
        drive: drive limits (``None``: the ideal robot, whose heading is the chaotic heading).
        detection_probability: the probability that the robot detects a target within one second spent
            inside its detection radius (1: at once, the paper's sensor); per step it is
            ``1 - (1 - p) ** dt``, so that the find rate does not depend on ``dt``.
        odometry_noise: drift of the position estimate [m per m travelled] that position-using planners
            (lawnmower, cyclic, chaotic_tour, territory, frontier, sweep) steer by; chaotic oscillators
            read no position.
        strategy: team search strategies (``None``: none; :class:`StrategySpec`).
        radius: body radius [m] (0: the paper's point robot). Walls and obstacles keep the body's centre
            this far away (the free space is shrunk once at setup); every group of a scenario has the
            same radius.
        report_noise: standard deviation [m] of the noise on the position the robot reports to the team
            (each axis, drawn anew every step; 0: the true position).
    """

    count: Integer = Field(1, ge=1, description="robots in the group")
    oscillator: OscillatorName = "lorenz"
    params: OscillatorParams = Field(default_factory=dict)
    state: Optional[Numbers] = Field(
        None, description="start state of every robot of the group (one cell's for hyperchaos); its length "
                          "is the system's dimension; not for a baseline planner",
        json_schema_extra={"doc_default": "the system's"})
    state_jitter: StateJitter = 0.0
    heading: HeadingSpec = Field(default_factory=HeadingSpec, description="the embedding (below)")
    speed: Number = Field(1.0, ge=0.0, description="v", json_schema_extra=_unit("m/s"))
    sensor_radius: Number = Field(0.25, gt=0.0, description="coverage and detection footprint",
                                  json_schema_extra=_unit("m"))
    start: Start = Field("random", description="`\"random\"` (seeded, in free space) or `count` points in "
                                               "the free space", json_schema_extra=_unit("m"))
    planner_params: PlannerParams = Field(default_factory=dict, description="parameters of a baseline planner")
    coverage_bias: CoverageBias = 0.0
    bias_lookahead: BiasLookahead = 1.0
    bias_angle: BiasAngle = 0.8
    cells: Integer = Field(1, ge=1, description="hyperchaos only: cells per robot; `1`: one cell per robot, "
                                                "coupled across robots (the framework's extension); `>= 2`: "
                                                "the paper's robot, a network of that many cells in every "
                                                "robot, coupled by `[coupling]` (eq. 10)")
    radius: Number = Field(0.0, ge=0.0, description="body radius: walls and obstacles keep the centre this far "
                                                    "away (0: a point robot); the same for every group",
                           json_schema_extra=_unit("m"))
    drive: Optional[DriveSpec] = Field(None, description="drive limits (below); absent: the ideal robot",
                                       json_schema_extra={"doc_default": "none"})
    detection_probability: Number = Field(1.0, gt=0.0, le=1.0, description="probability that the robot detects "
                                                                           "a target within one second in reach "
                                                                           "of it (a rate: the same whatever `dt`; "
                                                                           "seeded)")
    report_noise: Number = Field(0.0, ge=0.0, description="standard deviation of the noise on the position the "
                                                          "robot reports to the team, each axis, drawn anew every "
                                                          "step (seeded)", json_schema_extra=_unit("m"))
    odometry_noise: Number = Field(0.0, ge=0.0, le=10.0, description="drift of the position estimate that "
                                                                    "position-using planners steer by, per metre "
                                                                    "travelled (0: they know the true position)",
                                   json_schema_extra=_unit("m/m"))
    strategy: Optional[StrategySpec] = Field(None, description="team search strategies (below); absent: none",
                                             json_schema_extra={"doc_default": "none"})


Position = Annotated[Point, Field(description="centre; in the free space", json_schema_extra=_unit("m"))]
Hidden = Annotated[Bool, Field(description="known to the team only once sensed")]
FieldKind = Annotated[Literal["vdp", "none"], Field(description="`none`: detection only, no field")]
Mu = Annotated[Number, Field(gt=0.0, description="Van der Pol damping")]
Blend = Annotated[Literal["rising", "edge", "force", "printed"], Field(
    description="the field's weight in eq. 17: `rising` (1 at the centre, 0 at the influence radius), "
                "`edge` (1 at the radius), `force` (eq. 14 normalised), `printed` (as printed)")]
Influence = Annotated[Number, Field(gt=0.0, description="radius of the field; `>= radius`",
                                    json_schema_extra=_unit("m"))]


@spec
class TargetSpec:
    """A target: found when a robot comes within ``radius``; a VDP field inside ``influence``.

    ``blend`` is the field's weight in eq. 17 (:func:`swarmsearch.targets.vdp.blend_weight`):
    ``rising`` (1 at the centre, 0 at the influence radius), ``edge``, ``force`` or ``printed``.
    """

    position: Position
    radius: Number = Field(0.5, gt=0.0, description="detection radius and limit cycle",
                           json_schema_extra=_unit("m"))
    influence: Influence = 3.0
    hidden: Hidden = False
    field: FieldKind = "vdp"
    mu: Mu = 1.0
    blend: Blend = "rising"
    motion: Optional[MotionSpec] = Field(None, description="how the target moves (below); absent: static",
                                         json_schema_extra={"doc_default": "static"})


@spec
class VdpObstacleSpec:
    """A disk obstacle (hard wall at ``radius``) with a repelling VDP field inside ``influence``.

    Defaults that make the time-reversed field a fence: a weakly damped cycle (``mu = 0.1``, nearly
    a rotation, so the field turns a robot along the wall) with the ``edge`` weight (1 at the wall).
    """

    position: Position
    radius: Number = Field(1.0, gt=0.0, description="hard wall and limit cycle", json_schema_extra=_unit("m"))
    influence: Influence = 2.5
    hidden: Hidden = False
    field: FieldKind = "vdp"
    mu: Mu = 0.1
    blend: Blend = "edge"


@spec
class SearchSpec:
    """Concentric search around a found target (paper section 5)."""

    radius: Number = Field(2.0, gt=0.0, description="radius of the virtual circular mirror",
                           json_schema_extra=_unit("m"))
    dwell: Number = Field(30.0, ge=0.0, description="time spent searching", json_schema_extra=_unit("s"))
    on_found: Literal["stay", "dwell", "release"] = Field(
        "dwell", description="`stay`: search around the target for good; `dwell`: for `dwell` seconds, then "
                             "resume; `release`: no concentric search")


CommsRange = Annotated[Number, Field(ge=0.0, description="radio range; 0 means no communication",
                                     json_schema_extra=_unit("m"))]
ShareCoverage = Annotated[Bool, Field(description="merge the coverage maps over the communication graph")]


@spec
class CommsSpec:
    """Range-limited communication graph. ``range = 0`` means no communication."""

    range: CommsRange = 0.0
    latency: Integer = Field(0, ge=0, description="delay of a message", json_schema_extra=_unit("steps"))
    drop: Number = Field(0.0, ge=0.0, lt=1.0, description="probability that a message is lost")
    share_coverage: ShareCoverage = False


Graph = one_of({"name": (Literal["path", "ring", "complete", "comms"], is_text),
                "edges": (tuple[Edge, ...], is_array)},
               "expected one of ['path', 'ring', 'complete', 'comms'] or a list of [i, j] edges",
               "string or array of `[i, j]`")


@spec
class CouplingSpec:
    """Diffusive coupling of hyperchaos cells across robots (eqs. 5–6, 9–10).

    ``graph``: ``"path"`` | ``"ring"`` | ``"complete"`` | ``"comms"`` | edge list ``((i, j), ...)``.
    """

    graph: Graph = Field("path", description="`path`, `ring`, `complete`, `comms` (the live communication "
                                             "graph) or edges `[i, j]` of robots within a hyperchaos group")
    component: Literal["x", "y"] = Field("y", description="the equation the diffusive term is added to")
    strength: Number = Field(0.01, ge=0.0, description="D")
    law: Literal["diffusive", "repulsive"] = Field(
        "diffusive", description="`diffusive`: D (x_l - x_j), pulls coupled cells together (the paper's); "
                                 "`repulsive`: D (x_j - x_l) exp(-(x_j - x_l)^2 / (2 width^2)), keeps them apart")
    width: Number = Field(0.1, ge=1e-6, description="width of the repulsive law (differences of x it acts over); "
                                                   "only with `law = \"repulsive\"`")


Groups = Annotated[tuple[RobotGroupSpec, ...], _at_least(1, "needs at least one [[robots]] group")]

@spec
class Scenario:
    """A whole validated world.

    Attributes:
        name: short identifier.
        description: free text.
        arena, sim, robots, targets, vdp_obstacles, search, comms, coupling: the tables.
        source: the file it came from (``None`` when built in code); not part of the content
            (equality, :meth:`to_dict` and :attr:`hash` leave it out).
    """

    name: Text = Field(description="short identifier", json_schema_extra={"doc_default": "the file stem"})
    description: Text = Field("", description="what the scenario reproduces")
    arena: ArenaSpec = Field(default_factory=ArenaSpec, description="the world")
    sim: SimSpec = Field(default_factory=SimSpec, description="time stepping and the coverage grid")
    robots: Groups = Field((RobotGroupSpec(),), description="robot groups",
                           json_schema_extra={"doc_default": "one default group"})
    targets: tuple[TargetSpec, ...] = Field((), description="Van der Pol targets")
    vdp_obstacles: tuple[VdpObstacleSpec, ...] = Field((), description="Van der Pol obstacles")
    search: SearchSpec = Field(default_factory=SearchSpec, description="concentric search around a found "
                                                                       "target")
    comms: CommsSpec = Field(default_factory=CommsSpec, description="communication graph")
    coupling: CouplingSpec = Field(default_factory=CouplingSpec, description="coupling of hyperchaos cells "
                                                                             "across robots")
    patrol: Optional[PatrolSpec] = Field(None, description="points of interest to patrol; absent: no patrol")
    intruders: tuple[IntruderSpec, ...] = Field((), description="intruders evaluated against the patrol")
    source: Optional[str] = dataclasses.field(default=None, compare=False)

    @property
    def n_robots(self) -> int:
        """Total robots over all groups."""
        return sum(g.count for g in self.robots)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a TOML-shaped dict (what :func:`swarmsearch.load_scenario_dict` reads).

        Tuples become lists and unset optional fields (``None``) are left out, so that
        ``load_scenario_dict(s.to_dict()) == s``. ``source`` is left out.
        """
        return _drop_none(self._content())

    @property
    def hash(self) -> str:
        """Stable content hash (sha256, 16 hex digits) of the specification."""
        blob = json.dumps(self._content(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def _content(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d.pop("source", None)
        if d["sim"].get("collisions") == "none":  # added since results were stored: off its default only
            d["sim"].pop("collisions")
        for key, default in _LATER_COUPLING.items():  # likewise
            if d["coupling"].get(key) == default:
                d["coupling"].pop(key)
        for key, default in _LATER_TOP.items():
            if d.get(key) == default:
                d.pop(key)
        for target in d["targets"]:
            if target.get("motion") is None:
                target.pop("motion", None)
        for group in d["robots"]:  # fields added since results were stored count only off their default
            for key, default in _LATER_FIELDS.items():
                if group.get(key) == default:
                    group.pop(key)
        return json.loads(json.dumps(d, default=_jsonable))


#: Robot-group fields added after benchmark results were stored (keyed by the hash), with the default
#: at which they are left out of the hash.
_LATER_FIELDS = {"cells": 1, "radius": 0.0, "drive": None, "detection_probability": 1.0, "report_noise": 0.0,
                 "strategy": None, "odometry_noise": 0.0}
#: Top-level tables added after benchmark results were stored, with the default left out of the hash.
_LATER_TOP = {"patrol": None, "intruders": ()}
#: ``[coupling]`` fields added after benchmark results were stored, with the default left out of the hash.
_LATER_COUPLING = {"law": "diffusive", "width": 0.1}


def table_dict(table: Any) -> dict[str, Any]:
    """A table of the schema as a TOML-shaped dict (lists, no ``None`` entries)."""
    return _drop_none(json.loads(json.dumps(dataclasses.asdict(table), default=_jsonable)))


def _drop_none(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_drop_none(v) for v in value]
    return value


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON-able: {obj!r}")
