"""Chua's double scroll and Suykens' n-double scroll (paper eq. 4)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...errors import OscillatorError
from .base import CompiledSystem, as_float_tuple, as_int

__all__ = ["NScroll", "Chua", "scroll_h", "scroll_h_sum", "scroll_dh", "scroll_row", "default_breakpoints",
           "scroll_segment", "scroll_h1", "field", "jacobian"]

#: Suykens & Vandewalle's slopes ``m_0..m_{2n-1}`` and breakpoints ``c_1..c_{2n-1}``.
_DEFAULTS: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {
    1: ((-1 / 7, 2 / 7), (1.0,)),
    2: ((-1 / 7, 2 / 7, -4 / 7, 2 / 7), (1.0, 2.15, 4.0)),
    3: ((-1 / 7, 2 / 7, -4 / 7, 2 / 7, -4 / 7, 2 / 7), (1.0, 2.15, 3.6, 6.2, 9.0)),
}


def scroll_segment(p, a):
    """The segment ``k`` of the n-double scroll row ``p`` that holds ``a = |x|``: ``c_k <= a < c_{k+1}``
    (``c_0 = 0``; at a breakpoint, the outer segment). Its slope is ``p[3 + k]``."""
    n_seg = int(p[2])
    k = 0
    while k < n_seg - 1 and p[3 + n_seg + k] <= a:
        k += 1
    return k


def scroll_h1(p, x):
    """The piecewise-linear characteristic ``h(x)`` of the n-double scroll row ``p`` at one point.

    ``h`` is odd with slope ``m_k`` on ``c_k <= |x| < c_{k+1}`` (``c_0 = 0``):
    ``h(x) = sign(x) (h(C_k) + m_k (|x| - C_k))`` with ``C_k`` the start of the segment of ``|x|``
    (equal to Suykens' sum ``m_{2n-1} x + 1/2 sum_i (m_{i-1} - m_i)(|x + c_i| - |x - c_i|)``).

    Args:
        p: the row ``alpha, beta, S, m (S), c (S - 1), starts (S), h(starts) (S)``.
        x: the argument.

    Returns:
        ``h(x)``.
    """
    n_seg = int(p[2])
    a = abs(x)
    k = scroll_segment(p, a)
    sgn = 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)
    return sgn * (p[3 + 3 * n_seg - 1 + k] + p[3 + k] * (a - p[3 + 2 * n_seg - 1 + k]))


def field(p, y0, y1, y2, y3):
    """The n-double scroll (Chua for n = 1) at one state: ``(alpha (y - h(x)), x - y + z, -beta y, 0)``."""
    return p[0] * (y1 - scroll_h1(p, y0)), y0 - y1 + y2, -p[1] * y1, 0.0


def jacobian(p, y0, y1, y2, y3, J):
    """The n-double scroll's Jacobian at one state into ``J[:3, :3]``; ``h'`` is the slope of the segment
    of ``|x|``, the outer one at a breakpoint."""
    J[0, 0], J[0, 1], J[0, 2] = -p[0] * p[3 + scroll_segment(p, abs(y0))], p[0], 0.0
    J[1, 0], J[1, 1], J[1, 2] = 1.0, -1.0, 1.0
    J[2, 0], J[2, 1], J[2, 2] = 0.0, -p[1], 0.0


def default_breakpoints(n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Suykens' default ``(m, c)`` for an n-double scroll.

    Args:
        n: number of double scrolls (1, 2 or 3 have defaults).

    Returns:
        ``(m, c)`` with ``2n`` slopes and ``2n - 1`` breakpoints.

    Raises:
        OscillatorError: no defaults for this ``n``.
    """
    if n not in _DEFAULTS:
        raise OscillatorError(
            f"nscroll: no default breakpoints for n={n} (defaults exist for n=1, 2, 3); "
            f"pass m ({2 * n} values) and c ({2 * n - 1} values)"
        )
    return _DEFAULTS[n]


def _knots(m: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment starts ``C = (0, c_1, ..., c_{2n-1})`` and ``h(C)``."""
    starts = np.concatenate([[0.0], c])
    values = np.concatenate([[0.0], np.cumsum(m[:-1] * np.diff(starts))])
    return starts, values


def scroll_row(alpha: float, beta: float, m: np.ndarray, c: np.ndarray, knots: tuple | None = None) -> np.ndarray:
    """The flat n-double-scroll parameter row of the compiled field.

    Args:
        alpha, beta: circuit parameters.
        m: slopes, shape ``(2n,)``.
        c: breakpoints, shape ``(2n - 1,)``, increasing.
        knots: optional precomputed ``(starts, h(starts))``, each ``(2n,)``.

    Returns:
        ``(alpha, beta, 2n, m, c, starts, h(starts))``, shape ``(3 + 8 n - 1,)`` float64.
    """
    m, c = np.asarray(m, dtype=float).ravel(), np.asarray(c, dtype=float).ravel()
    starts, values = _knots(m, c) if knots is None else knots
    return np.concatenate([[float(alpha), float(beta), float(m.shape[0])], m, c, starts, values])


def scroll_h(x: np.ndarray, m: np.ndarray, c: np.ndarray, knots: tuple | None = None) -> np.ndarray:
    """Piecewise-linear characteristic ``h(x)``.

    ``h(x) = m_{2n-1} x + 1/2 sum_{i=1}^{2n-1} (m_{i-1} - m_i)(|x + c_i| - |x - c_i|)``:
    odd, with slope ``m_k`` on ``c_k <= |x| < c_{k+1}`` (``c_0 = 0``). Evaluated segment
    by segment by the compiled :func:`scroll_h1`, which equals the sum form.

    Args:
        x: shape ``(...)``.
        m: slopes, shape ``(2n,)``.
        c: breakpoints, shape ``(2n - 1,)``, increasing.
        knots: optional precomputed ``(starts, h(starts))``, each ``(2n,)``.

    Returns:
        Shape ``(...)``.
    """
    from ..fields import evaluate_scroll_h

    return evaluate_scroll_h(scroll_row(0.0, 0.0, m, c, knots), x)


def scroll_h_sum(x: np.ndarray, m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``h(x)`` by the literal sum formula (a slower reference of :func:`scroll_h`)."""
    dm = m[:-1] - m[1:]
    xe = np.asarray(x, dtype=float)[..., None]
    return m[-1] * xe[..., 0] + 0.5 * np.sum(dm * (np.abs(xe + c) - np.abs(xe - c)), axis=-1)


def scroll_dh(x: np.ndarray, m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Derivative ``h'(x)``: the slope ``m_k`` of the segment that contains ``|x|``.

    At a breakpoint the outer slope is returned.

    Args:
        x: shape ``(...)``.
        m: slopes, shape ``(2n,)``.
        c: breakpoints, shape ``(2n - 1,)``, increasing.

    Returns:
        Shape ``(...)``.
    """
    return m[np.searchsorted(c, np.abs(x), side="right")]


@dataclass(frozen=True)
class NScroll(CompiledSystem):
    """Suykens' n-double scroll (a generalised Chua circuit).

    .. math::
        x' = \\alpha (y - h(x)),\\quad y' = x - y + z,\\quad z' = -\\beta y

    with ``h`` the piecewise-linear characteristic of :func:`scroll_h`.

    Attributes:
        alpha, beta: circuit parameters (paper: 9, 12.787).
        n: number of double scrolls.
        m: ``2n`` slopes ``m_0..m_{2n-1}`` (``None``: Suykens' defaults for ``n``).
        c: ``2n - 1`` breakpoints ``c_1..c_{2n-1}`` (``None``: defaults for ``n``).
    """

    name: ClassVar[str] = "nscroll"
    citation: ClassVar[str] = (
        "J. A. K. Suykens and J. Vandewalle, Generation of n-double scrolls (n = 1, 2, 3, 4, ...), "
        "IEEE Trans. Circuits Syst. I 40(11) (1993) 861-867; J. A. K. Suykens, A. Huang and "
        "L. O. Chua, A family of n-scroll attractors from a generalized Chua's circuit, "
        "AEU 51(3) (1997) 131-138"
    )
    heading_index: ClassVar[int] = 0
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    alpha: float = 9.0
    beta: float = 12.787
    n: int = 1
    m: tuple[float, ...] | None = None
    c: tuple[float, ...] | None = None

    def _validate(self) -> None:
        super()._validate()
        n = as_int(self.name, "n", self.n, 1)
        object.__setattr__(self, "n", n)
        if self.m is None or self.c is None:
            dm, dc = default_breakpoints(n)
        m = dm if self.m is None else self.m
        c = dc if self.c is None else self.c
        object.__setattr__(self, "m", as_float_tuple(self.name, "m", m, 2 * n))
        object.__setattr__(self, "c", as_float_tuple(self.name, "c", c, 2 * n - 1))
        if any(b <= a for a, b in zip(self.c, self.c[1:])) or self.c[0] <= 0:
            raise OscillatorError(f"{self.name}: breakpoints c must be positive and increasing, got {self.c}")
        object.__setattr__(self, "_m", np.array(self.m))
        object.__setattr__(self, "_c", np.array(self.c))
        object.__setattr__(self, "_h_knots", _knots(self._m, self._c))

    @property
    def initial(self) -> np.ndarray:
        """The paper's start (0.1, -0.1, 0.1)."""
        return np.array([0.1, -0.1, 0.1])

    def h(self, x: np.ndarray) -> np.ndarray:
        """The characteristic ``h(x)``, elementwise."""
        return scroll_h(x, self._m, self._c, self._h_knots)

    def row(self) -> np.ndarray:
        """The row of :func:`scroll_row` (see :data:`~swarmsearch.dynamics.oscillators.families.FAMILIES`)."""
        return scroll_row(self.alpha, self.beta, self._m, self._c, self._h_knots)


@dataclass(frozen=True)
class Chua(NScroll):
    """Chua's double scroll: the n-double scroll with ``n = 1``, ``m = (-1/7, 2/7)``,
    ``c = (1,)``, ``alpha = 9``, ``beta = 100/7``."""

    name: ClassVar[str] = "chua"
    citation: ClassVar[str] = (
        "T. Matsumoto, L. O. Chua and M. Komuro, The double scroll, IEEE Trans. Circuits Syst. "
        "32(8) (1985) 797-818"
    )

    alpha: float = 9.0
    beta: float = 100.0 / 7.0
    n: int = 1
    m: tuple[float, ...] | None = None
    c: tuple[float, ...] | None = None

    @property
    def initial(self) -> np.ndarray:
        """A point on the double-scroll attractor (reached from (0.1, -0.1, 0.1) after t = 100)."""
        return np.array(_CHUA_START)


_CHUA_START = (0.0223, 0.2109, -0.5053)
