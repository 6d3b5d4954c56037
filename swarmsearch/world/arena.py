"""Arena geometry: shapely at setup, numpy arrays of edges in the hot loop.

The free space is a shapely geometry; its walls become one-sided segments (free side on the left)
that :mod:`swarmsearch.world.reflect` mirror-maps robot steps off. A bounded arena reflects off the
outer boundary, holes and obstacles; an unbounded arena (the paper's free-plane figures) reflects
off obstacles only, and its ``extent`` is merely the coverage and plotting window.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box

from ..errors import ScenarioError, SwarmsearchError
from .clearance import NEAR as NEAR_WALL, UNSURE, clearance_codes
from .inside import NEAR, PackedFree, inside_many
from .reflect import MoveResult, WallSet, mirror_move
from ..schema.spec import ArenaSpec

__all__ = ["free_space", "centre_space", "CIRCLE_RESOLUTION", "BODY_GROW", "Arena", "ring_edges"]

#: Segments per quarter circle when a disk obstacle is turned into a polygon.
CIRCLE_RESOLUTION = 16

Disks = tuple[tuple[float, float, float], ...]

#: A body of radius ``r`` shrinks the free space by ``r * BODY_GROW``: the rounded corners of the
#: shapely buffer are polygons whose chords lie at least ``r`` from the corner they go round.
BODY_GROW = 1.0 / np.cos(np.pi / (4 * CIRCLE_RESOLUTION))


def _obstacles(spec: ArenaSpec, extra_disks: Disks = ()) -> list:
    """The obstacle polygons of ``spec`` plus the extra disks, as shapely polygons."""
    holes = [Polygon(p) for p in spec.obstacles]
    # circumscribed polygons: the disk lies inside its polygon, so no free point is inside the disk
    grow = 1.0 / np.cos(np.pi / (4 * CIRCLE_RESOLUTION))
    holes += [Point(cx, cy).buffer(r * grow, quad_segs=CIRCLE_RESOLUTION) for cx, cy, r in (*spec.circles, *extra_disks)]
    return holes


def free_space(spec: ArenaSpec, extra_disks: tuple[tuple[float, float, float], ...] = ()):
    """Free space as a shapely geometry: boundary (or extent when unbounded) minus obstacles.

    Args:
        spec: the arena table.
        extra_disks: further disk obstacles ``(cx, cy, r)`` (VDP obstacles).

    Returns:
        A shapely ``Polygon`` or ``MultiPolygon`` (may be empty when obstacles cover everything).
    """
    if spec.unbounded:
        (x0, y0), (x1, y1) = spec.extent
        outer = box(x0, y0, x1, y1)
    else:
        outer = Polygon(spec.boundary)
    holes = _obstacles(spec, extra_disks)
    if holes:
        outer = outer.difference(shapely.union_all(holes))
    return shapely.normalize(outer)


def centre_space(spec: ArenaSpec, extra_disks: Disks = (), radius: float = 0.0):
    """Where the centre of a body of ``radius`` may be: ``(free, obstacles)``, the free space shrunk by
    the body (shapely buffer, once at setup) and, for an unbounded arena, the obstacles grown by it.

    With ``radius = 0`` this is :func:`free_space` and the obstacles as they are. Every point of the
    shrunk space is at least ``radius`` from every wall and obstacle of the scenario (the buffer's
    rounded corners are circumscribed, :data:`BODY_GROW`), so the mirror mapping of the body's centre
    off the shrunk walls is exact for the body.
    """
    holes = _obstacles(spec, extra_disks)
    grow = float(radius) * BODY_GROW
    if spec.unbounded:
        if grow > 0:
            holes = [h.buffer(grow, quad_segs=CIRCLE_RESOLUTION) for h in holes]
        obstacles = shapely.union_all(holes) if holes else shapely.Polygon()
        (x0, y0), (x1, y1) = spec.extent
        free = box(x0, y0, x1, y1)
        if holes:
            free = free.difference(obstacles)
        return shapely.normalize(free), obstacles
    free = free_space(spec, extra_disks)
    if grow > 0:
        free = shapely.normalize(free.buffer(-grow, quad_segs=CIRCLE_RESOLUTION))
    return free, (shapely.union_all(holes) if holes else shapely.Polygon())


def ring_edges(geometry, free_inside: bool = True) -> np.ndarray:
    """Every ring segment of a polygonal geometry, oriented with the free side on the left.

    Args:
        geometry: shapely (Multi)Polygon (other parts are ignored).
        free_inside: ``True`` when the polygons are the free space (bounded arena); ``False``
            when they are obstacles and the free space is outside them.

    Returns:
        Segments ``[a, b]``, shape ``(M, 2, 2)``.
    """
    parts = [g for g in shapely.get_parts(geometry) if g.geom_type == "Polygon" and not g.is_empty]
    if not parts:
        return np.zeros((0, 2, 2))
    oriented = shapely.orient_polygons(np.array(parts, dtype=object), exterior_cw=not free_inside)
    rings = np.concatenate([shapely.get_rings(g) for g in oriented])
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return np.stack([xy[:-1][same], xy[1:][same]], axis=1)


def _label_edges(edges: np.ndarray, sources) -> tuple[tuple[str, ...], np.ndarray]:
    """The object each edge lies on: ``(names, labels (M,) int)``, the nearest boundary of ``sources``
    to the edge's midpoint (shapely, at setup)."""
    if not sources:
        return ("walls",), np.zeros(len(edges), dtype=np.int64)
    names = tuple(name for name, _ in sources)
    if not len(edges):
        return names, np.zeros(0, dtype=np.int64)
    mids = shapely.points(edges.mean(axis=1))
    rims = np.array([shapely.boundary(g) for _, g in sources], dtype=object)
    dist = shapely.distance(mids[:, None], rims[None, :])
    return names, np.argmin(dist, axis=1).astype(np.int64)


