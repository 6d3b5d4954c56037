"""The compiled step: one call moves every robot of every env (numba).

For each robot, one call of ``kernel_for(kind, rk4)(pack, dt, max_bounces, state, actions, out, drive_state)``
(``pack``: the static arguments in one struct, :mod:`swarmsearch.sim.pack`) does:

1. (with actions) ``phi += turn dt`` and the heading ``theta = sigma gain raw + phi`` (eqs. 7–10);
2. the chord ``v dt (cos theta, sin theta)`` (or a step given by the caller when target fields or
   concentric search bend it); a robot with drive limits (:mod:`swarmsearch.team.drive`) moves along its
   own heading ``psi`` instead, turned toward ``theta`` at a bounded rate, at a bounded speed;
3. the mirror mapping off the walls (eqs. 11–12, :func:`swarmsearch.world.mirror.bounce`), flipping
   ``(sigma, phi)`` (and a limited robot's own heading, ``psi -> parity psi + offset``) and counting the bounces per robot and per (env, reflecting object);
4. the coverage footprint and its marks (:mod:`swarmsearch.world.cover`);
5. one explicit Runge–Kutta step of the robot's oscillator (lorenz, arnold, rossler, chua, nscroll,
   hamilton) with the scenario's tableau, and the new heading.

A robot that bounced has its end point checked by the compiled free-space test
(:mod:`swarmsearch.world.inside`); the rare one that is outside or undecided (within the rounding
margin of a wall) is left to the caller, who settles it exactly with shapely, applies the safety rule
and marks it with :func:`cover_bounced`. The kernel is specialised (compiled once, cached on disk) per oscillator
family of :data:`~swarmsearch.dynamics.oscillators.families.FAMILIES` (``_step_<name>``, generated
from the table); ``-1`` (``_step_mixed``) reads the family per group; and per tableau path, the classical
RK4 (``KERNELS``) or any other explicit tableau (``TABLEAU_KERNELS``, ``_step_<name>_tableau``; both
through :func:`kernel_for`). Its body (``_core_<name>``)
compiles without numba's reference counting: it allocates nothing (its work arrays are the reused
:class:`Scratch`) and every array it reads outlives the call, while counting the references to the
twenty-odd arrays a robot's laws take from the model's tuples cost more than the laws.
"""

from __future__ import annotations

import math
import types
from typing import NamedTuple

import numpy as np
from numba import njit

from ..dynamics.fields import field, law_key, table_key
from ..dynamics.heading import embed, raw_angle
from ..dynamics.oscillators.families import FAMILIES
from ..dynamics.rk import rk4_step4w, rk4_weights, rk_general4
from ..team.drive import follow
from ..world.cover import cover_robot, refresh, unchanged
from ..world.inside import inside_at
from ..world.mirror import bounce_walls, clear_step, free_length, in_box, take_box

__all__ = ["KERNELS", "STATE_DIM", "TABLEAU_KERNELS", "Scratch", "StepActions", "StepOut", "cover_bounced", "kernel_for"]

#: Width of the packed oscillator state of every robot.
STATE_DIM = 4

#: The least robots of a group stepped several at once (below it, copying the states costs more than
#: the SIMD step saves).
LANES_MIN = 8


