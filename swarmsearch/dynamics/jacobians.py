"""The analytic Jacobians of the compiled vector fields, and the tangent map of one family.

Each family of :mod:`swarmsearch.dynamics.fields` has its Jacobian ``J[i, j] = d f_i / d x_j`` here,
under the same name (``jacobians.lorenz(p, y0, y1, y2, y3, J)``), written into the top-left ``d x d``
block of a ``(4, 4)`` array (``d`` the family's dimension; the rest is never written). :func:`family_tangent` evaluates the field and ``J V`` for tangent vectors
``V``, the right-hand side of the variational equation integrated by
:mod:`swarmsearch.dynamics.benettin`; :func:`jacobian_rows` is the numpy ``jacobian`` of every
built-in system.

Nothing here is compiled at import; each function compiles on its first call and is cached on disk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fields import field_any, load4, load_row4, over_rows, scroll_segment, store4
from .kinds import ARNOLD, HAMILTON, LORENZ, NSCROLL, ROSSLER, VANDERPOL

__all__ = ["lorenz", "arnold", "rossler", "nscroll", "henon_heiles", "vanderpol", "jacobian_any", "family_tangent", "jacobian_rows", "evaluate_jacobian"]


@njit(cache=True, error_model="numpy", inline="always")
def lorenz(p, y0, y1, y2, y3, J):
    J[0, 0], J[0, 1], J[0, 2] = -p[0], p[0], 0.0
    J[1, 0], J[1, 1], J[1, 2] = p[1] - y2, -1.0, -y0
    J[2, 0], J[2, 1], J[2, 2] = y1, y0, -p[2]


@njit(cache=True, error_model="numpy", inline="always")
def arnold(p, y0, y1, y2, y3, J):
    J[0, 0], J[0, 1], J[0, 2] = 0.0, -p[2] * math.sin(y1), p[0] * math.cos(y2)
    J[1, 0], J[1, 1], J[1, 2] = p[1] * math.cos(y0), 0.0, -p[0] * math.sin(y2)
    J[2, 0], J[2, 1], J[2, 2] = -p[1] * math.sin(y0), p[2] * math.cos(y1), 0.0


@njit(cache=True, error_model="numpy", inline="always")
def rossler(p, y0, y1, y2, y3, J):
    J[0, 0], J[0, 1], J[0, 2] = 0.0, -1.0, -1.0
    J[1, 0], J[1, 1], J[1, 2] = 1.0, p[0], 0.0
    J[2, 0], J[2, 1], J[2, 2] = y2, 0.0, y0 - p[2]


@njit(cache=True, error_model="numpy", inline="always")
def nscroll(p, y0, y1, y2, y3, J):
    """The n-double scroll's; ``h'`` is the slope of the segment of ``|x|``, the outer one at a breakpoint."""
    J[0, 0], J[0, 1], J[0, 2] = -p[0] * p[3 + scroll_segment(p, abs(y0))], p[0], 0.0
    J[1, 0], J[1, 1], J[1, 2] = 1.0, -1.0, 1.0
    J[2, 0], J[2, 1], J[2, 2] = 0.0, -p[1], 0.0


@njit(cache=True, error_model="numpy", inline="always")
def henon_heiles(p, y0, y1, y2, y3, J):
    J[0, 0], J[0, 1], J[0, 2], J[0, 3] = 0.0, 0.0, 1.0, 0.0
    J[1, 0], J[1, 1], J[1, 2], J[1, 3] = 0.0, 0.0, 0.0, 1.0
    J[2, 0], J[2, 1], J[2, 2], J[2, 3] = -1.0 - 2.0 * p[0] * y1, -2.0 * p[0] * y0, 0.0, 0.0
    J[3, 0], J[3, 1], J[3, 2], J[3, 3] = -2.0 * p[0] * y0, -1.0 + 2.0 * p[0] * y1, 0.0, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def vanderpol(p, y0, y1, y2, y3, J):
    J[0, 0], J[0, 1] = 0.0, 1.0
    J[1, 0], J[1, 1] = -2.0 * p[0] * y0 * y1 - 1.0, p[0] * (1.0 - y0 * y0)


@njit(cache=True, error_model="numpy")
def jacobian_any(kind, p, y0, y1, y2, y3, J):
    """The Jacobian of family ``kind`` at one state into ``J[:d, :d]`` (``J`` ``(4, 4)``; NaN for an unknown code).

    Args:
        kind: family code of :data:`~swarmsearch.dynamics.kinds.KINDS`.
        p: the family's parameter row, ``(P,)``.
        y0, y1, y2, y3: the state (zeros past the family's dimension).
        J: ``(4, 4)`` float64, its ``d x d`` block written.
    """
    if kind == LORENZ:
        lorenz(p, y0, y1, y2, y3, J)
    elif kind == ARNOLD:
        arnold(p, y0, y1, y2, y3, J)
    elif kind == ROSSLER:
        rossler(p, y0, y1, y2, y3, J)
    elif kind == NSCROLL:
        nscroll(p, y0, y1, y2, y3, J)
    elif kind == HAMILTON:
        henon_heiles(p, y0, y1, y2, y3, J)
    elif kind == VANDERPOL:
        vanderpol(p, y0, y1, y2, y3, J)
    else:
        for i in range(4):
            for j in range(4):
                J[i, j] = np.nan


@njit(cache=True, error_model="numpy")
def family_tangent(args, y, V, f, JV):
    """The field and its action on tangent vectors for one family: ``f = f(y)``, ``JV = J(y) V``.

    Args:
        args: ``(kind, p, J)``: family code, parameter row ``(P,)`` and a ``(4, 4)`` scratch.
        y: ``(d,)`` state.
        V: ``(d, k)`` tangent vectors (``k`` may be 0).
        f: ``(d,)``, written.
        JV: ``(d, k)``, written.
    """
    kind, p, J = args
    d = y.shape[0]
    y0, y1, y2, y3 = load4(y)
    f0, f1, f2, f3 = field_any(kind, p, y0, y1, y2, y3)
    store4(f, f0, f1, f2, f3)
    k = V.shape[1]
    if k == 0:
        return
    jacobian_any(kind, p, y0, y1, y2, y3, J)
    for i in range(d):
        for c in range(k):
            acc = J[i, 0] * V[0, c]
            for j in range(1, d):
                acc += J[i, j] * V[j, c]
            JV[i, c] = acc


@njit(cache=True, error_model="numpy")
def jacobian_rows(kind, p, x, out):
    """The Jacobian of family ``kind`` at every row of ``x`` ``(R, d)`` into ``out`` ``(R, d, d)``."""
    J = np.zeros((4, 4))
    d = x.shape[1]
    for r in range(x.shape[0]):
        y0, y1, y2, y3 = load_row4(x, r)
        jacobian_any(kind, p, y0, y1, y2, y3, J)
        for i in range(d):
            for j in range(d):
                out[r, i, j] = J[i, j]


def evaluate_jacobian(kind: int, params: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The Jacobian of family ``kind`` over any leading axes (numpy in, numpy out).

    Args:
        kind: family code.
        params: parameter row ``(P,)`` float64.
        x: states ``(..., d)`` with ``d`` the family's dimension.

    Returns:
        ``J[..., i, j] = d f_i / d x_j``, shape ``(..., d, d)``.
    """
    d = np.shape(x)[-1]
    return over_rows(lambda p, flat, out: jacobian_rows(kind, p, flat, out), params, x, 1, (d, d))
