"""Van der Pol fields of targets and obstacles (paper eqs. 13–17).

Every object (target or VDP obstacle) carries a Van der Pol vector field centred on it and scaled so
that its limit cycle has the object's radius ``R``. A target's field has a stable limit cycle (a robot
is drawn onto it and circles the target); an obstacle's field is the same field with time reversed
(unstable limit cycle, it pushes a robot outward). Inside the influence radius ``D0`` the robot's own
velocity is blended with the field direction (eq. 17), averaged over the objects in range.

All functions are pure and vectorised over leading axes; the simulator calls them every step. Each law
is written once, as a compiled scalar function of :mod:`swarmsearch.targets.field_kernels` (one robot,
one object) that a compiled step can call directly; the functions here check names and shapes and run
those over the arrays. Nothing is compiled on import: numba is imported and the laws are compiled
(and cached on disk) on first use.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Sequence

import numpy as np

from ..errors import SwarmsearchError, did_you_mean

__all__ = [
    "cycle_max_radius",
    "FORMS",
    "BLENDS",
    "SCALES",
    "cycle_amplitude",
    "vdp_direction",
    "distracting_force",
    "blend_weight",
    "field_velocity",
    "FORM_CODES",
    "BLEND_CODES",
]

#: Field forms: ``"standard"`` x' = y, y' = mu (1 - x^2) y - x; ``"printed"`` uses (1 - y^2) y (eq. 13).
FORMS = ("standard", "printed")
#: Blend weights of the field direction: see :func:`blend_weight`.
BLENDS = ("rising", "edge", "force", "printed")
#: Length of the field velocity v'_k relative to the robot's speed I (eq. 16): ``full`` I, ``half`` I/2.
SCALES = {"full": 1.0, "half": 0.5}

#: Integer code of each field form, as the compiled laws take it.
FORM_CODES = {name: i for i, name in enumerate(FORMS)}
#: Integer code of each blend mode, as the compiled laws take it.
BLEND_CODES = {name: i for i, name in enumerate(BLENDS)}


def _check(name: str, value: str, choices) -> None:
    if value not in choices:
        raise SwarmsearchError(
            f"unknown {name} {value!r}; expected one of {', '.join(map(repr, choices))}"
            + did_you_mean(value, choices)
        )


def cycle_amplitude(form: str = "standard") -> float:
    """Amplitude of the unscaled limit cycle that is matched to the object's radius.

    ``standard``: the Van der Pol cycle has max |x| ≈ 2 (2.00–2.02 for mu ≤ 3).
    ``printed``: x' = y, y' = mu (1 - y^2) y - x (a Rayleigh oscillator) has max |y| ≈ 2/√3 for every
    mu (its x extent grows with mu), so that axis is matched instead.

    Args:
        form: ``"standard"`` or ``"printed"``.

    Returns:
        The amplitude ``A``; the field is scaled by ``s = R / A``.
    """
    _check("field form", form, FORMS)
    return 2.0 if form == "standard" else 2.0 / math.sqrt(3.0)


@lru_cache(maxsize=256)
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
    _check("field form", form, FORMS)
    return float(_kernels().cycle_max_radius_of(float(mu), FORM_CODES[form]))


def _kernels():
    """The compiled laws (imports numba on first use)."""
    from . import field_kernels

    return field_kernels


def _flat(a, shape, dtype=float) -> np.ndarray:
    """``a`` broadcast to ``shape``, as a flat contiguous writable array (no copy where it already is one)."""
    a = np.asarray(a, dtype=dtype)
    if a.shape != tuple(shape):
        a = np.broadcast_to(a, shape).copy()
    return np.ascontiguousarray(a).reshape(-1)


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
    One robot and one object: :func:`swarmsearch.targets.field_kernels.vdp_field_at`.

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
    _check("field form", form, FORMS)
    rel = np.asarray(rel, dtype=float)
    stable = np.asarray(stable, dtype=bool)
    shape = np.broadcast_shapes(rel.shape[:-1], np.shape(radius), np.shape(mu), stable.shape)
    out = _kernels().vdp_field_many(_flat(rel[..., 0], shape), _flat(rel[..., 1], shape), _flat(radius, shape),
                                    _flat(mu, shape), _flat(stable, shape, bool), FORM_CODES[form])
    return out.reshape(shape + (2,))


def distracting_force(d: np.ndarray) -> np.ndarray:
    """Magnitude of the distracting force, eq. 14 as printed.

    ``D(d) = 0.325 / ((0.2 d + 1) · exp(3 (0.2 d − 1)))``; ``D(0) = 0.325 e³ ≈ 6.528``, falling
    monotonically for d >= 0.

    Args:
        d: distance between robot and object, any shape.

    Returns:
        ``D(d)``, same shape as ``d`` (a float for a scalar ``d``).
    """
    d = np.asarray(d, dtype=float)
    out = _kernels().distracting_force_many(_flat(d, d.shape)).reshape(d.shape)
    return out if out.ndim else out[()]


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

    One robot and one object: :func:`swarmsearch.targets.field_kernels.blend_weight_at`.

    Args:
        d: robot–object distance, any shape.
        influence: ``D0`` (> 0), broadcastable to ``d``.
        mode: one of :data:`BLENDS`.
        radius: object radius ``R`` (< ``D0``), broadcastable to ``d``; used by ``"edge"`` only.

    Returns:
        ``w``, shape ``broadcast(d, influence)`` (and ``radius`` for ``"edge"``), in [0, 1].
    """
    _check("blend mode", mode, BLENDS)
    d = np.asarray(d, dtype=float)
    edge = mode == "edge"
    shape = np.broadcast_shapes(d.shape, np.shape(influence), *((np.shape(radius),) if edge else ()))
    r = _flat(radius, shape) if edge else np.zeros(math.prod(shape))
    out = _kernels().blend_weight_many(_flat(d, shape), _flat(influence, shape), r, BLEND_CODES[mode])
    return out.reshape(shape)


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
    nothing; where the average vanishes the robot keeps ``v_robot``. One robot:
    :func:`swarmsearch.targets.field_kernels.field_velocity_at`.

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
    modes = [blend] if isinstance(blend, str) else list(blend)
    for mode in modes:
        _check("blend mode", mode, BLENDS)
    _check("field form", form, FORMS)
    _check("field scale", scale, tuple(SCALES))
    positions = np.asarray(positions, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    k = centres.shape[0]
    if k == 0:
        return velocity.copy()
    lead = np.broadcast_shapes(positions.shape[:-1], velocity.shape[:-1])
    b = math.prod(lead)
    codes = np.array([BLEND_CODES[m] for m in modes], dtype=np.int64)
    out = _kernels().field_velocity_many(
        _flat(positions, lead + (2,)).reshape(b, 2),
        _flat(velocity, lead + (2,)).reshape(b, 2),
        np.ascontiguousarray(centres),
        _flat(radii, (k,)), _flat(influence, (k,)), _flat(mu, (k,)), _flat(stable, (k,), bool),
        _flat(codes, (k,), np.int64),
        _flat(active, lead + (k,), bool).reshape(b, k),
        FORM_CODES[form], SCALES[scale],
    )
    return out.reshape(lead + (2,))
