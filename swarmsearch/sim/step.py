"""One step of a run: ``step(setup, state, work, speed_scale, turn)``, its phases in their real order.

::

    steer        coverage bias and team strategies add to the caller's turn rates
    bend         VDP fields and concentric search bend the step of the robots they hold
    move         the compiled move: headings, chord, mirror mapping, coverage, oscillators (sim/move.py)
    clock        one step of dt; the planners' odometry follows the paths
    targets      moving targets move, evaders fleeing where the robots are now
    sense        detection, searches, the radio and the knowledge it spreads (targets/discovery.py)
    patrol       visits of the points of interest
    maps         coverage maps spread over each radio component
    controllers  the groups the compiled move does not advance (baselines, coupled networks, user systems)
    contacts     bodies that touch are mirror-mapped off each other
    reports      the positions the robots report to the team

The state is changed in place (its arrays may be replaced by fresh ones); ``work`` holds the step's
reusable buffers (:func:`new_work`), made once per batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IntegrationError
from ..dynamics.heading import embed
from ..team.steering import coverage_bias_turn
from .contacts import ContactSolver
from .coupling import advance_network, coupling_term
from .kernels import StepActions
from .maps import spread_maps
from .move import Scratch, move, new_scratch
from .pack import StepPack, step_pack
from .setup import Setup
from .state import State

__all__ = ["Work", "after_move", "before_move", "headings", "new_work", "step"]


@dataclass(eq=False)
class Work:
    """A batch's step buffers, made once and reused (none of them is state: a step leaves no value in
    them that the next step reads, apart from the contact solver's list of candidate pairs, a cache).

    Attributes:
        scratch: the compiled move's work arrays; pack: its static arguments (made on the first step);
        ones, zeros: ``(E, N)``; no_delta: ``(E, N, 2)``; flags: the action flag arrays by
        ``(scale, turn, delta)``; plain: the actions of a step without any; last: the last step's
        actions, reused while the caller passes the same arrays;
        contact: the contact solver (``None`` without collisions);
        has_field: some target or obstacle has a VDP field; can_search: found targets are searched;
        steers: coverage bias or team strategies add turn rates; shares_maps: coverage maps spread
        over the radio.
    """

    scratch: Scratch
    pack: StepPack | None
    ones: np.ndarray
    zeros: np.ndarray
    no_delta: np.ndarray
    flags: dict
    plain: StepActions
    last: StepActions | None
    contact: ContactSolver | None
    has_field: bool
    can_search: bool
    steers: bool
    shares_maps: bool


def new_work(setup: Setup, state: State) -> Work:
    """The step buffers of ``state``'s batch."""
    E, N = state.positions.shape[:2]
    ones, zeros, no_delta = np.ones((E, N)), np.zeros((E, N)), np.zeros((E, N, 2))
    flags = {(s, k, b): np.array([s, k, b], dtype=np.int64) for s in (0, 1) for k in (0, 1) for b in (0, 1)}
    disc = state.discovery
    contact = None if not setup.collide else ContactSolver(setup.model, setup.body_radius,
                                                           setup.robots.speed.max(initial=0.0) * setup.dt, E, N)
    return Work(scratch=new_scratch(setup.model, E), pack=None, ones=ones, zeros=zeros, no_delta=no_delta,
                flags=flags, plain=StepActions(flags=flags[0, 0, 0], scale=ones, turn=zeros, delta=no_delta,
                                               cpar=ones, coff=zeros),
                last=None, contact=contact, has_field=bool(disc.has_field.any()),
                can_search=disc.n_targets > 0 and setup.scenario.search.on_found != "release",
                steers=setup.biased or setup.strategies.on, shares_maps=bool(setup.scenario.comms.share_coverage))


def headings(setup: Setup, state: State) -> np.ndarray:
    """``(E, N)`` the headings of the controllers' states: ``theta = sigma g raw + phi`` (eqs. 7–10)."""
    raw = np.empty(state.theta.shape)
    estimate = state.odometry.estimate(state.positions)  # what the planners know of the positions
    for sl, ctrl, x in zip(setup.group_slices, setup.controllers, state.oscillators):
        raw[:, sl] = ctrl.raw_heading(x, estimate[:, sl])
    return embed(state.sigma, setup.robots.gain, raw, state.phi)


def step(setup: Setup, state: State, work: Work, speed_scale: np.ndarray | None, turn: np.ndarray | None) -> None:
    """Advance ``state`` by one step of ``setup.dt`` (see the module docstring for the phases).

    Args:
        speed_scale, turn: ``None`` or C-contiguous float64 ``(E, N)``: speed factors in [0, 1] and
            heading-offset rates [rad/s] (checked by the caller).

    Raises:
        SwarmsearchError: a non-finite step; IntegrationError: an oscillator state became non-finite.
    """
    actions = before_move(setup, state, work, speed_scale, turn)
    out = move(setup.model, state, actions, work.scratch, setup.arena.contains_fast, setup.kernel,
               work.pack or _pack(setup, work))
    after_move(setup, state, work, out.x)


def before_move(setup: Setup, state: State, work: Work, speed_scale: np.ndarray | None,
                turn: np.ndarray | None) -> StepActions:
    """The phases before the move (steer, bend): the move's actions."""
    state.pack_oscillators()
    if work.steers:
        turn = _steer(setup, state, turn)
    return _bend(setup, state, work, speed_scale, turn)


