"""The table of the oscillator families that have a compiled vector field: one entry per family.

An entry (:class:`Family`) is the family's integer code, its name, the systems that pack to it, its
state dimension, the layout of its parameter row and its two laws, written as plain Python on
scalars in the family's own module:

* ``field(p, y0, y1, y2, y3) -> (f0, f1, f2, f3)``: the vector field at one state (zeros past the
  family's dimension);
* ``jacobian(p, y0, y1, y2, y3, J)``: ``J[i, j] = d f_i / d x_j`` into the top-left ``d x d`` block of a
  ``(4, 4)`` array.

Everything compiled per family is generated from this table, when the compiled modules are imported:
the laws themselves (:mod:`swarmsearch.dynamics.fields`, :mod:`swarmsearch.dynamics.jacobians`), the
loops over rows of states (``_rows_<name>``, ``_jacobian_rows_<name>``, ``_rk_rows_<name>``), the
dispatch on a family code (constant or known at run time) and the simulator's step kernels
(:mod:`swarmsearch.sim.kernels`). A new compiled family is its module (a :class:`CompiledSystem`
subclass and its two laws) and an entry in :data:`FAMILIES`.

This module imports nothing compiled: the table is read without numba.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import arnold, hamilton, lorenz, rossler, scroll, vanderpol
from .base import System

__all__ = ["Family", "FAMILIES", "by_code", "family_of"]


@dataclass(frozen=True)
class Family:
    """One compiled oscillator family.

    Attributes:
        code: its integer code (the kernels' ``kind``), unique, ``>= 0``.
        name: its name, unique (the generated functions are named after it, e.g. ``_rows_<name>``).
        systems: the system classes that pack to it (each registered under its own ``name``).
        dim: state dimension, 1 to 4.
        row: the layout of the parameter row ``p`` its laws read.
        field: ``field(p, y0, y1, y2, y3) -> 4 floats``, plain Python on scalars.
        jacobian: ``jacobian(p, y0, y1, y2, y3, J)``, writing ``J[:dim, :dim]`` of a ``(4, 4)`` array.
        helpers: plain Python functions the laws call (compiled with them).
        law_name: the name of the compiled laws in :mod:`swarmsearch.dynamics.fields` and
            :mod:`swarmsearch.dynamics.jacobians` (default ``name``).
    """

    code: int
    name: str
    systems: tuple[type[System], ...]
    dim: int
    row: str
    field: Callable
    jacobian: Callable
    helpers: tuple[Callable, ...] = ()
    law_name: str = ""

    def __post_init__(self) -> None:
        if not self.law_name:
            object.__setattr__(self, "law_name", self.name)


#: Every compiled family (``S = 2 n`` segments of the n-double scroll).
FAMILIES: tuple[Family, ...] = (
    Family(0, "lorenz", (lorenz.Lorenz,), 3, "sigma, rho, beta", lorenz.field, lorenz.jacobian),
    Family(1, "arnold", (arnold.Arnold,), 3, "A, B, C", arnold.field, arnold.jacobian),
    Family(2, "rossler", (rossler.Rossler,), 3, "a, b, c", rossler.field, rossler.jacobian),
    Family(3, "nscroll", (scroll.NScroll, scroll.Chua), 3,
           "alpha, beta, S, m (S), c (S - 1), segment starts (S), h at the starts (S)", scroll.field,
           scroll.jacobian, helpers=(scroll.scroll_segment, scroll.scroll_h1)),
    Family(4, "hamilton", (hamilton.HenonHeiles,), 4, "lam", hamilton.field, hamilton.jacobian,
           law_name="henon_heiles"),
    Family(5, "vanderpol", (vanderpol.VanDerPol,), 2, "mu", vanderpol.field, vanderpol.jacobian),
)


def _check(families: tuple[Family, ...]) -> None:
    codes = [f.code for f in families]
    names = [f.name for f in families]
    if len(set(codes)) != len(codes) or min(codes) < 0 or len(set(names)) != len(names):
        raise ValueError(f"family codes and names must be unique, codes >= 0: {list(zip(codes, names))}")
    if any(not 1 <= f.dim <= 4 for f in families):
        raise ValueError("a compiled family has 1 to 4 state components")


_check(FAMILIES)
_BY_CODE = {f.code: f for f in FAMILIES}
_BY_CLASS = {cls: f for f in FAMILIES for cls in f.systems}


def by_code(code: int) -> Family:
    """The family of a code (``KeyError`` for an unknown one)."""
    return _BY_CODE[code]


def family_of(cls: type) -> Family | None:
    """The family a system class packs to: that of the nearest class of its MRO in the table, else ``None``."""
    for c in cls.__mro__:
        fam = _BY_CLASS.get(c)
        if fam is not None:
            return fam
    return None
