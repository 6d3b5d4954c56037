"""The batched simulator: E environments × N robots stepped together with numpy.

One step of robot time ``dt``, for all robots of all envs at once:

1. every group's controller gives a raw heading; ``theta = sigma * gain * raw + phi`` (eqs. 7–10);
2. the velocity ``v (cos theta, sin theta)`` is blended with the VDP fields of the targets and
   obstacles in range (eqs. 13–17, :mod:`swarmsearch.targets.search`);
3. robots in concentric search are mirror-mapped inside their search disk; then every step is
   mirror-mapped off the arena's edges (eqs. 11–12, :mod:`swarmsearch.world.arena`), flipping ``(sigma, phi)``;
4. the oscillators advance by ``time_scale * dt`` (coupled across robots where the scenario says);
5. coverage is marked, targets are detected, knowledge spreads over the communication graph.

The position update is first order in the heading (the step is the chord ``v dt`` along the heading
at the start of the step); its length is exactly ``v dt`` and is preserved by the mirror mapping.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass

import numpy as np

from ..dynamics import integrate
from ..dynamics import oscillators as osc
from ..world.arena import Arena
from ..team.comms import CommsState, spread
from ..world.coverage import CoverageGrid
from ..targets.discovery import Discovery
from ..errors import IntegrationError, SwarmsearchError, did_you_mean
from ..team.planners import Controller, make_controller
from ..schema.spec import Scenario
from ..team.steering import coverage_bias_turn

__all__ = ["BACKENDS", "Simulator", "Trajectory", "resolve_backend"]

#: Step backends: ``numpy`` (the default, the same bits everywhere), ``numba`` (compiled, the ``fast``
#: extra) and ``auto`` (numba when it is installed).
BACKENDS = ("numpy", "numba", "auto")


def resolve_backend(backend: str | None = None) -> str:
    """The backend a simulator runs on: ``"numpy"`` or ``"numba"``.

    Args:
        backend: one of :data:`BACKENDS`; ``None`` reads the environment variable
            ``SWARMSEARCH_BACKEND`` (default ``"numpy"``).

    Raises:
        SwarmsearchError: unknown name, or ``"numba"`` without numba installed.
    """
    source = "backend"
    if backend is None:
        backend, source = os.environ.get("SWARMSEARCH_BACKEND", "").strip() or "numpy", "SWARMSEARCH_BACKEND"
    if backend not in BACKENDS:
        raise SwarmsearchError(f"{source}: unknown backend {backend!r}{did_you_mean(str(backend), BACKENDS)}; "
                               f"choose from {', '.join(BACKENDS)}")
    has_numba = importlib.util.find_spec("numba") is not None
    if backend == "auto":
        return "numba" if has_numba else "numpy"
    if backend == "numba" and not has_numba:
        raise SwarmsearchError(f"{source}: backend 'numba' needs numba (pip install 'swarmsearch[fast]')")
    return backend


@dataclass(frozen=True)
class Trajectory:
    """Recorded samples of a run.

    Attributes:
        t: ``(T,)`` times [s].
        positions: ``(T, E, N, 2)``.
        headings: ``(T, E, N)`` radians.
        coverage: ``(T, E)`` covered fraction.
        found: ``(T, E, K)`` bool.
    """

    t: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    coverage: np.ndarray
    found: np.ndarray


class Simulator:
    """Batched simulator of a scenario.

    Args:
        scenario: a validated :class:`~swarmsearch.schema.spec.Scenario` (see :func:`swarmsearch.load_scenario`).
        n_envs: number of independent environments E stepped together.
        seed: seed of the one generator of this simulator (``None``: fresh entropy). Independent streams
            are spawned from it for initial conditions, controller noise and communication, so adding
            draws to one does not shift the others.
        backend: ``"numpy"`` (default), ``"numba"`` or ``"auto"`` (see :func:`resolve_backend`); the
            compiled step does the same work and agrees with numpy to rounding.

    Attributes:
        backend: the backend in use, ``"numpy"`` or ``"numba"``.
        time: current time [s].
        steps_done: number of steps taken.
        positions: ``(E, N, 2)`` robot positions [m].
        sigma, phi: ``(E, N)`` mirror parity of each robot's heading map.
        covered: ``(E, n_cells)`` bool coverage grid; ``visits`` ``(E, n_cells)`` visit counts.
        path_length: ``(E, N)`` distance travelled [m].
        robot_map: ``(E, N, n_cells)`` bool, the coverage map each robot knows of — its own footprints,
            merged over its communication component every step when ``[comms] share_coverage`` is
            on — kept when maps are shared or a group uses ``coverage_bias``, else ``None`` (then only
            the team map ``covered`` exists).
    """

    def __init__(self, scenario: Scenario, n_envs: int = 1, seed: int | None = None,
                 backend: str | None = None):
        self.backend = resolve_backend(backend)
        self.scenario = scenario
        self.n_envs = int(n_envs)
        if self.n_envs < 1:
            raise ValueError("n_envs must be at least 1")
        self.seed = seed
        self.dt = float(scenario.sim.dt)
        self.tableau = integrate.get_tableau(scenario.sim.integrator)
        disks = tuple((o.position[0], o.position[1], o.radius) for o in scenario.vdp_obstacles)
        self.arena = Arena.from_spec(scenario.arena, extra_disks=disks)
        groups = scenario.robots
        self.group_slices: list[slice] = []
        start = 0
        for g in groups:
            self.group_slices.append(slice(start, start + g.count))
            start += g.count
        self.n_robots = start
        self.speed = np.concatenate([np.full(g.count, g.speed, float) for g in groups])
        self.gain = np.concatenate([np.full(g.count, g.heading.gain, float) for g in groups])
        self.sensor_radius = np.concatenate([np.full(g.count, g.sensor_radius, float) for g in groups])
        self.bias_gain = np.concatenate([np.full(g.count, g.coverage_bias, float) for g in groups])
        self.bias_lookahead = np.concatenate([np.full(g.count, g.bias_lookahead, float) for g in groups])
        self.bias_angle = np.concatenate([np.full(g.count, g.bias_angle, float) for g in groups])
        self._biased = bool(self.bias_gain.any())
        self.controllers: list[Controller] = []
        self._live_coupling: list[tuple[np.ndarray, float, int] | None] = []
        for g in groups:
            system, live = self._coupled_system(g)
            self.controllers.append(make_controller(g, self.tableau, system, arena=self.arena))
            self._live_coupling.append(live)
        mirror = np.concatenate([np.full(g.count, c.mirror) for g, c in zip(groups, self.controllers)])
        self._mirror = None if mirror.all() else mirror
        self.grid = CoverageGrid(self.arena.free, self.arena.bounds, scenario.sim.cell_size,
                                 float(self.sensor_radius.max()))
        self._compiled = None
        if self.backend == "numba":
            from .compiled_step import CompiledStep

            self._compiled = CompiledStep(self)
        self.reset(seed)

    # ------------------------------------------------------------------ setup
    def _coupled_system(self, group):
        """The coupled network of a hyperchaos group, and its live-coupling data when coupled over
        the communication graph: ``(edges (M, 2) local indices, strength, component index)``."""
        if group.oscillator != "hyperchaos":
            return None, None
        c = self.scenario.coupling
        params = dict(group.params)
        if c.graph == "comms":
            system = osc.make("hyperchaos", cells=group.count, coupling=c.component, strength=0.0,
                              graph="complete", **params)
            return system, (np.asarray(system.edges), float(c.strength), 0 if c.component == "x" else 1)
        graph = [tuple(e) for e in c.graph] if isinstance(c.graph, tuple) else c.graph
        system = osc.make("hyperchaos", cells=group.count, coupling=c.component, strength=c.strength,
                          graph=graph, **params)
        return system, None

    def reset(self, seed: int | None = None) -> None:
        """Restart from t = 0. A new ``seed`` reseeds; ``None`` keeps the current seed sequence, so
        ``reset()`` replays the same run."""
        if seed is not None or not hasattr(self, "_seed_seq"):
            self._seed_seq = np.random.SeedSequence(seed)
            self.seed = self._seed_seq.entropy if seed is None else seed
            self._children = tuple(self._seed_seq.spawn(3))
        init_seq, noise_seq, comms_seq = self._children
        init_rng = np.random.Generator(np.random.PCG64(init_seq))
        self.noise_rng = np.random.Generator(np.random.PCG64(noise_seq))
        comms_rng = np.random.Generator(np.random.PCG64(comms_seq))
        E, N = self.n_envs, self.n_robots
        self.time = 0.0
        self.steps_done = 0
        self.positions = np.empty((E, N, 2))
        self.states: list[np.ndarray] = []
        for g, sl, ctrl in zip(self.scenario.robots, self.group_slices, self.controllers):
            if isinstance(g.start, str):
                margin = float(min(g.sensor_radius, 0.5 * self.scenario.sim.cell_size))
                self.positions[:, sl] = self.arena.sample_free(init_rng, E * g.count, margin=margin).reshape(E, g.count, 2)
            else:
                self.positions[:, sl] = np.asarray(g.start, dtype=float)[None]
            self.states.append(ctrl.initial_state(init_rng, E, g.count))
        self.sigma = np.ones((E, N))
        self.phi = np.concatenate([np.full(g.count, g.heading.offset, float) for g in self.scenario.robots])[None].repeat(E, 0)
        self.path_length = np.zeros((E, N))
        self.bounces = np.zeros((E, N), dtype=np.int64)
        self.covered = np.zeros((E, self.grid.n_cells), dtype=bool)
        self.visits = np.zeros((E, self.grid.n_cells), dtype=np.int64)
        self._footprint = self.grid.footprint(self.positions, self.sensor_radius)
        self.grid.mark(self.covered, self.visits, self._footprint, None)
        self.robot_map = None
        if self.scenario.comms.share_coverage or self._biased:
            self.robot_map = np.zeros((E, N, self.grid.n_cells), dtype=bool)
            self._mark_robot_maps()
        self.discovery = Discovery(self.scenario, E, N, self.sensor_radius)
        c = self.scenario.comms
        self.comms = CommsState(E, N, self.discovery.n_shared, c.range, c.latency, c.drop, comms_rng)
        self.discovery.observe(self)
        self._headings = self._compute_headings()

    # ------------------------------------------------------------------ properties
    @property
    def headings(self) -> np.ndarray:
        """``(E, N)`` current headings theta [rad]."""
        return self._headings

    @property
    def coverage(self) -> np.ndarray:
        """``(E,)`` fraction of free grid cells covered so far."""
        return self.grid.fraction(self.covered)

    @property
    def found(self) -> np.ndarray:
        """``(E, K)`` bool: some robot has come within the target's radius."""
        return self.discovery.found.copy()

    @property
    def known(self) -> np.ndarray:
        """``(E, N, K)`` bool: robot n knows that target k has been found."""
        return self.discovery.known.copy()

    @property
    def events(self) -> list[dict]:
        """Records ``{"time", "env", "robot", "target", "kind"}`` in order of occurrence."""
        return self.discovery.events

    @property
    def searching(self) -> np.ndarray:
        """``(E, N)`` bool: the robot is in concentric search around a found target."""
        return self.discovery.searching.copy()

    def oscillator_state(self, group: int = 0) -> np.ndarray:
        """``(E, Ng, d)`` internal state of a robot group's controller."""
        return self.states[group]

    def comm_graph(self, env: int = 0):
        """The communication graph of one env at the current step, as a ``networkx.Graph``."""
        from ..team.comms import comm_graph

        return comm_graph(self.positions[env], self.scenario.comms.range)

    # ------------------------------------------------------------------ stepping
    def _compute_headings(self) -> np.ndarray:
        raw = np.empty((self.n_envs, self.n_robots))
        for sl, ctrl, x in zip(self.group_slices, self.controllers, self.states):
            raw[:, sl] = ctrl.raw_heading(x, self.positions[:, sl])
        return self.sigma * self.gain * raw + self.phi

    def step(self, n: int = 1, speed_scale: np.ndarray | None = None, turn: np.ndarray | None = None) -> None:
        """Advance ``n`` steps of ``dt``.

        Args:
            n: number of steps.
            speed_scale: optional ``(E, N)`` factor in [0, 1] on each robot's speed (RL actions).
            turn: optional ``(E, N)`` heading-offset rate [rad/s] added to phi (RL actions).
        """
        once = self._step_once if self._compiled is None else self._step_once_compiled
        for _ in range(int(n)):
            once(speed_scale, turn)

    def _step_once(self, speed_scale, turn) -> None:
        dt = self.dt
        E, N = self.n_envs, self.n_robots
        if self._biased:
            bias = coverage_bias_turn(self.grid, self.robot_map, self.positions, self._headings, self.bias_gain,
                                      self.bias_lookahead, self.bias_angle)
            turn = bias if turn is None else turn + bias
        if turn is not None:
            self.phi = self.phi + turn * dt
            self._headings = self._compute_headings()
        theta = self._headings
        speed = self.speed if speed_scale is None else self.speed * speed_scale
        vel = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * np.broadcast_to(speed, (E, N))[..., None]
        vel = self.discovery.field_velocity(self.positions, vel)
        start = self.positions
        target_end, parity, offset = self.discovery.confine(start, start + vel * dt)
        moved = self.arena.move_traced(start, target_end - start, self.scenario.sim.max_bounces)
        end, p2, o2 = moved.end, moved.parity, moved.offset
        parity, offset = parity * p2, p2 * offset + o2
        if self._mirror is not None:  # planners that plan around walls keep their own heading
            parity = np.where(self._mirror, parity, 1.0)
            offset = np.where(self._mirror, offset, 0.0)
        self.sigma = self.sigma * parity
        self.phi = parity * self.phi + offset
        self.bounces += moved.bounces
        self.path_length += moved.travelled
        self.positions = end
        self.time = (self.steps_done + 1) * dt
        self.steps_done += 1
        previous = self._footprint
        self._footprint = self.grid.footprint(self.positions, self.sensor_radius)
        self.grid.mark(self.covered, self.visits, self._footprint, previous)
        self.discovery.observe(self)
        if self.robot_map is not None:
            self._mark_robot_maps()
            if self.scenario.comms.share_coverage and self.comms.last_labels is not None:
                self.robot_map = spread(self.robot_map, self.comms.last_labels)
        pairs = self.comms.last_pairs
        for gi, (sl, ctrl) in enumerate(zip(self.group_slices, self.controllers)):
            with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is reported just below
                self.states[gi] = ctrl.advance(self.states[gi], dt, self.noise_rng, self._coupling_term(gi, sl, pairs),
                                               positions=self.positions[:, sl])
        for x, ctrl in zip(self.states, self.controllers):
            if not np.isfinite(x).all():
                name = getattr(getattr(ctrl, "system", None), "name", type(ctrl).__name__)
                raise IntegrationError(f"{name}: state became non-finite at t={self.time:g} s; "
                                       f"dt={dt:g} (time_scale included) is too large for {self.tableau.name}")
        self._headings = self._compute_headings()

    def _step_once_compiled(self, speed_scale, turn) -> None:
        """:meth:`_step_once` with the move, reflection, coverage and oscillators in one compiled call."""
        cs = self._compiled
        dt = self.dt
        E, N = self.n_envs, self.n_robots
        cs.pack(self)
        if self._biased:
            bias = coverage_bias_turn(self.grid, self.robot_map, self.positions, self._headings, self.bias_gain,
                                      self.bias_lookahead, self.bias_angle)
            turn = bias if turn is None else turn + bias
        disc = self.discovery
        if cs.discovery is not disc:
            cs.discovery, cs.has_field = disc, bool(disc.has_field.any())
        bent = cs.has_field or bool(disc.searching.any())
        kernel_turn = turn is not None and cs.all_compiled and not bent
        if turn is not None and not kernel_turn:
            self.phi = self.phi + turn * dt
            self._headings = self._compute_headings()
        start = self.positions
        cpar, coff, delta = cs.ones, cs.zeros, cs.no_delta
        if bent:
            theta = self._headings
            speed = self.speed if speed_scale is None else self.speed * speed_scale
            vel = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * np.broadcast_to(speed, (E, N))[..., None]
            vel = disc.field_velocity(start, vel)
            target_end, cpar, coff = disc.confine(start, start + vel * dt)
            delta = np.ascontiguousarray(target_end - start)
        scale = cs.ones if speed_scale is None else _as_en(speed_scale, E, N)
        turn_in = _as_en(turn, E, N) if kernel_turn else cs.zeros
        flags_in = cs.flags_in
        flags_in[0], flags_in[1], flags_in[2] = speed_scale is not None, kernel_turn, bent
        end = np.empty((E, N, 2))
        sigma, phi, theta = np.empty((E, N)), np.empty((E, N)), np.empty((E, N))
        travelled, contact, before, nbs = cs.travelled, cs.contact, cs.before, cs.nbs  # scratch
        fp_new = np.empty_like(self._footprint)
        x_out = np.empty_like(cs.x)
        flags = cs.flags_out
        flags[:] = 0
        cs.kernel((start, self._headings, self.sigma, self.phi, self.speed, scale, turn_in, delta, cpar, coff,
                    cs.mirror, flags_in, dt, int(self.scenario.sim.max_bounces), cs.walls, cs.wi, cs.wf,
                    cs.cell_start, cs.cell_walls, cs.clear, cs.gf, cs.gi, cs.r2, cs.padded, cs.offsets,
                    self.covered, self.visits, self._footprint, fp_new, cs.rgroup, cs.gtab, cs.gpar, cs.gh,
                    self.gain, cs.x, x_out, cs.A, cs.b, end, sigma, phi, theta, nbs, self.bounces,
                    self.path_length, travelled, contact, before, flags))
        if flags[0]:
            raise SwarmsearchError("Arena.move: non-finite start or delta")
        if flags[1]:  # the safety rule for robots that bounced, then their coverage
            idx = np.flatnonzero(nbs.reshape(-1))
            flat_end, flat_trav = end.reshape(-1, 2), travelled.reshape(-1)
            bad = idx[~self.arena.contains_fast(flat_end[idx])]
            if len(bad):
                cs.repair(flat_end, flat_trav, bad, contact.reshape(-1, 2), before.reshape(-1, 2),
                        np.reshape(start, (-1, 2)), self.arena._ws.back, self.arena.contains_fast)
            e, n = np.divmod(idx, N)
            cs.cover_kernel(e, n, end, self.path_length, travelled, cs.gf, cs.gi, cs.r2, cs.padded, cs.offsets,
                         self.covered, self.visits, self._footprint, fp_new)
        self.sigma, self.phi, self.positions = sigma, phi, end
        self.time = (self.steps_done + 1) * dt
        self.steps_done += 1
        self._footprint = fp_new
        disc.observe(self)
        if self.robot_map is not None:
            self._mark_robot_maps()
            if self.scenario.comms.share_coverage and self.comms.last_labels is not None:
                self.robot_map = spread(self.robot_map, self.comms.last_labels)
        cs.adopt(self, x_out)
        pairs = self.comms.last_pairs
        compiled = cs.compiled_list
        for gi, (sl, ctrl) in enumerate(zip(self.group_slices, self.controllers)):
            if compiled[gi]:
                continue
            with np.errstate(over="ignore", invalid="ignore"):
                self.states[gi] = ctrl.advance(self.states[gi], dt, self.noise_rng, self._coupling_term(gi, sl, pairs),
                                               positions=self.positions[:, sl])
        for gi, (sl, x, ctrl) in enumerate(zip(self.group_slices, self.states, self.controllers)):
            ok = flags[cs.flag_slot[gi]] if compiled[gi] else np.isfinite(x).all()
            if not ok:
                name = getattr(getattr(ctrl, "system", None), "name", type(ctrl).__name__)
                raise IntegrationError(f"{name}: state became non-finite at t={self.time:g} s; "
                                       f"dt={dt:g} (time_scale included) is too large for {self.tableau.name}")
            if not compiled[gi]:
                theta[:, sl] = self.sigma[:, sl] * self.gain[sl] * ctrl.raw_heading(x, self.positions[:, sl]) \
                    + self.phi[:, sl]
        self._headings = theta

    def _mark_robot_maps(self) -> None:
        """Each robot marks its own footprint on its own coverage map."""
        fp = self._footprint
        valid = fp >= 0
        e, n, _ = np.nonzero(valid)
        self.robot_map[e, n, fp[valid]] = True

    def _coupling_term(self, gi: int, sl: slice, pairs):
        live = self._live_coupling[gi]
        if live is None or pairs is None:
            return None
        edges, strength, comp = live
        env, i, j = pairs
        inside = (i >= sl.start) & (i < sl.stop) & (j >= sl.start) & (j < sl.stop)
        env, a, b = env[inside], i[inside] - sl.start, j[inside] - sl.start
        n = sl.stop - sl.start
        lookup = np.full((n, n), -1, dtype=np.int64)
        lookup[edges[:, 0], edges[:, 1]] = np.arange(len(edges))
        lookup[edges[:, 1], edges[:, 0]] = np.arange(len(edges))
        weights = np.zeros((self.n_envs, len(edges)))
        weights[env, lookup[a, b]] = 1.0
        from ..dynamics.oscillators.coupled import diffusive_coupling

        def term(x: np.ndarray) -> np.ndarray:
            out = np.zeros_like(x)
            out[..., comp] = diffusive_coupling(x, edges, weights, strength)
            return out

        return term

    # ------------------------------------------------------------------ recording
    def run(self, n_steps: int, record_every: int = 1, progress: bool = False) -> Trajectory:
        """Step exactly ``n_steps`` times, sampling the start, every ``record_every`` steps, and the
        last step (also when ``n_steps`` is not a multiple of ``record_every``).

        Returns:
            The :class:`Trajectory` of the samples.
        """
        n_steps, record_every = int(n_steps), max(1, int(record_every))
        chunks = [record_every] * (n_steps // record_every)
        if n_steps % record_every:
            chunks.append(n_steps % record_every)
        samples = len(chunks) + 1
        E, N = self.n_envs, self.n_robots
        K = self.discovery.n_targets
        t = np.empty(samples)
        pos = np.empty((samples, E, N, 2))
        head = np.empty((samples, E, N))
        cov = np.empty((samples, E))
        found = np.empty((samples, E, K), dtype=bool)
        bar = _progress(samples - 1) if progress else None

        def record(s: int) -> None:
            t[s], pos[s], head[s], cov[s], found[s] = self.time, self.positions, self.headings, self.coverage, self.discovery.found

        record(0)
        for s, chunk in enumerate(chunks, start=1):
            self.step(chunk)
            record(s)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        return Trajectory(t, pos, head, cov, found)


def _as_en(values, n_envs: int, n_robots: int) -> np.ndarray:
    """A per-robot action as a contiguous ``(E, N)`` float array."""
    if isinstance(values, np.ndarray) and values.shape == (n_envs, n_robots) and values.dtype == np.float64:
        return np.ascontiguousarray(values)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n_envs, n_robots)))


def _progress(total: int):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the dev extra
        return None
    return tqdm(total=total, unit="sample", leave=False, mininterval=0.5)
