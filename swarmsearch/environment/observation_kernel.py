"""The compiled fields of the observations: position, heading and the local coverage patch."""

from __future__ import annotations

import math

from numba import njit

__all__ = ["observation_kernel"]


@njit(cache=True, error_model="numpy")
def observation_kernel(pos, theta, lo, span, clip, gf, padded, pnx, pad, clip_lo, clip_hi, stencil, covered, out,
                       p0, q0, x, widths, scale, o0, counts, others, nb, searching, s0):
    """Position, heading and coverage-patch fields of the observations (see :mod:`swarmsearch.environment.observation`).

    Args:
        pos: ``(E, N, 2)``; theta: ``(E, N)``; lo, span: ``(2,)`` the window; clip: clip positions to [-1, 1].
        gf: coverage grid origin (2) and cell size; padded, pnx, pad: the observation's padded lookup;
            clip_lo, clip_hi: ``(2,)`` cell clip; stencil: ``(P²,)`` flat offsets; covered: ``(E, C)``.
        out: ``(E, N, D)`` float32, written at ``p0`` (position, heading) and ``q0`` (patch).
        x: ``(E, N, 4)`` the oscillator states the step keeps; widths: ``(N,)`` int, how many of a
            robot's components go to the oscillator field at ``o0`` as ``tanh(x / scale)`` (0: the
            caller fills them); counts: ``(E, N)`` int, robots in radio range of each robot, written at
            ``nb`` divided by the number of other robots ``others`` (0: the field stays 0); searching:
            ``(E, N)`` bool, written at ``s0`` as 1.0 / 0.0.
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
            for c in range(widths[n]):
                out[e, n, o0 + c] = math.tanh(x[e, n, c] / scale)
            if others > 0.0:
                out[e, n, nb] = counts[e, n] / others
            out[e, n, s0] = 1.0 if searching[e, n] else 0.0