class Arena:
    """The free space, its reflecting walls and the mirror-mapping step.

    Attributes:
        free: free space (shapely, prepared) of the robots' centres; for an unbounded arena the extent
            minus obstacles (grown by the body radius where robots have bodies).
        space: the free space of the scenario itself (the same object as ``free`` for point robots);
            coverage cells and the free area are counted on it.
        body_radius: the robots' body radius [m] (0: point robots).
        free_prepared: the same geometry object, prepared for fast point queries.
        walls: the reflecting walls as a shapely geometry (empty when there are none).
        edges: reflecting wall segments ``[a, b]``, ``(M, 2, 2)`` float64, free side on the left.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the coverage window (boundary bounds, or extent).
        area: free area inside the window [m^2] (of ``space``).
        unbounded: no outer wall; only obstacles reflect.
        scale: length scale ``L`` of the tolerances [m].
        wall_names: the objects whose walls reflect, in the order of the bounce counts per object
            (``"boundary"`` for the outer wall, then ``"obstacles[i]"``, ``"circles[i]"``,
            ``"vdp_obstacles[i]"`` as in the scenario; ``("walls",)`` for an arena built from
            geometry alone).
        edge_labels: ``(M,)`` int, the index in ``wall_names`` of the object each edge belongs to.
    """

    def __init__(self, free, *, obstacles=None, unbounded: bool = False,
                 bounds: tuple[float, float, float, float] | None = None,
                 broad_phase: bool | None = None, sources=None, space=None, body_radius: float = 0.0):
        """Build from geometry.

        Args:
            free: the free space (bounded), or the window minus obstacles (unbounded).
            obstacles: the obstacle geometry whose boundary reflects (unbounded only).
            unbounded: whether there is no outer wall.
            bounds: coverage window; defaults to ``free.bounds``.
            broad_phase: force the grid broad phase on or off (``None``: by wall count).
            sources: ``[(name, geometry), ...]``, the objects whose boundaries the walls lie on (each
                edge is labelled with the nearest); ``None``: one object, ``"walls"``.
            space: the scenario's free space when ``free`` is that of bodies' centres (``None``: ``free``).
            body_radius: the radius ``free`` was shrunk by [m].
        """
        self.free = free
        shapely.prepare(free)
        self.free_prepared = free
        self.space = free if space is None else space
        self.body_radius = float(body_radius)
        self.unbounded = bool(unbounded)
        self.bounds = tuple(float(v) for v in (bounds if bounds is not None else self.space.bounds))
        self.area = float(self.space.area)
        if self.unbounded:
            self._obstacles = obstacles if obstacles is not None else shapely.Polygon()
            shapely.prepare(self._obstacles)
            self.edges = ring_edges(self._obstacles, free_inside=False)
            self.walls = self._obstacles.boundary
        else:
            self._obstacles = None
            self.edges = ring_edges(free, free_inside=True)
            self.walls = free.boundary
        shapely.prepare(self.walls)
        pts = np.concatenate([self.edges.reshape(-1, 2), np.reshape(self.bounds, (2, 2))])
        self.scale = float(max(1.0, np.hypot(*(pts.max(axis=0) - pts.min(axis=0)))))
        self.wall_names, self.edge_labels = _label_edges(self.edges, sources)
        self._ws = WallSet.build(self.edges, self.scale, broad_phase=broad_phase, labels=self.edge_labels)
        self._edge_start = self.edges[:, 0, :].copy()
        self._edge_dir = self.edges[:, 1, :] - self.edges[:, 0, :]
        self._edge_inv_len2 = 1.0 / np.maximum((self._edge_dir ** 2).sum(-1), 1e-300)
        self._near2 = (1e-9 * self.scale) ** 2
        self._packed_free: PackedFree | None = None
        self._regions: dict[float, object] = {}  # margin -> the free space at least that far from the walls

    @classmethod
    def from_spec(cls, spec: ArenaSpec, extra_disks: Disks = (), *, broad_phase: bool | None = None,
                  body_radius: float = 0.0) -> "Arena":
        """The arena of a scenario.

        Args:
            spec: the arena table.
            extra_disks: further disk obstacles ``(cx, cy, r)`` (VDP obstacles).
            broad_phase: force the grid broad phase on or off (``None``: by wall count).
            body_radius: the robots' body radius [m]: the walls become those of :func:`centre_space`.

        Raises:
            ScenarioError: missing boundary or extent, unusable polygons, no free space left, or no room
                for a body of that radius.
        """
        if spec.unbounded and spec.extent is None:
            raise ScenarioError("arena.extent: required when unbounded = true")
        if not spec.unbounded and spec.boundary is None:
            raise ScenarioError("arena.boundary: required unless unbounded = true")
        try:
            rings = [("arena.boundary", spec.boundary)] if not spec.unbounded else []
            rings += [(f"arena.obstacles[{i}]", p) for i, p in enumerate(spec.obstacles)]
            for field, ring in rings:
                poly = Polygon(ring)
                if not poly.is_valid or poly.area <= 0:
                    raise ScenarioError(f"{field}: invalid polygon ({shapely.is_valid_reason(poly)})")
            free = free_space(spec, extra_disks)
            holes = _obstacles(spec, extra_disks)
            obstacles = shapely.union_all(holes) if holes else shapely.Polygon()
        except (shapely.errors.GEOSException, ValueError) as exc:
            raise ScenarioError(f"arena: invalid polygon geometry ({exc})") from None
        if free.is_empty or free.area <= 0:
            raise ScenarioError("arena: no free space left (obstacles cover the whole arena)")
        space = free
        if body_radius > 0:
            free, obstacles = centre_space(spec, extra_disks, body_radius)
            if free.is_empty or free.area <= 0:
                raise ScenarioError(f"robots.radius: a body of radius {body_radius:g} m does not fit in the arena")
        sources = [] if spec.unbounded else [("boundary", Polygon(spec.boundary))]
        named = [*(f"obstacles[{i}]" for i in range(len(spec.obstacles))),
                 *(f"circles[{i}]" for i in range(len(spec.circles))),
                 *(f"vdp_obstacles[{i}]" for i in range(len(extra_disks)))]
        sources += list(zip(named, holes))
        if spec.unbounded:
            (x0, y0), (x1, y1) = spec.extent
            return cls(free, obstacles=obstacles, unbounded=True, bounds=(x0, y0, x1, y1), broad_phase=broad_phase,
                       sources=sources, space=space, body_radius=body_radius)
        return cls(free, bounds=Polygon(spec.boundary).bounds, broad_phase=broad_phase, sources=sources,
                   space=space, body_radius=body_radius)

    @property
    def wall_set(self) -> WallSet:
        """The reflecting walls (:class:`~swarmsearch.world.reflect.WallSet`; ``.packed()`` for compiled code)."""
        return self._ws

    @property
    def n_edges(self) -> int:
        """Number of reflecting wall segments ``M`` (after dropping zero-length ones)."""
        return self._ws.n

    @property
    def uses_broad_phase(self) -> bool:
        """Whether :meth:`move` looks walls up in the grid."""
        return self._ws.use_grid

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether points lie in the free space; points on a wall count as inside.

        For an unbounded arena this means "not strictly inside an obstacle": points outside the
        extent are allowed.

        Args:
            points: ``(..., 2)``.

        Returns:
            ``(...)`` bool.
        """
        pts = np.asarray(points, dtype=float)
        x, y = pts[..., 0], pts[..., 1]
        if self.unbounded:
            return ~shapely.contains_xy(self._obstacles, x, y)
        return shapely.intersects_xy(self.free_prepared, x, y)

    def contains_fast(self, points: np.ndarray) -> np.ndarray:
        """:meth:`contains` by the compiled even-odd test (:mod:`swarmsearch.world.inside`), for the
        per-step safety rule of the mirror mapping; points within ``1e-9 · scale`` of a wall, where
        floating point could disagree with shapely's exact predicates, are passed to :meth:`contains`.

        Args:
            points: ``(B, 2)``.

        Returns:
            ``(B,)`` bool, equal to ``contains(points)``.
        """
        pts = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
        if pts.shape[0] == 0 or len(self.edges) == 0:
            return self.contains(pts)
        verdict = np.empty(pts.shape[0], dtype=np.int64)
        pf = self.packed_free()
        inside_many(pf.edges, pf.params, pts, verdict)
        inside = verdict == 1
        near = verdict == NEAR
        if near.any():
            inside[near] = self.contains(pts[near])
        return inside

    def packed_free(self) -> PackedFree:
        """The walls of the compiled free-space test (built once, then kept)."""
        if self._packed_free is None:
            edges = np.column_stack([self._edge_start, self._edge_dir, self._edge_inv_len2])
            self._packed_free = PackedFree(np.ascontiguousarray(edges.reshape(-1, 5), dtype=float),
                                           np.array([self._near2, 1.0 if self.unbounded else 0.0]))
        return self._packed_free

    def sample_free(self, rng: np.random.Generator, n: int, margin: float = 0.0) -> np.ndarray:
        """Uniform points in the free space (inside the window), at least ``margin`` from any wall.

        Args:
            rng: the random stream.
            n: number of points.
            margin: clearance from reflecting walls [m] (the extent of an unbounded arena is no wall).

        Returns:
            ``(n, 2)``.

        Raises:
            SwarmsearchError: no room at that margin.
        """
        return self.sample_free_each([rng], n, margin)[0]

    def sample_free_each(self, rngs: Sequence[np.random.Generator], n: int, margin: float = 0.0) -> np.ndarray:
        """:meth:`sample_free` from each of several streams, ``(k, n, 2)``: row ``j`` is exactly
        ``sample_free(rngs[j], n, margin)``; the point tests of all streams run in one shapely call.

        Each stream draws rounds of candidate points (64 or more, doubling) until ``n`` of them are
        inside the free space and clear of the walls; the first ``n`` of those are its points.
        """
        region = self._regions.get(margin)
        if region is None:
            region = self.free
            if margin > 0 and len(self.edges):
                region = self.free.difference(self.walls.buffer(margin))
            self._regions[margin] = region
        if region.is_empty or region.area <= 0:
            raise SwarmsearchError(f"arena: cannot place {n} points at least {margin} m from the walls")
        x0, y0, x1, y1 = region.bounds
        lo, hi = np.array([x0, y0]), np.array([x1, y1])
        k = len(rngs)
        out = [np.empty((0, 2))] * k
        batch = [max(64, int(2 * n * (x1 - x0) * (y1 - y0) / region.area))] * k
        walls = margin > 0 and len(self.edges)
        pending = list(range(k))
        for _ in range(100):
            pending = [j for j in pending if len(out[j]) < n]
            if not pending:
                break
            pts = [rngs[j].uniform(lo, hi, size=(batch[j], 2)) for j in pending]
            # a round's points are tested in order, a prefix first: the first n points kept are the
            # same whether the rest of the round is tested or not
            tested = [0] * len(pending)
            kept = [[] for _ in pending]
            want = [min(len(p), 2 * (n - len(out[j])) + 8) for j, p in zip(pending, pts)]
            while True:
                todo = [(q, tested[q], want[q]) for q in range(len(pending)) if want[q] > tested[q]]
                if not todo:
                    break
                flat = np.concatenate([pts[q][a:b] for q, a, b in todo])
                keep = self._clear(flat, margin, walls)
                at = 0
                for q, a, b in todo:
                    kept[q].append(pts[q][a:b][keep[at:at + b - a]])
                    at += b - a
                    tested[q] = b
                    have = len(out[pending[q]]) + sum(len(c) for c in kept[q])
                    want[q] = b if have >= n else len(pts[q])  # enough, or the rest of the round
            for q, j in enumerate(pending):
                out[j] = np.concatenate([out[j], *kept[q]])
                batch[j] = min(2 * batch[j], 1 << 20)
        if any(len(o) < n for o in out):
            raise SwarmsearchError(f"arena: cannot place {n} points at least {margin} m from the walls")
        return np.stack([o[:n] for o in out]) if k else np.empty((0, n, 2))

    def _clear(self, pts: np.ndarray, margin: float, walls: bool) -> np.ndarray:
        """``(B,)`` bool: the points ``(B, 2)`` are in the free space and, with ``walls``, farther than
        ``margin`` from every wall."""
        keep = shapely.contains_xy(self.free_prepared, pts[:, 0], pts[:, 1])
        if walls and keep.any():
            at = np.flatnonzero(keep)
            code = clearance_codes(pts[at], self.edges, margin, 1e-9 * self.scale)
            keep[at[code == NEAR_WALL]] = False
            unsure = at[code == UNSURE]
            if len(unsure):  # within a hair of the margin: shapely's exact answer
                keep[unsure] = ~shapely.dwithin(self.walls, shapely.points(pts[unsure]), margin)
        return keep

    def move_traced(self, start: np.ndarray, delta: np.ndarray, max_bounces: int = 8) -> MoveResult:
        """:meth:`move` with the diagnostics of :class:`swarmsearch.world.reflect.MoveResult`.

        Args:
            start: ``(..., 2)`` inside the free space.
            delta: ``(..., 2)`` unconstrained steps.
            max_bounces: reflections resolved within the step.

        Returns:
            A :class:`~swarmsearch.world.reflect.MoveResult` with the leading shape of ``start``.
        """
        start = np.asarray(start, dtype=float)
        delta = np.asarray(delta, dtype=float)
        if start.shape != delta.shape or start.shape[-1:] != (2,):
            raise SwarmsearchError(f"Arena.move: start and delta must both be (..., 2), got {start.shape} and {delta.shape}")
        if int(max_bounces) != max_bounces or max_bounces < 0:
            raise SwarmsearchError(f"Arena.move: max_bounces must be an integer >= 0, got {max_bounces!r}")
        if not (np.isfinite(start).all() and np.isfinite(delta).all()):
            raise SwarmsearchError("Arena.move: non-finite start or delta")
        lead = start.shape[:-1]
        res = mirror_move(self._ws, start.reshape(-1, 2), delta.reshape(-1, 2), int(max_bounces), self.contains_fast)
        return MoveResult(*(v.reshape(lead + v.shape[1:]) for v in res))

    def move(self, start: np.ndarray, delta: np.ndarray, max_bounces: int = 8
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Mirror-map steps off every wall they hit.

        Args:
            start: ``(B, 2)`` (any leading shape) inside the free space.
            delta: ``(B, 2)`` the unconstrained steps.
            max_bounces: reflections resolved within the step; beyond that the safety rule of
                :func:`swarmsearch.world.reflect.mirror_move` stops the robot.

        Returns:
            ``(end (B, 2), parity (B,) in {+1., -1.}, offset (B,) [rad], bounces (B,) int)``: the new
            positions and the heading map ``phi_out = parity * phi + offset``, ``sigma_out = parity * sigma``.
        """
        res = self.move_traced(start, delta, max_bounces)
        return res.end, res.parity, res.offset, res.bounces
