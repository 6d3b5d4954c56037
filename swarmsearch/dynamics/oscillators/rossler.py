"""The Rössler system."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import System

__all__ = ["Rossler"]


@dataclass(frozen=True)
class Rossler(System):
    """Rössler's single-scroll attractor.

    .. math::
        x' = -y - z,\\quad y' = x + a y,\\quad z' = b + z (x - c)

    Attributes:
        a, b, c: the classic (0.2, 0.2, 5.7).
    """

    name: ClassVar[str] = "rossler"
    citation: ClassVar[str] = "O. E. Rössler, An equation for continuous chaos, Phys. Lett. A 57 (1976) 397-398"
    heading_index: ClassVar[int] = 0
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    a: float = 0.2
    b: float = 0.2
    c: float = 5.7

    @property
    def dim(self) -> int:
        """3."""
        return 3

    @property
    def initial(self) -> np.ndarray:
        """(1, 1, 0), which reaches the attractor after a short transient."""
        return np.array([1.0, 1.0, 0.0])

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., 3) -> (..., 3)``."""
        x = np.asarray(x, dtype=float)
        x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
        out = np.empty_like(x)
        out[..., 0] = -x2 - x3
        out[..., 1] = x1 + self.a * x2
        out[..., 2] = self.b + x3 * (x1 - self.c)
        return out

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 3) -> (..., 3, 3)``."""
        x = np.asarray(x, dtype=float)
        jac = np.zeros(x.shape + (3,))
        jac[..., 0, 1] = -1.0
        jac[..., 0, 2] = -1.0
        jac[..., 1, 0] = 1.0
        jac[..., 1, 1] = self.a
        jac[..., 2, 0] = x[..., 2]
        jac[..., 2, 2] = x[..., 0] - self.c
        return jac
