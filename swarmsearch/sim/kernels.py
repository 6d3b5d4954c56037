"""The compiled step: one call moves every robot of every env (numba).

For each robot, one call of ``KERNELS[kind](walls, grid, robots, groups, dt, max_bounces, state,
actions, out)`` does:

1. (with actions) ``phi += turn dt`` and the heading ``theta = sigma gain raw + phi`` (eqs. 7–10);
2. the chord ``v dt (cos theta, sin theta)`` (or a step given by the caller when target fields or
   concentric search bend it);
3. the mirror mapping off the walls (eqs. 11–12, :func:`swarmsearch.world.mirror.bounce`), flipping
   ``(sigma, phi)``;
4. the coverage footprint and its marks (:mod:`swarmsearch.world.cover`);
5. one explicit Runge–Kutta step of the robot's oscillator (lorenz, arnold, rossler, chua, nscroll,
   hamilton) with the scenario's tableau, and the new heading.

Robots that bounced are left unmarked: the caller checks their end points against the free space
(the inside test of the safety rule needs the arena's geometry) and marks them with
:func:`cover_bounced`. The kernel is specialised (compiled once, cached on disk) per oscillator kind;
``-1`` reads the kind per group.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..world.cover import cover_robot, refresh, unchanged
from ..world.mirror import bounce_walls, clear_step

__all__ = ["KERNELS", "KINDS", "MODES", "STATE_DIM", "Scratch", "StepActions", "StepOut", "cover_bounced",
           "observation_kernel"]

#: Oscillator families with a compiled vector field, by registry name.
KINDS = {"lorenz": 0, "arnold": 1, "rossler": 2, "nscroll": 3, "chua": 3, "hamilton": 4}
#: Heading modes, as in :mod:`swarmsearch.team.heading`.
MODES = {"state": 0, "phase": 1, "velocity": 2}
#: Width of the packed oscillator state of every robot.
STATE_DIM = 4


@njit(cache=True, error_model="numpy", inline="always")
def _deriv(kind, p, g, y0, y1, y2, y3):
    """Vector field of one robot's oscillator (group ``g`` of the parameter table ``p``), as 4 scalars."""
    if kind == 0:  # lorenz: sigma, rho, beta
        return p[g, 0] * (y1 - y0), y0 * (p[g, 1] - y2) - y1, y0 * y1 - p[g, 2] * y2, 0.0
    if kind == 1:  # arnold: A, B, C
        return (p[g, 0] * math.sin(y2) + p[g, 2] * math.cos(y1), p[g, 1] * math.sin(y0) + p[g, 0] * math.cos(y2),
                p[g, 2] * math.sin(y1) + p[g, 1] * math.cos(y0), 0.0)
    if kind == 2:  # rossler: a, b, c
        return -y1 - y2, y0 + p[g, 0] * y1, p[g, 1] + y2 * (y0 - p[g, 2]), 0.0
    if kind == 3:  # n-scroll: alpha, beta, segments S, m (S), c (S - 1), starts (S), values (S)
        n_seg = int(p[g, 2])
        a = abs(y0)
        k = 0
        while k < n_seg - 1 and p[g, 3 + n_seg + k] <= a:
            k += 1
        sgn = 1.0 if y0 > 0 else (-1.0 if y0 < 0 else 0.0)
        h = sgn * (p[g, 3 + 3 * n_seg - 1 + k] + p[g, 3 + k] * (a - p[g, 3 + 2 * n_seg - 1 + k]))
        return p[g, 0] * (y1 - h), y0 - y1 + y2, -p[g, 1] * y1, 0.0
    # hamilton (Henon-Heiles): lam
    return y2, y3, -y0 - 2.0 * p[g, 0] * y0 * y1, -y1 - p[g, 0] * (y0 * y0 - y1 * y1)


@njit(cache=True, error_model="numpy")
def _raw(kind, p, g, mode, index, pi, pj, x, e, n, tmp):
    """Raw heading angle of the state ``x[e, n]`` (``tmp`` (4,) scratch)."""
    if mode == 0:
        return x[e, n, index]
    if mode == 1:
        return math.atan2(x[e, n, pj], x[e, n, pi])
    tmp[0], tmp[1], tmp[2], tmp[3] = _deriv(kind, p, g, x[e, n, 0], x[e, n, 1], x[e, n, 2], x[e, n, 3])
    return math.atan2(tmp[pj], tmp[pi])


