"""The batched simulator: E environments × N robots, one compiled step for all of them.

One step of robot time ``dt``, for all robots of all envs at once:

1. every group's controller gives a raw heading; ``theta = sigma * gain * raw + phi`` (eqs. 7–10);
2. the velocity ``v (cos theta, sin theta)`` is blended with the VDP fields of the targets and
   obstacles in range (eqs. 13–17, :mod:`swarmsearch.targets.search`);
3. robots in concentric search are mirror-mapped inside their search disk; then every step is
   mirror-mapped off the arena's edges (eqs. 11–12, :mod:`swarmsearch.world.mirror`), flipping ``(sigma, phi)``;
4. the oscillators advance by ``time_scale * dt`` (coupled across robots where the scenario says);
5. coverage is marked, targets are detected, knowledge spreads over the communication graph.

Steps 1–4 and the coverage marks run in one compiled call (:func:`swarmsearch.sim.move.move` over the
:class:`~swarmsearch.sim.model.Model` and the :class:`~swarmsearch.sim.state.State`); a heading source
the kernel does not know (a baseline planner, a coupled network, a user's own oscillator) steps through
its controller's ``advance``/``raw_heading`` (:class:`swarmsearch.team.planners.Controller`, the one
plug-in interface) and hands the kernel its heading.

The position update is first order in the heading (the step is the chord ``v dt`` along the heading
at the start of the step); its length is exactly ``v dt`` and is preserved by the mirror mapping.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..dynamics import integrate
from ..errors import IntegrationError, SwarmsearchError
from ..schema.spec import Scenario
from ..targets.discovery import Discovery
from ..targets.motion import TargetMotion, motion_table
from ..team.comms import CommsState, spread
from ..team.drive import build_drive, new_drive_state
from ..team.heading import embed
from ..team.planners import Controller, make_controller
from ..team.steering import coverage_bias_turn
from ..team.odometry import Odometry
from ..team.reports import PositionReports
from ..team.strategies import Strategies
from ..team.streams import EnvStreams
from ..world.arena import Arena
from ..world.coverage import CoverageGrid
from ..world.idleness import Patrol, patrol_table
from .arguments import checked_already, fits_in_memory, real_array, whole
from .backend import BACKENDS, resolve_backend
from .contacts import CONTACT_PASSES, START_PASSES, ContactSolver
from .coupling import LiveCoupling, advance_network, compiled_network, coupled_system, coupling_term
from .kernels import KERNELS, STATE_DIM, StepActions
from .model import build_model
from .pack import StepPack, step_pack
from .recording import Trajectory, record
from .seeds import check_seed, env_children, generator, motion_keys, odometry_streams, report_streams, sense_streams
from .state import State
from .move import BoundKernel, move, new_scratch

__all__ = ["BACKENDS", "CONTACT_PASSES", "START_PASSES", "Simulator", "Trajectory", "resolve_backend"]

class Simulator:
    """Batched simulator of a scenario.

    Args:
        scenario: a validated :class:`~swarmsearch.schema.spec.Scenario` (see :func:`swarmsearch.load_scenario`).
        n_envs: number of independent environments E stepped together.
        seed: seed of the one generator of this simulator (``None``: fresh entropy). Independent streams
            are spawned from it for initial conditions, controller noise and communication, so adding
            draws to one does not shift the others. A sequence of E ints seeds each env on its own:
            env ``e`` then runs exactly like ``Simulator(scenario, n_envs=1, seed=seed[e])``, and
            :meth:`reset_envs` can restart some envs while the others go on.
        backend: kept for old callers; the step is compiled whatever it says (see :func:`resolve_backend`).

    Attributes:
        model: the static :class:`~swarmsearch.sim.model.Model`; state: the :class:`~swarmsearch.sim.state.State`.
        time: current time [s] since the last :meth:`reset`.
        steps_done: number of steps taken since the last :meth:`reset`.
        env_steps: ``(E,)`` int, steps each env has taken since it was last reset (:meth:`reset_envs`).
        env_time: ``(E,)`` each env's own time [s], ``env_steps * dt``; detection, dwell timers and
            events run on it.
        positions: ``(E, N, 2)`` robot positions [m].
        sigma, phi: ``(E, N)`` mirror parity of each robot's heading map.
        covered: ``(E, n_cells)`` bool coverage grid; ``visits`` ``(E, n_cells)`` visit counts.
        path_length: ``(E, N)`` distance travelled [m].
        robot_map: ``(E, N, n_cells)`` bool, the coverage map each robot knows of — its own footprints,
            merged over its communication component every step when ``[comms] share_coverage`` is
            on — kept when maps are shared or a group uses ``coverage_bias`` or the frontier strategy, else ``None`` (then only
            the team map ``covered`` exists).
        n_covered: ``(E,)`` covered cells.
    """

    def __init__(self, scenario: Scenario, n_envs: int = 1, seed: int | None = None,
                 backend: str | None = None):
        if not isinstance(scenario, Scenario):
            raise SwarmsearchError(f"scenario must be a Scenario (swarmsearch.load_scenario(...)), "
                                   f"got {type(scenario).__name__} {scenario!r:.60}")
        self.backend = resolve_backend(backend)
        self.scenario = scenario
        self.n_envs = whole("n_envs", n_envs, 1)
        check_seed(seed, self.n_envs)
        self.seed = seed
        self.dt = float(scenario.sim.dt)
        self.tableau = integrate.get_tableau(scenario.sim.integrator)
        disks = tuple((o.position[0], o.position[1], o.radius) for o in scenario.vdp_obstacles)
        #: the robots' body radius [m] (one for the team: the walls of the centres' free space)
        self.body_radius = float(max(g.radius for g in scenario.robots))
        self.arena = Arena.from_spec(scenario.arena, extra_disks=disks, body_radius=self.body_radius)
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
        #: (N,) the standard deviation of each robot's position reports [m] (``[[robots]] report_noise``)
        self.report_noise = np.concatenate([np.full(g.count, g.report_noise, float) for g in groups])
        self.detection_probability = np.concatenate([np.full(g.count, g.detection_probability, float)
                                                     for g in groups])
        self.bias_gain = np.concatenate([np.full(g.count, g.coverage_bias, float) for g in groups])
        self.bias_lookahead = np.concatenate([np.full(g.count, g.bias_lookahead, float) for g in groups])
        self.bias_angle = np.concatenate([np.full(g.count, g.bias_angle, float) for g in groups])
        self._biased = bool(self.bias_gain.any())
        self.grid = CoverageGrid(self.arena.space, self.arena.bounds, scenario.sim.cell_size,
                                 float(self.sensor_radius.max()))
        patrol = scenario.patrol  # the patrol planners' points of interest ("cells": the free cells' centres)
        points = None if patrol is None else (self.grid.centres[self.grid.free_mask] if isinstance(patrol.points, str)
                                              else np.asarray(patrol.points, dtype=float))
        self.controllers: list[Controller] = []
        self._live_coupling: list[LiveCoupling | None] = []
        for g in groups:
            system, live = coupled_system(scenario.coupling, g)
            self.controllers.append(make_controller(g, self.tableau, system, arena=self.arena, points=points))
            self._live_coupling.append(live)
        mirror = np.concatenate([np.full(g.count, c.mirror) for g, c in zip(groups, self.controllers)])
        self.model = build_model(dt=self.dt, max_bounces=int(scenario.sim.max_bounces), arena=self.arena,
                                 grid=self.grid, tableau=self.tableau, controllers=self.controllers,
                                 group_slices=self.group_slices, live=[lv is not None for lv in self._live_coupling],
                                 speed=self.speed, gain=self.gain, sensor_radius=self.sensor_radius, mirror=mirror,
                                 drive=build_drive([g.drive for g in groups], [g.count for g in groups]))
        self._compiled_groups = [i for i, ok in enumerate(self.model.compiled) if ok]
        #: the team strategies (dispersion, territory, frontier) of ``[[robots]] strategy``
        self.strategies = Strategies(groups, self.grid, self.model.walls, scenario.comms.range, self.dt)
        #: per group, the compiled coupled network (hyperchaos) it is advanced with, else None
        self._networks = [compiled_network(ctrl) for ctrl in self.controllers]
        self._kernel = BoundKernel(KERNELS[self.model.kind])
        self._collide = scenario.sim.collisions == "reflect"
        table = motion_table(scenario.targets)
        #: the targets' motion (:class:`~swarmsearch.targets.motion.TargetMotion`), ``None`` when all are static
        self.motion = None if table is None else TargetMotion(table, self.model.walls, self.model.free,
                                                              scenario.sim.max_bounces)
        self._patrol_table = patrol_table(scenario, self.grid, self.sensor_radius)  # None: no points to patrol
        self._static_keys = tuple(vars(self)) + ("_static_keys",)  # what reset() leaves as it is
        self._fresh_sims: dict[int, Simulator] = {}
        self.reset(seed)

    def __getstate__(self) -> dict:
        """Copies and pickles leave the compiled :class:`~swarmsearch.sim.pack.StepPack` behind (the copy
        makes its own on its first step)."""
        state = self.__dict__.copy()
        state["_pack"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        """A copy's (or an unpickled) ``states`` of the compiled groups are arrays of their own (copies do
        not keep numpy views): make them views of its ``state.x`` again, or changes made to them before
        the copy's first step (a forecast's perturbation) would be lost."""
        self.__dict__.update(state)
        views, states = self.__dict__.get("_views"), self.__dict__.get("states")
        if views is None or states is None or "state" not in self.__dict__:
            return
        for gi in self._compiled_groups:
            if views[gi] is states[gi]:  # else: set from outside, taken over by _pack_states at the next step
                d = views[gi].shape[-1]
                views[gi] = states[gi] = self.state.x[:, self.group_slices[gi], :d]

    def reset(self, seed: int | Sequence[int] | None = None) -> None:
        """Restart every env from t = 0. A new ``seed`` reseeds; ``None`` keeps the current seed
        sequence(s), so ``reset()`` replays the same run.

        ``seed`` may be a sequence of E ints: env ``e`` then draws its initial conditions, controller
        noise and radio drops from streams of its own, and runs exactly like
        ``Simulator(scenario, n_envs=1, seed=seed[e])``.
        """
        check_seed(seed, self.n_envs)
        if seed is not None or not hasattr(self, "_seed_seq"):
            if seed is not None and not isinstance(seed, (int, np.integer)):
                seeds = [int(s) for s in seed]
                if len(seeds) != self.n_envs:
                    raise SwarmsearchError(f"seed: {len(seeds)} seeds given for {self.n_envs} envs")
                self.seed = seeds
                # env e's streams: the three children of SeedSequence(seeds[e]), as spawn(3) makes them
                self._seed_seq = self._children = [env_children(s) for s in seeds]
            else:
                self._seed_seq = np.random.SeedSequence(seed)
                self.seed = self._seed_seq.entropy if seed is None else seed
                self._children = tuple(self._seed_seq.spawn(3))
        if isinstance(self._children, list):  # one set of streams per env
            init = [generator(c[0].sequence()) for c in self._children]
            self.noise_rng = EnvStreams([c[1] for c in self._children])  # generators made on first draw
            comms_rng = EnvStreams([c[2] for c in self._children])
        else:
            init_seq, noise_seq, comms_seq = self._children
            init = [generator(init_seq)]
            self.noise_rng = generator(noise_seq)
            comms_rng = generator(comms_seq)
        self.sense_rng = sense_streams(self._children, self._seed_seq)
        noisy = bool((self.report_noise > 0.0).any())
        self.reports = PositionReports(self.report_noise,
                                       report_streams(self._children, self._seed_seq) if noisy else None)
        drift = np.concatenate([np.full(g.count, g.odometry_noise, float) for g in self.scenario.robots])
        #: the position estimates of the position-using planners (:mod:`swarmsearch.team.odometry`)
        self.odometry = Odometry(drift, odometry_streams(self._children, self._seed_seq) if (drift > 0).any()
                                 else None, self.n_envs)
        E, N = self.n_envs, self.n_robots
        fits_in_memory("n_envs", E, E * (24.0 * self.grid.n_cells + 512.0 * N))  # before E envs of arrays
        if self._collide:
            self._contact = ContactSolver(self.model, self.body_radius, self.speed.max(initial=0.0) * self.dt, E, N)
        self.time = 0.0
        self.steps_done = 0
        self._reset_at = np.zeros(E, dtype=np.int64)  # steps_done when each env was last reset
        x = np.zeros((E, N, STATE_DIM))
        # all envs from one stream, or one env from each
        positions, self.states = self._draw_initial(init, E // len(init))
        phi = np.concatenate([np.full(g.count, g.heading.offset, float) for g in self.scenario.robots])[None].repeat(E, 0)
        covered = np.zeros((E, self.grid.n_cells), dtype=bool)
        visits = np.zeros((E, self.grid.n_cells), dtype=np.int64)
        footprint = self.grid.footprint(positions, self.sensor_radius)
        self.grid.mark(covered, visits, footprint, None)
        keep_maps = self.scenario.comms.share_coverage or self._biased or self.strategies.needs_maps
        self.state = State(positions=positions, theta=np.zeros((E, N)), sigma=np.ones((E, N)), phi=phi, x=x,
                           path_length=np.zeros((E, N)), bounces=np.zeros((E, N), dtype=np.int64),
                           covered=covered, visits=visits, footprint=footprint,
                           anchor=np.full((E, N, 3), -1.0), n_covered=covered.sum(axis=1),
                           robot_maps=np.zeros((E, N, self.grid.n_cells) if keep_maps else (1, 1, 0), dtype=bool),
                           wall_bounces=np.zeros((E, len(self.arena.wall_names)), dtype=np.int64),
                           drive=new_drive_state(self.model.drive, np.zeros((E, N))),
                           contacts=np.zeros(E, dtype=np.int64), contact_steps=np.zeros((E, N), dtype=np.int64),
                           robot_contacts=np.zeros((E, N), dtype=np.int64))
        self._reported = self.reports.report(positions)  # the reports of the start positions
        #: visits and idleness of the points of interest (:class:`~swarmsearch.world.idleness.Patrol`), or None
        self.patrol = None if self._patrol_table is None else Patrol(self._patrol_table, positions)
        self._views: list[np.ndarray | None] = [None] * len(self.states)
        self._pack_states()
        if keep_maps:
            self._mark_robot_maps()
        self.discovery = Discovery(self.scenario, E, N, self.sensor_radius, self.detection_probability,
                                   self.sense_rng, self.dt)
        if self.motion is not None:
            self.state.targets = self.motion.start(motion_keys(self._children, self._seed_seq, E))
        c = self.scenario.comms
        self.comms = CommsState(E, N, self.discovery.n_shared, c.range, c.latency, c.drop, comms_rng)
        self.discovery.observe(self)
        self.state.theta = self._compute_headings()
        self.state.drive = new_drive_state(self.model.drive, self.state.theta)
        if self.strategies.on:
            self._strategy_state = self.strategies.new_state(positions)
        shape = (E, N)
        self._ones, self._zeros, self._no_delta = np.ones(shape), np.zeros(shape), np.zeros(shape + (2,))
        self._has_field = bool(self.discovery.has_field.any())
        self._can_search = self.discovery.n_targets > 0 and self.scenario.search.on_found != "release"
        self._scratch = new_scratch(self.model, E)
        self._pack: StepPack | None = None  # the kernel's static arguments, made on the first step
        self._last_actions: StepActions | None = None
        self._flags = {(s, k, b): np.array([s, k, b], dtype=np.int64) for s in (0, 1) for k in (0, 1) for b in (0, 1)}
        self._plain = StepActions(flags=self._flags[0, 0, 0], scale=self._ones, turn=self._zeros, delta=self._no_delta,
                                  cpar=self._ones, coff=self._zeros)

    def reset_envs(self, envs: Sequence[int] | np.ndarray, seeds: Sequence[int] | None = None) -> None:
        """Restart some envs from their own t = 0 while the others go on.

        Env ``envs[j]`` becomes exactly what env 0 of ``Simulator(scenario, n_envs=1, seed=seeds[j])`` is
        after construction — positions, oscillator states, headings, parity, coverage, visits,
        footprints, robot maps, targets found and known, searches, messages in transit on the radio,
        its random streams and its clock (:attr:`env_steps`, :attr:`env_time`); the other envs are not
        touched, so they go on exactly as in a batch that was never reset. The graph of the last radio
        update (``comms.last_pairs``, ``last_labels``) takes the fresh envs' links too.

        Args:
            envs: ``(k,)`` distinct env indices.
            seeds: ``k`` ints, the new seeds of those envs (``None``: each env's current seed again).

        Raises:
            SwarmsearchError: the simulator was not seeded per env (``seed`` a sequence of E ints), or
                bad indices or seeds.
        """
        if not isinstance(self._children, list):
            raise SwarmsearchError("reset_envs needs a simulator seeded per env (seed = a list of n_envs ints)")
        idx = np.asarray(envs, dtype=np.int64).reshape(-1)
        if len(idx) == 0:
            return
        if len(np.unique(idx)) != len(idx) or idx.min() < 0 or idx.max() >= self.n_envs:
            raise SwarmsearchError(f"reset_envs: envs must be distinct indices in 0..{self.n_envs - 1}, "
                                   f"got {idx.tolist()}")
        new_seeds = [self.seed[e] for e in idx] if seeds is None else [int(s) for s in seeds]
        if len(new_seeds) != len(idx):
            raise SwarmsearchError(f"reset_envs: {len(new_seeds)} seeds given for {len(idx)} envs")
        fresh = self._fresh_batch(len(idx))
        fresh.reset(new_seeds)
        self._take_rows(idx, fresh)

    def _fresh_batch(self, n_envs: int) -> "Simulator":
        """A simulator of ``n_envs`` envs sharing this one's model, arena and controllers (built once per
        size, then only reset)."""
        sim = self._fresh_sims.get(n_envs)
        if sim is None:
            sim = object.__new__(Simulator)
            sim.__dict__.update({k: self.__dict__[k] for k in self._static_keys})
            sim.n_envs = n_envs
            sim._fresh_sims = {}
            if len(self._fresh_sims) >= 8:
                self._fresh_sims.pop(next(iter(self._fresh_sims)))
            self._fresh_sims[n_envs] = sim
        return sim

    def _take_rows(self, idx: np.ndarray, fresh: "Simulator") -> None:
        """Make envs ``idx`` of this simulator the envs of ``fresh`` (same order)."""
        self._pack_states()
        self.state.take_rows(idx, fresh.state)
        for gi in range(len(self.states)):
            self.states[gi][idx] = fresh.states[gi]
        self.discovery.take_rows(idx, fresh.discovery)
        self.odometry.take_rows(idx, fresh.odometry)
        self.comms.take_rows(idx, fresh.comms)
        if self.patrol is not None:
            self.patrol.take_rows(idx, fresh.patrol)
        if self.strategies.on:
            self._strategy_state.take_rows(idx, fresh._strategy_state)
        pairs = [(self.noise_rng, fresh.noise_rng), (self.sense_rng, fresh.sense_rng)]
        if self.reports.on:
            pairs.append((self.reports.rng, fresh.reports.rng))
            self._reported[idx] = fresh._reported
        for streams, fresh_streams in pairs:
            for j, e in enumerate(idx):
                streams.items[e] = fresh_streams.items[j]
        for j, e in enumerate(idx):
            self.seed[e] = fresh.seed[j]
            self._children[e] = fresh._children[j]
        self._reset_at[idx] = self.steps_done
        self._last_actions = None

    def _draw_initial(self, rngs: list[np.random.Generator], rows: int) -> tuple[np.ndarray, list[np.ndarray]]:
        """The initial positions ``(k * rows, N, 2)`` and controller states (one ``(k * rows, Ng, d)`` per
        group) of ``rows`` envs from each of the ``k`` streams ``rngs``, group by group; each stream
        draws exactly what it draws alone (the free-space tests of all streams are batched)."""
        k = len(rngs)
        positions = np.empty((k * rows, self.n_robots, 2))
        states = []
        for g, sl, ctrl in zip(self.scenario.robots, self.group_slices, self.controllers):
            if isinstance(g.start, str):
                # a body's radius already keeps its centre off the walls (its free space is shrunk)
                margin = 0.0 if self.body_radius > 0 else float(min(g.sensor_radius, 0.5 * self.scenario.sim.cell_size))
                pts = self.arena.sample_free_each(rngs, rows * g.count, margin=margin)
                positions[:, sl] = pts.reshape(k * rows, g.count, 2)
            else:
                positions[:, sl] = np.asarray(g.start, dtype=float)[None]
            if k == 1:
                states.append(ctrl.initial_state(rngs[0], rows, g.count))
            elif ctrl.row_draws and rows == 1:  # one call, each env's rows from its own stream
                states.append(ctrl.initial_state(EnvStreams(rngs), k, g.count))
            else:
                states.append(np.concatenate([ctrl.initial_state(rng, rows, g.count) for rng in rngs]))
        if self._collide:
            self._contact.separate(positions)
        return positions, states

    # ------------------------------------------------------------------ state
    positions = property(lambda self: self.state.positions,
                         lambda self, v: setattr(self.state, "positions", np.ascontiguousarray(v, dtype=float)),
                         doc="``(E, N, 2)`` robot positions [m].")
    sigma = property(lambda self: self.state.sigma,
                     lambda self, v: setattr(self.state, "sigma", np.ascontiguousarray(v, dtype=float)),
                     doc="``(E, N)`` mirror parity of the heading maps.")
    phi = property(lambda self: self.state.phi,
                   lambda self, v: setattr(self.state, "phi", np.ascontiguousarray(v, dtype=float)),
                   doc="``(E, N)`` heading offsets of the heading maps [rad].")
    @property
    def covered(self) -> np.ndarray:
        """``(E, n_cells)`` bool, the team's coverage grid."""
        return self.state.covered

    @covered.setter
    def covered(self, value: np.ndarray) -> None:
        self.state.covered = np.ascontiguousarray(value, dtype=bool)
        self.state.n_covered = np.count_nonzero(value, axis=1).astype(np.int64)

    @property
    def robot_map(self) -> np.ndarray | None:
        """``(E, N, n_cells)`` bool, each robot's own coverage map (``None`` when no robot keeps one)."""
        return self.state.robot_maps if self.state.robot_maps.shape[2] else None

    @robot_map.setter
    def robot_map(self, value: np.ndarray) -> None:
        self.state.robot_maps = np.ascontiguousarray(value, dtype=bool)
    visits = property(lambda self: self.state.visits,
                      lambda self, v: setattr(self.state, "visits", np.ascontiguousarray(v, dtype=np.int64)),
                      doc="``(E, n_cells)`` visit counts.")
    path_length = property(lambda self: self.state.path_length,
                           lambda self, v: setattr(self.state, "path_length", np.ascontiguousarray(v, dtype=float)),
                           doc="``(E, N)`` distance travelled [m].")
    bounces = property(lambda self: self.state.bounces,
                       lambda self, v: setattr(self.state, "bounces", np.ascontiguousarray(v, dtype=np.int64)),
                       doc="``(E, N)`` wall reflections so far.")

    @property
    def wall_bounces(self) -> np.ndarray:
        """``(E, R)`` int, reflections per env and reflecting object, in the order of
        ``arena.wall_names`` (the outer wall ``"boundary"``, then ``"obstacles[i]"``, ...)."""
        return self.state.wall_bounces

    @property
    def _footprint(self) -> np.ndarray:
        return self.state.footprint

    @property
    def n_covered(self) -> np.ndarray:
        """``(E,)`` number of covered cells."""
        return self.state.n_covered

    def _pack_states(self) -> None:
        """Make the compiled groups' ``states`` views of ``state.x`` (states set from outside since the
        last step are taken over first)."""
        for gi in self._compiled_groups:
            if self._views[gi] is not self.states[gi]:
                sl = self.group_slices[gi]
                d = self.states[gi].shape[-1]
                self.state.x[:, sl, :d] = self.states[gi]
                self._views[gi] = self.states[gi] = self.state.x[:, sl, :d]

    def _adopt(self, x: np.ndarray) -> None:
        """Make ``x`` the packed state and the compiled groups' ``states`` views of it."""
        self.state.x = x
        for gi in self._compiled_groups:
            sl = self.group_slices[gi]
            d = self._views[gi].shape[-1]
            self._views[gi] = self.states[gi] = x[:, sl, :d]

    # ------------------------------------------------------------------ properties
    @property
    def headings(self) -> np.ndarray:
        """``(E, N)`` current headings theta [rad]."""
        return self.state.theta

    @property
    def reported_positions(self) -> np.ndarray:
        """``(E, N, 2)`` the positions the robots reported to the team after the last step (or at reset):
        each robot's position plus its ``report_noise`` (:mod:`swarmsearch.team.reports`); the positions
        themselves (the same array) when no robot's reports are noisy."""
        return self._reported if self.reports.on else self.state.positions

    @property
    def body_headings(self) -> np.ndarray:
        """``(E, N)`` the robots' own headings [rad]: those of robots with drive limits follow the chaotic
        headings :attr:`headings` at a bounded rate (:mod:`swarmsearch.team.drive`); the others are them."""
        if not self.model.drive.on[0]:
            return self.state.theta
        return np.where(self.model.drive.limited.astype(bool), self.state.drive.psi, self.state.theta)

    @property
    def _headings(self) -> np.ndarray:
        return self.state.theta

    @_headings.setter
    def _headings(self, value: np.ndarray) -> None:
        self.state.theta = np.ascontiguousarray(value, dtype=float)

    @property
    def coverage(self) -> np.ndarray:
        """``(E,)`` fraction of free grid cells covered so far."""
        return self.state.n_covered / max(self.grid.n_free, 1)

    @property
    def target_positions(self) -> np.ndarray:
        """``(E, K, 2)`` where each env's targets are now [m] (the scenario's positions for static targets)."""
        return self.discovery.positions[:, : self.discovery.n_targets].copy()

    @property
    def idleness(self) -> np.ndarray | None:
        """``(E, P)`` each point of interest's idleness now [s] (:mod:`swarmsearch.world.idleness`), or None."""
        return None if self.patrol is None else self.patrol.idleness(self.env_time)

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
    def refresh_headings(self) -> None:
        """Recompute the headings from the controllers' states, after changing ``states`` from outside
        (a step does this itself for the next step's move)."""
        self._pack_states()
        self.state.theta = self._compute_headings()

    def _compute_headings(self) -> np.ndarray:
        raw = np.empty((self.n_envs, self.n_robots))
        estimate = self.odometry.estimate(self.positions)  # what the planners know of the positions
        for sl, ctrl, x in zip(self.group_slices, self.controllers, self.states):
            raw[:, sl] = ctrl.raw_heading(x, estimate[:, sl])
        return embed(self.sigma, self.gain, raw, self.phi)

    @property
    def env_steps(self) -> np.ndarray:
        """``(E,)`` int: steps each env has taken since it was last reset (:meth:`reset`, :meth:`reset_envs`)."""
        return self.steps_done - self._reset_at

    @property
    def env_time(self) -> np.ndarray:
        """``(E,)`` each env's own time [s], ``env_steps * dt``."""
        return self.env_steps * self.dt

    def step(self, n: int = 1, speed_scale: np.ndarray | None = None, turn: np.ndarray | None = None) -> None:
        """Advance ``n`` steps of ``dt``.

        Args:
            n: number of steps.
            speed_scale: optional ``(E, N)`` factor in [0, 1] on each robot's speed (RL actions).
            turn: optional ``(E, N)`` heading-offset rate [rad/s] added to phi (RL actions).

        Raises:
            SwarmsearchError: ``n`` not a whole number >= 0; ``speed_scale`` or ``turn`` not a real,
                finite array of shape ``(E, N)`` (or broadcast to it), ``speed_scale`` outside [0, 1].
        """
        n = whole("n", n, 0)
        shape = (self.n_envs, self.n_robots)
        if speed_scale is not None:
            speed_scale = real_array("speed_scale", speed_scale, shape, 0.0, 1.0)
        if turn is not None:
            turn = real_array("turn", turn, shape)
        self.advance(n, speed_scale, turn)

    def advance(self, n: int, speed_scale: np.ndarray | None = None, turn: np.ndarray | None = None) -> None:
        """:meth:`step` without its argument checks, for adapters whose arrays are already checked:
        ``n`` an int >= 0, ``speed_scale`` and ``turn`` C-contiguous float64 ``(E, N)`` arrays (or
        ``None``), finite, ``speed_scale`` in [0, 1] (the envs clip their actions to the action box).
        Arguments of another form go through :meth:`step`'s checks; a step that the values make
        non-finite (an infinite factor, a NaN turn) is refused with the error of those checks, which names
        the argument (the hot path reads no value)."""
        shape = (self.n_envs, self.n_robots)
        if speed_scale is not None and not checked_already(speed_scale, *shape):
            speed_scale = real_array("speed_scale", speed_scale, shape, 0.0, 1.0)
        if turn is not None and not checked_already(turn, *shape):
            turn = real_array("turn", turn, shape)
        try:
            for _ in range(n):
                self._step_once(speed_scale, turn)
                if self._collide:
                    self._contact.resolve(self.state)
                if self.reports.on:
                    self._reported = self.reports.report(self.state.positions)
        except SwarmsearchError:
            if speed_scale is not None:
                real_array("speed_scale", speed_scale, shape, 0.0, 1.0)  # raises naming it where it is the cause
            if turn is not None:
                real_array("turn", turn, shape)
            raise

    def _step_once(self, speed_scale, turn) -> None:
        dt = self.dt
        E, N = self.n_envs, self.n_robots
        model, state = self.model, self.state
        self._pack_states()
        if self._biased:
            bias = coverage_bias_turn(self.grid, self.robot_map, state.positions, state.theta, self.bias_gain,
                                      self.bias_lookahead, self.bias_angle)
            turn = bias if turn is None else turn + bias
        if self.strategies.on:
            c = self.comms
            steer = self.strategies.turn(self._strategy_state, self.odometry.estimate(state.positions), state.theta,
                                         self.robot_map,
                                         c.last_pairs if c.last_labels is not None else None, c.last_labels,
                                         self.reported_positions)
            turn = steer if turn is None else turn + steer
        disc = self.discovery
        bent = self._has_field or (self._can_search and bool(disc.searching.any()))
        kernel_turn = turn is not None and model.all_compiled and not bent
        if turn is not None and not kernel_turn:
            state.phi = state.phi + turn * dt
            state.theta = self._compute_headings()
        start = state.positions
        cpar, coff, delta = self._ones, self._zeros, self._no_delta
        if bent:
            delta, cpar, coff = disc.bent_step(start, state.theta, self.speed, _as_en(speed_scale, E, N)
                                               if speed_scale is not None else None, dt)
        if speed_scale is None and not kernel_turn and not bent:
            actions = self._plain
        elif not bent and kernel_turn and self._last_actions is not None and \
                self._last_actions.scale is speed_scale and self._last_actions.turn is turn:
            actions = self._last_actions  # the same action buffers as the last step (an env's): reused
        else:
            actions = StepActions(flags=self._flags[int(speed_scale is not None), int(kernel_turn), int(bent)],
                                  scale=self._ones if speed_scale is None else _as_en(speed_scale, E, N),
                                  turn=_as_en(turn, E, N) if kernel_turn else self._zeros, delta=delta,
                                  cpar=np.ascontiguousarray(cpar, dtype=float),
                                  coff=np.ascontiguousarray(coff, dtype=float))
            if not bent and kernel_turn:
                self._last_actions = actions
        scratch = self._scratch
        if self._pack is None:
            self._pack = step_pack(model, scratch)
        out = move(model, state, actions, scratch, self.arena.contains_fast, self._kernel, self._pack)
        self.odometry.update(state.path_length)
        self.time = (self.steps_done + 1) * dt
        self.steps_done += 1
        if self.motion is not None:  # the targets move after the robots, evaders fleeing where the robots are now
            self.motion.step(state.targets, state.positions, dt)
            disc.place_targets(state.targets.positions)
        disc.observe(self)
        if self.patrol is not None:
            self.patrol.update(self.state.positions, self.env_time)
        if self.scenario.comms.share_coverage and self.comms.last_labels is not None:
            self.robot_map = spread(self.state.robot_maps, self.comms.last_labels)
        self._adopt(out.x)
        if model.all_compiled and not scratch.flags[2]:
            return  # every group was advanced by the kernel and stayed finite
        pairs = self.comms.last_pairs
        theta = state.theta
        estimate = self.odometry.estimate(state.positions)
        for gi, (sl, ctrl) in enumerate(zip(self.group_slices, self.controllers)):
            if model.compiled[gi]:
                ok = scratch.flags[3 + int(model.robots.group[sl.start])]
            elif self._networks[gi] is not None:
                self.states[gi] = self._advance_network(gi, sl, ctrl, pairs)
                ok = np.isfinite(self.states[gi]).all()
            else:
                with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is reported just below
                    self.states[gi] = ctrl.advance(self.states[gi], dt, self.noise_rng,
                                                   coupling_term(self._live_coupling[gi], sl, self.n_envs, pairs),
                                                   positions=estimate[:, sl])
                ok = np.isfinite(self.states[gi]).all()
            if not ok:
                name = getattr(getattr(ctrl, "system", None), "name", type(ctrl).__name__)
                raise IntegrationError(f"{name}: state became non-finite at t={self.time:g} s; "
                                       f"dt={dt:g} (time_scale included) is too large for {self.tableau.name}")
            if not model.compiled[gi]:
                theta[:, sl] = embed(state.sigma[:, sl], self.gain[sl], ctrl.raw_heading(self.states[gi], estimate[:, sl]),
                                     state.phi[:, sl])

    def _mark_robot_maps(self) -> None:
        """Each robot marks its own footprint on its own coverage map (at reset; the step marks the cells
        a footprint enters)."""
        fp = self.state.footprint
        valid = fp >= 0
        e, n, _ = np.nonzero(valid)
        self.state.robot_maps[e, n, fp[valid]] = True

    def _advance_network(self, gi: int, sl: slice, ctrl, pairs) -> np.ndarray:
        """One compiled Runge–Kutta step of a coupled network group (:func:`~swarmsearch.sim.coupling.advance_network`)."""
        return advance_network(self._networks[gi], self._live_coupling[gi], self.states[gi], self.dt * ctrl.time_scale,
                               self.model.groups.A, self.model.groups.b, sl, pairs)

    # ------------------------------------------------------------------ recording
    def run(self, n_steps: int, record_every: int = 1, progress: bool = False) -> Trajectory:
        """Step exactly ``n_steps`` times, sampling the start, every ``record_every`` steps, and the
        last step (also when ``n_steps`` is not a multiple of ``record_every``).

        Returns:
            The :class:`~swarmsearch.sim.recording.Trajectory` of the samples.
        """
        return record(self, whole("n_steps", n_steps, 0), whole("record_every", record_every, 1), progress)



def _as_en(values, n_envs: int, n_robots: int) -> np.ndarray:
    """A per-robot action as a contiguous ``(E, N)`` float array."""
    if isinstance(values, np.ndarray) and values.shape == (n_envs, n_robots) and values.dtype == np.float64:
        return values if values.flags.c_contiguous else np.ascontiguousarray(values)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n_envs, n_robots)))
