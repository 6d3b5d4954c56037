"""The compiled fields of the observations, and their static arguments in one compiled struct.

The kernel writes every field but the nearest target's: position, heading, the oscillator entries
(``tanh`` values computed before the call, see :class:`ObsPack`), the search flag, the coverage patch
and the neighbour count. Its static arguments (the window, the padded patch lookup, the layout) are an
:class:`ObsPack`, one argument unboxed per call instead of a dozen arrays and scalars.
"""

from __future__ import annotations

import math

from numba import njit, types
from numba.core.extending import overload
from numba.experimental import structref

__all__ = ["ObsPack", "obs_pack", "observation_kernel"]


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
    kernel takes from ``tanh``; ``tanh`` ``(E, N, W)`` the ``tanh(x / scale)`` values the caller fills;
    ``ints`` ``(9,)`` clip flag, padded row length, pad, and the field offsets (position, patch,
    oscillator, neighbours, search); ``others`` the number of other robots (0: no neighbour field).
    """

    def __reduce__(self):
        raise TypeError("an ObsPack is not copied; the builder of a copy makes its own")


structref.define_boxing(ObsPackType, ObsPack)


def _new_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others):  # typed by its overload
    raise NotImplementedError


@overload(_new_pack)
def _new_pack_typed(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others):
    pack_type = ObsPackType([("lo", lo), ("span", span), ("gf", gf), ("padded", padded), ("stencil", stencil),
                             ("clip_lo", clip_lo), ("clip_hi", clip_hi), ("widths", widths), ("tanh", tanh),
                             ("ints", ints), ("others", others)])

    def impl(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others):
        pack = structref.new(pack_type)
        pack.lo, pack.span, pack.gf, pack.padded, pack.stencil = lo, span, gf, padded, stencil
        pack.clip_lo, pack.clip_hi, pack.widths, pack.tanh = clip_lo, clip_hi, widths, tanh
        pack.ints, pack.others = ints, others
        return pack

    return impl


@njit(cache=True)
def obs_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others):
    """The :class:`ObsPack` of these arrays (shared, not copied: what the caller writes to ``tanh`` the
    kernel reads). ``ints`` is int64 ``(9,)``: clip, pnx, pad, p0, q0, o0, nb, s0 (see the kernel),
    then 0; ``others`` a float."""
    return _new_pack(lo, span, gf, padded, stencil, clip_lo, clip_hi, widths, tanh, ints, others)


@njit(cache=True, error_model="numpy")
def observation_kernel(pack, pos, theta, covered, counts, searching, out):
    """Position, heading, oscillator, search, coverage-patch and neighbour fields of the observations
    (see :mod:`swarmsearch.environment.observation`); every other entry is set to 0.

    Args:
        pack: the :class:`ObsPack` of the builder.
        pos: ``(E, N, 2)``; theta: ``(E, N)``; covered: ``(E, C)`` bool, the team's coverage.
        counts: ``(E, N)`` int, robots in radio range of each robot, written divided by
            ``pack.others`` (0: the field is 0).
        searching: ``(E, N)`` bool, written as 1.0 / 0.0.
        out: ``(E, N, D)`` float32; the oscillator field gets ``pack.tanh[e, n, c]`` for the first
            ``pack.widths[n]`` components.
    """
    lo, span, gf, padded, stencil = pack.lo, pack.span, pack.gf, pack.padded, pack.stencil
    clip_lo, clip_hi, widths, tanh, ints, others = pack.clip_lo, pack.clip_hi, pack.widths, pack.tanh, pack.ints, \
        pack.others
    clip, pnx, pad, p0, q0, o0, nb, s0 = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5], ints[6], ints[7]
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
            bx = min(max(math.floor((px - gf[0]) / gf[2]), clip_lo[0]), clip_hi[0])
            by = min(max(math.floor((py - gf[1]) / gf[2]), clip_lo[1]), clip_hi[1])
            origin = (by + pad) * pnx + bx + pad
            for a in range(S):
                c = padded[origin + stencil[a]]
                out[e, n, q0 + a] = 1.0 if c < 0 or covered[e, c] else 0.0
            for c in range(widths[n]):
                out[e, n, o0 + c] = tanh[e, n, c]
            if others > 0.0:
                out[e, n, nb] = counts[e, n] / others
            out[e, n, s0] = 1.0 if searching[e, n] else 0.0
