"""Frozen, validated scenario specification.

These dataclasses are what :func:`swarmsearch.load_scenario` returns and what
:class:`swarmsearch.Simulator` consumes. They carry no behaviour beyond derived
properties; validation lives in :mod:`swarmsearch.config.scenario`.

Units: metres, seconds, radians.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

Point = tuple[float, float]
Polygon = tuple[Point, ...]

#: Non-chaotic baseline controllers a robot group may name instead of an oscillator.
BASELINE_PLANNERS: tuple[str, ...] = ("random_walk", "levy", "billiard", "lawnmower")

__all__ = [
    "BASELINE_PLANNERS",
    "ArenaSpec",
    "SimSpec",
    "HeadingSpec",
    "RobotGroupSpec",
    "TargetSpec",
    "VdpObstacleSpec",
    "SearchSpec",
    "CommsSpec",
    "CouplingSpec",
    "Scenario",
]


@dataclass(frozen=True)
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

    boundary: Polygon | None = None
    obstacles: tuple[Polygon, ...] = ()
    circles: tuple[tuple[float, float, float], ...] = ()
    unbounded: bool = False
    extent: tuple[Point, Point] | None = None


@dataclass(frozen=True)
class SimSpec:
    """Time stepping and the coverage grid.

    Attributes:
        dt: step size of robot time [s].
        duration: default horizon of ``swarmsearch run`` [s].
        cell_size: side of a coverage grid cell [m].
        integrator: tableau name for the oscillators (``rk4``, ``heun``, ``euler``, ...).
        max_bounces: reflections resolved within one step before the robot is stopped
            at its last contact point.
    """

    dt: float = 0.01
    duration: float = 100.0
    cell_size: float = 0.5
    integrator: str = "rk4"
    max_bounces: int = 8

    @property
    def steps(self) -> int:
        """Number of steps in ``duration``."""
        return int(round(self.duration / self.dt))


@dataclass(frozen=True)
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

    mode: str = "state"
    index: int | None = None
    indices: tuple[int, int] | None = None
    gain: float = 1.0
    offset: float = 0.0
    time_scale: float = 1.0


@dataclass(frozen=True)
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
    """

    count: int = 1
    oscillator: str = "lorenz"
    params: Mapping[str, float] = field(default_factory=dict)
    state: tuple[float, ...] | None = None
    state_jitter: float = 0.0
    heading: HeadingSpec = field(default_factory=HeadingSpec)
    speed: float = 1.0
    sensor_radius: float = 0.25
    start: tuple[Point, ...] | str = "random"
    planner_params: Mapping[str, float] = field(default_factory=dict)
    coverage_bias: float = 0.0
    bias_lookahead: float = 1.0
    bias_angle: float = 0.8


@dataclass(frozen=True)
class TargetSpec:
    """A target: found when a robot comes within ``radius``; a VDP field inside ``influence``.

    ``blend`` is the field's weight in eq. 17 (:func:`swarmsearch.targets.vdp.blend_weight`):
    ``rising`` (1 at the centre, 0 at the influence radius), ``edge``, ``force`` or ``printed``.
    """

    position: Point
    radius: float = 0.5
    influence: float = 3.0
    hidden: bool = False
    field: str = "vdp"
    mu: float = 1.0
    blend: str = "rising"


@dataclass(frozen=True)
class VdpObstacleSpec:
    """A disk obstacle (hard wall at ``radius``) with a repelling VDP field inside ``influence``.

    Defaults that make the time-reversed field a fence: a weakly damped cycle (``mu = 0.1``, nearly
    a rotation, so the field turns a robot along the wall) with the ``edge`` weight (1 at the wall).
    """

    position: Point
    radius: float = 1.0
    influence: float = 2.5
    hidden: bool = False
    field: str = "vdp"
    mu: float = 0.1
    blend: str = "edge"


@dataclass(frozen=True)
class SearchSpec:
    """Concentric search around a found target (paper section 5)."""

    radius: float = 2.0
    dwell: float = 30.0
    on_found: str = "dwell"


@dataclass(frozen=True)
class CommsSpec:
    """Range-limited communication graph. ``range = 0`` means no communication."""

    range: float = 0.0
    latency: int = 0
    drop: float = 0.0
    share_coverage: bool = False


@dataclass(frozen=True)
class CouplingSpec:
    """Diffusive coupling of hyperchaos cells across robots (eqs. 5–6, 9–10).

    ``graph``: ``"path"`` | ``"ring"`` | ``"complete"`` | ``"comms"`` | edge list ``((i, j), ...)``.
    """

    graph: str | tuple[tuple[int, int], ...] = "path"
    component: str = "y"
    strength: float = 0.01


@dataclass(frozen=True)
class Scenario:
    """A whole validated world.

    Attributes:
        name: short identifier.
        description: free text.
        arena, sim, robots, targets, vdp_obstacles, search, comms, coupling: the tables.
        source: the file it came from (``None`` when built in code).
    """

    name: str
    description: str = ""
    arena: ArenaSpec = field(default_factory=ArenaSpec)
    sim: SimSpec = field(default_factory=SimSpec)
    robots: tuple[RobotGroupSpec, ...] = (RobotGroupSpec(),)
    targets: tuple[TargetSpec, ...] = ()
    vdp_obstacles: tuple[VdpObstacleSpec, ...] = ()
    search: SearchSpec = field(default_factory=SearchSpec)
    comms: CommsSpec = field(default_factory=CommsSpec)
    coupling: CouplingSpec = field(default_factory=CouplingSpec)
    source: str | None = None

    @property
    def n_robots(self) -> int:
        """Total robots over all groups."""
        return sum(g.count for g in self.robots)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (JSON-able), without ``source``."""
        d = asdict(self)
        d.pop("source", None)
        return json.loads(json.dumps(d, default=_jsonable))

    @property
    def hash(self) -> str:
        """Stable content hash (sha256, 16 hex digits) of the specification."""
        blob = json.dumps(self.to_dict(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON-able: {obj!r}")
