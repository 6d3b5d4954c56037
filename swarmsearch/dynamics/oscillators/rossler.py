"""The Rössler system."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledSystem

__all__ = ["Rossler", "field", "jacobian"]


def field(p, y0, y1, y2, y3):
    """Rössler's field at one state, ``p = (a, b, c)``: ``(-y - z, x + a y, b + z (x - c), 0)``."""
    return -y1 - y2, y0 + p[0] * y1, p[1] + y2 * (y0 - p[2]), 0.0


def jacobian(p, y0, y1, y2, y3, J):
    """Rössler's Jacobian at one state into ``J[:3, :3]``."""
    J[0, 0], J[0, 1], J[0, 2] = 0.0, -1.0, -1.0
    J[1, 0], J[1, 1], J[1, 2] = 1.0, p[0], 0.0
    J[2, 0], J[2, 1], J[2, 2] = y2, 0.0, y0 - p[2]


@dataclass(frozen=True)
class Rossler(CompiledSystem):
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
    def initial(self) -> np.ndarray:
        """(1, 1, 0), which reaches the attractor after a short transient."""
        return np.array([1.0, 1.0, 0.0])
