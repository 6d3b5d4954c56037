"""Compiled Van der Pol field laws of targets and obstacles (paper eqs. 13–17), robot by robot.

Each law is a scalar numba function that a compiled simulator step can call for one robot; the
``*_many`` loops run it over flat arrays and back the public functions of
:mod:`swarmsearch.targets.vdp` (which validate names and shapes and then call them).

Codes: ``form`` 0 = ``"standard"``, 1 = ``"printed"`` (:data:`swarmsearch.targets.vdp.FORM_CODES`);
``mode`` 0 = ``"rising"``, 1 = ``"edge"``, 2 = ``"force"``, 3 = ``"printed"``
(:data:`swarmsearch.targets.vdp.BLEND_CODES`); ``scale`` is the factor ``c`` of eq. 16 (1.0 or 0.5).

This module imports numba; :mod:`swarmsearch.targets.vdp` imports it on first use.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..dynamics.fields import vanderpol

__all__ = [
    "AMPLITUDE_PRINTED",
    "AMPLITUDE_STANDARD",
    "EPS",
    "blend_weight_at",
    "blend_weight_many",
    "cycle_max_radius_of",
    "distracting_force_at",
    "distracting_force_many",
    "field_velocity_at",
    "field_velocity_many",
    "vdp_field_at",
    "vdp_field_many",
]

#: Amplitude of the unscaled limit cycle, ``"standard"`` form (max |x|).
AMPLITUDE_STANDARD = 2.0
#: Amplitude of the unscaled limit cycle, ``"printed"`` form (max |y| = 2/√3).
AMPLITUDE_PRINTED = 2.0 / math.sqrt(3.0)
#: Lengths below this count as zero (a vanishing field, a vanishing average).
EPS = 1e-12
# squared distances beyond D0² times this are out of range whatever the rounding of the exact distance
_OUT_OF_REACH = 1.0 + 1e-9


@njit(cache=True, error_model="numpy", inline="always")
def vdp_field_at(rx, ry, radius, mu, stable, form):
    """The VDP field of one object at one robot (eqs. 13 and 15).

    Args:
        rx, ry: robot position minus object centre [m].
        radius: object radius ``R`` (> 0); the field is scaled by ``s = R / A``.
        mu: VDP damping.
        stable: True for a target (stable cycle), False for an obstacle (time reversed).
        form: 0 ``standard`` ``f(u) = (u_y, mu (1 - u_x²) u_y - u_x)``, the oscillator's own law
            (:func:`swarmsearch.dynamics.fields.vanderpol`); 1 ``printed`` (``1 - u_y²``, the damping as
            the paper prints it).

    Returns:
        ``(fx, fy)``, the field vector ``± s f(rel / s)``.
    """
    s = radius / (AMPLITUDE_STANDARD if form == 0 else AMPLITUDE_PRINTED)
    ux = rx / s
    uy = ry / s
    if form == 0:
        gx, gy, _, _ = vanderpol((mu,), ux, uy, 0.0, 0.0)
    else:
        gx, gy = uy, mu * (1.0 - uy * uy) * uy - ux
    sign = 1.0 if stable else -1.0
    return sign * s * gx, sign * s * gy


@njit(cache=True, error_model="numpy", inline="always")
def distracting_force_at(d):
    """Eq. 14 as printed: ``D(d) = 0.325 / ((0.2 d + 1) exp(3 (0.2 d − 1)))``."""
    return 0.325 / ((0.2 * d + 1.0) * math.exp(3.0 * (0.2 * d - 1.0)))


@njit(cache=True, error_model="numpy", inline="always")
def blend_weight_at(d, influence, radius, mode):
    """Weight ``w`` of the field direction for one robot and one object (eq. 17).

    Args:
        d: robot–object distance [m].
        influence: influence radius ``D0`` [m].
        radius: object radius ``R`` (used by ``edge`` only).
        mode: 0 ``rising`` ``1 − d/D0``, 1 ``edge`` ``(D0 − d)/(D0 − R)``, 2 ``force`` ``D(d)/D(0)``,
            3 ``printed`` ``d/D0``.

    Returns:
        ``w`` clipped to [0, 1]; 0 at and beyond ``D0``.
    """
    if not d < influence:
        return 0.0
    if mode == 0:
        w = 1.0 - d / influence
    elif mode == 1:
        span = influence - radius
        if span < EPS:
            span = EPS
        w = (influence - d) / span
    elif mode == 2:
        w = distracting_force_at(d) / distracting_force_at(0.0)
    else:
        w = d / influence
    if w < 0.0:
        return 0.0
    if w > 1.0:
        return 1.0
    return w


@njit(cache=True, error_model="numpy", inline="always")
def field_velocity_at(px, py, vx, vy, centres, radii, influence, mu, stable, modes, active, form, scale):
    """One robot's velocity blended with the fields of the objects in range (eqs. 15–17).

    For each object ``k`` with ``active[k]`` and ``d_k < D0_k``, the field direction is normalised to
    the robot's speed ``I`` times ``scale`` and blended as ``(1 − w_k) v + w_k v'_k``; the blends are
    averaged and the mean is rescaled to ``I``. With no object in range, or where the mean vanishes,
    ``(vx, vy)`` is returned unchanged.

    Args:
        px, py: robot position [m].
        vx, vy: the robot's own velocity command [m/s].
        centres: object centres, shape (K, 2).
        radii: field radii ``R`` (limit-cycle size), shape (K,).
        influence: influence radii ``D0``, shape (K,).
        mu: VDP damping, shape (K,).
        stable: True for targets, False for obstacles, shape (K,) bool.
        modes: blend mode codes, shape (K,) int.
        active: which objects act on this robot, shape (K,) bool.
        form: field form code.
        scale: length factor ``c`` of the field velocity (1.0 ``full``, 0.5 ``half``).

    Returns:
        ``(vx, vy)``, of the robot's own speed.
    """
    speed = 0.0
    v_len = 0.0
    tx = 0.0
    ty = 0.0
    n = 0
    for k in range(centres.shape[0]):
        if not active[k]:
            continue
        rx = px - centres[k, 0]
        ry = py - centres[k, 1]
        reach = influence[k] * influence[k] * _OUT_OF_REACH
        if rx * rx + ry * ry > reach:  # clearly beyond D0: skip the exact distance
            continue
        d = math.hypot(rx, ry)
        if not d < influence[k]:
            continue
        if n == 0:
            speed = math.hypot(vx, vy)
            v_len = speed * scale
        fx, fy = vdp_field_at(rx, ry, radii[k], mu[k], stable[k], form)
        length = math.hypot(fx, fy)
        if length > EPS:
            ux = fx / length
            uy = fy / length
        else:
            ux = 0.0
            uy = 0.0
        w = blend_weight_at(d, influence[k], radii[k], modes[k])
        tx += (1.0 - w) * vx + w * (ux * v_len)
        ty += (1.0 - w) * vy + w * (uy * v_len)
        n += 1
    if n == 0:
        return vx, vy
    tx = tx / n
    ty = ty / n
    norm = math.hypot(tx, ty)
    if not norm > EPS * (speed if speed > 1.0 else 1.0):
        return vx, vy
    f = speed / norm
    return tx * f, ty * f


@njit(cache=True, error_model="numpy")
def vdp_field_many(rx, ry, radius, mu, stable, form):
    """:func:`vdp_field_at` over flat arrays (B,) of equal length; returns (B, 2)."""
    out = np.empty((rx.shape[0], 2))
    for i in range(rx.shape[0]):
        out[i, 0], out[i, 1] = vdp_field_at(rx[i], ry[i], radius[i], mu[i], stable[i], form)
    return out


@njit(cache=True, error_model="numpy")
def distracting_force_many(d):
    """:func:`distracting_force_at` over a flat array (B,); returns (B,)."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = distracting_force_at(d[i])
    return out


