"""The compiled vector fields of the oscillator families, generated from their table.

Every family of :data:`~swarmsearch.dynamics.oscillators.families.FAMILIES` has its field here,
compiled from its own law under the family's law name (``fields.lorenz(p, y0, y1, y2, y3)``): a scalar
function of a flat parameter row ``p`` (layouts in :data:`swarmsearch.dynamics.kinds.ROWS`) and a
state of up to four components, returning four derivative components (zeros past the family's
dimension). :func:`field` dispatches on the integer family code; called with a constant code inside
another compiled function it is chosen when that function compiles and reduces to the family's
formula. The numpy ``deriv`` of each built-in system evaluates these same functions through
:func:`deriv_rows` (one compiled loop per family, ``_rows_<name>``).

Nothing here is compiled at import; each function compiles on its first call and is cached on disk.
"""

from __future__ import annotations

import hashlib

import numpy as np
from numba import njit, types
from numba.extending import overload, register_jitable

from .kinds import KINDS
from .oscillators import scroll
from .oscillators.families import FAMILIES, Family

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
    "FIELDS",
    "law_key",
    "table_key",
    "branch",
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


#: How each family's laws compile: inlined into their callers.
LAW_OPTIONS = {"cache": True, "error_model": "numpy", "inline": "always"}


def law_key(family: Family) -> str:
    """A fingerprint of a family's entry and laws (their compiled bytecode and constants).

    The functions generated for a family hold it as a closure variable, which numba's disk cache
    hashes into each entry's key: a changed law compiles anew instead of loading the old one."""
    parts = [repr((family.code, family.name, family.dim))]
    for fn in (family.field, family.jacobian, *family.helpers):
        code = fn.__code__
        parts += [fn.__qualname__, code.co_code.hex(), repr(code.co_consts), repr(code.co_names)]
    return hashlib.sha1("|".join(parts).encode()).hexdigest()


def table_key() -> str:
    """The fingerprint of the whole table (:func:`law_key` of every family), for what dispatches on a
    family code known only at run time."""
    return hashlib.sha1("|".join(law_key(f) for f in FAMILIES).encode()).hexdigest()


def _compile_laws(family: Family):
    """The family's field, compiled (its helpers made callable from compiled code first)."""
    for helper in family.helpers:
        register_jitable(error_model="numpy")(helper)
    return njit(**LAW_OPTIONS)(family.field)


#: The compiled field of every family, by code.
FIELDS = {f.code: _compile_laws(f) for f in FAMILIES}

lorenz, arnold, rossler, nscroll, henon_heiles, vanderpol = (FIELDS[KINDS[n]] for n in (
    "lorenz", "arnold", "rossler", "nscroll", "hamilton", "vanderpol"))
scroll_segment = njit(**LAW_OPTIONS)(scroll.scroll_segment)
scroll_h1 = njit(**LAW_OPTIONS)(scroll.scroll_h1)


def branch(laws: dict, miss, arity: int):
    """One compiled function that calls the law of a family code known only at run time.

    Args:
        laws: the compiled law of each family code, all of one signature ``law(a0, ..., a{arity-1})``.
        miss: ``miss(kind, a0, ...)``, compiled, for a code of no family.
        arity: the number of the laws' arguments, 5 (fields) or 6 (Jacobians).

    Returns:
        ``chosen(kind, a0, ...)`` (inlined into its callers): a test of ``kind`` per family, in code order.
    """
    chosen = miss
    for code in sorted(laws, reverse=True):
        chosen = _LINKS[arity](code, laws[code], chosen)
    return chosen


def _link5(code: int, law, rest):
    """``law`` where ``kind == code``, ``rest`` otherwise (laws of five arguments)."""

    @njit(error_model="numpy", inline="always")
    def link(kind, a0, a1, a2, a3, a4):
        if kind == code:
            return law(a0, a1, a2, a3, a4)
        return rest(kind, a0, a1, a2, a3, a4)

    return link


def _link6(code: int, law, rest):
    """``law`` where ``kind == code``, ``rest`` otherwise (laws of six arguments)."""

    @njit(error_model="numpy", inline="always")
    def link(kind, a0, a1, a2, a3, a4, a5):
        if kind == code:
            return law(a0, a1, a2, a3, a4, a5)
        return rest(kind, a0, a1, a2, a3, a4, a5)

    return link


_LINKS = {5: _link5, 6: _link6}


@njit(error_model="numpy", inline="always")
def _no_field(kind, p, y0, y1, y2, y3):
    return np.nan, np.nan, np.nan, np.nan


_field_branch = branch(FIELDS, _no_field, 5)


def _make_field_any(key: str):
    def field_any(kind, p, y0, y1, y2, y3):
        """:func:`field` for a family code known only at run time (a branch per call)."""
        key  # the table's fingerprint, a closure variable: numba's cache entry is keyed by it
        return _field_branch(kind, p, y0, y1, y2, y3)

    return njit(cache=True, error_model="numpy")(field_any)


field_any = _make_field_any(table_key())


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
    if isinstance(kind, types.IntegerLiteral) and kind.literal_value in FIELDS:
        family = FIELDS[kind.literal_value]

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


def _make_rows(family: Family):
    """The compiled loop of :func:`deriv_rows` for one family, named ``_rows_<name>`` (its own cache file)."""
    klit, key = family.code, law_key(family)

    def rows(p, x, out):
        key  # the laws' fingerprint, a closure variable: numba's cache entry is keyed by it
        _rows(klit, p, x, out)

    rows.__name__ = rows.__qualname__ = f"_rows_{family.name}"
    return njit(cache=True, error_model="numpy")(rows)


#: ``ROWS_BY_KIND[kind](p, x (R, d), out (R, d))``: one compiled loop per family (each compiles on its own).
ROWS_BY_KIND = {f.code: _make_rows(f) for f in FAMILIES}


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
