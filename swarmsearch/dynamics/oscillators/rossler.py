"""The Rössler system."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..kinds import KINDS
from .base import System, compiled_deriv, compiled_jacobian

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
        """Vector field, ``(..., 3) -> (..., 3)`` (the compiled field of :func:`swarmsearch.dynamics.fields.rossler`)."""
        return compiled_deriv(self, x)

    def pack(self) -> tuple[int, np.ndarray]:
        """``(KINDS["rossler"], (a, b, c))``, see :meth:`System.pack`."""
        return KINDS["rossler"], np.array([self.a, self.b, self.c], dtype=float)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 3) -> (..., 3, 3)`` (compiled, :mod:`swarmsearch.dynamics.jacobians`)."""
        return compiled_jacobian(self, x)
