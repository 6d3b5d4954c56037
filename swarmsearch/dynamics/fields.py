"""The compiled vector fields of the oscillator families: the one place of their equations.

Every family is a scalar function of a flat parameter row ``p`` (layouts in
:data:`swarmsearch.dynamics.kinds.ROWS`) and a state of up to four components, returning four
derivative components (zeros past the family's dimension). :func:`field` dispatches on the integer
family code of :data:`~swarmsearch.dynamics.kinds.KINDS`; called with a constant code inside another
compiled function it is chosen when that function compiles and reduces to the family's formula. The numpy ``deriv`` of each built-in system
evaluates these same functions through :func:`deriv_rows`.

Nothing here is compiled at import; each function compiles on its first call and is cached on disk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from .kinds import ARNOLD, HAMILTON, KINDS, LORENZ, NSCROLL, ROSSLER, VANDERPOL

__all__ = [
    "KINDS",
    "load4",
    "load_row4",
    "store4",
    "store_row4",
    "lorenz",
    "arnold",
    "rossler",
    "scroll_segment",
    "scroll_h1",
    "nscroll",
    "henon_heiles",
    "vanderpol",
    "field",
    "field_any",
    "deriv_rows",
    "ROWS_BY_KIND",
    "scroll_h_rows",
    "evaluate",
    "evaluate_scroll_h",
    "over_rows",
]


@njit(cache=True, error_model="numpy", inline="always")
def load4(x):
    """A state ``x`` ``(d,)``, ``1 <= d <= 4``, as the four scalars the fields take (zeros past ``d``)."""
    d = x.shape[0]
    return x[0], x[1] if d > 1 else 0.0, x[2] if d > 2 else 0.0, x[3] if d > 3 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def load_row4(x, r):
    """Row ``r`` of states ``x`` ``(R, d)`` as :func:`load4` reads a state."""
    d = x.shape[1]
    return x[r, 0], x[r, 1] if d > 1 else 0.0, x[r, 2] if d > 2 else 0.0, x[r, 3] if d > 3 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def store4(out, z0, z1, z2, z3):
    """The first ``d`` of four scalars into ``out`` ``(d,)``."""
    d = out.shape[0]
    out[0] = z0
    if d > 1:
        out[1] = z1
    if d > 2:
        out[2] = z2
    if d > 3:
        out[3] = z3


@njit(cache=True, error_model="numpy", inline="always")
def store_row4(out, r, z0, z1, z2, z3):
    """The first ``d`` of four scalars into row ``r`` of ``out`` ``(R, d)``."""
    d = out.shape[1]
    out[r, 0] = z0
    if d > 1:
        out[r, 1] = z1
    if d > 2:
        out[r, 2] = z2
    if d > 3:
        out[r, 3] = z3


@njit(cache=True, error_model="numpy", inline="always")
def lorenz(p, y0, y1, y2, y3):
    """Lorenz: ``p = (sigma, rho, beta)``; ``(sigma (y - x), x (rho - z) - y, x y - beta z, 0)``."""
    return p[0] * (y1 - y0), y0 * (p[1] - y2) - y1, y0 * y1 - p[2] * y2, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def arnold(p, y0, y1, y2, y3):
    """Arnold (ABC) flow: ``p = (A, B, C)``."""
    return (p[0] * math.sin(y2) + p[2] * math.cos(y1), p[1] * math.sin(y0) + p[0] * math.cos(y2),
            p[2] * math.sin(y1) + p[1] * math.cos(y0), 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def rossler(p, y0, y1, y2, y3):
    """Rössler: ``p = (a, b, c)``; ``(-y - z, x + a y, b + z (x - c), 0)``."""
    return -y1 - y2, y0 + p[0] * y1, p[1] + y2 * (y0 - p[2]), 0.0


@njit(cache=True, error_model="numpy", inline="always")
def scroll_segment(p, a):
    """The segment ``k`` of the n-double scroll row ``p`` that holds ``a = |x|``: ``c_k <= a < c_{k+1}``
    (``c_0 = 0``; at a breakpoint, the outer segment). Its slope is ``p[3 + k]``."""
    n_seg = int(p[2])
    k = 0
    while k < n_seg - 1 and p[3 + n_seg + k] <= a:
        k += 1
    return k


@njit(cache=True, error_model="numpy", inline="always")
def scroll_h1(p, x):
    """The piecewise-linear characteristic ``h(x)`` of the n-double scroll row ``p``.

    ``h`` is odd with slope ``m_k`` on ``c_k <= |x| < c_{k+1}`` (``c_0 = 0``):
    ``h(x) = sign(x) (h(C_k) + m_k (|x| - C_k))`` with ``C_k`` the start of the segment of ``|x|``
    (equal to Suykens' sum ``m_{2n-1} x + 1/2 sum_i (m_{i-1} - m_i)(|x + c_i| - |x - c_i|)``).

    Args:
        p: the row ``alpha, beta, S, m (S), c (S - 1), starts (S), h(starts) (S)``.
        x: the argument.

    Returns:
        ``h(x)``.
    """
    n_seg = int(p[2])
    a = abs(x)
    k = scroll_segment(p, a)
    sgn = 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)
    return sgn * (p[3 + 3 * n_seg - 1 + k] + p[3 + k] * (a - p[3 + 2 * n_seg - 1 + k]))


@njit(cache=True, error_model="numpy", inline="always")
def nscroll(p, y0, y1, y2, y3):
    """n-double scroll (Chua for n = 1): ``(alpha (y - h(x)), x - y + z, -beta y, 0)``."""
    return p[0] * (y1 - scroll_h1(p, y0)), y0 - y1 + y2, -p[1] * y1, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def henon_heiles(p, y0, y1, y2, y3):
    """Hénon-Heiles, state ``(x, y, px, py)``, ``p = (lam,)``."""
    return y2, y3, -y0 - 2.0 * p[0] * y0 * y1, -y1 - p[0] * (y0 * y0 - y1 * y1)


@njit(cache=True, error_model="numpy", inline="always")
def vanderpol(p, y0, y1, y2, y3):
    """Van der Pol, ``p = (mu,)``; ``(y, mu (1 - x^2) y - x, 0, 0)``."""
    return y1, p[0] * (1.0 - y0 * y0) * y1 - y0, 0.0, 0.0


_FAMILIES = {LORENZ: lorenz, ARNOLD: arnold, ROSSLER: rossler, NSCROLL: nscroll, HAMILTON: henon_heiles,
             VANDERPOL: vanderpol}


@njit(cache=True, error_model="numpy")
def field_any(kind, p, y0, y1, y2, y3):
    """:func:`field` for a family code known only at run time (a branch per call)."""
    if kind == LORENZ:
        return lorenz(p, y0, y1, y2, y3)
    if kind == ARNOLD:
        return arnold(p, y0, y1, y2, y3)
    if kind == ROSSLER:
        return rossler(p, y0, y1, y2, y3)
    if kind == NSCROLL:
        return nscroll(p, y0, y1, y2, y3)
    if kind == HAMILTON:
        return henon_heiles(p, y0, y1, y2, y3)
    if kind == VANDERPOL:
        return vanderpol(p, y0, y1, y2, y3)
    return np.nan, np.nan, np.nan, np.nan


def field(kind, p, y0, y1, y2, y3):
    """The vector field of family ``kind`` (a code of ``KINDS``) at one state.

    In compiled code a constant ``kind`` (a literal, or a module constant such as
    :data:`~swarmsearch.dynamics.kinds.LORENZ`) selects that family's function when the caller is
    compiled, so the call is the family's formula alone; a ``kind`` known only at run time goes
    through :func:`field_any`. From Python it calls :func:`field_any`.

    Args:
        kind: family code.
        p: the family's parameter row, ``(P,)``.
        y0, y1, y2, y3: the state (zeros past the family's dimension).

    Returns:
        The four derivative components (zeros past the family's dimension; NaN for an unknown code).
    """
    return field_any(kind, p, y0, y1, y2, y3)


@overload(field, prefer_literal=True)
def _field_overload(kind, p, y0, y1, y2, y3):
    """Compile-time choice of the family for a literal ``kind``, the run-time branch otherwise."""
    if isinstance(kind, types.IntegerLiteral) and kind.literal_value in _FAMILIES:
        family = _FAMILIES[kind.literal_value]

        def literal_impl(kind, p, y0, y1, y2, y3):
            return family(p, y0, y1, y2, y3)

        return literal_impl

    def runtime_impl(kind, p, y0, y1, y2, y3):
        return field_any(kind, p, y0, y1, y2, y3)

    return runtime_impl


@njit(cache=True, error_model="numpy", inline="always")
def _rows(kind, p, x, out):
    """The field of family ``kind`` at every row of ``x`` ``(R, d)`` into ``out`` (``kind`` a constant per caller)."""
    for r in range(x.shape[0]):
        y0, y1, y2, y3 = load_row4(x, r)
        f0, f1, f2, f3 = field(kind, p, y0, y1, y2, y3)
        store_row4(out, r, f0, f1, f2, f3)


@njit(cache=True, error_model="numpy")
def _rows_lorenz(p, x, out):
    _rows(LORENZ, p, x, out)


@njit(cache=True, error_model="numpy")
def _rows_arnold(p, x, out):
    _rows(ARNOLD, p, x, out)


@njit(cache=True, error_model="numpy")
def _rows_rossler(p, x, out):
    _rows(ROSSLER, p, x, out)


@njit(cache=True, error_model="numpy")
def _rows_nscroll(p, x, out):
    _rows(NSCROLL, p, x, out)


@njit(cache=True, error_model="numpy")
def _rows_hamilton(p, x, out):
    _rows(HAMILTON, p, x, out)


@njit(cache=True, error_model="numpy")
def _rows_vanderpol(p, x, out):
    _rows(VANDERPOL, p, x, out)


#: ``ROWS_BY_KIND[kind](p, x (R, d), out (R, d))``: one compiled loop per family (each compiles on its own).
ROWS_BY_KIND = {LORENZ: _rows_lorenz, ARNOLD: _rows_arnold, ROSSLER: _rows_rossler, NSCROLL: _rows_nscroll,
                HAMILTON: _rows_hamilton, VANDERPOL: _rows_vanderpol}


def deriv_rows(kind: int, p: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """The field at every row of ``x``, into ``out`` (the compiled loop of family ``kind``).

    Args:
        kind: family code.
        p: parameter row ``(P,)`` float64.
        x: states ``(R, d)`` float64, ``1 <= d <= 4``.
        out: ``(R, d)`` float64, written.
    """
    ROWS_BY_KIND[kind](p, x, out)


@njit(cache=True, error_model="numpy")
def scroll_h_rows(p, x, out):
    """``h`` of the n-double scroll row ``p`` at every entry of ``x`` ``(R,)``, into ``out`` ``(R,)``."""
    for r in range(x.shape[0]):
        out[r] = scroll_h1(p, x[r])


def over_rows(rows, params: np.ndarray, x, item_ndim: int, out_item: tuple[int, ...]) -> np.ndarray:
    """A compiled row function over any leading axes of ``x`` (numpy in, numpy out).

    Args:
        rows: ``rows(params, flat, out)``, ``flat`` ``(R, *item)`` into ``out`` ``(R, *out_item)``.
        params: its parameter row ``(P,)`` float64.
        x: ``(..., *item)``, where ``item`` is the last ``item_ndim`` axes.
        item_ndim: the number of trailing axes of one item of ``x``.
        out_item: the shape of one item of the result.

    Returns:
        ``(..., *out_item)``.
    """
    x = np.asarray(x, dtype=float)
    lead = x.shape[:x.ndim - item_ndim]
    flat = np.ascontiguousarray(x.reshape((-1,) + x.shape[x.ndim - item_ndim:]))
    out = np.empty((flat.shape[0],) + tuple(out_item))
    rows(params, flat, out)
    return out.reshape(lead + tuple(out_item))


def evaluate(kind: int, params: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The field of family ``kind`` over any leading axes (numpy in, numpy out).

    Args:
        kind: family code.
        params: parameter row ``(P,)`` float64.
        x: states ``(..., d)`` with ``d`` the family's dimension.

    Returns:
        ``f(x)``, shape ``(..., d)``.
    """
    d = np.shape(x)[-1]
    return over_rows(ROWS_BY_KIND[kind], params, x, 1, (d,))


def evaluate_scroll_h(params: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``h(x)`` of the n-double scroll row ``params`` elementwise, any shape."""
    return over_rows(scroll_h_rows, params, x, 0, ())
