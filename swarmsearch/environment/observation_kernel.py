"""The compiled fields of the observations, and their static arguments in one compiled struct.

The kernel writes every field but the nearest target's: position, heading, the oscillator entries,
the search flag, the coverage patch and the neighbour count. Its static arguments (the window, the
padded patch lookup, the layout) are an :class:`ObsPack`, one argument unboxed per call instead of a
dozen arrays and scalars.

The oscillator entries are ``tanh(x / scale)`` as numpy computes it, rounded to float32. numpy's
``tanh`` (vectorised, SVML-derived) and libm's (the kernel's ``math.tanh``) differ by a few float64
ulps (at most 3 in the 6e6 values the tests check), so they almost always round to the same float32.
For a small team the kernel takes libm's value where every float64 within 64 ulps of it rounds to the
same float32 — then numpy's does too — and reports the rare value where this does not hold, which the
caller then takes from numpy; for larger batches numpy's vectorised ``tanh`` (into ``pack.tanh``) is
the cheaper one and the kernel copies it. Either way the observations are numpy's values, bit for bit.

A large batch is written in env chunks on several threads (:func:`observe`, :mod:`swarmsearch.sim.threads`;
the kernel releases the interpreter lock): each env's rows depend on that env's arrays only, so the
observations are the same bits for any count of threads.
"""

from __future__ import annotations

import math
import weakref

import numpy as np
from numba import njit, types
from numba.core.extending import overload
from numba.experimental import structref

from ..sim import threads
from ..world.cells import grid_coord

__all__ = ["ObsPack", "obs_pack", "observation_kernel", "observe", "rounds_alike"]


