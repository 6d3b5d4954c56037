"""The compiled explicit Runge-Kutta step of one oscillator state over any Butcher tableau.

The operations run in the order of :func:`swarmsearch.dynamics.integrate.step`: a stage increment
is ``a_i0 k_0 + a_i1 k_1 + ...`` over the nonzero entries only, left to right; a stage with no
nonzero entry is evaluated at ``x``; the update is ``x + h (b_0 k_0 + b_1 k_1 + ...)`` over the
nonzero weights. Both paths (the general loop and the unrolled classical RK4) therefore give the
numpy step's results to the last bit, given the same vector field.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .fields import field, law_key, load4, load_row4, store4, store_row4
from .oscillators.families import FAMILIES, Family

__all__ = ["combine", "is_classical_rk4", "rk_step4", "rk4_step4", "rk4_step4w", "rk4_weights", "rk_general4", "rk_step", "rk_rows", "RK_ROWS", "RK_ROWS_TABLEAU"]


def is_classical_rk4(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether a tableau has the sparsity of classical RK4 (only ``a10, a21, a32`` and every ``b`` nonzero).

    Args:
        a: ``(s, s)`` stage matrix.
        b: ``(s,)`` weights.

    Returns:
        ``True`` where :func:`rk4_step4` may replace the general loop.
    """
    a, b = np.asarray(a), np.asarray(b)
    pattern = np.zeros((4, 4), dtype=bool)
    pattern[1, 0] = pattern[2, 1] = pattern[3, 2] = True
    return bool(a.shape == (4, 4) and np.array_equal(a != 0, pattern) and np.all(b != 0))


@njit(cache=True, error_model="numpy", inline="always")
def combine(c, count, h, x, k, acc, out):
    """``out = x + h (c_0 k_0 + c_1 k_1 + ...)`` over the nonzero ``c_j`` with ``j < count``, summed left
    to right: a stage's point (``c`` row ``i`` of ``A``, ``count = i``) or the update (``c = b``,
    ``count = s``) of a state held in one flat array (the stepper of arrays of any size:
    :func:`swarmsearch.dynamics.network.network_rk_step`, the Benettin loop's state with its tangent
    vectors; :func:`rk_general4` is the same law on four scalars).

    Args:
        c: ``(>= count,)`` coefficients; h: step size.
        x: ``(m,)`` the state at the start of the step.
        k: ``(>= count, >= m)`` the stages' derivatives (row ``j``, first ``m`` entries).
        acc: ``(m,)`` scratch for the sum (may be ``out``, not ``x``).
        out: ``(m,)``, written (may be ``x``).

    Returns:
        False where no coefficient is nonzero: then nothing is written (the stage is evaluated at ``x``).
    """
    m = x.shape[0]
    first = True
    for j in range(count):
        cj = c[j]
        if cj != 0.0:
            if first:
                for q in range(m):
                    acc[q] = cj * k[j, q]
                first = False
            else:
                for q in range(m):
                    acc[q] = acc[q] + cj * k[j, q]
    if first:
        return False
    for q in range(m):
        out[q] = x[q] + h * acc[q]
    return True


@njit(cache=True, error_model="numpy", inline="always")
def rk4_weights(A, b):
    """The seven coefficients ``(a10, a21, a32, b0, b1, b2, b3)`` of a tableau with the sparsity of
    classical RK4, for :func:`rk4_step4w`: read once before a loop over robots, they leave the loop's
    body free of loads that a store might alias, so that the compiler can run it on several robots at
    once (SIMD)."""
    return A[1, 0], A[2, 1], A[3, 2], b[0], b[1], b[2], b[3]


@njit(cache=True, error_model="numpy", inline="always")
def rk4_step4w(kind, p, h, w, x0, x1, x2, x3):
    """The classical-RK4 step of :func:`rk4_step4` with the tableau's coefficients ``w`` of :func:`rk4_weights`.

    Args:
        kind, p: family code and parameter row (see :func:`swarmsearch.dynamics.fields.field`).
        h: step size.
        w: ``(a10, a21, a32, b0, b1, b2, b3)``.
        x0, x1, x2, x3: the state (zeros past the family's dimension).

    Returns:
        The new state, four components.
    """
    a1, a2, a3, b0, b1, b2, b3 = w
    k00, k01, k02, k03 = field(kind, p, x0, x1, x2, x3)
    k10, k11, k12, k13 = field(kind, p, x0 + h * (a1 * k00), x1 + h * (a1 * k01), x2 + h * (a1 * k02),
                               x3 + h * (a1 * k03))
    k20, k21, k22, k23 = field(kind, p, x0 + h * (a2 * k10), x1 + h * (a2 * k11), x2 + h * (a2 * k12),
                               x3 + h * (a2 * k13))
    k30, k31, k32, k33 = field(kind, p, x0 + h * (a3 * k20), x1 + h * (a3 * k21), x2 + h * (a3 * k22),
                               x3 + h * (a3 * k23))
    return (x0 + h * (b0 * k00 + b1 * k10 + b2 * k20 + b3 * k30),
            x1 + h * (b0 * k01 + b1 * k11 + b2 * k21 + b3 * k31),
            x2 + h * (b0 * k02 + b1 * k12 + b2 * k22 + b3 * k32),
            x3 + h * (b0 * k03 + b1 * k13 + b2 * k23 + b3 * k33))


@njit(cache=True, error_model="numpy", inline="always")
def rk4_step4(kind, p, h, A, b, x0, x1, x2, x3):
    """The classical-RK4 step of :func:`rk_step4`, unrolled (the same operations in the same order).

    Args:
        kind, p: family code and parameter row (see :func:`swarmsearch.dynamics.fields.field`).
        h: step size.
        A, b: a tableau with the sparsity of classical RK4 (:func:`is_classical_rk4`).
        x0, x1, x2, x3: the state (zeros past the family's dimension).

    Returns:
        The new state, four components.
    """
    return rk4_step4w(kind, p, h, rk4_weights(A, b), x0, x1, x2, x3)


