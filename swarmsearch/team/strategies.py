"""Team search strategies: dispersion, territory and frontier turns on top of the chaotic heading.

Every strategy is a turn rate added to the heading offset phi — the channel of ``coverage_bias``
(:mod:`swarmsearch.team.steering`) and of the environment's actions — so the oscillator, which no
strategy touches, still drives the heading ``theta = sigma g raw + phi``. A robot group turns them on
with ``[[robots]] strategy = {...}`` (:class:`~swarmsearch.schema.spec.StrategySpec`); the rules are
compiled (:mod:`swarmsearch.team.strategy_kernels`):

* **dispersion** (``dispersion`` [rad/s]): away from the robots in radio range. Robot ``n`` sums
  ``(1 - d / range) (p_n - q_m) / d`` over its radio neighbours ``m`` (the pairs of the last radio
  update, no all-pairs work) into ``R`` and turns at ``gain min(1, |R|) toward(atan2 R)``; ``p_n`` is its
  own true position, ``q_m`` the position ``m`` reports (:mod:`swarmsearch.team.reports`), ``d = |p_n - q_m|``.
* **territory** (``territory``, ``territory_lookahead``): each robot keeps the last known position of
  every teammate — their starts at deployment, then, every step, the positions the robots of its radio
  component (multi-hop) report — and, from its own true position, stays in its Voronoi cell among them: it probes three
  points ``territory_lookahead`` ahead (straight on and ``± bias_angle``), a probe being *mine* in a
  free cell closer to itself than to any known teammate, and turns at
  ``gain (u_left − u_right)(1 − u_ahead)``, as the coverage bias does with uncovered cells. It costs
  ``O(N^2)`` per env and step (the known positions), meant for teams up to about a hundred.
* **frontier** (``frontier``, ``frontier_radius``): today's coverage bias extended. When the coverage
  probes (``bias_lookahead``, ``bias_angle``) all see covered ground, the robot heads for the nearest
  uncovered free cell of its own coverage map within ``frontier_radius`` and in sight (no wall
  between; searched ring by ring, the cell kept until covered or out of sight), at
  ``gain toward(bearing)``; a search that found nothing waits until the robot has gone a quarter of
  the radius. Nothing is planned around walls: a frontier behind one is left to the chaotic heading.
* **sweep** (``sweep``, ``sweep_radius``, ``sweep_lookahead``): the coverage bias on *unsearched* ground, in
  place of ``coverage_bias``. Three probes ``sweep_lookahead`` ahead (straight on and ``± bias_angle``) are
  unsearched where no covered cell lies within ``sweep_radius`` of them; the turn is
  ``gain (u_left − u_right)(1 − u_ahead)`` on them, so sweeps lie about a search radius apart. When none
  is unsearched, the robot heads for the nearest unsearched cell within ``frontier_radius`` and in sight
  (kept until searched; a failed search waits as the frontier's does); when there is none, the same rule
  on uncovered cells ``bias_lookahead`` ahead fills the gaps between the sweeps.

``toward(b)`` is ``sin(b − theta)`` while the bearing is ahead and the full rate while it is behind.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..schema.spec import RobotGroupSpec, StrategySpec
from ..world.coverage import CoverageGrid
from ..world.mirror import PackedWalls
from .strategy_kernels import dispersion_add, frontier_add, sweep_add, territory_add

__all__ = ["Strategies", "StrategyState"]

_NO_LABELS = np.zeros((0, 0), dtype=np.int64)


@dataclass
class StrategyState:
    """What the strategies remember, per env (batch axis E).

    Attributes:
        known: ``(E, N, N, 2)`` each robot's last known team positions (territory; else ``(E, N, 0, 2)``).
        target: ``(E, N)`` int64 the frontier cell each robot heads for (-1: none).
        wait: ``(E, N)`` int64 steps before a failed frontier search is tried again.
        push: ``(E, N, 2)`` work array of the dispersion.
        sweep_target, sweep_wait: ``(E, N)`` int64, the same two of the sweep (unsearched cells).
    """

    known: np.ndarray
    target: np.ndarray
    wait: np.ndarray
    push: np.ndarray
    sweep_target: np.ndarray
    sweep_wait: np.ndarray

    def take_rows(self, idx: np.ndarray, other: "StrategyState") -> None:
        """Envs ``idx`` take the state of ``other``'s envs (same order)."""
        for name in ("known", "target", "wait", "sweep_target", "sweep_wait"):
            getattr(self, name)[idx] = getattr(other, name)


