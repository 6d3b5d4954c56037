"""The start of a run: ``init(setup, seeds) -> State``.

Each env draws its start from its own streams (:mod:`swarmsearch.sim.seeds`): positions and
controller states from the initial-condition stream, in group order; then the coverage under the
start footprints is marked, the targets are observed once (a robot that starts on a target finds
it at t = 0), and the headings are computed.
"""

from __future__ import annotations

import numpy as np

from ..targets.discovery import Discovery
from ..team.comms import CommsState
from ..team.drive import new_drive_state
from ..team.odometry import Odometry
from ..team.reports import PositionReports
from ..team.streams import EnvStreams
from ..world.idleness import Patrol
from .arguments import fits_in_memory
from .contacts import ContactSolver
from .kernels import STATE_DIM
from .seeds import Seeds, generator, motion_keys, odometry_streams, report_streams, sense_streams
from .setup import Setup
from .state import Clock, State

__all__ = ["init"]


def init(setup: Setup, seeds: Seeds, n_envs: int, observe: bool = True) -> State:
    """The state of ``n_envs`` envs at t = 0 (``seeds`` per env: one env per seed).

    ``observe=False`` leaves out the first observation of the targets (and so the radio's first
    exchange): not a start to run from, but one to compile the move on (:mod:`swarmsearch.sim.warm`).

    Raises:
        SwarmsearchError: the batch would not fit in memory.
    """
    E, N = n_envs, setup.n_robots
    grid, robots, scenario = setup.grid, setup.robots, setup.scenario
    children, seq = seeds.children, seeds.seq
    if seeds.per_env:  # one set of streams per env
        initial = [generator(c[0].sequence()) for c in children]
        noise_rng = EnvStreams([c[1] for c in children])  # generators made on first draw
        comms_rng = EnvStreams([c[2] for c in children])
    else:
        initial = [generator(children[0])]
        noise_rng, comms_rng = generator(children[1]), generator(children[2])
    noisy = bool((robots.report_noise > 0.0).any())
    reports = PositionReports(robots.report_noise, report_streams(children, seq) if noisy else None)
    drift = robots.odometry_noise
    odometry = Odometry(drift, odometry_streams(children, seq) if (drift > 0).any() else None, E)
    fits_in_memory("n_envs", E, E * (24.0 * grid.n_cells + 512.0 * N))  # before E envs of arrays
    positions, oscillators = _draw_initial(setup, initial, E // len(initial))
    covered = np.zeros((E, grid.n_cells), dtype=bool)
    visits = np.zeros((E, grid.n_cells), dtype=np.int64)
    footprint = grid.footprint(positions, robots.sensor_radius)
    grid.mark(covered, visits, footprint, None)
    state = State(positions=positions, theta=np.zeros((E, N)), sigma=np.ones((E, N)),
                  phi=robots.offset[None].repeat(E, 0), x=np.zeros((E, N, STATE_DIM)),
                  path_length=np.zeros((E, N)), bounces=np.zeros((E, N), dtype=np.int64),
                  covered=covered, visits=visits, footprint=footprint,
                  anchor=np.full((E, N, 3), -1.0), n_covered=covered.sum(axis=1),
                  robot_maps=np.zeros((E, N, grid.n_cells) if setup.keep_maps else (1, 1, 0), dtype=bool),
                  wall_bounces=np.zeros((E, len(setup.arena.wall_names)), dtype=np.int64),
                  drive=new_drive_state(setup.model.drive, np.zeros((E, N))),
                  contacts=np.zeros(E, dtype=np.int64), contact_steps=np.zeros((E, N), dtype=np.int64),
                  robot_contacts=np.zeros((E, N), dtype=np.int64),
                  oscillators=oscillators, packed=setup.compiled_groups, reports=reports,
                  reported=reports.report(positions), odometry=odometry,
                  patrol=None if setup.patrol is None else Patrol(setup.patrol, positions),
                  noise_rng=noise_rng, sense_rng=sense_streams(children, seq), seeds=seeds,
                  clock=Clock(dt=setup.dt, steps_done=0, reset_at=np.zeros(E, dtype=np.int64)))
    state.pack_oscillators()
    if setup.keep_maps:  # each robot marks its own footprint on its own map
        valid = footprint >= 0
        e, n, _ = np.nonzero(valid)
        state.robot_maps[e, n, footprint[valid]] = True
    state.discovery = Discovery(scenario, E, N, robots.sensor_radius, robots.detection_probability,
                                state.sense_rng, setup.dt)
    if setup.motion is not None:
        state.targets = setup.motion.start(motion_keys(children, seq, E))
    c = scenario.comms
    state.comms = CommsState(E, N, state.discovery.n_shared, c.range, c.latency, c.drop, comms_rng)
    if observe:
        state.discovery.observe(state)
    from .step import headings  # the step's own heading law

    state.theta = headings(setup, state)
    state.drive = new_drive_state(setup.model.drive, state.theta)
    if setup.strategies.on:
        state.strategy = setup.strategies.new_state(positions)
    return state


def _draw_initial(setup: Setup, rngs: list[np.random.Generator], rows: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """The initial positions ``(k * rows, N, 2)`` and controller states (one ``(k * rows, Ng, d)`` per
    group) of ``rows`` envs from each of the ``k`` streams ``rngs``, group by group; each stream
    draws exactly what it draws alone (the free-space tests of all streams are batched)."""
    k = len(rngs)
    scenario = setup.scenario
    positions = np.empty((k * rows, setup.n_robots, 2))
    states = []
    for g, sl, ctrl in zip(scenario.robots, setup.group_slices, setup.controllers):
        if isinstance(g.start, str):
            # a body's radius already keeps its centre off the walls (its free space is shrunk)
            margin = 0.0 if setup.body_radius > 0 else float(min(g.sensor_radius, 0.5 * scenario.sim.cell_size))
            pts = setup.arena.sample_free_each(rngs, rows * g.count, margin=margin)
            positions[:, sl] = pts.reshape(k * rows, g.count, 2)
        else:
            positions[:, sl] = np.asarray(g.start, dtype=float)[None]
        if k == 1:
            states.append(ctrl.initial_state(rngs[0], rows, g.count))
        elif ctrl.row_draws and rows == 1:  # one call, each env's rows from its own stream
            states.append(ctrl.initial_state(EnvStreams(rngs), k, g.count))
        else:
            states.append(np.concatenate([ctrl.initial_state(rng, rows, g.count) for rng in rngs]))
    if setup.collide:
        ContactSolver(setup.model, setup.body_radius, setup.robots.speed.max(initial=0.0) * setup.dt,
                      k * rows, setup.n_robots).separate(positions)
    return positions, states
