"""The Van der Pol oscillator (the field of targets and obstacles, paper eq. 13)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledSystem

__all__ = ["VanDerPol", "field", "jacobian"]


def field(p, y0, y1, y2, y3):
    """Van der Pol at one state, ``p = (mu,)``: ``(y, mu (1 - x^2) y - x, 0, 0)``."""
    return y1, p[0] * (1.0 - y0 * y0) * y1 - y0, 0.0, 0.0


def jacobian(p, y0, y1, y2, y3, J):
    """Van der Pol's Jacobian at one state into ``J[:2, :2]``."""
    J[0, 0], J[0, 1] = 0.0, 1.0
    J[1, 0], J[1, 1] = -2.0 * p[0] * y0 * y1 - 1.0, p[0] * (1.0 - y0 * y0)


@dataclass(frozen=True)
class VanDerPol(CompiledSystem):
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
    def initial(self) -> np.ndarray:
        """(0.1, 0)."""
        return np.array([0.1, 0.0])