class Strategies:
    """The team strategies of a scenario's robots: the per-robot gains and the compiled rules (static; a batch's
    memory is a :class:`StrategyState`).

    Args:
        groups: the scenario's robot groups.
        grid: the coverage grid.
        walls: the arena's packed walls (the frontier's line of sight).
        comm_range: ``[comms] range`` [m].
        dt: the step [s] (for the frontier's retry wait).

    Attributes:
        dispersion, territory, frontier, sweep: ``(N,)`` gains [rad/s]; territory_lookahead, frontier_radius,
            sweep_radius, sweep_lookahead, angle, lookahead: ``(N,)`` [m] / [rad] (``angle`` and ``lookahead``:
            the coverage probes' ``bias_angle`` and ``bias_lookahead``).
        on: any gain is not 0; needs_maps: the frontier or the sweep needs the robots' coverage maps.
    """

    def __init__(self, groups: Sequence[RobotGroupSpec], grid: CoverageGrid, walls: PackedWalls, comm_range: float,
                 dt: float):
        specs = [g.strategy if g.strategy is not None else StrategySpec() for g in groups]

        def per_robot(values) -> np.ndarray:
            return np.concatenate([np.full(g.count, float(v)) for g, v in zip(groups, values)])

        self.dispersion = per_robot(s.dispersion for s in specs)
        self.territory = per_robot(s.territory for s in specs)
        self.territory_lookahead = per_robot(s.territory_lookahead for s in specs)
        self.frontier = per_robot(s.frontier for s in specs)
        self.frontier_radius = per_robot(s.frontier_radius for s in specs)
        self.sweep = per_robot(s.sweep for s in specs)
        self.sweep_radius = per_robot(s.sweep_radius for s in specs)
        self.sweep_lookahead = per_robot(s.sweep_lookahead for s in specs)
        self.angle = per_robot(g.bias_angle for g in groups)
        self.lookahead = per_robot(g.bias_lookahead for g in groups)
        speed = per_robot(g.speed for g in groups)
        with np.errstate(divide="ignore"):
            steps = np.where(speed > 0, 0.25 * self.frontier_radius / np.maximum(speed * dt, 1e-300), 1.0)
        self.retry = np.minimum(np.ceil(steps), 10**6).astype(np.int64)
        self.comm_range = float(comm_range)
        self.use_dispersion = bool(self.dispersion.any()) and self.comm_range > 0
        self.use_territory = bool(self.territory.any())
        self.use_frontier = bool(self.frontier.any())
        self.use_sweep = bool(self.sweep.any())
        self.on = self.use_dispersion or self.use_territory or self.use_frontier or self.use_sweep
        self.needs_maps = self.use_frontier or self.use_sweep
        self.n_robots = len(self.dispersion)
        self._g = (np.ascontiguousarray(grid.free_mask, dtype=bool), float(grid.origin[0]), float(grid.origin[1]),
                   float(grid.cell_size), int(grid.nx), int(grid.ny))
        self._walls = (walls.walls, walls.wi, walls.wf, walls.cell_start, walls.cell_walls)

    def new_state(self, positions: np.ndarray) -> "StrategyState":
        """The state of a batch starting at ``positions`` ``(E, N, 2)``: every robot knows the team's starts."""
        E, N = positions.shape[:2]
        if self.use_territory:
            known = np.array(np.broadcast_to(positions[:, None], (E, N, N, 2)), dtype=float)  # a copy
        else:
            known = np.zeros((E, N, 0, 2))
        return StrategyState(known=known, target=np.full((E, N), -1, dtype=np.int64),
                             wait=np.zeros((E, N), dtype=np.int64), push=np.zeros((E, N, 2)),
                             sweep_target=np.full((E, N), -1, dtype=np.int64),
                             sweep_wait=np.zeros((E, N), dtype=np.int64))

    def turn(self, state: "StrategyState", positions: np.ndarray, headings: np.ndarray, robot_map: np.ndarray | None,
             pairs: tuple[np.ndarray, np.ndarray, np.ndarray] | None, labels: np.ndarray | None,
             reported: np.ndarray | None = None) -> np.ndarray:
        """The strategies' turn rates ``(E, N)`` [rad/s] this step (a new array); updates ``state``.

        Args:
            state: the batch's :class:`StrategyState` (:meth:`new_state`).
            positions: ``(E, N, 2)`` the true positions; headings: ``(E, N)`` [rad].
            robot_map: ``(E, N, n_cells)`` bool coverage maps (needed by the frontier and the sweep).
            pairs: the radio's pairs ``(env, i, j)`` of the last update (``None``: no radio).
            labels: ``(E, N)`` component labels of the last update (``None``: no radio).
            reported: ``(E, N, 2)`` the positions the robots report to the team
                (:attr:`~swarmsearch.sim.simulator.Simulator.reported_positions`), read for the teammates
                (dispersion, territory); ``None`` or ``positions`` itself: no report noise.
        """
        pos = np.ascontiguousarray(positions, dtype=float)
        rep = pos if reported is None or reported is positions else np.ascontiguousarray(reported, dtype=float)
        th = np.ascontiguousarray(headings, dtype=float)
        out = np.zeros(th.shape)
        if self.use_dispersion and pairs is not None and len(pairs[0]):
            dispersion_add(pairs[0], pairs[1], pairs[2], pos, rep, th, self.dispersion, self.comm_range, state.push, out)
        if self.use_territory:
            lab = _NO_LABELS if labels is None else np.ascontiguousarray(labels, dtype=np.int64)
            territory_add(lab, pos, rep, th, self.territory, self.territory_lookahead, self.angle, state.known,
                          *self._g, out)
        if self.use_sweep:
            sweep_add(pos, th, self.sweep, self.sweep_radius, self.sweep_lookahead, self.lookahead, self.angle,
                      self.frontier_radius, self.retry, robot_map, *self._g, self._walls, state.sweep_target,
                      state.sweep_wait, out)
        if self.use_frontier:
            frontier_add(pos, th, self.frontier, self.frontier_radius, self.lookahead, self.angle, self.retry,
                         robot_map, *self._g, self._walls, state.target, state.wait, out)
        return out
