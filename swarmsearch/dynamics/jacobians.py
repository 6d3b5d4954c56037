"""The analytic Jacobians of the compiled vector fields, and the tangent map of one family.

Every family of :data:`~swarmsearch.dynamics.oscillators.families.FAMILIES` has its Jacobian
``J[i, j] = d f_i / d x_j`` here, compiled from its own law under the same name as its field
(``jacobians.lorenz(p, y0, y1, y2, y3, J)``), written into the top-left ``d x d`` block of a
``(4, 4)`` array (``d`` the family's dimension; the rest is never written). :func:`jacobian`
dispatches on the family code as :func:`swarmsearch.dynamics.fields.field` does. :func:`family_tangent`
evaluates the field and ``J V`` for tangent vectors ``V``, the right-hand side of the variational
equation integrated by :mod:`swarmsearch.dynamics.benettin`; :func:`jacobian_rows` (one compiled loop
per family, ``_jacobian_rows_<name>``) is the numpy ``jacobian`` of every built-in system.

Nothing here is compiled at import; each function compiles on its first call and is cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

from .fields import LAW_OPTIONS, branch, field_any, law_key, load4, load_row4, over_rows, store4, table_key
from .kinds import KINDS
from .oscillators.families import FAMILIES, Family

__all__ = ["JACOBIANS", "JACOBIAN_ROWS", "lorenz", "arnold", "rossler", "nscroll", "henon_heiles", "vanderpol", "jacobian",
           "jacobian_any", "family_tangent", "jacobian_rows", "evaluate_jacobian"]

#: The compiled Jacobian of every family, by code.
JACOBIANS = {f.code: njit(**LAW_OPTIONS)(f.jacobian) for f in FAMILIES}

lorenz, arnold, rossler, nscroll, henon_heiles, vanderpol = (JACOBIANS[KINDS[n]] for n in (
    "lorenz", "arnold", "rossler", "nscroll", "hamilton", "vanderpol"))


@njit(error_model="numpy", inline="always")
def _no_jacobian(kind, p, y0, y1, y2, y3, J):
    for i in range(4):
        for j in range(4):
            J[i, j] = np.nan


_jacobian_branch = branch(JACOBIANS, _no_jacobian, 6)


def _make_jacobian_any(key: str):
    def jacobian_any(kind, p, y0, y1, y2, y3, J):
        """The Jacobian of family ``kind`` at one state into ``J[:d, :d]`` (``J`` ``(4, 4)``; NaN for an unknown code).

        Args:
            kind: family code of :data:`~swarmsearch.dynamics.kinds.KINDS`.
            p: the family's parameter row, ``(P,)``.
            y0, y1, y2, y3: the state (zeros past the family's dimension).
            J: ``(4, 4)`` float64, its ``d x d`` block written.
        """
        key  # the table's fingerprint, a closure variable: numba's cache entry is keyed by it
        _jacobian_branch(kind, p, y0, y1, y2, y3, J)

    return njit(cache=True, error_model="numpy")(jacobian_any)


jacobian_any = _make_jacobian_any(table_key())


def jacobian(kind, p, y0, y1, y2, y3, J):
    """The Jacobian of family ``kind`` at one state into ``J[:d, :d]``: in compiled code a constant ``kind``
    selects the family's law when the caller compiles, any other goes through :func:`jacobian_any`
    (as :func:`swarmsearch.dynamics.fields.field` does)."""
    jacobian_any(kind, p, y0, y1, y2, y3, J)


@overload(jacobian, prefer_literal=True)
def _jacobian_overload(kind, p, y0, y1, y2, y3, J):
    """Compile-time choice of the family for a literal ``kind``, the run-time branch otherwise."""
    if isinstance(kind, types.IntegerLiteral) and kind.literal_value in JACOBIANS:
        law = JACOBIANS[kind.literal_value]

        def literal_impl(kind, p, y0, y1, y2, y3, J):
            law(p, y0, y1, y2, y3, J)

        return literal_impl

    def runtime_impl(kind, p, y0, y1, y2, y3, J):
        jacobian_any(kind, p, y0, y1, y2, y3, J)

    return runtime_impl


def _make_family_tangent(key: str):
    def family_tangent(args, y, V, f, JV):
        """The field and its action on tangent vectors for one family: ``f = f(y)``, ``JV = J(y) V``.

        Args:
            args: ``(kind, p, J)``: family code, parameter row ``(P,)`` and a ``(4, 4)`` scratch.
            y: ``(d,)`` state.
            V: ``(d, k)`` tangent vectors (``k`` may be 0).
            f: ``(d,)``, written.
            JV: ``(d, k)``, written.
        """
        key  # the table's fingerprint, a closure variable: numba's cache entry is keyed by it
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

    family_tangent.__qualname__ = "family_tangent"
    return njit(cache=True, error_model="numpy")(family_tangent)


family_tangent = _make_family_tangent(table_key())


@njit(cache=True, error_model="numpy", inline="always")
def _jacobian_rows(kind, p, x, out):
    """The Jacobian of family ``kind`` at every row of ``x`` ``(R, d)`` into ``out`` ``(R, d, d)`` (``kind`` a
    constant per caller)."""
    J = np.zeros((4, 4))
    d = x.shape[1]
    for r in range(x.shape[0]):
        y0, y1, y2, y3 = load_row4(x, r)
        jacobian(kind, p, y0, y1, y2, y3, J)
        for i in range(d):
            for j in range(d):
                out[r, i, j] = J[i, j]


def _make_jacobian_rows(family: Family):
    """The compiled loop of :func:`jacobian_rows` for one family, named ``_jacobian_rows_<name>``."""
    klit, key = family.code, law_key(family)

    def rows(p, x, out):
        key  # the laws' fingerprint, a closure variable: numba's cache entry is keyed by it
        _jacobian_rows(klit, p, x, out)

    rows.__name__ = rows.__qualname__ = f"_jacobian_rows_{family.name}"
    return njit(cache=True, error_model="numpy")(rows)


#: ``JACOBIAN_ROWS[kind](p, x (R, d), out (R, d, d))``: one compiled loop per family.
JACOBIAN_ROWS = {f.code: _make_jacobian_rows(f) for f in FAMILIES}


def jacobian_rows(kind: int, p: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """The Jacobian of family ``kind`` at every row of ``x`` ``(R, d)`` into ``out`` ``(R, d, d)`` (the
    compiled loop of the family)."""
    JACOBIAN_ROWS[kind](p, x, out)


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
    return over_rows(JACOBIAN_ROWS[kind], params, x, 1, (d, d))
