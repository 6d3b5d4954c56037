"""The embedding of an oscillator into a robot's heading (eqs. 7–10, DESIGN §2).

A robot's heading is ``theta = sigma * gain * raw + phi`` where ``raw`` is read off the oscillator
state and ``(sigma, phi)`` is the robot's mirror parity, changed only by walls (see
:mod:`swarmsearch.world.arena`). Three ways to read ``raw``:

* ``state``: ``raw = x[k]`` (the paper's and Nakamura's choice: the heading *is* a state variable);
* ``phase``: ``raw = atan2(x[j], x[i])``, the polar angle of the trajectory in the plane (i, j);
* ``velocity``: ``raw = atan2(dx[j], dx[i])``, the direction of motion of the oscillator in that
  plane (the paper's "chaotic trajectory in any plane").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ScenarioError

__all__ = ["HEADING_MODES", "HeadingMap"]

HEADING_MODES = ("state", "phase", "velocity")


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

    def raw(self, x: np.ndarray, dx: np.ndarray | None = None) -> np.ndarray:
        """Raw heading angle.

        Args:
            x: oscillator states, shape ``(..., d)``.
            dx: their time derivatives ``(..., d)``; required in ``velocity`` mode.

        Returns:
            ``(...)`` radians (unwrapped in ``state`` mode, in (-pi, pi] otherwise).
        """
        if self.mode == "state":
            return x[..., self.index]
        i, j = self.plane
        if self.mode == "phase":
            return np.arctan2(x[..., j], x[..., i])
        if dx is None:
            raise ValueError("velocity mode needs the derivative dx")
        return np.arctan2(dx[..., j], dx[..., i])
