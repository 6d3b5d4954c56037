"""The embedding of an oscillator into a robot's heading (eqs. 7–10, DESIGN §2).

A robot's heading is ``theta = sigma * gain * raw + phi`` where ``raw`` is read off the oscillator
state and ``(sigma, phi)`` is the robot's mirror parity, changed only by walls (see
:mod:`swarmsearch.world.arena`). Three ways to read ``raw``:

* ``state``: ``raw = x[k]`` (the paper's and Nakamura's choice: the heading *is* a state variable);
* ``phase``: ``raw = atan2(x[j], x[i])``, the polar angle of the trajectory in the plane (i, j);
* ``velocity``: ``raw = atan2(dx[j], dx[i])``, the direction of motion of the oscillator in that
  plane (the paper's "chaotic trajectory in any plane").

Both laws are compiled per robot for other compiled code to call: :func:`raw_angle` (mode by code,
:data:`MODE_CODES`) and :func:`embed`, which is also plain numpy over arrays of any broadcastable
shapes (the same operations, so the same bits, with nothing to compile); :meth:`HeadingMap.raw` runs
:func:`raw_angle` over a batch (in state mode it returns the component itself, a view).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numba.extending import register_jitable

from ..errors import ScenarioError

__all__ = ["HEADING_MODES", "MODE_CODES", "HeadingMap", "embed", "raw_angle", "raw_angles"]

HEADING_MODES = ("state", "phase", "velocity")
#: Heading modes by the code the compiled functions take.
MODE_CODES = {"state": 0, "phase": 1, "velocity": 2}


@njit(cache=True, error_model="numpy")
def raw_angle(mode: int, xk: float, xi: float, xj: float, dxi: float, dxj: float) -> float:
    """Raw heading angle of one oscillator state, from the components its mode reads.

    Args:
        mode: :data:`MODE_CODES` value.
        xk: component ``k`` of the state (state mode).
        xi, xj: components ``i``, ``j`` of the state (phase mode).
        dxi, dxj: components ``i``, ``j`` of its time derivative (velocity mode).

    Returns:
        ``x[k]``, ``atan2(x[j], x[i])`` or ``atan2(dx[j], dx[i])`` [rad].
    """
    if mode == 0:
        return xk
    if mode == 1:
        return math.atan2(xj, xi)
    return math.atan2(dxj, dxi)


@register_jitable(error_model="numpy")
def embed(sigma, gain, raw, phi):
    """The heading ``theta = sigma * gain * raw + phi`` [rad] of a robot with mirror parity ``(sigma, phi)``:
    floats in compiled code, floats or broadcastable arrays (e.g. ``(E, N)``, ``(N,)``) from Python."""
    return sigma * gain * raw + phi


@njit(cache=True, error_model="numpy")
def raw_angles(mode: int, index: int, i: int, j: int, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """:func:`raw_angle` of every row of ``x`` ``(R, d)`` with component ``index`` and plane ``(i, j)``
    (``dx`` ``(R, d)`` in velocity mode, else any 2-D array); returns ``(R,)``."""
    out = np.empty(x.shape[0])
    for r in range(x.shape[0]):
        if mode == 2:
            out[r] = raw_angle(mode, 0.0, 0.0, 0.0, dx[r, i], dx[r, j])
        else:
            out[r] = raw_angle(mode, x[r, index], x[r, i], x[r, j], 0.0, 0.0)
    return out


@dataclass(frozen=True)
class HeadingMap:
    """How to read a raw angle off an oscillator state.

    Attributes:
        mode: one of :data:`HEADING_MODES`.
        index: component ``k`` for ``state`` mode.
        plane: components ``(i, j)`` for ``phase`` and ``velocity`` modes.
    """

    mode: str
    index: int
    plane: tuple[int, int]

    def __post_init__(self) -> None:
        if self.mode not in HEADING_MODES:
            raise ScenarioError(f"heading.mode: unknown mode {self.mode!r}; expected one of {HEADING_MODES}")

    @classmethod
    def for_system(cls, system, mode: str = "state", index: int | None = None,
                   indices: tuple[int, int] | None = None, cell_dim: int | None = None) -> "HeadingMap":
        """The map with the system's defaults filled in.

        Args:
            system: an oscillator (``heading_index``, ``heading_plane``).
            mode: heading mode.
            index: state component, ``None`` for the system's default.
            indices: plane, ``None`` for the system's default.
            cell_dim: dimension of the per-robot state (a coupled network's cell), for range checks.
        """
        k = int(system.heading_index if index is None else index)
        plane = tuple(int(v) for v in (system.heading_plane if indices is None else indices))
        dim = int(cell_dim if cell_dim is not None else system.dim)
        if not 0 <= k < dim:
            raise ScenarioError(f"heading.index: {k} out of range for a state of dimension {dim}")
        if len(plane) != 2 or not all(0 <= v < dim for v in plane) or plane[0] == plane[1]:
            raise ScenarioError(f"heading.indices: {list(plane)} must be two distinct components below {dim}")
        return cls(mode, k, plane)  # type: ignore[arg-type]

    @property
    def code(self) -> int:
        """The mode's code for the compiled functions (:data:`MODE_CODES`)."""
        return MODE_CODES[self.mode]

    def raw(self, x: np.ndarray, dx: np.ndarray | None = None) -> np.ndarray:
        """Raw heading angle.

        Args:
            x: oscillator states, shape ``(..., d)``.
            dx: their time derivatives ``(..., d)``; required in ``velocity`` mode.

        Returns:
            ``(...)`` radians (unwrapped in ``state`` mode, in (-pi, pi] otherwise).
        """
        x = np.asarray(x, dtype=float)
        d = x.shape[-1]
        for k in ((self.index,) if self.mode == "state" else self.plane):
            if not -d <= k < d:
                raise IndexError(f"heading: component {k} out of range for a state of dimension {d}")
        if self.mode == "state":  # raw_angle's state branch, without a copy
            return x[..., self.index]
        index, (i, j) = self.index % d, (v % d for v in self.plane)
        if self.mode == "velocity":
            if dx is None:
                raise ValueError("velocity mode needs the derivative dx")
            d2 = np.ascontiguousarray(np.broadcast_to(dx, x.shape), dtype=float).reshape(-1, x.shape[-1])
        else:
            d2 = _NO_DX
        x2 = np.ascontiguousarray(x).reshape(-1, x.shape[-1])
        return raw_angles(self.code, index, i, j, x2, d2).reshape(x.shape[:-1])


_NO_DX = np.zeros((1, 1))
