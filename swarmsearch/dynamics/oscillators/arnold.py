"""The Arnold (ABC) flow used by Nakamura & Sekiguchi's chaotic mobile robot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..kinds import KINDS
from .base import System, compiled_deriv, compiled_jacobian

__all__ = ["Arnold"]


@dataclass(frozen=True)
class Arnold(System):
    """Arnold-Beltrami-Childress flow, a divergence-free (volume-preserving) field.

    .. math::
        x_1' = A \\sin x_3 + C \\cos x_2,\\quad x_2' = B \\sin x_1 + A \\cos x_3,\\quad
        x_3' = C \\sin x_2 + B \\cos x_1

    The Lyapunov spectrum sums to zero. Whether an orbit is chaotic depends on the start:
    with A = B = C = 1 the start (4, 3.5, 0) lies on a regular orbit.

    Attributes:
        A, B, C: the three amplitudes.
    """

    name: ClassVar[str] = "arnold"
    citation: ClassVar[str] = (
        "Y. Nakamura and A. Sekiguchi, The chaotic mobile robot, IEEE Trans. Robotics and "
        "Automation 17(6) (2001) 898-904; T. Dombre et al., Chaotic streamlines in the ABC flows, "
        "J. Fluid Mech. 167 (1986) 353-391"
    )
    heading_index: ClassVar[int] = 2
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    A: float = 0.5
    B: float = 0.25
    C: float = 0.25

    @property
    def dim(self) -> int:
        """3."""
        return 3

    @property
    def initial(self) -> np.ndarray:
        """Nakamura's start (4, 3.5, 0)."""
        return np.array([4.0, 3.5, 0.0])

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., 3) -> (..., 3)`` (the compiled field of :func:`swarmsearch.dynamics.fields.arnold`)."""
        return compiled_deriv(self, x)

    def pack(self) -> tuple[int, np.ndarray]:
        """``(KINDS["arnold"], (A, B, C))``, see :meth:`System.pack`."""
        return KINDS["arnold"], np.array([self.A, self.B, self.C], dtype=float)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 3) -> (..., 3, 3)`` (zero diagonal: divergence-free; compiled, :mod:`swarmsearch.dynamics.jacobians`)."""
        return compiled_jacobian(self, x)
