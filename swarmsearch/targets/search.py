"""Targets and VDP obstacles: fields, detection, and the concentric-search mirror (section 5).

The field functions (eqs. 13–17) live in :mod:`swarmsearch.targets.vdp` and are re-exported here.
This module adds detection (a target is found when a robot comes within its radius) and the virtual
circular mirror that confines a robot searching concentrically around a found target. Both are
written once, as compiled scalar functions of :mod:`swarmsearch.targets.search_kernels` (one robot) that
a compiled step can call directly; the functions here check shapes and run those over the arrays
(numba is imported, and the laws compiled and cached on disk, on first use).
"""

from __future__ import annotations

import numpy as np

from ..errors import SwarmsearchError, did_you_mean
from .vdp import (
    BLEND_CODES,
    BLENDS,
    FORM_CODES,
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
    "BLEND_CODES",
    "BLENDS",
    "FORM_CODES",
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


def _kernels():
    """The compiled laws (imports numba on first use)."""
    from . import search_kernels

    return search_kernels


def _contiguous(a, shape) -> np.ndarray:
    """``a`` as a float array of ``shape``, contiguous and writable (no copy where it already is one)."""
    a = np.asarray(a, dtype=float)
    if a.shape != tuple(shape):
        a = np.broadcast_to(a, shape).copy()
    return np.ascontiguousarray(a)


def detect(positions: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Which robot is within which target's detection radius (distance <= radius).

    One robot and one target: :func:`swarmsearch.targets.search_kernels.detect_at`.

    Args:
        positions: robot positions, shape (E, N, 2) (any leading axes work).
        centres: target centres, shape (K, 2).
        radii: detection radii, shape (K,).

    Returns:
        Boolean array, shape (E, N, K).
    """
    positions = np.asarray(positions, dtype=float)
    centres = np.ascontiguousarray(np.asarray(centres, dtype=float).reshape(-1, 2))
    k = centres.shape[0]
    radii = _contiguous(radii, (k,))
    flat = np.ascontiguousarray(positions.reshape(-1, 2))
    return _kernels().detect_many(flat, centres, radii).reshape(positions.shape[:-1] + (k,))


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
    ``σ_out = parity·σ``, so that ``θ_out = parity·θ_in + offset``. One step:
    :func:`swarmsearch.targets.search_kernels.reflect_in_disk_at`.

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
    start = np.ascontiguousarray(np.asarray(start, dtype=float))
    end = np.ascontiguousarray(np.asarray(end, dtype=float))
    b = start.shape[0]
    centre = _contiguous(centre, (b, 2))
    radius = _contiguous(radius, (b,))
    if np.any(~(radius > 0)):
        raise SwarmsearchError("concentric search radius must be > 0")
    return _kernels().reflect_in_disk_many(start, end, centre, radius, int(max_bounces))
