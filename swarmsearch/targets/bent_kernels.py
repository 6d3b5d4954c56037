"""The step of robots whose path the targets bend, in one compiled call per step.

Where a scenario has target or obstacle fields, or a robot is in concentric search, the step a robot
takes is not its chord ``v dt (cos theta, sin theta)``: its velocity is blended with the VDP fields in
range (eqs. 13–17, :func:`~swarmsearch.targets.field_kernels.field_velocity_at`) and, in search, the
step is mirror-mapped inside the search disk
(:func:`~swarmsearch.targets.search_kernels.reflect_in_disk_at`). :func:`bent_steps` does both for
every robot of every env and writes the step and its heading map, which the step kernel then takes as
the caller's step (:class:`swarmsearch.sim.kernels.StepActions`).
"""

from __future__ import annotations

import math

from numba import njit

from .field_kernels import field_velocity_at
from .search_kernels import reflect_in_disk_at

__all__ = ["bent_steps"]

#: Most reflections off the search circle within one step.
SEARCH_BOUNCES = 16


@njit(cache=True, error_model="numpy")
def bent_steps(pos, theta, speed, factor, use_factor, dt, centres, radii, influence, mu, stable, modes, form, scale,
               has_field, hidden, known, sensed, fields_on, searching, search_centre, search_radius, delta, parity,
               offset, active):
    """The steps of every robot, bent by the fields and confined by concentric search.

    Args:
        pos: ``(E, N, 2)`` start points; theta: ``(E, N)`` headings [rad]; speed: ``(N,)`` [m/s]; factor:
            ``(E, N)`` speed factors, used where ``use_factor``; dt [s]. A robot's own velocity is
            ``speed (cos theta, sin theta)``.
        centres: ``(E, K + Ko, 2)`` each env's objects (targets, then obstacles with fields); radii, influence, mu:
            ``(K + Ko,)`` limit-cycle radius, influence radius, VDP damping; stable: ``(K + Ko,)`` bool;
            modes: ``(K + Ko,)`` int blend codes; form, scale: the field form code and speed factor.
        has_field: ``(K + Ko,)`` bool; hidden: ``(K + Ko,)`` bool (a hidden target has no field until it
            is found); known: ``(E, N, K)`` bool, targets the robot knows (their fields no longer act);
            sensed: ``(E, N, Ko)`` bool, obstacles whose fields act on the robot.
        fields_on: whether any object has a field (else the velocities are kept).
        searching: ``(E, N)`` bool; search_centre: ``(E, N, 2)`` the centre of each robot's search
            (where its target was when the robot found it);
        search_radius: the search disk's radius [m] (only robots inside their disk are mirrored).
        delta: ``(E, N, 2)`` out, the steps [m]; parity, offset: ``(E, N)`` out, the heading map of
            the disk's mirror (1 and 0 where there was none).
        active: ``(K + Ko,)`` bool scratch.
    """
    E, N = pos.shape[0], pos.shape[1]
    nt = known.shape[2]
    n_obj = centres.shape[1]
    for e in range(E):
        for n in range(N):
            px, py = pos[e, n, 0], pos[e, n, 1]
            sp = speed[n] * factor[e, n] if use_factor else speed[n]
            vx, vy = math.cos(theta[e, n]) * sp, math.sin(theta[e, n]) * sp
            if fields_on:
                for k in range(n_obj):
                    if k < nt:
                        active[k] = (not known[e, n, k]) and (not hidden[k]) and has_field[k]
                    else:
                        active[k] = sensed[e, n, k - nt] and has_field[k]
                vx, vy = field_velocity_at(px, py, vx, vy, centres[e], radii, influence, mu, stable, modes, active,
                                           form, scale)
            ex, ey = px + vx * dt, py + vy * dt
            par, off = 1.0, 0.0
            if searching[e, n]:
                cx, cy = search_centre[e, n, 0], search_centre[e, n, 1]
                dx, dy = px - cx, py - cy
                if math.sqrt(dx * dx + dy * dy) <= search_radius:
                    ex, ey, p, off = reflect_in_disk_at(px, py, ex, ey, cx, cy, search_radius, SEARCH_BOUNCES)
                    par = float(p)
            delta[e, n, 0], delta[e, n, 1] = ex - px, ey - py
            parity[e, n], offset[e, n] = par, off
