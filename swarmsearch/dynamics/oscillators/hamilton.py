"""Hénon-Heiles, the conservative chaotic system shipped under the name ``hamilton``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledSystem

__all__ = ["HenonHeiles", "field", "jacobian"]


def field(p, y0, y1, y2, y3):
    """Hénon-Heiles at one state ``(x, y, px, py)``, ``p = (lam,)``."""
    return y2, y3, -y0 - 2.0 * p[0] * y0 * y1, -y1 - p[0] * (y0 * y0 - y1 * y1)


def jacobian(p, y0, y1, y2, y3, J):
    """Hénon-Heiles' Jacobian at one state into ``J[:4, :4]``."""
    J[0, 0], J[0, 1], J[0, 2], J[0, 3] = 0.0, 0.0, 1.0, 0.0
    J[1, 0], J[1, 1], J[1, 2], J[1, 3] = 0.0, 0.0, 0.0, 1.0
    J[2, 0], J[2, 1], J[2, 2], J[2, 3] = -1.0 - 2.0 * p[0] * y1, -2.0 * p[0] * y0, 0.0, 0.0
    J[3, 0], J[3, 1], J[3, 2], J[3, 3] = -2.0 * p[0] * y0, -1.0 + 2.0 * p[0] * y1, 0.0, 0.0


@dataclass(frozen=True)
class HenonHeiles(CompiledSystem):
    """Hénon-Heiles Hamiltonian, state ordered ``(x, y, px, py)``.

    .. math::
        H = \\tfrac12 (p_x^2 + p_y^2) + \\tfrac12 (x^2 + y^2) + \\lambda (x^2 y - y^3 / 3)

    .. math::
        x' = p_x,\\quad y' = p_y,\\quad p_x' = -x - 2 \\lambda x y,\\quad
        p_y' = -y - \\lambda (x^2 - y^2)

    Why it stands in for the paper's "Hamilton" system: the system printed in the paper
    (eq. 3) has two state variables and no explicit time dependence. By the
    Poincaré-Bendixson theorem a bounded orbit of a 2-D autonomous flow tends to an
    equilibrium or a periodic orbit, so that system cannot be chaotic. Hénon-Heiles is the
    textbook conservative (Hamiltonian) system with chaotic orbits: two degrees of
    freedom, a 4-D phase space, a 3-D energy surface, and for ``lambda = 1`` bounded
    orbits below the escape energy 1/6, chaotic in much of the surface near 1/8-1/6.
    The default start has energy 0.14 on a chaotic orbit. The robot's heading is the
    velocity angle ``atan2(py, px)`` ("phase" mode on the plane (2, 3)).

    Attributes:
        lam: strength of the cubic coupling (lambda).
    """

    name: ClassVar[str] = "hamilton"
    citation: ClassVar[str] = (
        "M. Hénon and C. Heiles, The applicability of the third integral of motion: some "
        "numerical experiments, Astron. J. 69 (1964) 73-79"
    )
    heading_index: ClassVar[int] = 2
    heading_plane: ClassVar[tuple[int, int]] = (2, 3)
    heading_mode: ClassVar[str] = "phase"

    lam: float = 1.0

    @property
    def initial(self) -> np.ndarray:
        """``(0, -0.1, px, 0)`` with ``px > 0`` set so that the energy is 0.14 (``lam = 1``).

        For another ``lam`` the same position and momentum are used; check :meth:`energy`.
        """
        x, y, py, energy = 0.0, -0.1, 0.0, 0.14
        potential = 0.5 * (x * x + y * y) + 1.0 * (x * x * y - y**3 / 3.0)
        px = float(np.sqrt(2.0 * (energy - potential) - py * py))
        return np.array([x, y, px, py])

    def energy(self, x: np.ndarray) -> np.ndarray:
        """The Hamiltonian.

        Args:
            x: states, shape ``(..., 4)``.

        Returns:
            ``H(x)``, shape ``(...)``.
        """
        x = np.asarray(x, dtype=float)
        q1, q2, p1, p2 = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
        return 0.5 * (p1 * p1 + p2 * p2) + 0.5 * (q1 * q1 + q2 * q2) + self.lam * (q1 * q1 * q2 - q2**3 / 3.0)
