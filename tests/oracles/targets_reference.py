"""Plain numpy reference of the target laws (eqs. 13–17, detection, the concentric-search mirror).

The same laws as :mod:`swarmsearch.targets.field_kernels` and :mod:`swarmsearch.targets.search_kernels`,
written array at a time in numpy, without the name checks, so that the compiled laws can be tested
against an independent statement of the formulas. Slow; tests only.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["cycle_max_radius", "vdp_direction", "distracting_force", "blend_weight", "field_velocity", "detect",
           "reflect_in_disk"]

SCALES = {"full": 1.0, "half": 0.5}
_EPS = 1e-12
_TOL = 1e-9


def cycle_max_radius(mu: float, form: str = "standard") -> float:
    """Largest distance from the centre reached on the unscaled limit cycle, max |u| (numerical).

    The Van der Pol cycle is not a circle: for mu = 1 it reaches |x| = 2, |y| ≈ 2.67 and |u| ≈ 2.83.
    The simulator scales each object's field by ``R · A / max|u|`` so that the whole cycle lies within
    the object's radius R: a robot captured on a target's cycle is within its detection radius, and an
    obstacle's (unstable) cycle lies inside its hard wall, so everywhere outside the wall the
    time-reversed field pushes outward.

    Args:
        mu: VDP damping (> 0).
        form: ``"standard"`` or ``"printed"``.

    Returns:
        max |u| over one period of the settled cycle.
    """
    mu = float(mu)

    def f(u):
        x, y = u
        if form == "standard":
            return np.array([y, mu * (1.0 - x * x) * y - x])
        return np.array([y, mu * (1.0 - y * y) * y - x])

    u = np.array([(2.0 if form == "standard" else 2.0 / np.sqrt(3.0)), 0.0])
    h = 4e-3 if mu < 5 else 4e-3 * 5 / mu
    period = 2 * np.pi + 2.0 * mu * 2.0  # generous: more than one period for mu up to ~10
    best = 0.0
    for phase in (0, 1):
        for _ in range(int((25.0 if phase == 0 else period) / h)):
            k1 = f(u); k2 = f(u + 0.5 * h * k1); k3 = f(u + 0.5 * h * k2); k4 = f(u + h * k3)  # noqa: E702
            u = u + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if phase == 1:
                best = max(best, float(np.hypot(*u)))
    return best


def vdp_direction(
    rel: np.ndarray,
    radius,
    mu,
    *,
    stable: bool | np.ndarray = True,
    form: str = "standard",
) -> np.ndarray:
    """The VDP field of an object at a robot, in world coordinates (eqs. 13 and 15).

    With ``s = R / A`` (``A`` from :func:`cycle_amplitude`) and ``u = rel / s`` the field is
    ``s · f(u)`` with ``f(u) = (u_y, mu (1 - u_x²) u_y - u_x)`` (``form="standard"``) or
    ``f(u) = (u_y, mu (1 - u_y²) u_y - u_x)`` (``form="printed"``), i.e. the velocity of the scaled
    oscillator ``p = p_o + s u``. Its limit cycle has the object's radius. ``stable=False`` reverses
    time (``-f``): the limit cycle becomes unstable and pushes a robot outside it further out.

    Args:
        rel: robot position minus object centre, shape (..., 2).
        radius: object radius ``R`` (> 0), broadcastable to ``rel[..., 0]``.
        mu: VDP damping ``mu`` (>= 0), broadcastable to ``rel[..., 0]``.
        stable: True for a target, False for an obstacle; bool or bool array broadcastable to
            ``rel[..., 0]``.
        form: ``"standard"`` or ``"printed"``.

    Returns:
        The field vector, shape (..., 2) (zero at the centre, the fixed point).
    """
    rel = np.asarray(rel, dtype=float)
    s = np.asarray(radius, dtype=float) / (2.0 if form == "standard" else 2.0 / np.sqrt(3.0))
    mu = np.asarray(mu, dtype=float)
    ux = rel[..., 0] / s
    uy = rel[..., 1] / s
    damp = 1.0 - (ux * ux if form == "standard" else uy * uy)
    sign = np.where(np.asarray(stable, dtype=bool), 1.0, -1.0)
    fx = sign * s * uy
    fy = sign * s * (mu * damp * uy - ux)
    return np.stack(np.broadcast_arrays(fx, fy), axis=-1)


def distracting_force(d: np.ndarray) -> np.ndarray:
    """Magnitude of the distracting force, eq. 14 as printed.

    ``D(d) = 0.325 / ((0.2 d + 1) · exp(3 (0.2 d − 1)))``; ``D(0) = 0.325 e³ ≈ 6.528``, falling
    monotonically for d >= 0.

    Args:
        d: distance between robot and object, any shape.

    Returns:
        ``D(d)``, same shape as ``d``.
    """
    d = np.asarray(d, dtype=float)
    return 0.325 / ((0.2 * d + 1.0) * np.exp(3.0 * (0.2 * d - 1.0)))


def blend_weight(d: np.ndarray, influence, mode: str = "rising", *, radius=0.0) -> np.ndarray:
    """Weight ``w`` of the field direction in the blend ``(1 − w) v_robot + w v'_k`` (eq. 17).

    Modes (every mode is 0 at and beyond the influence radius ``D0``):

    * ``"rising"`` (default): ``w = 1 − d / D0`` clipped to [0, 1] — 1 at the centre, 0 at ``D0``.
    * ``"edge"``: ``w = (D0 − d) / (D0 − R)`` clipped to [0, 1] — 1 on and inside the object's
      radius ``R`` (the limit cycle), 0 at ``D0``.
    * ``"force"``: ``w = D(d) / D(0)`` with ``D`` from eq. 14 (:func:`distracting_force`), 1 at the
      centre, dropping to 0 at ``D0`` with a jump.
    * ``"printed"``: ``w = d / D0`` inside ``D0``, the weights as printed in eq. 17 (the field counts
      most at the rim, least at the centre).

    Args:
        d: robot–object distance, any shape.
        influence: ``D0`` (> 0), broadcastable to ``d``.
        mode: one of :data:`BLENDS`.
        radius: object radius ``R`` (< ``D0``), broadcastable to ``d``; used by ``"edge"`` only.

    Returns:
        ``w``, shape ``broadcast(d, influence)``, in [0, 1].
    """
    d = np.asarray(d, dtype=float)
    d0 = np.asarray(influence, dtype=float)
    inside = d < d0
    if mode == "rising":
        w = 1.0 - d / d0
    elif mode == "edge":
        r = np.asarray(radius, dtype=float)
        w = (d0 - d) / np.maximum(d0 - r, _EPS)
    elif mode == "force":
        w = distracting_force(d) / distracting_force(0.0)
    else:
        w = d / d0
    return np.where(inside, np.clip(w, 0.0, 1.0), 0.0)


def field_velocity(
    positions: np.ndarray,
    velocity: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    influence: np.ndarray,
    mu: np.ndarray,
    stable: np.ndarray,
    active: np.ndarray,
    *,
    blend: str | Sequence[str] = "rising",
    form: str = "standard",
    scale: str = "full",
) -> np.ndarray:
    """The robots' velocity after blending with the fields of the objects in range (eqs. 15–17).

    For robot i and object k with ``d_k < D0_k`` and ``active[..., k]``: the field direction
    ``x̄_k`` (:func:`vdp_direction`) is normalised to the robot's speed, ``v'_k = x̄_k / L · I · c``
    (``L = |x̄_k|``, ``I = |v_robot|``, ``c`` = 1 for ``scale="full"``, 1/2 for ``"half"`` as printed);
    the blend ``(1 − w_k) v_robot + w_k v'_k`` (:func:`blend_weight`) is averaged over the ``n`` objects
    in range, and the result is rescaled to the robot's speed ``I``. Robots with no object in range
    keep ``v_robot`` exactly. Where the field vanishes (a robot at an object's centre) it contributes
    nothing; where the average vanishes the robot keeps ``v_robot``.

    Args:
        positions: robot positions, shape (E, N, 2).
        velocity: the robots' own velocity commands ``v (cos θ, sin θ)``, shape (E, N, 2).
        centres: object centres, shape (K, 2).
        radii: object radii ``R`` (limit-cycle size), shape (K,).
        influence: influence radii ``D0``, shape (K,).
        mu: VDP damping, shape (K,).
        stable: True for targets, False for obstacles, shape (K,).
        active: which objects act on which robot, shape (E, N, K) bool.
        blend: weight mode, see :func:`blend_weight`, or one mode per object (K,).
        form: field form, see :func:`vdp_direction`.
        scale: ``"full"`` or ``"half"`` (eq. 16's I/2).

    Returns:
        The new velocities, shape (E, N, 2), each of the robot's own speed.
    """
    positions = np.asarray(positions, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    if centres.shape[0] == 0:
        return velocity.copy()
    rel = positions[..., None, :] - centres  # (E, N, K, 2)
    dist = np.hypot(rel[..., 0], rel[..., 1])  # (E, N, K)
    field = vdp_direction(rel, radii, mu, stable=stable, form=form)
    length = np.hypot(field[..., 0], field[..., 1])
    speed = np.hypot(velocity[..., 0], velocity[..., 1])  # (E, N)
    unit = field / np.where(length > _EPS, length, 1.0)[..., None]
    unit = np.where((length > _EPS)[..., None], unit, 0.0)
    v_field = unit * (speed[..., None, None] * SCALES[scale])
    if isinstance(blend, str):
        w = blend_weight(dist, influence, blend, radius=radii)
    else:  # one mode per object
        modes = np.asarray(blend)
        w = np.zeros_like(dist)
        for mode in np.unique(modes):
            k = modes == mode
            w[..., k] = blend_weight(dist[..., k], np.asarray(influence, float)[k], str(mode),
                                     radius=np.asarray(radii, float)[k])
    in_range = np.asarray(active, dtype=bool) & (dist < np.asarray(influence, dtype=float))
    w = np.where(in_range, w, 0.0)[..., None]
    mixed = (1.0 - w) * velocity[..., None, :] + w * v_field  # (E, N, K, 2)
    n = in_range.sum(axis=-1)  # (E, N)
    total = np.where(in_range[..., None], mixed, 0.0).sum(axis=-2) / np.maximum(n, 1)[..., None]
    norm = np.hypot(total[..., 0], total[..., 1])
    ok = (n > 0) & (norm > _EPS * np.maximum(speed, 1.0))
    rescaled = total * (speed / np.where(ok, norm, 1.0))[..., None]
    return np.where(ok[..., None], rescaled, velocity)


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
