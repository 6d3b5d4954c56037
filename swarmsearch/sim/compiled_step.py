"""The packed arrays of one simulator for the compiled step (:mod:`swarmsearch.sim.kernels`).

Imported only with ``backend="numba"``: it builds, once per simulator, the read-only arrays the kernel
reads (walls, grids, groups, tableau) and keeps the state buffer of the groups it advances.
"""

from __future__ import annotations

import numpy as np

from .kernels import KERNELS, KINDS, MODES, W_COLS, cover_kernel

__all__ = ["CompiledStep"]


class CompiledStep:
    """The packed, read-only arrays of one simulator for :func:`step_kernel`, and its state buffer.

    Args:
        sim: a :class:`~swarmsearch.sim.simulator.Simulator` (its arena, grid, groups and tableau).

    Attributes:
        compiled: ``(G,)`` bool, which robot groups the kernel advances (the others stay on numpy).
        all_compiled: every group is advanced by the kernel.
    """

    def __init__(self, sim) -> None:
        from ..dynamics.oscillators import registry
        from ..team.planners import OscillatorController

        ws = sim.arena._ws
        self.walls = np.ascontiguousarray(np.column_stack(
            [ws.a, ws.s, ws.cos2, ws.sin2, ws.alpha2, ws.ext, ws.neg_tol]).reshape(-1, W_COLS), dtype=float)
        self.wi = np.array([int(ws.use_grid), ws.shape[0], ws.shape[1], ws.clear_shape[0], ws.clear_shape[1]],
                           dtype=np.int64)
        self.wf = np.array([ws.back, ws.origin[0], ws.origin[1], ws.cell, ws.clear_origin[0], ws.clear_origin[1],
                            ws.clear_cell], dtype=float)
        self.cell_start = np.ascontiguousarray(ws.cell_start, dtype=np.int64)
        self.cell_walls = np.ascontiguousarray(ws.cell_walls, dtype=np.int64)
        self.clear = np.ascontiguousarray(ws.clear, dtype=np.uint8)
        g = sim.grid
        self.gf = np.array([g.origin[0], g.origin[1], g.cell_size], dtype=float)
        self.gi = np.array([g.nx, g.ny, g._pnx, g._pad, g._reach], dtype=np.int64)
        self.r2 = np.asarray(sim.sensor_radius, dtype=float) ** 2
        self.padded = np.ascontiguousarray(g._padded, dtype=np.int64)
        self.offsets = np.ascontiguousarray(g._offsets, dtype=np.int64)
        n = sim.n_robots
        self.mirror = np.ones(n, np.uint8) if sim._mirror is None else np.asarray(sim._mirror, np.uint8)
        self.A = np.ascontiguousarray(sim.tableau.a, dtype=float)
        self.b = np.ascontiguousarray(sim.tableau.b, dtype=float)
        pattern = np.zeros((4, 4), dtype=bool)
        pattern[1, 0] = pattern[2, 1] = pattern[3, 2] = True
        self.rk4 = bool(self.A.shape == (4, 4) and np.array_equal(self.A != 0, pattern) and np.all(self.b != 0))
        builtin = {name: registry.get_class(name) for name in KINDS}
        self.rgroup = np.full(n, -1, dtype=np.int64)
        rows, pars, steps, compiled = [], [], [], []
        for gi_, (sl, ctrl) in enumerate(zip(sim.group_slices, sim.controllers)):
            system = getattr(ctrl, "system", None)
            name = getattr(system, "name", None)
            ok = (type(ctrl) is OscillatorController and name in KINDS and type(system) is builtin[name]
                  and ctrl.cells == 1 and sim._live_coupling[gi_] is None)
            compiled.append(ok)
            if not ok:
                continue
            self.rgroup[sl] = len(rows)
            h = ctrl.heading
            rows.append([KINDS[name], ctrl.cell_dim, MODES[h.mode], h.index, h.plane[0], h.plane[1], sl.start])
            pars.append(_params(name, system))
            steps.append(sim.dt * ctrl.time_scale)
        self.compiled = np.array(compiled, dtype=bool)
        self._compiled_groups = [i for i, ok in enumerate(compiled) if ok]
        self.compiled_list = list(compiled)
        #: index into ``flags_out`` of each compiled group's finite flag
        self.flag_slot = [2 + int(self.rgroup[sl.start]) if ok else -1 for ok, sl in zip(compiled, sim.group_slices)]
        from ..world.reflect import _repair

        self.repair = _repair
        self.cover_kernel = cover_kernel
        kinds = {r[0] for r in rows}
        self.klit = kinds.pop() if len(kinds) == 1 else -1
        #: the kernel for these groups, called with the argument tuple of :func:`step_kernel` (no ``klit``)
        self.kernel = KERNELS[self.klit]
        self.all_compiled = bool(self.compiled.all())
        width = max([len(p) for p in pars] + [1])
        self.gtab = np.array(rows, dtype=np.int64).reshape(-1, 7)
        self.gpar = np.array([p + [0.0] * (width - len(p)) for p in pars], dtype=float).reshape(-1, width)
        self.gh = np.array(steps, dtype=float)
        self.dim = 4
        self.flags_out = np.zeros(2 + len(rows), dtype=np.int64)
        self.flags_in = np.array([0, 0, 0, int(self.rk4)], dtype=np.int64)
        self.discovery, self.has_field = None, False
        self._views: list = []
        self.x = np.zeros((0, 0, self.dim))

    def pack(self, sim) -> None:
        """Gather the compiled groups' states into one ``(E, N, 4)`` buffer and make ``sim.states``
        views of it (states set from outside since the last step are taken over)."""
        views, states = self._views, sim.states
        if len(views) == len(states) and self.x.shape[:2] == (sim.n_envs, sim.n_robots):
            for gi_ in self._compiled_groups:
                if views[gi_] is not states[gi_]:
                    break
            else:
                return
        shape = (sim.n_envs, sim.n_robots)
        self.ones, self.zeros, self.no_delta = np.ones(shape), np.zeros(shape), np.zeros(shape + (2,))
        self.travelled, self.nbs = np.zeros(shape), np.zeros(shape, dtype=np.int64)
        self.contact, self.before = np.zeros(shape + (2,)), np.zeros(shape + (2,))
        self.x = np.zeros((sim.n_envs, sim.n_robots, self.dim))
        self._views = list(sim.states)
        for gi_, (ok, sl) in enumerate(zip(self.compiled, sim.group_slices)):
            if ok:
                d = sim.states[gi_].shape[-1]
                self.x[:, sl, :d] = sim.states[gi_]
                self._views[gi_] = sim.states[gi_] = self.x[:, sl, :d]

    def adopt(self, sim, x: np.ndarray) -> None:
        """Make ``x`` the state buffer and ``sim.states`` (compiled groups) views of it."""
        self.x = x
        for gi_, (ok, sl) in enumerate(zip(self.compiled, sim.group_slices)):
            if ok:
                d = self._views[gi_].shape[-1]
                self._views[gi_] = sim.states[gi_] = x[:, sl, :d]


def _params(name: str, system) -> list[float]:
    """The flat parameter row of a compiled oscillator (see :func:`_deriv`)."""
    if name == "lorenz":
        return [system.sigma, system.rho, system.beta]
    if name == "arnold":
        return [system.A, system.B, system.C]
    if name == "rossler":
        return [system.a, system.b, system.c]
    if name == "hamilton":
        return [system.lam]
    starts, values = system._h_knots
    m, c = list(system._m), list(system._c)
    return [system.alpha, system.beta, float(len(m))] + m + c + list(starts) + list(values)
