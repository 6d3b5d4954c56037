"""Per-robot observation vectors built from a :class:`~swarmsearch.sim.simulator.Simulator`'s state.

One robot's float32 vector, ``P`` the patch side, length ``D = 13 + P²`` (38 for the default P = 5):

- ``[0:2]`` x, y: position normalised to the arena window, ``2 (x - x0) / (x1 - x0) - 1``, in [-1, 1]
  (unbounded arenas: not clipped, and the Box is open there);
- ``[2:4]`` cos θ, sin θ: the heading;
- ``[4:8]`` ``tanh(x_i / state_scale)`` of the first up to 4 components of the robot's controller
  state, zero-padded;
- ``[8]`` 1 while the robot is in concentric search around a found target, else 0;
- ``[9:11]`` dx, dy to the nearest target on the map (not hidden) that this robot does not know to be
  found, divided by the window's width and height, clipped to [-1, 1]; 0 when there is none;
- ``[11]`` 1 when there is such a target, else 0;
- ``[12:12+P²]`` the team's coverage map in the P × P cells centred on the robot's cell, row by row
  from the lowest y, each row by increasing x: 1 covered, 0 not yet; cells outside the grid or not in
  free space count as covered (1);
- ``[12+P²]`` robots within communication range, divided by N - 1 (0 for a single robot).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SwarmsearchError

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.simulator import Simulator

__all__ = ["ObservationBuilder", "FIELDS"]

#: ``(name, width)`` of the observation fields in order; ``patch`` has width P².
FIELDS: tuple[tuple[str, int | None], ...] = (
    ("position", 2),
    ("heading", 2),
    ("oscillator", 4),
    ("searching", 1),
    ("target_offset", 2),
    ("target_flag", 1),
    ("patch", None),
    ("neighbours", 1),
)

_OSC_WIDTH = 4

#: The most oscillator entries (envs × robots × width) for which the observation kernel computes
#: ``tanh`` itself (beyond, numpy's vectorised ``tanh`` is cheaper); see
#: :mod:`swarmsearch.environment.observation_kernel`.
KERNEL_TANH_MAX = 256


class ObservationBuilder:
    """Builds the observations of every robot of every env of a simulator at once.

    Args:
        sim: the simulator (its arena, grid, scenario and robot count fix the layout).
        state_scale: divisor inside ``tanh`` for the oscillator entries (> 0).
        patch: side P of the local coverage patch, odd and >= 1.

    Attributes:
        size: D, the length of one robot's vector.
        slices: ``{field name: slice}`` into the vector.
        low, high: ``(D,)`` float32 bounds of the observation Box.
    """

    def __init__(self, sim: "Simulator", state_scale: float = 10.0, patch: int = 5):
        from ..sim.arguments import bounded_whole, number

        state_scale = number("state_scale", state_scale, 0.0)
        if state_scale <= 0:
            raise SwarmsearchError(f"state_scale must be a positive number, got {state_scale!r}")
        p = bounded_whole("patch", patch, 1, "patch")  # before the (E, N, P^2) patch arrays are allocated
        if p % 2 == 0:
            raise SwarmsearchError(f"patch must be an odd whole number >= 1, got {patch!r}")
        patch = p
        self.state_scale = state_scale
        self.patch = int(patch)
        self.slices: dict[str, slice] = {}
        start = 0
        for name, width in FIELDS:
            w = self.patch**2 if width is None else width
            self.slices[name] = slice(start, start + w)
            start += w
        self.size = start
        x0, y0, x1, y1 = sim.arena.bounds
        self._lo = np.array([x0, y0], dtype=float)
        self._span = np.array([x1 - x0, y1 - y0], dtype=float)
        self._unbounded = bool(sim.arena.unbounded)
        self.low = np.zeros(self.size, dtype=np.float32)
        self.high = np.ones(self.size, dtype=np.float32)
        for name in ("position", "heading", "oscillator", "target_offset"):
            self.low[self.slices[name]] = -1.0
        if self._unbounded:
            self.low[self.slices["position"]] = -np.inf
            self.high[self.slices["position"]] = np.inf
        h = self.patch // 2
        ox, oy = np.meshgrid(np.arange(-h, h + 1), np.arange(-h, h + 1))
        self._stencil = np.stack([ox.ravel(), oy.ravel()], axis=1)  # (P², 2), rows of increasing y
        k = sim.discovery.n_targets
        self._target_centres = sim.discovery.centres[:k]
        self._target_on_map = ~sim.discovery.hidden[:k]
        # the patch lookup: a padded copy of the grid mapping cells to flat free-cell indices (-1 outside
        # the grid or off the free space), and the stencil as flat offsets into it
        g = sim.grid
        self._pad = pad = 2 * h + 1
        self._pnx = g.nx + 2 * pad
        padded = np.full((g.ny + 2 * pad, self._pnx), -1, dtype=np.int64)
        padded[pad:pad + g.ny, pad:pad + g.nx] = np.where(g.free_mask, np.arange(g.n_cells), -1).reshape(g.ny, g.nx)
        self._padded = padded.ravel()
        self._stencil_flat = self._stencil[:, 1] * self._pnx + self._stencil[:, 0]          # (P²,)
        self._clip = np.array([g.nx - 1 + h + 1, g.ny - 1 + h + 1], dtype=np.int64)
        self._pos0 = self.slices["position"].start
        self._osc0 = self.slices["oscillator"].start
        self._search = self.slices["searching"].start
        self._patch_sl = self.slices["patch"]
        self._nb = self.slices["neighbours"].start
        self._clip_lo = np.full(2, -(pad - h), dtype=np.int64)
        self._grid = np.array([g.origin[0], g.origin[1], g.cell_size], dtype=float)
        from ..compiled import BoundKernel
        from .observation_kernel import observation_kernel

        self._kernel = BoundKernel(observation_kernel)
        self._no_counts = np.zeros((sim.n_envs, sim.n_robots), dtype=np.int64)
        #: the neighbour field's divisor: the other robots (0 leaves the field 0: one robot, or no radio)
        self._others = float(sim.n_robots - 1) if sim.n_robots >= 2 and sim.scenario.comms.range > 0 else 0.0
        # the oscillator field of every group: numpy's tanh, bit for bit. When every group is compiled
        # with the same width, the kernel writes it: for a small batch with libm's tanh where that is
        # certain to round like numpy's (see observation_kernel; one numpy call in context costs more
        # than the kernel's few values), else copied from numpy's vectorised tanh of the step's packed
        # states; otherwise group by group after the kernel
        compiled = getattr(sim.model, "compiled", (False,) * len(sim.group_slices))
        self._tanh_groups = [(gi, min(sim.states[gi].shape[-1], _OSC_WIDTH)) for gi in range(len(sim.group_slices))]
        widths = {w for _, w in self._tanh_groups}
        self._tanh_packed = widths.pop() if all(compiled) and len(widths) == 1 else 0
        #: whether the kernel computes the oscillator field itself (a small batch, see above)
        self._own_tanh = bool(self._tanh_packed) and sim.n_envs * sim.n_robots * self._tanh_packed <= KERNEL_TANH_MAX
        #: (N,) the oscillator components the kernel writes (0: filled group by group)
        self._widths = np.full(sim.n_robots, self._tanh_packed, dtype=np.int64)
        self._tanh_buf = np.zeros(sim.state.x.shape if self._tanh_packed else (sim.n_envs, sim.n_robots, 1))
        self._ints = np.array([not self._unbounded, self._pnx, self._pad, self._pos0, self._patch_sl.start,
                               self._osc0, self._nb, self._search, self._own_tanh], dtype=np.int64)
        self._pack = None  # the kernel's ObsPack, made on the first build (copies make their own)
        self._shape = (sim.n_envs, sim.n_robots, self.size)

    def __getstate__(self) -> dict:
        """Copies and pickles leave the compiled :class:`~swarmsearch.environment.observation_kernel.ObsPack`
        behind (made again on the first build)."""
        state = self.__dict__.copy()
        state["_pack"] = None
        return state

    def _make_pack(self):
        from .observation_kernel import obs_pack

        self._pack_args = (self._lo, self._span, self._grid, self._padded, self._stencil_flat, self._clip_lo,
                           self._clip, self._widths, self._tanh_buf, self._ints, self._others, self.state_scale)
        self._pack = obs_pack(*self._pack_args)
        return self._pack

    def build(self, sim: "Simulator") -> np.ndarray:
        """The observations of all robots.

        Args:
            sim: the simulator the builder was made for, in its current state.

        Returns:
            ``(E, N, D)`` float32, a new array.
        """
        from .observation_kernel import observe

        pack = self._pack or self._make_pack()
        state = sim.state
        out = np.empty(self._shape, dtype=np.float32)  # the kernel zeroes it; float64 values are rounded on assignment
        if self._tanh_packed and not self._own_tanh:
            self._numpy_tanh(state.x)
        if not observe(self._kernel.call, pack, self._pack_args, state.positions, state.theta, state.covered,
                       sim.comms.counts_for(state.positions) if self._others else self._no_counts,
                       sim.discovery.searching, state.x, out):
            # a value of libm's tanh that numpy's might round to another float32: the field from numpy
            w, o0 = self._tanh_packed, self._osc0
            out[:, :, o0:o0 + w] = self._numpy_tanh(state.x)[..., :w]
        if not self._tanh_packed:
            o0 = self._osc0
            for gi, w in self._tanh_groups:
                out[:, sim.group_slices[gi], o0:o0 + w] = np.tanh(sim.states[gi][..., :w] / self.state_scale)
        if len(self._target_centres):
            out[..., self.slices["target_offset"]], out[..., self.slices["target_flag"]] = self._nearest_target(sim)
        return out

    def _numpy_tanh(self, x: np.ndarray) -> np.ndarray:
        """``tanh(x / state_scale)`` of the packed states ``(E, N, 4)`` by numpy, into the buffer the
        kernel copies from (returned)."""
        buf = self._tanh_buf
        np.divide(x, self.state_scale, buf)
        return np.tanh(buf, buf)

    def _nearest_target(self, sim: "Simulator") -> tuple[np.ndarray, np.ndarray]:
        """``((E, N, 2) offsets, (E, N, 1) flags)``."""
        E, N = sim.n_envs, sim.n_robots
        if len(self._target_centres) == 0:
            return np.zeros((E, N, 2)), np.zeros((E, N, 1))
        targets = sim.discovery.positions[:, None, : len(self._target_centres)]  # (E, 1, K, 2): targets move
        rel = targets - sim.positions[:, :, None, :]                            # (E, N, K, 2)
        candidate = self._target_on_map[None, None] & ~sim.discovery.known       # (E, N, K)
        dist = np.where(candidate, np.hypot(rel[..., 0], rel[..., 1]), np.inf)
        k = dist.argmin(axis=-1)                                                # (E, N)
        any_ = candidate.any(axis=-1)
        nearest = np.take_along_axis(rel, k[..., None, None], axis=2)[:, :, 0]   # (E, N, 2)
        offset = np.where(any_[..., None], np.clip(nearest / self._span, -1.0, 1.0), 0.0)
        return offset, any_[..., None].astype(float)

