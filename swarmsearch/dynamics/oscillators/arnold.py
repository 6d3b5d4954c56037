"""The Arnold (ABC) flow used by Nakamura & Sekiguchi's chaotic mobile robot."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledSystem

__all__ = ["Arnold", "field", "jacobian"]


def field(p, y0, y1, y2, y3):
    """The ABC flow at one state, ``p = (A, B, C)``."""
    return (p[0] * math.sin(y2) + p[2] * math.cos(y1), p[1] * math.sin(y0) + p[0] * math.cos(y2),
            p[2] * math.sin(y1) + p[1] * math.cos(y0), 0.0)


def jacobian(p, y0, y1, y2, y3, J):
    """The ABC flow's Jacobian at one state into ``J[:3, :3]`` (zero diagonal: divergence-free)."""
    J[0, 0], J[0, 1], J[0, 2] = 0.0, -p[2] * math.sin(y1), p[0] * math.cos(y2)
    J[1, 0], J[1, 1], J[1, 2] = p[1] * math.cos(y0), 0.0, -p[0] * math.sin(y2)
    J[2, 0], J[2, 1], J[2, 2] = -p[1] * math.sin(y0), p[2] * math.cos(y1), 0.0


@dataclass(frozen=True)
class Arnold(CompiledSystem):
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
    def initial(self) -> np.ndarray:
        """Nakamura's start (4, 3.5, 0)."""
        return np.array([4.0, 3.5, 0.0])
