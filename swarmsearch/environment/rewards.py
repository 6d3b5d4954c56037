"""Rewards to learn from, written once over batch arrays (E envs, N robots) for every env of the package.

A reward of one env step is, per robot ``n`` of env ``e``:

    r[e, n] = area_reward * A[e, n] + find_reward * F[e, n] - time_cost

- ``credit="team"`` (the default): ``A[e, n]`` is the free area [m²] newly covered by the whole team
  during the step and ``F[e, n]`` the number of targets found for the first time, the same for every
  robot (the team reward repeated per agent, so a sum over agents reads N times the team return);
- ``credit="own"``: ``A[e, n]`` is robot n's share of the newly covered area (a new cell under the
  sensors of k robots at the end of the simulator step that covered it counts 1/k to each of them)
  and ``F[e, n]`` the targets robot n found first (the lowest-index robot when several detect a
  target in the same step); summed over the robots these are exactly the team's terms.
- ``time_cost`` is paid by every robot at every env step.

The defaults (team credit, ``area_reward = 1``, ``find_reward = 10``, ``time_cost = 0``) are the
reward the environment always had, bit for bit. Cells covered and targets found at ``reset`` earn
nothing.

:class:`RewardSpec` holds the options (checked once); :class:`Rewards` follows one simulator and
returns ``(E, N)`` float64 arrays; :func:`team_terms`, :func:`own_area`, :func:`combine` are the
array formulas it is made of.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SwarmsearchError, did_you_mean

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.simulator import Simulator

__all__ = ["CREDITS", "RewardSpec", "Rewards", "combine", "own_area", "team_terms"]

#: How the area and find terms are credited to the robots.
CREDITS = ("team", "own")


@dataclass(frozen=True)
class RewardSpec:
    """The reward options of an env.

    Attributes:
        credit: ``"team"`` (every robot gets the team's terms) or ``"own"`` (each robot its own share).
        area_reward: reward per m² of newly covered free area.
        find_reward: reward per target found for the first time.
        time_cost: cost per env step, paid by every robot.
    """

    credit: str = "team"
    area_reward: float = 1.0
    find_reward: float = 10.0
    time_cost: float = 0.0

    def __post_init__(self):
        if self.credit not in CREDITS:
            raise SwarmsearchError(f"reward_credit {self.credit!r} is not one of {', '.join(map(repr, CREDITS))}"
                                   f"{did_you_mean(str(self.credit), CREDITS)}")
        for name in ("area_reward", "find_reward", "time_cost"):
            value = getattr(self, name)
            real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            ok = real and bool(np.isfinite(float(value)))  # a string, even "1", is not a number
            if not ok:
                raise SwarmsearchError(f"{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def per_substep(self) -> bool:
        """Whether the terms must be read after every simulator step (own credit needs the sensors'
        cells at the end of each one)."""
        return self.credit == "own"


def team_terms(n_covered: np.ndarray, n_covered_before: np.ndarray, n_found: np.ndarray,
               n_found_before: np.ndarray, cell_area: float) -> tuple[np.ndarray, np.ndarray]:
    """The team's terms of a step (arrays ``(E,)`` or, for one env, plain ints).

    Args:
        n_covered, n_covered_before: ``(E,)`` covered cells after and before the step.
        n_found, n_found_before: ``(E,)`` targets found after and before the step.
        cell_area: area of a grid cell [m²].

    Returns:
        ``(area (E,) [m²] float64, found (E,) int)``.
    """
    return (n_covered - n_covered_before) * cell_area, n_found - n_found_before


def own_area(covered: np.ndarray, covered_before: np.ndarray, footprint: np.ndarray, cell_area: float,
             envs: np.ndarray | None = None) -> np.ndarray:
    """Each robot's share of the cells newly covered in one simulator step.

    Args:
        covered, covered_before: ``(E, C)`` bool, the team's coverage after and before the step.
        footprint: ``(E, N, S)`` int, the cells under each robot's sensor after the step (``-1``: none);
            every newly covered cell is under at least one of them.
        cell_area: area of a grid cell [m²].
        envs: ``(k,)`` the envs to look at (those whose covered count changed); ``None``: all.

    Returns:
        ``(E, N)`` float64 [m²]: a new cell under k robots counts ``cell_area / k`` to each.
    """
    E, N, S = footprint.shape
    out = np.zeros((E, N))
    rows = np.arange(E) if envs is None else np.asarray(envs, dtype=np.int64)
    if rows.size == 0:
        return out
    fp = footprint[rows]  # (k, N, S)
    valid = fp >= 0
    cell = np.where(valid, fp, 0).reshape(rows.size, N * S)
    new = (covered[rows] & ~covered_before[rows])
    hit = valid & np.take_along_axis(new, cell, axis=1).reshape(rows.size, N, S)
    if not hit.any():
        return out
    k, n, s = np.nonzero(hit)
    key = k * covered.shape[1] + fp[k, n, s]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    np.add.at(out, (rows[k], n), cell_area / counts[inverse])
    return out


def combine(spec: RewardSpec, area, found):
    """``area_reward * area + find_reward * found - time_cost``, term by term, in the shape of the terms
    (``(E,)`` team, ``(E, N)`` own, or plain numbers); a weight of 1 or a term of 0 is skipped, so the
    default is ``area + 10 * found`` exactly."""
    r = area if spec.area_reward == 1.0 else spec.area_reward * area
    if spec.find_reward != 0.0:
        r = r + found * spec.find_reward
    if spec.time_cost != 0.0:
        r = r - spec.time_cost
    return r


class Rewards:
    """The rewards of one simulator's envs, step after step.

    Call :meth:`reset` after the simulator (or some of its envs) reset, :meth:`substep` after every
    simulator step when :attr:`RewardSpec.per_substep` (own credit), and :meth:`step` once at the end
    of each env step: it returns the ``(E, N)`` rewards since the last call.

    Attributes:
        spec: the options.
        n_covered, n_found: ``(E,)`` int, covered cells and targets found at the last :meth:`step`.
    """

    def __init__(self, sim: "Simulator", spec: RewardSpec | None = None):
        self.spec = RewardSpec() if spec is None else spec
        self.cell_area = float(sim.grid.cell_size) ** 2
        self.n_robots = int(sim.n_robots)
        self.reset(sim)

    @staticmethod
    def _found(sim: "Simulator") -> np.ndarray:
        found = sim.discovery.found
        return np.count_nonzero(found, axis=1) if found.shape[1] else np.zeros(found.shape[0], dtype=np.int64)

    def reset(self, sim: "Simulator", envs: np.ndarray | None = None) -> None:
        """Start counting from the simulator's present state (every env, or only ``envs``)."""
        if envs is None:
            self.n_covered = sim.n_covered.copy()
            self.n_found = self._found(sim)
            if self.spec.per_substep:
                self._covered = sim.covered.copy()
                self._n_sub = self.n_covered.copy()
                self._own = np.zeros((sim.n_envs, self.n_robots))
                self._own_found = np.zeros((sim.n_envs, self.n_robots))
                self._events = len(sim.discovery.events)
            return
        envs = np.asarray(envs, dtype=np.int64)
        self.n_covered[envs] = sim.n_covered[envs]
        self.n_found[envs] = self._found(sim)[envs]
        if self.spec.per_substep:
            self._covered[envs] = sim.covered[envs]
            self._n_sub[envs] = sim.n_covered[envs]
            self._own[envs] = 0.0
            self._own_found[envs] = 0.0
            self._events = len(sim.discovery.events)

    def substep(self, sim: "Simulator") -> None:
        """Credit the cells and targets of the simulator step just taken (own credit only)."""
        if not self.spec.per_substep:
            return
        n_covered = sim.n_covered
        changed = np.flatnonzero(n_covered != self._n_sub)
        if changed.size:
            covered = sim.covered
            self._own += own_area(covered, self._covered, sim.state.footprint, self.cell_area, changed)
            self._covered[changed] = covered[changed]
            self._n_sub[changed] = n_covered[changed]
        events = sim.discovery.events
        if len(events) > self._events:
            for ev in events[self._events:]:
                if ev["kind"] == "found":
                    self._own_found[ev["env"], ev["robot"]] += 1.0
            self._events = len(events)

    def step(self, sim: "Simulator") -> np.ndarray:
        """The ``(E, N)`` rewards since the last call, and the counts moved on."""
        n_covered, n_found = sim.n_covered, self._found(sim)
        if self.spec.per_substep:
            area, found = self._own, self._own_found
            self._own = np.zeros_like(area)
            self._own_found = np.zeros_like(found)
        else:
            area, found = team_terms(n_covered, self.n_covered, n_found, self.n_found, self.cell_area)
        self.n_covered = n_covered.copy()
        self.n_found = n_found
        r = combine(self.spec, area, found)
        if r.ndim == 1:  # the team's reward, repeated for every robot
            return np.repeat(r[:, None], self.n_robots, axis=1)
        return r.copy() if r is area else r
