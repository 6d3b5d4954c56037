"""Compiled kernels of one simulator step (numba; the optional ``fast`` extra).

One call of :func:`step_kernel` does, robot by robot, what the numpy step does array by array:

1. (with actions) ``phi += turn dt`` and the heading ``theta = sigma gain raw + phi``;
2. the chord ``v dt (cos theta, sin theta)`` (or a step given by the caller when target fields or
   concentric search bend it);
3. the mirror mapping off the walls, the algorithm of :func:`swarmsearch.world.reflect.mirror_move` with its
   tolerances, clear-space grid, wall grid and ``max_bounces`` stop rule;
4. the coverage footprint and its marks, visits counted when a cell enters a robot's footprint;
5. one explicit Runge-Kutta step of the robot's oscillator (lorenz, arnold, rossler, chua, nscroll,
   hamilton) with the scenario's tableau, and the new heading.

Robots that bounced are left unmarked: the caller checks their end points against the free space
(the inside test of the safety rule needs the arena's geometry) and marks them with
:func:`cover_kernel`. Every operation is written in the order the numpy code uses, so both backends
agree to rounding.

This module imports numba; :mod:`swarmsearch.sim.simulator` imports it only for ``backend="numba"``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["KERNELS", "KINDS", "MODES", "W_COLS", "cover_kernel", "observation_kernel", "step_kernel"]

#: Oscillator families with a compiled vector field, by registry name.
KINDS = {"lorenz": 0, "arnold": 1, "rossler": 2, "nscroll": 3, "chua": 3, "hamilton": 4}
#: Heading modes, as in :mod:`swarmsearch.team.heading`.
MODES = {"state": 0, "phase": 1, "velocity": 2}
#: Columns of the packed wall array: a (2), s (2), cos 2a, sin 2a, 2a, ext, neg_tol.
W_COLS = 9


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


@njit(cache=True, error_model="numpy")
def _brute(walls, px, py, rx, ry, last, back_len):
    """Nearest hit against every wall: ``(t, wall)``, ``wall = -1`` where none."""
    back = -back_len / max(math.hypot(rx, ry), 1e-300)
    best, arg = np.inf, -1
    for j in range(walls.shape[0]):
        if j == last:
            continue
        t = _cross(walls, j, px, py, rx, ry, back)
        if t < best:
            best, arg = t, j
    return best, arg


@njit(cache=True, error_model="numpy")
def _cross(walls, j, px, py, rx, ry, back):
    """Contact parameter with wall ``j``, ``inf`` where there is no outward crossing."""
    sx, sy = walls[j, 2], walls[j, 3]
    qx = walls[j, 0] - px
    qy = walls[j, 1] - py
    denom = rx * sy - ry * sx
    tnum = qx * sy - qy * sx
    unum = qx * ry - qy * rx
    ext = walls[j, 7]
    if (denom > 0 and tnum <= denom and tnum >= walls[j, 8] and tnum >= back * denom
            and unum >= -ext * denom and unum <= denom + ext * denom):
        return tnum / denom
    return np.inf


@njit(cache=True, error_model="numpy")
def _hits(walls, wi, wf, cell_start, cell_walls, px, py, rx, ry, last):
    """Nearest outward wall crossing of the sub-step ``p -> p + r``: ``(t >= 0, wall)``."""
    if wi[0] == 0:
        t, w = _brute(walls, px, py, rx, ry, last, wf[0])
        return max(t, 0.0), w
    nx, ny = wi[1], wi[2]
    ox, oy, cell = wf[1], wf[2], wf[3]
    qx, qy = px + rx, py + ry
    lox, hix = (min(px, qx) - ox) / cell, (max(px, qx) - ox) / cell
    loy, hiy = (min(py, qy) - oy) / cell, (max(py, qy) - oy) / cell
    if not (hix >= 0 and lox < nx and hiy >= 0 and loy < ny):
        return np.inf, -1
    ilox = int(min(max(math.floor(min(max(lox, -1.0), nx)), 0), nx - 1))
    iloy = int(min(max(math.floor(min(max(loy, -1.0), ny)), 0), ny - 1))
    ihix = int(min(max(math.floor(min(max(hix, -1.0), nx)), 0), nx - 1))
    ihiy = int(min(max(math.floor(min(max(hiy, -1.0), ny)), 0), ny - 1))
    spx, spy = ihix - ilox, ihiy - iloy
    if spx > 1 or spy > 1:
        t, w = _brute(walls, px, py, rx, ry, last, wf[0])
        return max(t, 0.0), w
    back = -wf[0] / max(math.hypot(rx, ry), 1e-300)
    best, arg = np.inf, -1
    for slot in range(4):
        dx, dy = slot % 2, slot // 2
        if dx > spx or dy > spy:
            continue
        c = (iloy + dy) * nx + ilox + dx
        for q in range(cell_start[c], cell_start[c + 1]):
            j = cell_walls[q]
            if j == last:
                continue
            t = _cross(walls, j, px, py, rx, ry, back)
            if t < best:
                best, arg = t, j
    return max(best, 0.0), arg


@njit(cache=True, error_model="numpy")
def _cover(e, n, px, py, gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new):
    """Footprint of robot ``(e, n)`` at ``(px, py)`` into ``fp_new``, and its new cells marked."""
    ox, oy, cs = gf[0], gf[1], gf[2]
    nx, ny, pnx, pad, reach = gi[0], gi[1], gi[2], gi[3], gi[4]
    w = offsets.shape[0]
    relx, rely = (px - ox) / cs, (py - oy) / cs
    bx0, by0 = math.floor(relx), math.floor(rely)
    lo = -(reach + 1)
    bx = int(min(max(bx0, lo), nx - 1 - lo)) + pad
    by = int(min(max(by0, lo), ny - 1 - lo)) + pad
    origin = by * pnx + bx
    rr = r2[n]
    changed = False
    for iy in range(w):
        dy = ((by0 + offsets[iy]) + 0.5 - rely) * cs
        for ix in range(w):
            dx = ((bx0 + offsets[ix]) + 0.5 - relx) * cs
            a = iy * w + ix
            c = -1
            if dy * dy + dx * dx <= rr:
                c = padded[origin + offsets[iy] * pnx + offsets[ix]]
            fp_new[e, n, a] = c
            if c != fp_prev[e, n, a]:
                changed = True
    if not changed:
        return
    size = w * w
    for a in range(size):
        c = fp_new[e, n, a]
        if c < 0:
            continue
        seen = False
        for q in range(size):
            if fp_prev[e, n, q] == c:
                seen = True
                break
        if not seen:
            covered[e, c] = True
            visits[e, c] += 1


def step_kernel(pos, theta, sigma, phi, speed, scale, turn, delta, cpar, coff, mirror, flags_in,
                dt, max_bounces, walls, wi, wf, cell_start, cell_walls, clear,
                gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new,
                rgroup, gtab, gpar, gh, gain, x_in, x_out, A, b, klit,
                end, sigma_out, phi_out, theta_out, nbs, bounces, path_length, travelled, contact, before, flags_out):
    """One step of every robot (see the module docstring), in place on the outputs.

    Args:
        pos, theta, sigma, phi: ``(E, N, 2)``, ``(E, N)`` state at the start of the step.
        speed: ``(N,)``; scale, turn: ``(E, N)`` speed factor and turn rate (used per ``flags_in``).
        delta: ``(E, N, 2)`` the caller's step (used per ``flags_in``); cpar, coff: ``(E, N)`` the
            heading map of concentric search; mirror: ``(N,)`` uint8, walls mirror the heading.
        flags_in: ``(4,)`` int: use scale, use turn (heading recomputed here), use delta, the tableau
            is classical RK4 (only ``A[1, 0], A[2, 1], A[3, 2]`` and every ``b`` nonzero).
        walls: ``(M, 9)`` packed walls; wi: ``(5,)`` use_grid, nx, ny, clear nx, clear ny;
            wf: ``(7,)`` back, grid origin (2), cell, clear origin (2), clear cell;
            cell_start, cell_walls: the wall grid; clear: clear-space cells (uint8).
        gf, gi: coverage grid origin (2), cell size; nx, ny, padded nx, pad, reach; r2: ``(N,)``;
            padded, offsets: the padded free-cell lookup and stencil offsets.
        covered, visits: ``(E, C)`` updated in place; fp_prev, fp_new: ``(E, N, S)`` footprints.
        rgroup: ``(N,)`` compiled group of each robot (-1: the caller advances it);
            gtab: ``(G, 7)`` kind, dim, mode, index, plane i, plane j, robot start; gpar: ``(G, P)``;
            gh: ``(G,)`` oscillator step; gain: ``(N,)``; x_in, x_out: ``(E, N, D)`` packed states;
            A, b: the Runge-Kutta tableau; klit: the one oscillator kind of every compiled group (the
            kernel is compiled for it), or -1 for a mix.
        end, sigma_out, phi_out, theta_out: outputs; nbs: ``(E, N)`` bounces of this step, also added
            to ``bounces`` in place; path_length: added to in place (only for robots that did not bounce); travelled, contact,
            before: ``(E, N)``,
            ``(E, N, 2)`` per-robot move data for the safety rule.
        flags_out: ``(2 + G,)`` int: non-finite step, robots that bounced, then per group 1 where its
            states stayed finite.
    """
    args = (pos, theta, sigma, phi, speed, scale, turn, delta, cpar, coff, mirror, flags_in,
            dt, max_bounces, walls, wi, wf, cell_start, cell_walls, clear,
            gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new,
            rgroup, gtab, gpar, gh, gain, x_in, x_out, A, b,
            end, sigma_out, phi_out, theta_out, nbs, bounces, path_length, travelled, contact, before, flags_out)
    KERNELS[klit](args)


@njit(cache=True, error_model="numpy", inline="always")
def _step_impl(args, klit):
    """The body of :func:`step_kernel` for oscillator kind ``klit`` (a constant in each caller)."""
    (pos, theta, sigma, phi, speed, scale, turn, delta, cpar, coff, mirror, flags_in,
     dt, max_bounces, walls, wi, wf, cell_start, cell_walls, clear,
     gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new,
     rgroup, gtab, gpar, gh, gain, x_in, x_out, A, b,
     end, sigma_out, phi_out, theta_out, nbs, bounces, path_length, travelled, contact, before, flags_out) = args
    E, N = pos.shape[0], pos.shape[1]
    G = gtab.shape[0]
    use_scale, use_turn, use_delta, rk4 = flags_in[0], flags_in[1], flags_in[2], flags_in[3]
    k = np.empty((max(b.shape[0], 1), 4))
    tmp = np.empty(4)
    step = np.empty((E, N, 2))
    pre = np.empty((E, N))
    # the steps first: a non-finite one changes nothing
    for e in range(E):
        for n in range(N):
            px, py = pos[e, n, 0], pos[e, n, 1]
            if use_delta:
                dx, dy = delta[e, n, 0], delta[e, n, 1]
                pre[e, n] = phi[e, n]
            else:
                ph = phi[e, n]
                th = theta[e, n]
                if use_turn:
                    ph = ph + turn[e, n] * dt
                    g = rgroup[n]
                    kind = klit if klit >= 0 else gtab[g, 0]
                    raw = _raw(kind, gpar, g, gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], x_in, e, n, tmp)
                    th = sigma[e, n] * gain[n] * raw + ph
                pre[e, n] = ph
                sp = speed[n] * scale[e, n] if use_scale else speed[n]
                tx = px + math.cos(th) * sp * dt
                ty = py + math.sin(th) * sp * dt
                dx, dy = tx - px, ty - py
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(dx) and math.isfinite(dy)):
                flags_out[0] = 1
                return
            step[e, n, 0], step[e, n, 1] = dx, dy
    M = walls.shape[0]
    eta = wf[0]
    cnx, cny = wi[3], wi[4]
    n_bounced = 0
    for g in range(G):
        flags_out[2 + g] = 1
    for e in range(E):
        for n in range(N):
            sx, sy = pos[e, n, 0], pos[e, n, 1]
            rx, ry = step[e, n, 0], step[e, n, 1]
            ex, ey = sx + rx, sy + ry
            trav = math.hypot(rx, ry)
            par, off, nb = 1.0, 0.0, 0
            contact[e, n, 0], contact[e, n, 1] = sx, sy
            before[e, n, 0], before[e, n, 1] = sx, sy
            test = M > 0
            if test:
                ax, ay = math.floor((sx - wf[4]) / wf[6]), math.floor((sy - wf[5]) / wf[6])
                bx, by = math.floor((ex - wf[4]) / wf[6]), math.floor((ey - wf[5]) / wf[6])
                if ax == bx and ay == by and ax >= 0 and ax < cnx and ay >= 0 and ay < cny:
                    if clear[int(ay) * cnx + int(ax)]:
                        test = False
            if test:
                ppx, ppy = sx, sy
                last = -1
                done = 0.0
                for kk in range(max_bounces + 1):
                    t, wall = _hits(walls, wi, wf, cell_start, cell_walls, ppx, ppy, rx, ry, last)
                    if wall < 0:
                        if kk > 0:
                            ex, ey = ppx + rx, ppy + ry
                            trav = done + math.hypot(rx, ry)
                        break
                    rlen = math.hypot(rx, ry)
                    if kk == max_bounces:
                        ts = t - min(eta / max(rlen, 1e-300), 0.5 * t)
                        ex, ey = ppx + ts * rx, ppy + ts * ry
                        trav = done + ts * rlen
                        break
                    hx, hy = ppx + t * rx, ppy + t * ry
                    restx, resty = (1.0 - t) * rx, (1.0 - t) * ry
                    c2, s2 = walls[wall, 4], walls[wall, 5]
                    rx, ry = c2 * restx + s2 * resty, s2 * restx - c2 * resty
                    done = done + t * rlen
                    before[e, n, 0], before[e, n, 1] = ppx, ppy
                    contact[e, n, 0], contact[e, n, 1] = hx, hy
                    ppx, ppy = hx, hy
                    last = wall
                    par = -par
                    off = walls[wall, 6] - off
                    nb += 1
            off = (off + math.pi) % (2.0 * math.pi) - math.pi
            end[e, n, 0], end[e, n, 1] = ex, ey
            travelled[e, n] = trav
            nbs[e, n] = nb
            bounces[e, n] += nb
            p2 = par
            parity = cpar[e, n] * p2
            offset = p2 * coff[e, n] + off
            if not mirror[n]:
                parity, offset = 1.0, 0.0
            sg = sigma[e, n] * parity
            ph = parity * pre[e, n] + offset
            sigma_out[e, n], phi_out[e, n] = sg, ph
            if nb > 0:
                n_bounced += 1
            else:
                path_length[e, n] += trav
                _cover(e, n, ex, ey, gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new)
    for e in range(E):
        for n in range(N):
            g = rgroup[n]
            if g >= 0:
                sg, ph = sigma_out[e, n], phi_out[e, n]
                kind, d = (klit if klit >= 0 else gtab[g, 0]), gtab[g, 1]
                if rk4:
                    _rk4_step(kind, gpar, g, gh[g], A, b, x_in, x_out, e, n)
                else:
                    _rk_step(kind, gpar, g, gh[g], A, b, k, x_in, x_out, e, n)
                for c in range(d):
                    if not math.isfinite(x_out[e, n, c]):
                        flags_out[2 + g] = 0
                raw = _raw(kind, gpar, g, gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], x_out, e, n, tmp)
                theta_out[e, n] = sg * gain[n] * raw + ph
    flags_out[1] = n_bounced


@njit(cache=True, error_model="numpy")
def _step_mixed(args):
    _step_impl(args, -1)


@njit(cache=True, error_model="numpy")
def _step_lorenz(args):
    _step_impl(args, 0)


@njit(cache=True, error_model="numpy")
def _step_arnold(args):
    _step_impl(args, 1)


@njit(cache=True, error_model="numpy")
def _step_rossler(args):
    _step_impl(args, 2)


@njit(cache=True, error_model="numpy")
def _step_nscroll(args):
    _step_impl(args, 3)


@njit(cache=True, error_model="numpy")
def _step_hamilton(args):
    _step_impl(args, 4)


#: The kernel compiled for each oscillator kind (``-1``: any mix, read per group).
KERNELS = {-1: _step_mixed, 0: _step_lorenz, 1: _step_arnold, 2: _step_rossler, 3: _step_nscroll,
           4: _step_hamilton}


@njit(cache=True, error_model="numpy")
def cover_kernel(env, robot, end, path_length, travelled, gf, gi, r2, padded, offsets, covered, visits,
                 fp_prev, fp_new):
    """Path length and coverage of the robots ``(env[i], robot[i])`` left by :func:`step_kernel`."""
    for i in range(env.shape[0]):
        e, n = env[i], robot[i]
        path_length[e, n] += travelled[e, n]
        _cover(e, n, end[e, n, 0], end[e, n, 1], gf, gi, r2, padded, offsets, covered, visits, fp_prev, fp_new)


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
