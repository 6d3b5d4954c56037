"""Integer codes of the oscillator families that have a compiled vector field, by name.

A built-in system packs itself (:meth:`swarmsearch.dynamics.oscillators.System.pack`) into one of
these codes and a flat parameter row; the layout of each row is given in :data:`ROWS`. Both tables
are read off :data:`swarmsearch.dynamics.oscillators.families.FAMILIES`. This module imports nothing
compiled, so the tables can be read without numba.
"""

from __future__ import annotations

from .oscillators.families import FAMILIES

__all__ = ["KINDS", "ROWS", "LORENZ", "ARNOLD", "ROSSLER", "NSCROLL", "HAMILTON", "VANDERPOL"]

#: Family code by registry name (``chua`` is an n-double scroll).
KINDS: dict[str, int] = {cls.name: fam.code for fam in FAMILIES for cls in fam.systems}

#: The parameter row of each family code.
ROWS: dict[int, str] = {fam.code: fam.row for fam in FAMILIES}

#: The codes of the built-in families, by name.
LORENZ, ARNOLD, ROSSLER, NSCROLL, HAMILTON, VANDERPOL = (KINDS[n] for n in ("lorenz", "arnold", "rossler", "nscroll",
                                                                            "hamilton", "vanderpol"))