@njit(cache=True, error_model="numpy", inline="always")
def _raw(kind, p, mode, index, pi, pj, x0, x1, x2, x3):
    """Raw heading of one oscillator state (the embedding of :mod:`swarmsearch.dynamics.heading`)."""
    if mode == 2:
        d0, d1, d2, d3 = field(kind, p, x0, x1, x2, x3)
        dx = (d0, d1, d2, d3)
        return raw_angle(mode, 0.0, 0.0, 0.0, dx[pi], dx[pj])
    xs = (x0, x1, x2, x3)
    return raw_angle(mode, xs[index], xs[pi], xs[pj], 0.0, 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def _advance(kind, p, h, A, b, rk4, mode, index, pi, pj, d, x_in, x_out, e, lo, hi, sigma_out, phi_out, gain,
             theta_out, k, lanes):
    """One Runge–Kutta step of robots ``lo..hi-1`` of env ``e`` (one group: family ``kind``, parameter row
    ``p``) and their new headings; returns False where a state became non-finite. The tableau's path
    is chosen once for the group (a call per robot to the general path would cost more than the law).

    On the classical-RK4 path, for a group of at least :data:`LANES_MIN` robots, the states are copied
    into the rows of ``lanes[0]`` (``lanes`` ``(2, 4, N)``, robot ``lo + j`` in column ``j``) and stepped
    into ``lanes[1]`` by a loop whose body holds nothing but the law, which the compiler runs on several
    robots at once (SIMD): the same operations on each robot, so the same bits."""
    ok = True
    src, dst = lanes[0], lanes[1]
    w = rk4_weights(A, b) if rk4 else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    simd = rk4 and hi - lo >= LANES_MIN
    if simd:
        for j in range(hi - lo):
            n = lo + j
            src[0, j], src[1, j], src[2, j], src[3, j] = x_in[e, n, 0], x_in[e, n, 1], x_in[e, n, 2], x_in[e, n, 3]
        for j in range(hi - lo):  # from 0: a loop from a start known only at run time is not vectorized
            dst[0, j], dst[1, j], dst[2, j], dst[3, j] = rk4_step4w(kind, p, h, w, src[0, j], src[1, j], src[2, j],
                                                                    src[3, j])
    for n in range(lo, hi):
        if simd:
            j = n - lo
            y0, y1, y2, y3 = dst[0, j], dst[1, j], dst[2, j], dst[3, j]
        elif rk4:
            y0, y1, y2, y3 = rk4_step4w(kind, p, h, w, x_in[e, n, 0], x_in[e, n, 1], x_in[e, n, 2], x_in[e, n, 3])
        else:
            y0, y1, y2, y3 = rk_general4(kind, p, h, A, b, x_in[e, n, 0], x_in[e, n, 1], x_in[e, n, 2],
                                         x_in[e, n, 3], k)
        x_out[e, n, 0], x_out[e, n, 1], x_out[e, n, 2], x_out[e, n, 3] = y0, y1, y2, y3
        if not (math.isfinite(y0) and math.isfinite(y1) and (d < 3 or math.isfinite(y2))
                and (d < 4 or math.isfinite(y3))):
            ok = False
        theta_out[e, n] = embed(sigma_out[e, n], gain[n], _raw(kind, p, mode, index, pi, pj, y0, y1, y2, y3),
                                phi_out[e, n])
    return ok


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
        pending: ``(E, N)`` uint8, 1 where a robot bounced and its end point is not certainly in the free
            space (the caller checks it exactly, repairs it by the safety rule where needed, and marks
            its coverage);
        flags: ``(3 + G,)`` int: non-finite step, robots pending, compiled groups that did not stay
            finite, then per compiled group 1 where
            its states stayed finite;
        step: ``(E, N, 2)`` each robot's step before the mirror mapping [m]; pre: ``(E, N)`` its heading
            offset before it; psin: ``(E, N)`` (``(0, 0)`` without drive limits) a limited robot's own
            heading before it;
        stages: ``(s, 4)`` Runge–Kutta stages; lanes: ``(2, 4, N)`` the oscillator states of an env as
            rows, before and after a classical-RK4 step; trace: ``(6 + max_bounces,)`` a bounce's record;
        slots: ``(S,)`` int, a footprint being made;
        box: ``(E, N, 4)`` each robot's clear rectangle (:func:`swarmsearch.world.mirror.in_box`; a
            cache, empty at first).
    """

    nbs: np.ndarray
    travelled: np.ndarray
    contact: np.ndarray
    before: np.ndarray
    pending: np.ndarray
    flags: np.ndarray
    step: np.ndarray
    pre: np.ndarray
    psin: np.ndarray
    stages: np.ndarray
    lanes: np.ndarray
    trace: np.ndarray
    slots: np.ndarray
    box: np.ndarray


def _make_core(klit: int, name: str = "", key: str = "", rk4: bool = True):
    """The body of the step for family ``klit`` (``-1``: the family read per group), compiled without
    reference counting, for the classical RK4 tableau (``rk4``) or for any other explicit one.

    ``rk4`` is a constant of the closure as well, so the path of the other tableaux is pruned before
    typing: a run with RK4 does not compile the general Runge–Kutta loop (about 2 s of the first compile),
    nor a run with another tableau the unrolled RK4 and its SIMD lanes.

    ``klit`` is a constant of the closure, so that the family's field folds into the unrolled RK4 and
    the run-time branch is pruned before typing. One function per family, not one body inlined into
    each family's function: numba's splicing of the inlined body cost about 10 s of each family's
    first compile, half of it. Each family's function has a name of its own (``_core_<name>``), so that
    it has its own file in numba's disk cache: processes that compile different families at once do
    not overwrite one another's index. ``key`` (the fingerprint of the family's laws, or of the whole
    table for ``-1``) is a closure variable too, which numba hashes into the cache entry's key.
    """
    fixed = klit >= 0
    RK4 = bool(rk4)

    def core(walls, free, grid, robots, groups, dt, max_bounces, state, act, out, scr, dv, dst):
        """One step of every robot (see the module docstring)."""
        key  # a closure variable: numba's cache entry is keyed by it
        pw, pg, rb, gr = walls, grid, robots, groups
        pos, theta, sigma, phi, x_in, covered, visits, footprint, anchor, bounces, path_length, counts, maps, hits = state
        use_maps = maps.shape[2] > 0
        end, sigma_out, phi_out, theta_out, x_out = out.pos, out.sigma, out.phi, out.theta, out.x
        flags_out = scr.flags
        E, N = pos.shape[0], pos.shape[1]
        gtab, gpar, gh, A, b = gr.table, gr.params, gr.h, gr.A, gr.b
        G = gtab.shape[0]
        use_scale, use_turn, use_delta = act.flags[0], act.flags[1], act.flags[2]
        flags_out[0], flags_out[1] = 0, 0
        k, trace, scratch, step, pre, psin, box = scr.stages, scr.trace, scr.slots, scr.step, scr.pre, scr.psin, scr.box
        label = pw.label
        drv = dv.on[0] != 0
        # the steps first: a non-finite one changes nothing
        for e in range(E):
            for n in range(N):
                px, py = pos[e, n, 0], pos[e, n, 1]
                if use_delta:
                    dx, dy = act.delta[e, n, 0], act.delta[e, n, 1]
                    pre[e, n] = phi[e, n]
                    if drv:
                        ln = math.hypot(dx, dy)
                        ref = math.atan2(dy, dx) if ln > 0.0 else dst.psi[e, n]
                        if dv.limited[n]:
                            ps, om, vv, atl = follow(ref, dst.psi[e, n], ln / dt, dt, dv.turn[n], dv.speed[n],
                                                     dv.half_base[n], dv.wheel[n])
                            dst.omega[e, n], dst.v[e, n] = om, vv
                            if atl:
                                dst.limited_steps[e, n] += 1
                            dx, dy = math.cos(ps) * vv * dt, math.sin(ps) * vv * dt
                            ref = ps
                        psin[e, n] = ref
                else:
                    ph = phi[e, n]
                    th = theta[e, n]
                    if use_turn:
                        ph = ph + act.turn[e, n] * dt
                        g = rb.group[n]
                        kg = klit if fixed else gtab[g, 0]
                        raw = _raw(kg, gpar[g], gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], x_in[e, n, 0], x_in[e, n, 1],
                                   x_in[e, n, 2], x_in[e, n, 3])
                        th = embed(sigma[e, n], rb.gain[n], raw, ph)
                    pre[e, n] = ph
                    sp = rb.speed[n] * act.scale[e, n] if use_scale else rb.speed[n]
                    if drv:
                        if dv.limited[n]:  # the robot's own heading follows the chaotic one (team.drive)
                            th, om, sp, atl = follow(th, dst.psi[e, n], sp, dt, dv.turn[n], dv.speed[n], dv.half_base[n],
                                                     dv.wheel[n])
                            dst.omega[e, n], dst.v[e, n] = om, sp
                            if atl:
                                dst.limited_steps[e, n] += 1
                        psin[e, n] = th
                    tx = px + math.cos(th) * sp * dt
                    ty = py + math.sin(th) * sp * dt
                    dx, dy = tx - px, ty - py
                if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(dx) and math.isfinite(dy)):
                    flags_out[0] = 1
                    return
                step[e, n, 0], step[e, n, 1] = dx, dy
        n_bounced = 0
        n_walls = pw.walls.shape[0]
        flags_out[2] = 0
        for g in range(G):
            flags_out[3 + g] = 1
        for e in range(E):
            for n in range(N):
                sx, sy, rx, ry = pos[e, n, 0], pos[e, n, 1], step[e, n, 0], step[e, n, 1]
                if n_walls == 0 or in_box(box, e, n, sx, sy, sx + rx, sy + ry):
                    ex, ey, trav, par, off, nb = sx + rx, sy + ry, free_length(rx, ry), 1.0, 0.0, 0
                elif clear_step(pw.wi, pw.wf, pw.clear, sx, sy, sx + rx, sy + ry):
                    ex, ey, trav, par, off, nb = sx + rx, sy + ry, free_length(rx, ry), 1.0, 0.0, 0
                    take_box(pw.wi, pw.wf, pw.boxes, box, e, n, ex, ey)
                else:
                    ex, ey, trav, par, off, nb = bounce_walls(pw.walls, pw.wi, pw.wf, pw.cell_start, pw.cell_walls,
                                                              sx, sy, rx, ry, max_bounces, trace)
                    take_box(pw.wi, pw.wf, pw.boxes, box, e, n, ex, ey)
                    for i in range(nb):
                        hits[e, label[int(trace[5 + i])]] += 1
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
                if drv:
                    dst.psi[e, n] = par * psin[e, n] + off
                sigma_out[e, n] = sigma[e, n] * parity
                phi_out[e, n] = parity * pre[e, n] + offset
                scr.pending[e, n] = 0
                if nb > 0 and inside_at(free.edges, free.params, ex, ey) != 1:
                    scr.pending[e, n] = 1  # outside or undecided: the caller applies the safety rule
                    n_bounced += 1
                else:
                    path_length[e, n] += trav
                    if not unchanged(anchor, e, n, ex, ey):
                        refresh(ex, ey, rb.r2[n], pg, footprint, anchor, e, n, scratch, covered, visits, counts, maps,
                                use_maps)
        for e in range(E):
            for g in range(G):
                p = gpar[g]
                lo, hi = gtab[g, 6], gtab[g, 7]
                kg = klit if fixed else gtab[g, 0]
                ok = _advance(kg, p, gh[g], A, b, RK4, gtab[g, 2], gtab[g, 3], gtab[g, 4], gtab[g, 5], gtab[g, 1], x_in,
                              x_out, e, lo, hi, sigma_out, phi_out, rb.gain, theta_out, k, scr.lanes)
                if not ok:
                    flags_out[3 + g] = 0
                    flags_out[2] += 1
        flags_out[1] = n_bounced

    core.__name__ = core.__qualname__ = f"_core_{name or (klit if fixed else 'mixed')}"
    return njit(cache=True, error_model="numpy", _nrt=False)(core)


def _make_step(name: str, key: str):
    """The step kernel of family ``name``: its body ``_core_<name>`` (:func:`_make_core`), called with the
    arrays taken out of the pack (a struct needs the reference counting the body goes without).

    The body is a global of this module, looked up by its own name: the function is this one's code
    with the global it calls renamed. A closure holding the body would not do: numba keys a closure's
    disk cache by its contents, and a compiled function pickles differently in every process (the
    cache would never hit)."""

    def step(pk, dt, max_bounces, state, act, out, dst):
        key  # a closure variable: numba's cache entry is keyed by it
        _CORE(pk.walls, pk.free, pk.grid, pk.robots, pk.groups, dt, max_bounces, state, act, out, pk.scratch,
              pk.drive, dst)

    names = tuple(f"_core_{name}" if n == "_CORE" else n for n in step.__code__.co_names)
    step = types.FunctionType(step.__code__.replace(co_names=names), globals(), f"_step_{name}", None,
                              step.__closure__)
    step.__qualname__ = f"_step_{name}"
    return njit(cache=True, error_model="numpy", nogil=True)(step)


def _generate(klit: int, name: str, key: str) -> None:
    """The bodies and the steps of one family, kept under their names in this module (``_core_<name>``,
    ``_step_<name>`` for RK4, ``_core_<name>_tableau``, ``_step_<name>_tableau`` for the other tableaux: a
    kernel pickles by its import path, :class:`swarmsearch.compiled.BoundKernel`)."""
    for rk4, label, table in ((True, name, KERNELS), (False, f"{name}_tableau", TABLEAU_KERNELS)):
        globals()[f"_core_{label}"] = _make_core(klit, label, key, rk4)
        table[klit] = globals()[f"_step_{label}"] = _make_step(label, key)


def kernel_for(kind: int, rk4: int):
    """The step kernel of oscillator family ``kind`` (``-1``: a mix) and a tableau (``rk4``: 1 for the
    classical RK4, :attr:`swarmsearch.sim.model.GroupTable.rk4`)."""
    return (KERNELS if rk4 else TABLEAU_KERNELS)[kind]


#: The step kernel compiled for each oscillator family (``-1``: any mix, read per group), called as
#: ``KERNELS[model.kind](pack, dt, max_bounces, state, actions, out, drive_state)``, ``pack`` the
#: :class:`~swarmsearch.sim.pack.StepPack` of the model's walls, free space, grid, robot and group
#: tables, drive limits and the scratch arrays. Generated from the family table.
KERNELS: dict = {}
#: The same for the other explicit tableaux (euler, heun, ...: ``GroupTable.rk4 == 0``), :func:`kernel_for`.
TABLEAU_KERNELS: dict = {}
_generate(-1, "mixed", table_key())
for _fam in FAMILIES:
    _generate(_fam.code, _fam.name, law_key(_fam))
del _fam


@njit(cache=True, error_model="numpy")
def cover_bounced(env, robot, grid, r2, end, travelled, state):
    """Path length and coverage of the robots ``(env[i], robot[i])`` that bounced (after the safety
    rule has checked their end points, which needs the arena's inside test)."""
    _, _, _, _, _, covered, visits, footprint, anchor, _, path_length, counts, maps, _ = state
    use_maps = maps.shape[2] > 0
    scratch = np.empty(footprint.shape[2], dtype=np.int64)
    for i in range(env.shape[0]):
        e, n = env[i], robot[i]
        path_length[e, n] += travelled[e, n]
        cover_robot(end[e, n, 0], end[e, n, 1], r2[n], grid, footprint, anchor, e, n, scratch, covered, visits,
                    counts, maps, use_maps)
