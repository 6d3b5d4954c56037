"""Targets and VDP obstacles: fields, detection, and the concentric-search mirror (section 5).

The field functions (eqs. 13–17) live in :mod:`swarmsearch.targets.vdp` and are re-exported here.
This module adds detection (a target is found when a robot comes within its radius) and the virtual
circular mirror that confines a robot searching concentrically around a found target.
"""

from __future__ import annotations

import numpy as np

from ..errors import SwarmsearchError, did_you_mean
from .vdp import (
    BLENDS,
    FORMS,
    SCALES,
    blend_weight,
    cycle_amplitude,
    cycle_max_radius,
    distracting_force,
    field_velocity,
    vdp_direction,
)

__all__ = [
    "BLENDS",
    "FORMS",
    "SCALES",
    "ON_FOUND",
    "check_on_found",
    "cycle_amplitude",
    "cycle_max_radius",
    "vdp_direction",
    "distracting_force",
    "blend_weight",
    "field_velocity",
    "detect",
    "reflect_in_disk",
]

#: What a robot does after finding a target: ``stay`` confined for ever, ``dwell`` confined for
#: ``dwell`` seconds then resumes, ``release`` not confined.
ON_FOUND = ("stay", "dwell", "release")

#: Relative tolerance on "inside the disk" (a start on the circle counts as inside).
_TOL = 1e-9


def check_on_found(mode: str) -> str:
    """Validate an ``on_found`` mode.

    Args:
        mode: ``"stay"``, ``"dwell"`` or ``"release"``.

    Returns:
        ``mode`` unchanged.

    Raises:
        SwarmsearchError: for any other value.
    """
    if mode not in ON_FOUND:
        raise SwarmsearchError(
            f"unknown on_found mode {mode!r}; expected one of {', '.join(map(repr, ON_FOUND))}"
            + did_you_mean(mode, ON_FOUND)
        )
    return mode


def detect(positions: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Which robot is within which target's detection radius (distance <= radius).

    Args:
        positions: robot positions, shape (E, N, 2) (any leading axes work).
        centres: target centres, shape (K, 2).
        radii: detection radii, shape (K,).

    Returns:
        Boolean array, shape (E, N, K).
    """
    positions = np.asarray(positions, dtype=float)
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    rel = positions[..., None, :] - centres
    d2 = rel[..., 0] ** 2 + rel[..., 1] ** 2
    r = np.asarray(radii, dtype=float)
    return d2 <= r * r


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def reflect_in_disk(
    start: np.ndarray,
    end: np.ndarray,
    centre: np.ndarray,
    radius: np.ndarray,
    *,
    max_bounces: int = 16,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mirror-map a straight step off the inside of a circle (the concentric-search mirror).

    A step ``start -> end`` that would leave the disk is reflected off the tangent line at the
    crossing point: the direction ``u`` becomes ``u − 2 (u·n) n`` (``n`` the outward normal), i.e. the
    heading ``θ -> 2α − θ`` with ``α`` the tangent direction, and the rest of the step continues from
    the crossing point. Several crossings in one step are handled, up to ``max_bounces``. The heading
    map of the whole step is returned in the walls' convention: ``φ_out = parity·φ + offset`` and
    ``σ_out = parity·σ``, so that ``θ_out = parity·θ_in + offset``.

    The path length is preserved. Last resort (documented): an end point still outside the disk —
    after ``max_bounces`` grazing crossings, from rounding, or for a step that starts outside the disk
    (those are not mirrored) — is pulled radially onto the circle. The result is never outside.

    Args:
        start: step start points, shape (B, 2), inside the disk.
        end: unconstrained step end points, shape (B, 2).
        centre: disk centres, shape (B, 2) (or broadcastable).
        radius: disk radii (> 0), shape (B,) (or broadcastable).
        max_bounces: most reflections per step.

    Returns:
        ``(end, parity, offset)``: mirrored end points (B, 2); parity (B,) int, ±1 (−1 after an odd
        number of reflections); offset (B,) float radians in [−π, π).
    """
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    b = start.shape[0]
    centre = np.broadcast_to(np.asarray(centre, dtype=float), (b, 2))
    radius = np.broadcast_to(np.asarray(radius, dtype=float), (b,))
    if np.any(~(radius > 0)):
        raise SwarmsearchError("concentric search radius must be > 0")
    step = end - start
    remaining = np.hypot(step[:, 0], step[:, 1])
    u = step / np.where(remaining > 0, remaining, 1.0)[:, None]
    p = start - centre  # work relative to the centre
    parity = np.ones(b, dtype=int)
    offset = np.zeros(b)
    r2 = radius * radius
    inside = (p[:, 0] ** 2 + p[:, 1] ** 2) <= r2 * (1.0 + _TOL) ** 2
    todo = inside & (remaining > 0)
    bounced = np.zeros(b, dtype=bool)
    for _ in range(max_bounces):
        if not todo.any():
            break
        q = p[todo]
        uu = u[todo]
        qu = np.einsum("ij,ij->i", q, uu)
        c = np.einsum("ij,ij->i", q, q) - r2[todo]
        t_exit = -qu + np.sqrt(np.maximum(qu * qu - c, 0.0))  # forward root of |q + t u| = r
        rem = remaining[todo]
        hits = t_exit < rem
        idx = np.flatnonzero(todo)
        hit_idx = idx[hits]
        h = q[hits] + t_exit[hits, None] * uu[hits]
        n = h / np.hypot(h[:, 0], h[:, 1])[:, None]
        h = n * radius[hit_idx, None]  # exactly on the circle
        un = np.einsum("ij,ij->i", uu[hits], n)
        u[hit_idx] = uu[hits] - 2.0 * un[:, None] * n
        alpha = np.arctan2(n[:, 1], n[:, 0]) + 0.5 * np.pi  # tangent direction
        offset[hit_idx] = _wrap(2.0 * alpha - offset[hit_idx])
        parity[hit_idx] = -parity[hit_idx]
        bounced[hit_idx] = True
        remaining[hit_idx] = rem[hits] - t_exit[hits]
        p[hit_idx] = h
        done_idx = idx[~hits]
        p[done_idx] = p[done_idx] + remaining[done_idx, None] * u[done_idx]
        remaining[done_idx] = 0.0
        todo[done_idx] = False
    # bounded count exhausted: finish the step straight, the radial clip below keeps it inside
    left = todo
    p[left] = p[left] + remaining[left, None] * u[left]
    straight = ~inside | ~bounced  # untouched steps keep their end point exactly
    result = np.where(straight[:, None], end, p + centre)
    rel = result - centre
    rho = np.hypot(rel[:, 0], rel[:, 1])
    out = rho > radius
    result[out] = centre[out] + rel[out] * (radius[out] * (1.0 - 1e-12) / rho[out])[:, None]
    return result, parity, offset
