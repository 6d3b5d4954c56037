"""The Lorenz system (paper eq. 2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledSystem

__all__ = ["Lorenz", "field", "jacobian"]


def field(p, y0, y1, y2, y3):
    """Lorenz's field at one state, ``p = (sigma, rho, beta)``: ``(sigma (y - x), x (rho - z) - y, x y - beta z, 0)``."""
    return p[0] * (y1 - y0), y0 * (p[1] - y2) - y1, y0 * y1 - p[2] * y2, 0.0


def jacobian(p, y0, y1, y2, y3, J):
    """Lorenz's Jacobian at one state into ``J[:3, :3]``."""
    J[0, 0], J[0, 1], J[0, 2] = -p[0], p[0], 0.0
    J[1, 0], J[1, 1], J[1, 2] = p[1] - y2, -1.0, -y0
    J[2, 0], J[2, 1], J[2, 2] = y1, y0, -p[2]


@dataclass(frozen=True)
class Lorenz(CompiledSystem):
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
    def initial(self) -> np.ndarray:
        """The paper's start (0.10, 0.265, 0.27)."""
        return np.array([0.10, 0.265, 0.27])
