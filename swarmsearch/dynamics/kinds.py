"""Integer codes of the oscillator families that have a compiled vector field.

A built-in system packs itself (:meth:`swarmsearch.dynamics.oscillators.System.pack`) into one of
these codes and a flat parameter row; the layout of each row is given in :data:`ROWS`. This module
imports nothing compiled, so the tables can be read without numba.
"""

from __future__ import annotations

__all__ = ["KINDS", "ROWS", "LORENZ", "ARNOLD", "ROSSLER", "NSCROLL", "HAMILTON", "VANDERPOL"]

LORENZ, ARNOLD, ROSSLER, NSCROLL, HAMILTON, VANDERPOL = 0, 1, 2, 3, 4, 5

#: Family code by registry name (``chua`` is an n-double scroll).
KINDS: dict[str, int] = {
    "lorenz": LORENZ,
    "arnold": ARNOLD,
    "rossler": ROSSLER,
    "nscroll": NSCROLL,
    "chua": NSCROLL,
    "hamilton": HAMILTON,
    "vanderpol": VANDERPOL,
}

#: The parameter row of each family code (``S = 2 n`` segments of the n-double scroll).
ROWS: dict[int, str] = {
    LORENZ: "sigma, rho, beta",
    ARNOLD: "A, B, C",
    ROSSLER: "a, b, c",
    NSCROLL: "alpha, beta, S, m (S), c (S - 1), segment starts (S), h at the starts (S)",
    HAMILTON: "lam",
    VANDERPOL: "mu",
}