@njit(cache=True, error_model="numpy")
def _rk_step(kind, p, g, h, A, b, k, x, out, e, n):
    """One explicit Runge-Kutta step of ``x[e, n]`` into ``out[e, n]`` (``k`` ``(s, 4)`` scratch).

    Zero tableau entries are skipped and sums run in the same order as :func:`swarmsearch.dynamics.integrate.step`.
    """
    x0, x1, x2, x3 = x[e, n, 0], x[e, n, 1], x[e, n, 2], x[e, n, 3]
    s = b.shape[0]
    for i in range(s):
        first = True
        i0 = i1 = i2 = i3 = 0.0
        for j in range(i):
            aij = A[i, j]
            if aij != 0.0:
                if first:
                    i0, i1, i2, i3 = aij * k[j, 0], aij * k[j, 1], aij * k[j, 2], aij * k[j, 3]
                    first = False
                else:
                    i0, i1, i2, i3 = i0 + aij * k[j, 0], i1 + aij * k[j, 1], i2 + aij * k[j, 2], i3 + aij * k[j, 3]
        if first:
            y0, y1, y2, y3 = x0, x1, x2, x3
        else:
            y0, y1, y2, y3 = x0 + h * i0, x1 + h * i1, x2 + h * i2, x3 + h * i3
        k[i, 0], k[i, 1], k[i, 2], k[i, 3] = _deriv(kind, p, g, y0, y1, y2, y3)
    first = True
    a0 = a1 = a2 = a3 = 0.0
    for i in range(s):
        bi = b[i]
        if bi != 0.0:
            if first:
                a0, a1, a2, a3 = bi * k[i, 0], bi * k[i, 1], bi * k[i, 2], bi * k[i, 3]
                first = False
            else:
                a0, a1, a2, a3 = a0 + bi * k[i, 0], a1 + bi * k[i, 1], a2 + bi * k[i, 2], a3 + bi * k[i, 3]
    out[e, n, 0], out[e, n, 1], out[e, n, 2], out[e, n, 3] = x0 + h * a0, x1 + h * a1, x2 + h * a2, x3 + h * a3


class StepActions(NamedTuple):
    """What acts on the robots this step (``flags`` say which of the arrays are used).

    Attributes:
        flags: ``(3,)`` int: use ``scale``, use ``turn`` (the heading is recomputed here), use ``delta``.
        scale: ``(E, N)`` speed factor in [0, 1]; turn: ``(E, N)`` heading-offset rate [rad/s].
        delta: ``(E, N, 2)`` the step given by the caller (target fields or concentric search bent it);
        cpar, coff: ``(E, N)`` the heading map of concentric search (parity, offset).
    """

    flags: np.ndarray
    scale: np.ndarray
    turn: np.ndarray
    delta: np.ndarray
    cpar: np.ndarray
    coff: np.ndarray


class StepOut(NamedTuple):
    """Where the step writes the new state (fresh arrays each step, so that arrays held from the last
    step keep their values).

    Attributes:
        pos: ``(E, N, 2)``; sigma, phi, theta: ``(E, N)``; x: ``(E, N, 4)`` oscillator states.
    """

    pos: np.ndarray
    sigma: np.ndarray
    phi: np.ndarray
    theta: np.ndarray
    x: np.ndarray


class Scratch(NamedTuple):
    """Per-step work arrays, reused from step to step.

    Attributes:
        nbs: ``(E, N)`` int, bounces of this step; travelled: ``(E, N)`` [m];
        contact, before: ``(E, N, 2)`` the last contact and the start of its sub-step (safety rule);
        flags: ``(2 + G,)`` int: non-finite step, robots that bounced, then per compiled group 1 where
            its states stayed finite.
    """

    nbs: np.ndarray
    travelled: np.ndarray
    contact: np.ndarray
    before: np.ndarray
    flags: np.ndarray


