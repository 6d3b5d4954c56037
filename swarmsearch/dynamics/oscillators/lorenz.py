"""The Lorenz system (paper eq. 2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..kinds import KINDS
from .base import System, compiled_deriv, compiled_jacobian

__all__ = ["Lorenz"]


@dataclass(frozen=True)
class Lorenz(System):
    """Lorenz convection model.

    .. math::
        x_1' = \\sigma (x_2 - x_1),\\quad x_2' = \\rho x_1 - x_2 - x_1 x_3,\\quad
        x_3' = x_1 x_2 - \\beta x_3

    Attributes:
        sigma: Prandtl number.
        rho: reduced Rayleigh number (the paper's ``r``).
        beta: geometric factor (the paper's ``b``).
    """

    name: ClassVar[str] = "lorenz"
    citation: ClassVar[str] = "E. N. Lorenz, Deterministic nonperiodic flow, J. Atmos. Sci. 20 (1963) 130-141"
    heading_index: ClassVar[int] = 2
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    sigma: float = 10.0
    rho: float = 28.0
    beta: float = 8.0 / 3.0

    @property
    def dim(self) -> int:
        """3."""
        return 3

    @property
    def initial(self) -> np.ndarray:
        """The paper's start (0.10, 0.265, 0.27)."""
        return np.array([0.10, 0.265, 0.27])

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., 3) -> (..., 3)`` (the compiled field of :func:`swarmsearch.dynamics.fields.lorenz`)."""
        return compiled_deriv(self, x)

    def pack(self) -> tuple[int, np.ndarray]:
        """``(KINDS["lorenz"], (sigma, rho, beta))``, see :meth:`System.pack`."""
        return KINDS["lorenz"], np.array([self.sigma, self.rho, self.beta], dtype=float)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 3) -> (..., 3, 3)`` (compiled, :mod:`swarmsearch.dynamics.jacobians`)."""
        return compiled_jacobian(self, x)