@njit(cache=True, error_model="numpy")
def blend_weight_many(d, influence, radius, mode):
    """:func:`blend_weight_at` over flat arrays (B,) of equal length; returns (B,)."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = blend_weight_at(d[i], influence[i], radius[i], mode)
    return out


@njit(cache=True, error_model="numpy")
def field_velocity_many(positions, velocity, centres, radii, influence, mu, stable, modes, active, form, scale):
    """:func:`field_velocity_at` for every robot.

    Args:
        positions, velocity: shape (B, 2).
        centres: (K, 2); radii, influence, mu: (K,) float; stable (K,) bool; modes (K,) int.
        active: (B, K) bool.
        form, scale: as in :func:`field_velocity_at`.

    Returns:
        The new velocities, shape (B, 2).
    """
    out = np.empty((positions.shape[0], 2))
    for i in range(positions.shape[0]):
        out[i, 0], out[i, 1] = field_velocity_at(positions[i, 0], positions[i, 1], velocity[i, 0], velocity[i, 1],
                                                 centres, radii, influence, mu, stable, modes, active[i], form,
                                                 scale)
    return out


@njit(cache=True, error_model="numpy")
def cycle_max_radius_of(mu, form):
    """Largest ``|u|`` on the settled unscaled limit cycle (RK4, 25 s to settle, then one period).

    Args:
        mu: VDP damping (> 0).
        form: field form code.

    Returns:
        max |u| over the second phase.
    """
    amp = AMPLITUDE_STANDARD if form == 0 else AMPLITUDE_PRINTED
    u0 = amp
    u1 = 0.0
    h = 4e-3 if mu < 5 else 4e-3 * 5 / mu
    period = 2 * math.pi + 2.0 * mu * 2.0  # more than one period for mu up to ~10
    best = 0.0
    for phase in range(2):
        for _ in range(int((25.0 if phase == 0 else period) / h)):
            # the unscaled field is the field of an object of radius A (s = 1)
            a0, a1 = vdp_field_at(u0, u1, amp, mu, True, form)
            b0, b1 = vdp_field_at(u0 + 0.5 * h * a0, u1 + 0.5 * h * a1, amp, mu, True, form)
            c0, c1 = vdp_field_at(u0 + 0.5 * h * b0, u1 + 0.5 * h * b1, amp, mu, True, form)
            d0, d1 = vdp_field_at(u0 + h * c0, u1 + h * c1, amp, mu, True, form)
            u0 = u0 + h / 6.0 * (a0 + 2 * b0 + 2 * c0 + d0)
            u1 = u1 + h / 6.0 * (a1 + 2 * b1 + 2 * c1 + d1)
            if phase == 1:
                r = math.hypot(u0, u1)
                if r > best:
                    best = r
    return best
