"""Compiled hyperchaos: n-double-scroll cells coupled diffusively over a graph, for many envs at once.

A network of ``L`` cells (cell ``j`` on robot ``j``) has the field of each cell
(:func:`swarmsearch.dynamics.fields.nscroll`) plus, on component ``comp`` (0: x, 1: y), the coupling
``D * sum_{l in N(j)} w_jl (x_l - x_j)`` over an undirected edge list with per-env weights
(1 = edge live, 0 = not). The coupling is summed as :func:`~swarmsearch.dynamics.oscillators.diffusive_coupling`
does: for cell ``j``, the fluxes ``w (x_b - x_a)`` of the edges ``(a, b)`` with ``a = j`` in edge
order, minus those with ``b = j``, times ``D``, added to the cell's own derivative.

A fixed graph is the edge list with unit weights (``weights`` of shape ``(1, M)``); the live
communication graph is the complete edge list with the weights of the pairs in range.

Two coupling laws (``law``): 0, diffusive (attractive), the flux of edge ``(a, b)`` is
``w (x_b - x_a)``; 1, repulsive (desynchronising), the flux is ``-w d exp(-d^2 / (2 l^2))`` with
``d = x_b - x_a`` and ``scale = 1 / (2 l^2)``: near synchrony it is the diffusive flux with the sign
of D reversed, and it vanishes for differences far beyond the width ``l``, so every cell's coupling
term stays below ``D l exp(-1/2)`` per edge.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .fields import nscroll
from .rk import combine
from .jacobians import nscroll as nscroll_jacobian

__all__ = ["LAW_CODES", "coupling_rows", "network_field", "network_rk_step", "network_tangent", "network_jacobian_rows",
           "tangent_args"]

#: ``[coupling] law`` values and their kernel codes.
LAW_CODES = {"diffusive": 0, "repulsive": 1}


@njit(cache=True, error_model="numpy", inline="always")
def _flux_sums(edges, weights, wr, law, scale, y, pos, neg):
    """Per cell, the fluxes of the edges leaving it (``pos``) and entering it (``neg``): ``w (x_b - x_a)``
    (``law`` 0) or ``-w d exp(-scale d^2)``, ``d = x_b - x_a`` (``law`` 1)."""
    for j in range(y.shape[0]):
        pos[j] = 0.0
        neg[j] = 0.0
    for m in range(edges.shape[0]):
        a, b = edges[m, 0], edges[m, 1]
        if law == 0:
            flux = weights[wr, m] * (y[b, 0] - y[a, 0])
        else:
            d = y[b, 0] - y[a, 0]
            flux = -weights[wr, m] * d * np.exp(-scale * d * d)
        pos[a] += flux
        neg[b] += flux


@njit(cache=True, error_model="numpy")
def coupling_rows(edges, weights, law, scale, x, out):
    """The unscaled coupling ``sum_{l in N(j)} w_jl (x_l - x_j)`` (``law`` 0) or
    ``sum_{l in N(j)} w_jl (x_j - x_l) exp(-scale (x_j - x_l)^2)`` (``law`` 1) of every cell, one
    network per row.

    Args:
        edges: ``(M, 2)`` int64 undirected edges.
        weights: ``(R, M)`` or ``(1, M)`` edge weights.
        law: 0 diffusive, 1 repulsive (:data:`LAW_CODES`); scale: ``1 / (2 l^2)`` (law 1 only).
        x: ``(R, L, q)`` cell states (only ``[..., 0]`` is read).
        out: ``(R, L)``, written.
    """
    L = x.shape[1]
    pos, neg = np.empty(L), np.empty(L)
    one = weights.shape[0] == 1
    for r in range(x.shape[0]):
        _flux_sums(edges, weights, 0 if one else r, law, scale, x[r], pos, neg)
        for j in range(L):
            out[r, j] = pos[j] - neg[j]


@njit(cache=True, error_model="numpy", inline="always")
def _cells_field(p, strength, comp, law, scale, edges, weights, wr, y, f, pos, neg):
    """The network field at the cell states ``y`` ``(L, 3)`` into ``f`` ``(L, 3)``, weight row ``wr``."""
    L = y.shape[0]
    for j in range(L):
        f[j, 0], f[j, 1], f[j, 2], _ = nscroll(p, y[j, 0], y[j, 1], y[j, 2], 0.0)
    _flux_sums(edges, weights, wr, law, scale, y, pos, neg)
    for j in range(L):
        f[j, comp] = f[j, comp] + (pos[j] - neg[j]) * strength


@njit(cache=True, error_model="numpy")
def network_field(p, strength, comp, law, scale, edges, weights, x, out):
    """The field of coupled networks, one per row.

    Args:
        p: the n-double-scroll parameter row of every cell (see :data:`~swarmsearch.dynamics.kinds.ROWS`).
        strength: D.
        comp: 0 (coupling added to x') or 1 (to y').
        law: 0 diffusive, 1 repulsive (:data:`LAW_CODES`); scale: ``1 / (2 l^2)`` (law 1 only).
        edges: ``(M, 2)`` int64 undirected edges, each listed once.
        weights: ``(E, M)`` or ``(1, M)`` (one row for every network) edge weights.
        x: ``(E, L, 3)`` cell states.
        out: ``(E, L, 3)``, written.
    """
    L = x.shape[1]
    pos, neg = np.empty(L), np.empty(L)
    one = weights.shape[0] == 1
    for e in range(x.shape[0]):
        _cells_field(p, strength, comp, law, scale, edges, weights, 0 if one else e, x[e], out[e], pos, neg)


@njit(cache=True, error_model="numpy")
def network_rk_step(p, strength, comp, law, scale, edges, weights, h, A, b, x, out):
    """One explicit Runge-Kutta step of every env's coupled network.

    The stages follow :func:`swarmsearch.dynamics.integrate.step` applied to the whole ``(E, L, 3)``
    array (nonzero tableau entries only, summed left to right).

    Args:
        p, strength, comp, law, scale, edges, weights: see :func:`network_field`.
        h: step size.
        A: ``(s, s)`` stage matrix; b: ``(s,)`` weights.
        x: ``(E, L, 3)`` C-contiguous states at the start of the step.
        out: ``(E, L, 3)`` C-contiguous, the new states, written (may not be ``x``).
    """
    E, L = x.shape[0], x.shape[1]
    s, m = b.shape[0], 3 * L
    k = np.empty((s, m))  # each stage's field, the cells' states flat
    y = np.empty(m)
    pos, neg = np.empty(L), np.empty(L)
    one = weights.shape[0] == 1
    for e in range(E):
        wr = 0 if one else e
        xe = x[e].reshape(m)
        for i in range(s):
            at = y if combine(A[i], i, h, xe, k, y, y) else xe
            _cells_field(p, strength, comp, law, scale, edges, weights, wr, at.reshape(L, 3), k[i].reshape(L, 3), pos,
                         neg)
        combine(b, s, h, xe, k, y, out[e].reshape(m))


@njit(cache=True, error_model="numpy")
def network_tangent(args, y, V, f, JV):
    """The field of one network and its action on tangent vectors: ``f = f(y)``, ``JV = J(y) V``.

    ``J`` is block-diagonal in the cells (each the n-double scroll's Jacobian) plus, on row
    ``comp`` of each cell, the derivative of the coupling with respect to the x-components:
    ``D w`` per edge (law 0), ``-D w (1 - 2 scale d^2) exp(-scale d^2)`` (law 1).

    Args:
        args: ``(p, strength, comp, law, scale, edges, weights, J, pos, neg)``: see
            :func:`network_field` (``weights`` ``(1, M)``), a ``(4, 4)`` and two ``(L,)`` scratches.
        y: ``(3 L,)`` cell-major state.
        V: ``(3 L, k)`` tangent vectors (``k`` may be 0).
        f: ``(3 L,)``, written.
        JV: ``(3 L, k)``, written.
    """
    p, strength, comp, law, scale, edges, weights, J, pos, neg = args
    L = y.shape[0] // 3
    _cells_field(p, strength, comp, law, scale, edges, weights, 0, y.reshape((L, 3)), f.reshape((L, 3)), pos, neg)
    k = V.shape[1]
    for j in range(L):
        nscroll_jacobian(p, y[3 * j], y[3 * j + 1], y[3 * j + 2], 0.0, J)
        for i in range(3):
            for c in range(k):
                JV[3 * j + i, c] = J[i, 0] * V[3 * j, c] + J[i, 1] * V[3 * j + 1, c] + J[i, 2] * V[3 * j + 2, c]
    for c in range(k):
        for j in range(L):
            pos[j] = 0.0
            neg[j] = 0.0
        for m in range(edges.shape[0]):
            a, b = edges[m, 0], edges[m, 1]
            dd = V[3 * b, c] - V[3 * a, c]
            if law == 0:
                dflux = weights[0, m] * dd
            else:
                d = y[3 * b] - y[3 * a]
                dflux = -weights[0, m] * (1.0 - 2.0 * scale * d * d) * np.exp(-scale * d * d) * dd
            pos[a] += dflux
            neg[b] += dflux
        for j in range(L):
            JV[3 * j + comp, c] += (pos[j] - neg[j]) * strength


@njit(cache=True, error_model="numpy")
def network_jacobian_rows(args, x, out):
    """The dense Jacobian of one network at every row of ``x`` ``(R, 3 L)`` into ``out`` ``(R, 3 L, 3 L)``
    (:func:`network_tangent` applied to the identity)."""
    n = x.shape[1]
    eye = np.zeros((n, n))
    for i in range(n):
        eye[i, i] = 1.0
    f = np.empty(n)
    for r in range(x.shape[0]):
        network_tangent(args, x[r], eye, f, out[r])


def tangent_args(net, cells: int) -> tuple:
    """The ``args`` of :func:`network_tangent` for a network's compiled form (scratch arrays included).

    Args:
        net: a :class:`~swarmsearch.dynamics.oscillators.Network` with ``(1, M)`` weights.
        cells: number of cells L.
    """
    return (net.params, float(net.strength), int(net.comp), int(net.law), float(net.scale), net.edges, net.weights,
            np.zeros((4, 4)), np.empty(cells), np.empty(cells))
