"""The Van der Pol oscillator (the field of targets and obstacles, paper eq. 13)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..kinds import KINDS
from .base import System, compiled_deriv, compiled_jacobian

__all__ = ["VanDerPol"]


@dataclass(frozen=True)
class VanDerPol(System):
    """Van der Pol oscillator in its standard (Liénard-free) form.

    .. math::
        x' = y,\\quad y' = \\mu (1 - x^2) y - x

    For ``mu > 0`` every orbit but the origin tends to a stable limit cycle of amplitude
    ``max |x| ~= 2.0`` (``mu <= 2``). The paper prints the damping as ``(1 - y^2) y``;
    the standard form is used here.

    Attributes:
        mu: nonlinear damping.
    """

    name: ClassVar[str] = "vanderpol"
    citation: ClassVar[str] = "B. van der Pol, On relaxation-oscillations, Phil. Mag. 2 (1926) 978-992"
    heading_index: ClassVar[int] = 0
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    mu: float = 1.0

    @property
    def dim(self) -> int:
        """2."""
        return 2

    @property
    def initial(self) -> np.ndarray:
        """(0.1, 0)."""
        return np.array([0.1, 0.0])

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., 2) -> (..., 2)`` (the compiled field of :func:`swarmsearch.dynamics.fields.vanderpol`)."""
        return compiled_deriv(self, x)

    def pack(self) -> tuple[int, np.ndarray]:
        """``(KINDS["vanderpol"], (mu,))``, see :meth:`System.pack`."""
        return KINDS["vanderpol"], np.array([self.mu], dtype=float)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 2) -> (..., 2, 2)`` (compiled, :mod:`swarmsearch.dynamics.jacobians`)."""
        return compiled_jacobian(self, x)