@structref.register
class ObsPackType(types.StructRef):
    """The numba type of an :class:`ObsPack` (fields typed by what they hold)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class ObsPack(structref.StructRefProxy):
    """The observation kernel's static arguments, for compiled code only (it does not pickle: the
    :class:`~swarmsearch.environment.observation.ObservationBuilder` of a copy makes its own).

    Fields (see :func:`obs_pack`): ``lo``, ``span`` ``(2,)`` the window; ``gf`` ``(3,)`` the grid origin
    and cell size; ``padded`` the padded cell lookup, ``stencil`` ``(P²,)`` flat offsets into it,
    ``clip_lo``, ``clip_hi`` ``(2,)`` the cell clip; ``widths`` ``(N,)`` oscillator components the
    kernel writes; ``tanh`` ``(E, N, W)`` the ``tanh(x / scale)`` values the caller fills (numpy's);
    ``ints`` ``(9,)`` clip flag, padded row length, pad, the field offsets (position, patch,
    oscillator, neighbours, search), and 1 where the kernel computes the oscillator entries itself
    (libm's ``tanh`` with the rounding check, see the module docstring) instead of copying ``tanh``;
    ``others`` the number of other robots (0: no neighbour field); ``scale`` the divisor inside ``tanh``.
    """

    def __reduce__(self):
        raise TypeError("an ObsPack is not copied; the builder of a copy makes its own")


structref.define_boxing(ObsPackType, ObsPack)


def _new_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others, scale):  # typed by its overload
    raise NotImplementedError


@overload(_new_pack)
def _new_pack_typed(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others, scale):
    pack_type = ObsPackType([("lo", lo), ("span", span), ("gf", gf), ("padded", padded), ("stencil", stencil),
                             ("clip_lo", clip_lo), ("clip_hi", clip_hi), ("widths", widths), ("tanh", tanh),
                             ("ints", ints), ("others", others), ("scale", scale)])

    def impl(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others, scale):
        pack = structref.new(pack_type)
        pack.lo, pack.span, pack.gf, pack.padded, pack.stencil = lo, span, gf, padded, stencil
        pack.clip_lo, pack.clip_hi, pack.widths, pack.tanh = clip_lo, clip_hi, widths, tanh
        pack.ints, pack.others, pack.scale = ints, others, scale
        return pack

    return impl


@njit(cache=True)
def obs_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others, scale):
    """The :class:`ObsPack` of these arrays (shared, not copied: what the caller writes to ``tanh`` the
    kernel reads). ``ints`` is int64 ``(9,)``: clip, pnx, pad, p0, q0, o0, nb, s0 (see the kernel),
    then the kernel-tanh flag; ``others`` and ``scale`` floats."""
    return _new_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others, scale)


@njit(cache=True, error_model="numpy", inline="always")
def rounds_alike(v):
    """Whether every float64 within 64 ulps of ``v`` rounds to the same float32 as ``v`` (False for a
    value that is not finite). An ulp of ``v`` is at most ``|v| 2**-52``, so ``|v| 2**-46`` spans 64 of
    them; rounding is monotone, so the two ends of the interval decide."""
    d = abs(v) * 2.0**-46 + 1e-300
    return np.float32(v - d) == np.float32(v + d)


@njit(cache=True, error_model="numpy", nogil=True)
def observation_kernel(pack, pos, theta, covered, counts, searching, x, out):
    """Position, heading, oscillator, search, coverage-patch and neighbour fields of the observations
    (see :mod:`swarmsearch.environment.observation`); every other entry is set to 0.

    Args:
        pack: the :class:`ObsPack` of the builder.
        pos: ``(E, N, 2)``; theta: ``(E, N)``; covered: ``(E, C)`` bool, the team's coverage.
        counts: ``(E, N)`` int, robots in radio range of each robot, written divided by
            ``pack.others`` (0: the field is 0).
        searching: ``(E, N)`` bool, written as 1.0 / 0.0.
        x: ``(E, N, 4)`` the oscillator states the step keeps (read with the kernel-tanh flag).
        out: ``(E, N, D)`` float32; the oscillator field gets ``tanh(x[e, n, c] / pack.scale)`` for the
            first ``pack.widths[n]`` components: copied from ``pack.tanh``, or with the kernel-tanh flag
            computed here (module docstring).

    Returns:
        False where, with the kernel-tanh flag, some oscillator entry is not certain to be numpy's
        value (every field is written all the same; the caller then writes that field from numpy's
        ``tanh``); True otherwise.
    """
    lo, span, gf, padded, stencil = pack.lo, pack.span, pack.gf, pack.padded, pack.stencil
    clip_lo, clip_hi, widths, tanh, ints, others = pack.clip_lo, pack.clip_hi, pack.widths, pack.tanh, pack.ints, \
        pack.others
    clip, pnx, pad, p0, q0, o0, nb, s0 = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5], ints[6], ints[7]
    own_tanh, scale = ints[8], pack.scale
    certain = True
    E, N = pos.shape[0], pos.shape[1]
    S = stencil.shape[0]
    D = out.shape[2]
    for e in range(E):
        for n in range(N):
            for c in range(D):
                out[e, n, c] = 0.0
            px, py = pos[e, n, 0], pos[e, n, 1]
            ux = 2.0 * (px - lo[0]) / span[0] - 1.0
            uy = 2.0 * (py - lo[1]) / span[1] - 1.0
            if clip:
                ux, uy = min(max(ux, -1.0), 1.0), min(max(uy, -1.0), 1.0)
            out[e, n, p0], out[e, n, p0 + 1] = ux, uy
            out[e, n, p0 + 2], out[e, n, p0 + 3] = math.cos(theta[e, n]), math.sin(theta[e, n])
            bx = min(max(math.floor(grid_coord(px, gf[0], gf[2])), clip_lo[0]), clip_hi[0])
            by = min(max(math.floor(grid_coord(py, gf[1], gf[2])), clip_lo[1]), clip_hi[1])
            origin = (by + pad) * pnx + bx + pad
            for a in range(S):
                c = padded[origin + stencil[a]]
                out[e, n, q0 + a] = 1.0 if c < 0 or covered[e, c] else 0.0
            if own_tanh:
                for c in range(widths[n]):
                    v = math.tanh(x[e, n, c] / scale)
                    certain &= rounds_alike(v)
                    out[e, n, o0 + c] = v
            else:
                for c in range(widths[n]):
                    out[e, n, o0 + c] = tanh[e, n, c]
            if others > 0.0:
                out[e, n, nb] = counts[e, n] / others
            out[e, n, s0] = 1.0 if searching[e, n] else 0.0
    return certain


#: The argument of :func:`obs_pack` that has the env axis first (``tanh``, ``(E, N, W)``).
_PER_ENV = 8

_chunk_packs: "weakref.WeakKeyDictionary[ObsPack, tuple]" = weakref.WeakKeyDictionary()


def observe(call, pack: ObsPack, pack_args: tuple, pos, theta, covered, counts, searching, x, out) -> bool:
    """:func:`observation_kernel` (``call``: it, or its bound entry point) over the envs in chunks, one a
    thread (:func:`swarmsearch.sim.threads.bounds`; a small batch in one call on this thread).

    Args:
        call: the kernel to call.
        pack: the :class:`ObsPack` of ``pack_args`` (used as it is for a single call).
        pack_args: the arguments :func:`obs_pack` made ``pack`` of (each chunk's pack holds its rows of
            ``tanh``).
        pos, theta, covered, counts, searching, x, out: as for :func:`observation_kernel`, ``(E, ...)``.

    Returns:
        The kernel's flag over every env: False where some chunk's oscillator entry is not certain.
    """
    E, N = pos.shape[0], pos.shape[1]
    bounds = threads.bounds(E, N) if E * N >= 2 * threads.MIN_ROBOTS else None
    if bounds is None or len(bounds) < 2:
        return call(pack, pos, theta, covered, counts, searching, x, out)
    got = _chunk_packs.get(pack)
    if got is None or got[0] != bounds:
        tanh = pack_args[_PER_ENV]
        packs = [obs_pack(*pack_args[:_PER_ENV], tanh[lo:hi], *pack_args[_PER_ENV + 1:]) for lo, hi in bounds]
        got = _chunk_packs[pack] = (bounds, packs)
    calls = [(p, pos[lo:hi], theta[lo:hi], covered[lo:hi], counts[lo:hi], searching[lo:hi], x[lo:hi], out[lo:hi])
             for p, (lo, hi) in zip(got[1], bounds)]
    if hasattr(call, "__func__"):  # a kernel not bound yet (its first call compiles or loads it): in turn, here
        return all([call(*c) for c in calls])
    return all(threads.run(call, calls))