@njit(cache=True, error_model="numpy", inline="always")
def _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, klit):
    """One step of every robot (see the module docstring); ``klit`` is a constant in each caller."""
    pw, pg, rb, gr = walls, grid, robots, groups
    pos, theta, sigma, phi, x_in, covered, visits, footprint, anchor, bounces, path_length, counts, maps = state
    use_maps = maps.shape[2] > 0
    end, sigma_out, phi_out, theta_out, x_out = out.pos, out.sigma, out.phi, out.theta, out.x
    flags_out = scr.flags
    E, N = pos.shape[0], pos.shape[1]
    gtab, gpar, gh, A, b = gr.table, gr.params, gr.h, gr.A, gr.b
    G = gtab.shape[0]
    use_scale, use_turn, use_delta = act.flags[0], act.flags[1], act.flags[2]
    k = np.empty((max(b.shape[0], 1), 4))
    tmp = np.empty(4)
    trace = np.empty(5)
    scratch = np.empty(footprint.shape[2], dtype=np.int64)
    step = np.empty((E, N, 2))
    pre = np.empty((E, N))
    # the steps first: a non-finite one changes nothing
    for e in range(E):
        for n in range(N):
            px, py = pos[e, n, 0], pos[e, n, 1]
            if use_delta:
                dx, dy = act.delta[e, n, 0], act.delta[e, n, 1]
                pre[e, n] = phi[e, n]
            else:
                ph = phi[e, n]
                th = theta[e, n]
                if use_turn:
                    ph = ph + act.turn[e, n] * dt
                    g = rb.group[n]
                    kind = klit if klit >= 0 else gtab[g, 0]
                    raw = _raw(kind, gpar, g, gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], x_in, e, n, tmp)
                    th = sigma[e, n] * rb.gain[n] * raw + ph
                pre[e, n] = ph
                sp = rb.speed[n] * act.scale[e, n] if use_scale else rb.speed[n]
                tx = px + math.cos(th) * sp * dt
                ty = py + math.sin(th) * sp * dt
                dx, dy = tx - px, ty - py
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(dx) and math.isfinite(dy)):
                flags_out[0] = 1
                return
            step[e, n, 0], step[e, n, 1] = dx, dy
    n_bounced = 0
    n_walls = pw.walls.shape[0]
    for g in range(G):
        flags_out[2 + g] = 1
    for e in range(E):
        for n in range(N):
            sx, sy, rx, ry = pos[e, n, 0], pos[e, n, 1], step[e, n, 0], step[e, n, 1]
            if n_walls == 0 or clear_step(pw.wi, pw.wf, pw.clear, sx, sy, sx + rx, sy + ry):
                ex, ey, trav, par, off, nb = sx + rx, sy + ry, math.hypot(rx, ry), 1.0, 0.0, 0
            else:
                ex, ey, trav, par, off, nb = bounce_walls(pw.walls, pw.wi, pw.wf, pw.cell_start, pw.cell_walls,
                                                          sx, sy, rx, ry, max_bounces, trace)
                scr.contact[e, n, 0], scr.contact[e, n, 1] = trace[0], trace[1]
                scr.before[e, n, 0], scr.before[e, n, 1] = trace[2], trace[3]
            end[e, n, 0], end[e, n, 1] = ex, ey
            scr.travelled[e, n] = trav
            scr.nbs[e, n] = nb
            bounces[e, n] += nb
            parity = act.cpar[e, n] * par
            offset = par * act.coff[e, n] + off
            if not rb.mirror[n]:
                parity, offset = 1.0, 0.0
            sigma_out[e, n] = sigma[e, n] * parity
            phi_out[e, n] = parity * pre[e, n] + offset
            if nb > 0:
                n_bounced += 1
            else:
                path_length[e, n] += trav
                if not unchanged(anchor, e, n, ex, ey):
                    refresh(ex, ey, rb.r2[n], pg, footprint, anchor, e, n, scratch, covered, visits, counts, maps,
                            use_maps)
    for e in range(E):
        for n in range(N):
            g = rb.group[n]
            if g >= 0:
                kind, d = (klit if klit >= 0 else gtab[g, 0]), gtab[g, 1]
                if gr.rk4:
                    _rk4_step(kind, gpar, g, gh[g], A, b, x_in, x_out, e, n)
                else:
                    _rk_step(kind, gpar, g, gh[g], A, b, k, x_in, x_out, e, n)
                for c in range(d):
                    if not math.isfinite(x_out[e, n, c]):
                        flags_out[2 + g] = 0
                raw = _raw(kind, gpar, g, gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], x_out, e, n, tmp)
                theta_out[e, n] = sigma_out[e, n] * rb.gain[n] * raw + phi_out[e, n]
    flags_out[1] = n_bounced


@njit(cache=True, error_model="numpy")
def _step_mixed(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, -1)


@njit(cache=True, error_model="numpy")
def _step_lorenz(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, 0)


@njit(cache=True, error_model="numpy")
def _step_arnold(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, 1)


@njit(cache=True, error_model="numpy")
def _step_rossler(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, 2)


@njit(cache=True, error_model="numpy")
def _step_nscroll(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, 3)


@njit(cache=True, error_model="numpy")
def _step_hamilton(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr):
    _step_impl(walls, grid, robots, groups, dt, max_bounces, state, act, out, scr, 4)


#: The step kernel compiled for each oscillator kind (``-1``: any mix, read per group), called as
#: ``KERNELS[model.kind](walls, grid, robots, groups, dt, max_bounces, state, actions, out, scratch)``.
KERNELS = {-1: _step_mixed, 0: _step_lorenz, 1: _step_arnold, 2: _step_rossler, 3: _step_nscroll,
           4: _step_hamilton}