def after_move(setup: Setup, state: State, work: Work, x: np.ndarray) -> None:
    """The phases after the move (clock to reports), ``x`` ``(E, N, 4)`` the oscillator states it wrote."""
    state.odometry.update(state.path_length)
    state.clock.steps_done += 1
    if setup.motion is not None:
        setup.motion.step(state.targets, state.positions, setup.dt)
        state.discovery.place_targets(state.targets.positions)
    state.discovery.observe(state)
    if state.patrol is not None:
        state.patrol.update(state.positions, state.clock.env_time)
    if work.shares_maps and state.comms.last_labels is not None:
        state.robot_maps = spread_maps(state.robot_maps, state.comms.last_labels)
    state.adopt(x)
    if not setup.model.all_compiled or work.scratch.flags[2]:
        _controllers(setup, state, work)
    if work.contact is not None:
        work.contact.resolve(state)
    if state.reports.on:
        state.reported = state.reports.report(state.positions)


def _pack(setup: Setup, work: Work) -> StepPack:
    work.pack = step_pack(setup.model, work.scratch)
    return work.pack


def _steer(setup: Setup, state: State, turn: np.ndarray | None) -> np.ndarray | None:
    """The caller's turn rates plus those of coverage bias and the team strategies."""
    if setup.biased:
        r = setup.robots
        bias = coverage_bias_turn(setup.grid, state.robot_maps if state.robot_maps.shape[2] else None,
                                  state.positions, state.theta, r.bias_gain, r.bias_lookahead, r.bias_angle)
        turn = bias if turn is None else turn + bias
    if setup.strategies.on:
        c = state.comms
        steer = setup.strategies.turn(state.strategy, state.odometry.estimate(state.positions), state.theta,
                                      state.robot_maps if state.robot_maps.shape[2] else None,
                                      c.last_pairs if c.last_labels is not None else None, c.last_labels,
                                      state.reported if state.reports.on else state.positions)
        turn = steer if turn is None else turn + steer
    return turn


def _bend(setup: Setup, state: State, work: Work, speed_scale, turn) -> StepActions:
    """The move's actions: speed factors, turn rates (applied here where the move cannot), and the step
    that VDP fields and concentric search bend."""
    disc, model = state.discovery, setup.model
    E, N = state.theta.shape
    bent = work.has_field or (work.can_search and bool(disc.searching.any()))
    kernel_turn = turn is not None and model.all_compiled and not bent
    if turn is not None and not kernel_turn:
        state.phi = state.phi + turn * setup.dt
        state.theta = headings(setup, state)
    if speed_scale is None and not kernel_turn and not bent:
        return work.plain
    last = work.last
    if not bent and kernel_turn and last is not None and last.scale is speed_scale and last.turn is turn:
        return last  # the same action buffers as the last step (an env's): reused
    cpar, coff, delta = work.ones, work.zeros, work.no_delta
    if bent:
        delta, cpar, coff = disc.bent_step(state.positions, state.theta, setup.robots.speed,
                                           _as_en(speed_scale, E, N) if speed_scale is not None else None, setup.dt)
    actions = StepActions(flags=work.flags[int(speed_scale is not None), int(kernel_turn), int(bent)],
                          scale=work.ones if speed_scale is None else _as_en(speed_scale, E, N),
                          turn=_as_en(turn, E, N) if kernel_turn else work.zeros, delta=delta,
                          cpar=np.ascontiguousarray(cpar, dtype=float), coff=np.ascontiguousarray(coff, dtype=float))
    if not bent and kernel_turn:
        work.last = actions
    return actions


def _controllers(setup: Setup, state: State, work: Work) -> None:
    """Advance the groups the compiled move does not, and check every group stayed finite."""
    model, dt, flags = setup.model, setup.dt, work.scratch.flags
    pairs = state.comms.last_pairs
    estimate = state.odometry.estimate(state.positions)
    osc = state.oscillators
    for gi, (sl, ctrl) in enumerate(zip(setup.group_slices, setup.controllers)):
        if model.compiled[gi]:
            ok = flags[3 + int(model.robots.group[sl.start])]
        else:
            if setup.networks[gi] is not None:
                osc[gi] = advance_network(setup.networks[gi], setup.live_coupling[gi], osc[gi], dt * ctrl.time_scale,
                                          model.groups.A, model.groups.b, sl, pairs)
            else:
                with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is reported just below
                    osc[gi] = ctrl.advance(osc[gi], dt, state.noise_rng,
                                           coupling_term(setup.live_coupling[gi], sl, len(state.theta), pairs),
                                           positions=estimate[:, sl])
            ok = np.isfinite(osc[gi]).all()
        if not ok:
            name = getattr(getattr(ctrl, "system", None), "name", type(ctrl).__name__)
            raise IntegrationError(f"{name}: state became non-finite at t={state.clock.time:g} s; "
                                   f"dt={dt:g} (time_scale included) is too large for {setup.tableau.name}")
        if not model.compiled[gi]:
            state.theta[:, sl] = embed(state.sigma[:, sl], setup.robots.gain[sl],
                                       ctrl.raw_heading(osc[gi], estimate[:, sl]), state.phi[:, sl])


def _as_en(values, n_envs: int, n_robots: int) -> np.ndarray:
    """A per-robot action as a contiguous ``(E, N)`` float array."""
    if isinstance(values, np.ndarray) and values.shape == (n_envs, n_robots) and values.dtype == np.float64:
        return values if values.flags.c_contiguous else np.ascontiguousarray(values)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n_envs, n_robots)))