@njit(cache=True, error_model="numpy", inline="always")
def rk_step4(kind, p, h, A, b, rk4, x0, x1, x2, x3, k):
    """One explicit Runge-Kutta step of one state given as four scalars.

    Args:
        kind: family code of :data:`~swarmsearch.dynamics.kinds.KINDS`.
        p: parameter row ``(P,)``.
        h: step size.
        A: ``(s, s)`` strictly lower triangular stage matrix; b: ``(s,)`` weights.
        rk4: the tableau has the classical RK4 sparsity (take the unrolled path).
        x0, x1, x2, x3: the state (zeros past the family's dimension).
        k: ``(s, 4)`` scratch for the stages (unused on the RK4 path).

    Returns:
        The new state, four components.
    """
    if rk4:
        return rk4_step4(kind, p, h, A, b, x0, x1, x2, x3)
    return rk_general4(kind, p, h, A, b, x0, x1, x2, x3, k)


@njit(cache=True, error_model="numpy")
def rk_general4(kind, p, h, A, b, x0, x1, x2, x3, k):
    """The general path of :func:`rk_step4`: any explicit tableau, stage by stage (``k`` ``(s, 4)`` scratch)."""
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
        k[i, 0], k[i, 1], k[i, 2], k[i, 3] = field(kind, p, y0, y1, y2, y3)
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
    return x0 + h * a0, x1 + h * a1, x2 + h * a2, x3 + h * a3


@njit(cache=True, error_model="numpy", inline="always")
def rk_step(kind, p, h, A, b, rk4, x, out, k):
    """One explicit Runge-Kutta step of one state, array in, array out.

    Args:
        kind, p, h, A, b, rk4: see :func:`rk_step4`.
        x: ``(d,)`` state, ``1 <= d <= 4``.
        out: ``(d,)``, written (may be ``x``).
        k: ``(s, 4)`` scratch.
    """
    y0, y1, y2, y3 = load4(x)
    z0, z1, z2, z3 = rk_step4(kind, p, h, A, b, rk4, y0, y1, y2, y3, k)
    store4(out, z0, z1, z2, z3)


@njit(cache=True, error_model="numpy", inline="always")
def _rk_rows(kind, p, h, A, b, rk4, x, n_steps, every, out):
    """``n_steps`` steps of every row of ``x``, recording every ``every``-th state (``kind`` a constant per caller).

    Args:
        kind, p, h, A, b, rk4: see :func:`rk_step4`.
        x: ``(R, d)`` states, advanced in place to the last state.
        n_steps: number of steps; every: record stride.
        out: ``(n_steps // every + 1, R, d)``; row 0 is the start.
    """
    R, d = x.shape[0], x.shape[1]
    k = np.empty((max(b.shape[0], 1), 4))
    for r in range(R):
        for j in range(d):
            out[0, r, j] = x[r, j]
        y0, y1, y2, y3 = load_row4(x, r)
        for i in range(1, n_steps + 1):
            y0, y1, y2, y3 = rk_step4(kind, p, h, A, b, rk4, y0, y1, y2, y3, k)
            if i % every == 0:
                t = i // every
                out[t, r, 0] = y0
                if d > 1:
                    out[t, r, 1] = y1
                if d > 2:
                    out[t, r, 2] = y2
                if d > 3:
                    out[t, r, 3] = y3
        store_row4(x, r, y0, y1, y2, y3)


def _make_rk_rows(family: Family, rk4: bool = True):
    """The compiled loop of :func:`rk_rows` for one family and tableau path, named ``_rk_rows_<name>``
    (classical RK4) or ``_rk_rows_<name>_tableau`` (any other tableau), each its own cache file. The path
    is a constant of the closure, so the other one is pruned before typing (it is never compiled)."""
    klit, key, RK4 = family.code, law_key(family), bool(rk4)

    def rk_rows(p, h, A, b, rk4, x, n_steps, every, out):
        key  # the laws' fingerprint, a closure variable: numba's cache entry is keyed by it
        _rk_rows(klit, p, h, A, b, RK4, x, n_steps, every, out)

    rk_rows.__name__ = rk_rows.__qualname__ = f"_rk_rows_{family.name}" + ("" if rk4 else "_tableau")
    return njit(cache=True, error_model="numpy")(rk_rows)


#: ``RK_ROWS[kind](p, h, A, b, rk4, x, n_steps, every, out)``: one compiled loop per family, for the
#: classical RK4 tableau (``rk4`` true); ``RK_ROWS_TABLEAU`` the same for the other tableaux.
RK_ROWS = {f.code: _make_rk_rows(f) for f in FAMILIES}
RK_ROWS_TABLEAU = {f.code: _make_rk_rows(f, rk4=False) for f in FAMILIES}


def rk_rows(kind: int, p: np.ndarray, h: float, A: np.ndarray, b: np.ndarray, rk4: bool, x: np.ndarray,
            n_steps: int, every: int, out: np.ndarray) -> None:
    """``n_steps`` steps of every row of ``x``, recording every ``every``-th state (one compiled loop per family).

    Args:
        kind, p, h, A, b, rk4: see :func:`rk_step4`.
        x: ``(R, d)`` float64 states, advanced in place to the last state.
        n_steps: number of steps; every: record stride.
        out: ``(n_steps // every + 1, R, d)`` float64; row 0 is the start.
    """
    (RK_ROWS if rk4 else RK_ROWS_TABLEAU)[kind](p, float(h), A, b, bool(rk4), x, int(n_steps), int(every), out)
