"""Robot–robot contact: bodies that touch are mirror-mapped off each other, compiled (one law).

Two bodies of radius ``r`` touch when their centres are closer than ``2 r``. For each touching pair
``(i, j)`` (found by the caller through the radio's cell list, :func:`swarmsearch.team.radio.pairs_kernel`,
never by an all-pairs loop) with unit normal ``n = (p_j - p_i) / |p_j - p_i|``:

1. the overlap ``2 r - d`` (plus a gap of ``GAP`` r) is removed by moving the two centres apart along
   ``n``, half each; each move is a step mirror-mapped off the walls
   (:func:`swarmsearch.world.mirror.bounce_walls`: a push into a wall slides along it, round the corner
   of a corridor), and what is still missing after ``i``'s push is given to ``j`` (then to ``i``
   again) along the new normal;
2. every robot moving toward the other (its heading has a positive component along the normal
   toward it) is mirror-mapped off the contact line, direction ``a = atan2(n) + pi / 2``: exactly the
   wall law (:mod:`swarmsearch.world.angles`), ``theta -> 2a - theta``, ``(sigma, phi) -> (-sigma, 2a - phi)``
   (and a limited robot's own heading ``psi -> 2a - psi``), so the chaotic controllers go on.

Pairs are taken in the order given (sorted by env, i, j); a robot may touch several others in one
step. The caller repeats the pass (new pairs) until no pair overlaps beyond the tolerance or the passes
are spent.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .angles import flip, mirror_angle, wrap
from .mirror import bounce_walls

__all__ = ["GAP", "TOLERANCE", "resolve_contacts"]

#: The gap left between two bodies a contact has separated, as a fraction of the radius.
GAP = 1e-9
#: Reflections of a push off the walls.
PUSH_BOUNCES = 8
#: Overlap allowed after the contact passes of a step, as a fraction of the radius.
TOLERANCE = 1e-6


@njit(cache=True, error_model="numpy", inline="always")
def _push(walls, wi, wf, cell_start, cell_walls, pos, e, n, dx, dy, trace):
    """Move robot ``(e, n)`` by ``(dx, dy)``, mirror-mapped off the walls (the push slides along a wall and
    round the corner of a corridor)."""
    sx, sy = pos[e, n, 0], pos[e, n, 1]
    if walls.shape[0] == 0:
        pos[e, n, 0], pos[e, n, 1] = sx + dx, sy + dy
        return 1.0
    ex, ey, trav, par, off, nb = bounce_walls(walls, wi, wf, cell_start, cell_walls, sx, sy, dx, dy, PUSH_BOUNCES,
                                              trace)
    pos[e, n, 0], pos[e, n, 1] = ex, ey


@njit(cache=True, error_model="numpy", inline="always")
def _reflect(e, n, a2, mirror, sigma, phi, theta, psi, has_psi):
    """Mirror-map robot ``(e, n)`` off a line of direction ``a`` (``a2 = 2a``): its heading, its own
    heading ``psi`` where it has one, and its heading map ``(sigma, phi)`` where ``mirror[n]``."""
    if mirror[n]:
        sigma[e, n], phi[e, n] = flip(sigma[e, n], phi[e, n], a2)
    theta[e, n] = mirror_angle(theta[e, n], a2)
    if has_psi:
        psi[e, n] = mirror_angle(psi[e, n], a2)


@njit(cache=True, error_model="numpy")
def resolve_contacts(walls, wi, wf, cell_start, cell_walls, radius, pairs, n_pairs, pos, sigma, phi, theta, psi,
                     limited, mirror, touched, contacts, robot_contacts, count):
    """One pass over the touching pairs (see the module docstring), in place.

    Args:
        walls, wi, wf, cell_start, cell_walls: the fields of :class:`~swarmsearch.world.mirror.PackedWalls`.
        radius: the body radius [m].
        pairs: ``(3, >= n_pairs)`` int rows env, i, j of the pairs within ``2 radius``.
        pos: ``(E, N, 2)``; sigma, phi, theta: ``(E, N)``, the heading maps and the headings of the next step.
        psi: ``(E, N)`` the limited robots' own headings (``(0, 0)`` when none); limited: ``(N,)`` uint8.
        mirror: ``(N,)`` uint8, 1 where the heading map ``(sigma, phi)`` is mirror-mapped.
        touched: ``(E, N)`` uint8, set to 1 for every robot in a contact.
        contacts: ``(E,)`` int, one added per pair separated when ``count`` is true;
        robot_contacts: ``(E, N)`` int, one added to each robot of such a pair.

    Returns:
        The number of pairs that overlapped (by more than ``TOLERANCE radius``) and were separated.
    """
    trace = np.empty(5)
    has_psi = psi.shape[0] > 0
    two_r = 2.0 * radius
    done = 0
    for k in range(n_pairs):
        e, i, j = pairs[0, k], pairs[1, k], pairs[2, k]
        dx = pos[e, j, 0] - pos[e, i, 0]
        dy = pos[e, j, 1] - pos[e, i, 1]
        d = math.hypot(dx, dy)
        if d >= two_r - TOLERANCE * radius:
            continue
        if d > 0.0:
            nx, ny = dx / d, dy / d
        else:  # the same point: any normal separates them
            nx, ny = 1.0, 0.0
        _push(walls, wi, wf, cell_start, cell_walls, pos, e, i, -0.5 * (two_r * (1.0 + GAP) - d) * nx,
              -0.5 * (two_r * (1.0 + GAP) - d) * ny, trace)
        # j takes what is left (all of it where i was pinned by a wall), then i again where j was pinned
        for who in range(2):
            qx = pos[e, j, 0] - pos[e, i, 0]
            qy = pos[e, j, 1] - pos[e, i, 1]
            dq = math.hypot(qx, qy)
            left = two_r * (1.0 + GAP) - dq
            if left <= 0.0 or dq == 0.0:
                break
            s_ = left if who == 0 else -left
            m = j if who == 0 else i
            _push(walls, wi, wf, cell_start, cell_walls, pos, e, m, s_ * qx / dq, s_ * qy / dq, trace)
        a2 = 2.0 * math.atan2(ny, nx) + math.pi  # twice the direction of the contact line
        a2 = wrap(a2)
        hi = psi[e, i] if has_psi and limited[i] else theta[e, i]
        hj = psi[e, j] if has_psi and limited[j] else theta[e, j]
        if math.cos(hi) * nx + math.sin(hi) * ny > 0.0:
            _reflect(e, i, a2, mirror, sigma, phi, theta, psi, has_psi)
        if math.cos(hj) * nx + math.sin(hj) * ny < 0.0:
            _reflect(e, j, a2, mirror, sigma, phi, theta, psi, has_psi)
        touched[e, i] = 1
        touched[e, j] = 1
        if count:
            contacts[e] += 1
            robot_contacts[e, i] += 1
            robot_contacts[e, j] += 1
        done += 1
    return done
