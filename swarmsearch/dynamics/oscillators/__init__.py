"""Chaotic oscillators that drive the robots' headings, plus Van der Pol for targets.

Use :func:`make` with a registered name (:func:`names`) and parameters by name::

    from swarmsearch.dynamics import oscillators as osc
    lorenz = osc.make("lorenz", rho=28.0)
    lorenz.deriv(lorenz.initial)
"""

from __future__ import annotations

from .arnold import Arnold
from .base import System
from .coupled import Hyperchaos, diffusive_coupling
from .hamilton import HenonHeiles
from .lorenz import Lorenz
from .registry import get_class, make, names, register, unregister
from .rossler import Rossler
from .scroll import Chua, NScroll, scroll_dh, scroll_h
from .vanderpol import VanDerPol

__all__ = [
    "System",
    "names",
    "make",
    "register",
    "unregister",
    "get_class",
    "Lorenz",
    "Arnold",
    "Chua",
    "NScroll",
    "HenonHeiles",
    "Rossler",
    "VanDerPol",
    "Hyperchaos",
    "diffusive_coupling",
    "scroll_h",
    "scroll_dh",
]
