"""Arena geometry: shapely at setup, numpy arrays of edges in the hot loop.

(Setup part. The reflection / mirror mapping lives below it.)
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon, box

from .spec import ArenaSpec

__all__ = ["free_space", "CIRCLE_RESOLUTION"]

#: Segments per quarter circle when a disk obstacle is turned into a polygon.
CIRCLE_RESOLUTION = 16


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
    holes = [Polygon(p) for p in spec.obstacles]
    holes += [Point(cx, cy).buffer(r, quad_segs=CIRCLE_RESOLUTION) for cx, cy, r in (*spec.circles, *extra_disks)]
    if holes:
        outer = outer.difference(shapely.union_all(holes))
    return shapely.normalize(outer)
