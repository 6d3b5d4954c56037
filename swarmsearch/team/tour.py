"""Routes between points of interest: shortest paths in the robots' free space, and a tour through them.

The free space of the robots' centres (already shrunk by the body radius,
:class:`~swarmsearch.world.arena.Arena` ``free``) is a polygonal domain, so a shortest path between two
of its points is a polyline that bends only at its reflex vertices (the corners that point into the
free space: a hole's corners, a room's inner corners). :class:`Routes` builds, once at setup, the
visibility graph of those vertices (shapely tests each candidate leg, networkx holds the graph and runs
Dijkstra from every vertex) and attaches the points of interest to it: the length from a point ``a``
to a point ``b`` is the straight line when ``b`` is in sight of ``a``, else
``min_{u, v} |a u| + D(u, v) + |v b|`` over the vertices ``u`` in sight of ``a`` and ``v`` in sight of ``b``
(``D``: the graph's shortest-path lengths), a min-plus product in numpy.

Waypoints keep off the walls: every reflex vertex is pulled ``inset`` metres into the free space along
its corner's bisector (default 5 cm), a point of interest closer than ``inset`` to a wall is moved to
the nearest point ``inset`` away, and a leg counts as in sight only when it lies in the free space
shrunk by ``inset / 2``. A robot following the waypoints so passes corners ``inset`` away. A leg that
starts at a robot's own position is only tested against the free space itself (the robot may be
close to a wall already).

:func:`tour_order` is the fixed cyclic order of the points: networkx's travelling-salesman
approximation (Christofides) over the shortest-path lengths for up to 40 points, the greedy tour
for up to 400, and rows of the points (boustrophedon, bottom to top) beyond.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..errors import ScenarioError

__all__ = ["INSET", "Routes", "reflex_vertices", "tour_order"]

#: How far waypoints are pulled off the walls [m].
INSET = 0.05


def _rings(free) -> list[np.ndarray]:
    """Every ring of ``free`` as ``(M, 2)`` vertices (closing vertex dropped), the free side on the left."""
    out = []
    geoms = getattr(free, "geoms", [free])
    for poly in geoms:
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        poly = shapely.geometry.polygon.orient(poly, 1.0)  # exterior counter-clockwise, holes clockwise
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords, dtype=float)[:-1]
            if len(xy) >= 3:
                out.append(xy)
    return out


def reflex_vertices(free, inset: float = INSET) -> np.ndarray:
    """The reflex vertices of the free space, each pulled ``inset`` into it.

    A vertex is reflex when the boundary turns right there (the free side on the left): the free angle
    at it exceeds 180°. It moves along the mean of its two edges' inward normals, by ``inset / cos(a/2)``
    (``a``: the turn), so it lies ``inset`` from both edges.

    Args:
        free: shapely (multi)polygon of the free space.
        inset: distance kept from the walls [m].

    Returns:
        ``(R, 2)`` the moved vertices.
    """
    out = []
    for xy in _rings(free):
        prev, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
        e_in, e_out = xy - prev, nxt - xy
        cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
        l_in = np.linalg.norm(e_in, axis=1)
        l_out = np.linalg.norm(e_out, axis=1)
        ok = (cross < -1e-12 * l_in * l_out) & (l_in > 0) & (l_out > 0)
        if not ok.any():
            continue
        n_in = np.stack([-e_in[:, 1], e_in[:, 0]], axis=1) / np.maximum(l_in, 1e-300)[:, None]
        n_out = np.stack([-e_out[:, 1], e_out[:, 0]], axis=1) / np.maximum(l_out, 1e-300)[:, None]
        bis = n_in + n_out
        norm = np.linalg.norm(bis, axis=1)
        cos_half = np.clip(0.5 * norm, 0.2, 1.0)
        moved = xy + bis / np.maximum(norm, 1e-300)[:, None] * (inset / cos_half)[:, None]
        out.append(moved[ok])
    return np.concatenate(out) if out else np.zeros((0, 2))


class Routes:
    """Shortest free-space paths between points of interest (and from any free point to them).

    Args:
        free: shapely (multi)polygon of the robots' centres' free space.
        points: ``(P, 2)`` the points of interest (in ``free``).
        inset: distance kept from the walls [m] (see the module).

    Attributes:
        points: ``(P, 2)`` the points as waypoints (moved off the walls where closer than ``inset``).
        vertices: ``(R, 2)`` the reflex vertices (moved off the walls).
        nodes: ``(P + R, 2)`` every waypoint a route may use: node ``k < P`` is point ``k``, node
            ``P + u`` is vertex ``u``.
        graph: the networkx graph of the vertices, edge weight the leg length [m].

    Raises:
        ScenarioError: no point given, or a point out of the free space.
    """

    def __init__(self, free, points: np.ndarray, inset: float = INSET):
        import networkx as nx

        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            raise ScenarioError("patrol.points: no point of interest to patrol")
        self._free = free
        shapely.prepare(free)
        inner = free.buffer(-inset)
        if inner.is_empty:  # too narrow for the inset: no margin
            inset, inner = 0.0, free
        self.inset = float(inset)
        self._clear = free.buffer(-0.5 * inset) if inset > 0 else free
        shapely.prepare(self._clear)
        shapely.prepare(inner)
        self.points = self._off_walls(pts, inner)
        verts = reflex_vertices(free, inset) if inset > 0 else reflex_vertices(free, 0.0)
        if len(verts):
            verts = verts[shapely.contains_xy(self._clear, verts[:, 0], verts[:, 1])]
        self.vertices = verts
        self.n_points, self.n_vertices = len(self.points), len(verts)
        self.nodes = np.concatenate([self.points, verts])
        R = self.n_vertices
        self.graph = nx.Graph()
        self.graph.add_nodes_from(range(R))
        if R > 1:
            i, j = np.triu_indices(R, 1)
            seen = self._sees(verts[i], verts[j], self._clear)
            for a, b, d in zip(i[seen], j[seen], np.linalg.norm(verts[i[seen]] - verts[j[seen]], axis=1)):
                self.graph.add_edge(int(a), int(b), weight=float(d))
        #: (R, R) vertex-to-vertex shortest-path lengths (inf: not connected); (R, R) the vertex after the first
        self._D = np.full((R, R), np.inf)
        self._after = np.full((R, R), -1, dtype=np.int64)
        for src, (dist, paths) in nx.all_pairs_dijkstra(self.graph, weight="weight"):
            for dst, d in dist.items():
                self._D[src, dst] = d
                p = paths[dst]
                self._after[src, dst] = p[1] if len(p) > 1 else src
        self._to: dict[int, np.ndarray] = {}      # point -> (R,) leg lengths from the vertices in its sight
        self._from: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # point -> lengths to vertices, first vertex
        self._hop: dict[tuple[int, int], int] = {}

    # ------------------------------------------------------------------ geometry
    @staticmethod
    def _off_walls(pts: np.ndarray, inner) -> np.ndarray:
        """``pts`` with those outside ``inner`` moved to the nearest point of it."""
        out = pts.copy()
        inside = shapely.contains_xy(inner, pts[:, 0], pts[:, 1])
        far = np.flatnonzero(~inside)
        if len(far):
            lines = shapely.shortest_line(inner, shapely.points(pts[far]))   # from inner to the point
            out[far] = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0]
        return out

    @staticmethod
    def _sees(a: np.ndarray, b: np.ndarray, region) -> np.ndarray:
        """``(M,)`` bool: the segment ``a[m] -> b[m]`` lies in ``region`` (``a``, ``b`` ``(M, 2)``)."""
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        same = np.all(np.abs(a - b) < 1e-12, axis=1)
        lines = shapely.linestrings(np.stack([a, b + same[:, None] * 1e-9], axis=1))
        return shapely.covers(region, lines)

    def _legs(self, p: np.ndarray, region) -> np.ndarray:
        """``(R,)`` the leg lengths from ``p`` to the vertices in its sight within ``region`` (inf elsewhere)."""
        R = self.n_vertices
        if R == 0:
            return np.zeros(0)
        seen = self._sees(np.broadcast_to(p, (R, 2)), self.vertices, region)
        return np.where(seen, np.linalg.norm(self.vertices - p, axis=1), np.inf)

    def _to_point(self, t: int) -> np.ndarray:
        legs = self._to.get(t)
        if legs is None:
            legs = self._to[t] = self._legs(self.points[t], self._clear)
        return legs

    def _spread(self, legs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """From leg lengths ``(R,)`` to the vertices in sight: the lengths to every vertex ``(R,)`` through
        them, and the first vertex of each such path ``(R,)`` (-1 where none)."""
        if self.n_vertices == 0:
            return np.zeros(0), np.zeros(0, dtype=np.int64)
        via = legs[:, None] + self._D                      # (first vertex v, vertex u)
        first = np.argmin(via, axis=0)
        dist = via[first, np.arange(self.n_vertices)]
        return dist, np.where(np.isfinite(dist), first, -1)

    def _from_point(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        got = self._from.get(a)
        if got is None:
            got = self._from[a] = self._spread(self._legs(self.points[a], self._clear))
        return got

    # ------------------------------------------------------------------ lengths and hops
    def length(self, a: int, b: int) -> float:
        """Shortest free-space length [m] from point ``a`` to point ``b`` (inf: no path)."""
        if a == b:
            return 0.0
        if self._sees(self.points[a][None], self.points[b][None], self._clear)[0]:
            return float(np.linalg.norm(self.points[a] - self.points[b]))
        dist, _ = self._from_point(a)
        return float(np.min(dist + self._to_point(b), initial=np.inf))

    def lengths(self) -> np.ndarray:
        """``(P, P)`` every point-to-point shortest length [m] (inf: no path)."""
        P = self.n_points
        i, j = np.triu_indices(P, 1)
        direct = self._sees(self.points[i], self.points[j], self._clear)
        out = np.zeros((P, P))
        if self.n_vertices:
            src = np.stack([self._from_point(a)[0] for a in range(P)])        # (P, R)
            dst = np.stack([self._to_point(b) for b in range(P)])             # (P, R)
            for a in range(P):
                out[a] = np.min(src[a][None, :] + dst, axis=1)
        else:
            out[:] = np.inf
        d = np.linalg.norm(self.points[i] - self.points[j], axis=1)
        out[i[direct], j[direct]] = d[direct]
        out = np.minimum(np.triu(out, 1), np.triu(out.T, 1))
        out = out + out.T
        np.fill_diagonal(out, 0.0)
        return out

    def _first(self, dist: np.ndarray, first: np.ndarray, t: int, direct: bool, d_direct: float) -> int:
        """The node after the source on its shortest way to point ``t``, given the source's lengths
        ``dist`` ``(R,)`` to the vertices and the first vertex ``first`` ``(R,)`` of each of those paths."""
        if self.n_vertices:
            total = dist + self._to_point(t)
            u = int(np.argmin(total))
            if np.isfinite(total[u]) and not (direct and d_direct <= total[u] + 1e-9):
                return self.n_points + int(first[u])
        return t  # in sight, or no way round: straight for it

    def hop(self, node: int, t: int) -> int:
        """The node after ``node`` on the shortest route from node ``node`` to point ``t`` (``t`` itself
        once it is in sight)."""
        key = (node, t)
        got = self._hop.get(key)
        if got is not None:
            return got
        P = self.n_points
        src = self.nodes[node]
        direct = bool(self._sees(src[None], self.points[t][None], self._clear)[0]) or node == t
        d_direct = float(np.linalg.norm(src - self.points[t]))
        if node < P:
            dist, first = self._from_point(node)
        else:
            dist, first = self._D[node - P], self._after[node - P]
        out = self._first(dist, first, t, direct, d_direct)
        if out == node:  # the route's first vertex is this vertex itself (a path of one vertex)
            out = t
        self._hop[key] = out
        return out

    def hop_from(self, xy: np.ndarray, t: int) -> int:
        """The first node on the shortest route from a free position ``xy`` ``(2,)`` to point ``t`` (legs
        from ``xy`` tested against the free space itself)."""
        xy = np.asarray(xy, dtype=float)
        direct = bool(self._sees(xy[None], self.points[t][None], self._free)[0])
        d_direct = float(np.linalg.norm(xy - self.points[t]))
        if direct or self.n_vertices == 0:
            return t
        dist, first = self._spread(self._legs(xy, self._free))
        return self._first(dist, first, t, direct, d_direct)

    def length_from(self, xy: np.ndarray, t: int) -> float:
        """Shortest free-space length [m] from a free position ``xy`` ``(2,)`` to point ``t`` (inf: no path)."""
        xy = np.asarray(xy, dtype=float)
        d_direct = float(np.linalg.norm(xy - self.points[t]))
        if bool(self._sees(xy[None], self.points[t][None], self._free)[0]):
            return d_direct
        if self.n_vertices == 0:
            return float("inf")
        dist, _ = self._spread(self._legs(xy, self._free))
        return float(np.min(dist + self._to_point(t), initial=np.inf))

    def path(self, a: int, b: int) -> np.ndarray:
        """The waypoints ``(W, 2)`` of the shortest route from point ``a`` to point ``b``, both included."""
        nodes = [a]
        while nodes[-1] != b and len(nodes) <= self.n_vertices + 2:
            nodes.append(self.hop(nodes[-1], b))
        return self.nodes[nodes]


def tour_order(lengths: np.ndarray, points: np.ndarray) -> np.ndarray:
    """A fixed cyclic order of the points, short in the lengths ``(P, P)``.

    Up to 40 points: networkx's ``traveling_salesman_problem`` (Christofides) on the complete graph
    of the lengths; up to 400: its greedy tour; beyond: rows of ``points`` ``(P, 2)`` bottom to top,
    alternately left to right and right to left (rows one median nearest-neighbour distance apart).

    Returns:
        ``(P,)`` int, each point once, in tour order from point 0.

    Raises:
        ScenarioError: some point cannot be reached from another.
    """
    import networkx as nx
    from networkx.algorithms import approximation as approx

    P = len(points)
    if P <= 2:
        return np.arange(P)
    if lengths is not None and not np.isfinite(lengths).all():
        a, b = np.argwhere(~np.isfinite(lengths))[0]
        raise ScenarioError(f"patrol.points: no free-space path from point {a} to point {b}")
    if P <= 400:
        g = nx.Graph()
        i, j = np.triu_indices(P, 1)
        g.add_weighted_edges_from(zip(i.tolist(), j.tolist(), lengths[i, j].tolist()))
        if P <= 40:
            cyc = approx.traveling_salesman_problem(g, weight="weight", cycle=True,
                                                    method=approx.christofides)
        else:
            cyc = approx.greedy_tsp(g, weight="weight", source=0)
        order = list(dict.fromkeys(int(k) for k in cyc))
        k0 = order.index(0)
        return np.array(order[k0:] + order[:k0], dtype=np.int64)
    d = np.diff(np.unique(np.round(points[:, 1], 9)))
    step = float(np.median(d)) if len(d) else 1.0
    row = np.round((points[:, 1] - points[:, 1].min()) / max(step, 1e-9)).astype(np.int64)
    x = np.where(row % 2 == 0, points[:, 0], -points[:, 0])
    return np.lexsort((x, row)).astype(np.int64)