@njit(cache=True, error_model="numpy")
def cover_bounced(env, robot, grid, r2, end, travelled, state):
    """Path length and coverage of the robots ``(env[i], robot[i])`` that bounced (after the safety
    rule has checked their end points, which needs the arena's inside test)."""
    _, _, _, _, _, covered, visits, footprint, anchor, _, path_length, counts, maps = state
    use_maps = maps.shape[2] > 0
    scratch = np.empty(footprint.shape[2], dtype=np.int64)
    for i in range(env.shape[0]):
        e, n = env[i], robot[i]
        path_length[e, n] += travelled[e, n]
        cover_robot(end[e, n, 0], end[e, n, 1], r2[n], grid, footprint, anchor, e, n, scratch, covered, visits,
                    counts, maps, use_maps)


@njit(cache=True, error_model="numpy")
def observation_kernel(pos, theta, lo, span, clip, gf, padded, pnx, pad, clip_lo, clip_hi, stencil, covered, out,
                       p0, q0):
    """Position, heading and coverage-patch fields of the observations (see :mod:`swarmsearch.environment.observation`).

    Args:
        pos: ``(E, N, 2)``; theta: ``(E, N)``; lo, span: ``(2,)`` the window; clip: clip positions to [-1, 1].
        gf: coverage grid origin (2) and cell size; padded, pnx, pad: the observation's padded lookup;
            clip_lo, clip_hi: ``(2,)`` cell clip; stencil: ``(P²,)`` flat offsets; covered: ``(E, C)``.
        out: ``(E, N, D)`` float32, written at ``p0`` (position, heading) and ``q0`` (patch).
    """
    E, N = pos.shape[0], pos.shape[1]
    S = stencil.shape[0]
    for e in range(E):
        for n in range(N):
            px, py = pos[e, n, 0], pos[e, n, 1]
            ux = 2.0 * (px - lo[0]) / span[0] - 1.0
            uy = 2.0 * (py - lo[1]) / span[1] - 1.0
            if clip:
                ux, uy = min(max(ux, -1.0), 1.0), min(max(uy, -1.0), 1.0)
            out[e, n, p0], out[e, n, p0 + 1] = ux, uy
            out[e, n, p0 + 2], out[e, n, p0 + 3] = math.cos(theta[e, n]), math.sin(theta[e, n])
            bx = min(max(math.floor((px - gf[0]) / gf[2]), clip_lo[0]), clip_hi[0])
            by = min(max(math.floor((py - gf[1]) / gf[2]), clip_lo[1]), clip_hi[1])
            origin = (by + pad) * pnx + bx + pad
            for a in range(S):
                c = padded[origin + stencil[a]]
                out[e, n, q0 + a] = 1.0 if c < 0 or covered[e, c] else 0.0


@njit(cache=True, error_model="numpy")
def _rk4_step(kind, p, g, h, A, b, x, out, e, n):
    """The classical RK4 step of :func:`_rk_step`, unrolled (the same operations in the same order)."""
    x0, x1, x2, x3 = x[e, n, 0], x[e, n, 1], x[e, n, 2], x[e, n, 3]
    a1, a2, a3 = A[1, 0], A[2, 1], A[3, 2]
    k00, k01, k02, k03 = _deriv(kind, p, g, x0, x1, x2, x3)
    k10, k11, k12, k13 = _deriv(kind, p, g, x0 + h * (a1 * k00), x1 + h * (a1 * k01), x2 + h * (a1 * k02),
                                x3 + h * (a1 * k03))
    k20, k21, k22, k23 = _deriv(kind, p, g, x0 + h * (a2 * k10), x1 + h * (a2 * k11), x2 + h * (a2 * k12),
                                x3 + h * (a2 * k13))
    k30, k31, k32, k33 = _deriv(kind, p, g, x0 + h * (a3 * k20), x1 + h * (a3 * k21), x2 + h * (a3 * k22),
                                x3 + h * (a3 * k23))
    b0, b1, b2, b3 = b[0], b[1], b[2], b[3]
    out[e, n, 0] = x0 + h * (b0 * k00 + b1 * k10 + b2 * k20 + b3 * k30)
    out[e, n, 1] = x1 + h * (b0 * k01 + b1 * k11 + b2 * k21 + b3 * k31)
    out[e, n, 2] = x2 + h * (b0 * k02 + b1 * k12 + b2 * k22 + b3 * k32)
    out[e, n, 3] = x3 + h * (b0 * k03 + b1 * k13 + b2 * k23 + b3 * k33)
