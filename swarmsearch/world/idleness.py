"""Visits of points of interest and their idleness (the patrol metrics of ``[patrol]``).

A point ``p`` is *in range* at a step when some robot's centre lies within that robot's visit radius
of it (``|x_n - p|^2 <= r_n^2``). A *visit* begins when a point comes in range of the team after a
step out of range of every robot (entries are counted, not steps in range; a point in range at the
start counts one visit). The *idleness* of a point at step time ``t`` is ``t`` minus the last step
time it was in range (0 while in range); the start counts as a visit of every point, so idleness
starts at 0 everywhere.

Metrics, over the step times ``t >= warmup`` after the start (the start itself is no sample):

* ``idleness_mean``: the idleness averaged over the points and those steps;
* ``idleness_worst``: its maximum over the points and those steps;
* intervals: the idle gap a new visit ends, ``t_entry - t_last_in_range``, counted when the entry is
  at ``t >= warmup`` and the point had a visit before (the start's pretended visit does not open an
  interval); their mean, standard deviation (population) and coefficient of variation std / mean,
  pooled over the points. A cyclic patrol has CV near 0, a memoryless one near 1.

Every *visit run* (env, point, first step time in range, last step time in range) is logged in a
growable buffer; :mod:`swarmsearch.sim.intruders` evaluates intruders exactly on it.

One compiled call (:func:`update_visits`) updates everything for all envs per step:
``O(E N P)`` distance tests. :class:`PatrolTable` is the frozen part (built once from the scenario),
:class:`PatrolState` the arrays with the env axis first, :class:`Patrol` the pair with its methods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..schema.spec import Scenario
from .coverage import CoverageGrid

__all__ = ["Patrol", "PatrolState", "PatrolTable", "WARMUP_TOLERANCE", "patrol_table", "update_visits"]

#: A step time counts as after the warm-up when ``t >= warmup - WARMUP_TOLERANCE`` [s] (step times are
#: ``k dt`` in floating point).
WARMUP_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class PatrolTable:
    """The points of interest and the visit radii (read-only arrays).

    Attributes:
        points: ``(P, 2)`` [m].
        radius: ``(N,)`` each robot's visit radius [m]; r2: ``(N,)`` its square.
        warmup: seconds left out of the metrics.
        cells: whether the points are the free coverage cells' centres (``points = "cells"``, or no
            ``[patrol]`` table: intruders then strike at the free cells).
    """

    points: np.ndarray
    radius: np.ndarray
    r2: np.ndarray
    warmup: float
    cells: bool

    @property
    def n_points(self) -> int:
        """P, the number of points."""
        return int(self.points.shape[0])

    @classmethod
    def build(cls, points, radius: np.ndarray, warmup: float = 0.0, cells: bool = False) -> "PatrolTable":
        """A table of ``points`` ``(P, 2)`` with per-robot visit radii ``radius`` ``(N,)``."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
        rad = np.ascontiguousarray(np.asarray(radius, dtype=float).reshape(-1))
        r2 = rad * rad
        for a in (pts, rad, r2):
            a.flags.writeable = False
        return cls(points=pts, radius=rad, r2=r2, warmup=float(warmup), cells=bool(cells))


def patrol_table(scenario: Scenario, grid: CoverageGrid, sensor_radius: np.ndarray) -> PatrolTable | None:
    """The table of a scenario's ``[patrol]``, or ``None`` without one.

    Without ``[patrol]`` but with intruders that strike (``strategy`` other than ``agent``), the points
    are the free coverage cells' centres, visited within each robot's sensor radius, no warm-up.

    Args:
        scenario: the scenario; grid: its coverage grid; sensor_radius: ``(N,)`` [m].
    """
    spec = scenario.patrol
    sensor = np.asarray(sensor_radius, dtype=float)
    if spec is None:
        if not any(it.strategy != "agent" for it in scenario.intruders):
            return None
        return PatrolTable.build(grid.centres[grid.free_mask], sensor, 0.0, cells=True)
    cells = isinstance(spec.points, str)
    pts = grid.centres[grid.free_mask] if cells else np.asarray(spec.points, dtype=float)
    radius = sensor if spec.radius is None else np.full(sensor.shape, float(spec.radius))
    return PatrolTable.build(pts, radius, spec.warmup, cells=cells)


@njit(cache=True, error_model="numpy")
def update_visits(pos, t, pts, r2, warm_from, sample, now, inr, last, seen, visits, idle_sum, samples, worst,
                  iv_sum, iv_sq, iv_n, open_run, log_ids, log_t, n_log):
    """One step of the visit bookkeeping of every env and point, in place.

    Args:
        pos: ``(E, N, 2)`` robot centres; t: ``(E,)`` each env's step time [s]; pts: ``(P, 2)``;
        r2: ``(N,)`` squared visit radii; warm_from: samples count from ``t >= warm_from``;
        sample: whether this step is a sample of the metrics (``False`` at the start);
        now: ``(E, P)`` bool scratch; the rest: the :class:`PatrolState` arrays; n_log: rows used.

    Returns:
        The rows of the log now used, or ``-(rows needed)`` when the log is too short: then nothing but
        ``now`` was written, and the caller grows the log and calls again.
    """
    E, N = pos.shape[0], pos.shape[1]
    P = pts.shape[0]
    entries = 0
    for e in range(E):
        for p in range(P):
            px, py = pts[p, 0], pts[p, 1]
            hit = False
            for n in range(N):
                dx = pos[e, n, 0] - px
                dy = pos[e, n, 1] - py
                if dx * dx + dy * dy <= r2[n]:
                    hit = True
                    break
            now[e, p] = hit
            if hit and not inr[e, p]:
                entries += 1
    if n_log + entries > log_t.shape[0]:
        return -(n_log + entries)
    for e in range(E):
        te = t[e]
        counted = sample and te >= warm_from
        if counted:
            samples[e] += 1
        for p in range(P):
            if now[e, p]:
                if not inr[e, p]:
                    visits[e, p] += 1
                    if seen[e, p] and counted:
                        gap = te - last[e, p]
                        iv_sum[e, p] += gap
                        iv_sq[e, p] += gap * gap
                        iv_n[e, p] += 1
                    seen[e, p] = True
                    inr[e, p] = True
                    log_ids[n_log, 0] = e
                    log_ids[n_log, 1] = p
                    log_t[n_log, 0] = te
                    log_t[n_log, 1] = te
                    open_run[e, p] = n_log
                    n_log += 1
                else:
                    log_t[open_run[e, p], 1] = te
                last[e, p] = te
            else:
                if inr[e, p]:
                    inr[e, p] = False
                    open_run[e, p] = -1
                if counted:
                    idle = te - last[e, p]
                    idle_sum[e, p] += idle
                    if idle > worst[e]:
                        worst[e] = idle
    return n_log


#: The :class:`PatrolState` arrays with the env axis first (what :meth:`PatrolState.take_rows` copies).
_ROWS = ("inr", "last", "seen", "visits", "idle_sum", "samples", "worst", "iv_sum", "iv_sq", "iv_n")


@dataclass(eq=False)
class PatrolState:
    """The visit bookkeeping of E envs.

    Attributes:
        inr: ``(E, P)`` bool, some robot in range at the last step; last: ``(E, P)`` last step time in
            range [s] (0 at the start); seen: ``(E, P)`` bool, the point has had a real visit;
        visits: ``(E, P)`` int, visits (entries); idle_sum: ``(E, P)`` idleness summed over the sample
            steps [s]; samples: ``(E,)`` int, sample steps; worst: ``(E,)`` the largest idleness sampled [s];
        iv_sum, iv_sq: ``(E, P)`` sums of the intervals and of their squares; iv_n: ``(E, P)`` int, counts;
        open_run: ``(E, P)`` int, the log row of the visit under way (-1: none);
        log_ids: ``(R, 2)`` int (env, point) and log_t: ``(R, 2)`` (first, last step time in range) of
            the visit runs, rows ``[0, n_log)`` used, in order of their first step;
        now: ``(E, P)`` bool scratch of the kernel.
    """

    inr: np.ndarray
    last: np.ndarray
    seen: np.ndarray
    visits: np.ndarray
    idle_sum: np.ndarray
    samples: np.ndarray
    worst: np.ndarray
    iv_sum: np.ndarray
    iv_sq: np.ndarray
    iv_n: np.ndarray
    open_run: np.ndarray
    log_ids: np.ndarray
    log_t: np.ndarray
    n_log: int
    now: np.ndarray

    @classmethod
    def empty(cls, n_envs: int, n_points: int, capacity: int | None = None) -> "PatrolState":
        """The state before the start: nothing in range, every point last visited at 0."""
        E, P = int(n_envs), int(n_points)
        cap = max(64, 2 * E * P) if capacity is None else int(capacity)
        return cls(inr=np.zeros((E, P), bool), last=np.zeros((E, P)), seen=np.zeros((E, P), bool),
                   visits=np.zeros((E, P), np.int64), idle_sum=np.zeros((E, P)), samples=np.zeros(E, np.int64),
                   worst=np.zeros(E), iv_sum=np.zeros((E, P)), iv_sq=np.zeros((E, P)),
                   iv_n=np.zeros((E, P), np.int64), open_run=np.full((E, P), -1, np.int64),
                   log_ids=np.zeros((cap, 2), np.int64), log_t=np.zeros((cap, 2)), n_log=0,
                   now=np.zeros((E, P), bool))

    def grow(self, rows: int) -> None:
        """Make room for at least ``rows`` log rows (the capacity at least doubles)."""
        cap = max(int(rows), 2 * self.log_t.shape[0])
        ids, ts = np.zeros((cap, 2), np.int64), np.zeros((cap, 2))
        ids[:self.n_log], ts[:self.n_log] = self.log_ids[:self.n_log], self.log_t[:self.n_log]
        self.log_ids, self.log_t = ids, ts

    def take_rows(self, idx: np.ndarray, other: "PatrolState") -> None:
        """Make envs ``idx`` ``(k,)`` the k envs of ``other`` (same order), in place: their arrays, and
        their visit runs in place of the old ones (``other``'s env ``j`` renumbered ``idx[j]``)."""
        idx = np.asarray(idx, dtype=np.int64)
        for name in _ROWS:
            getattr(self, name)[idx] = getattr(other, name)
        n = self.n_log
        keep = ~np.isin(self.log_ids[:n, 0], idx)
        new_row = np.full(n, -1, np.int64)
        new_row[keep] = np.arange(int(keep.sum()))
        ids = self.log_ids[:n][keep]
        ts = self.log_t[:n][keep]
        o_ids = other.log_ids[:other.n_log].copy()
        o_ids[:, 0] = idx[o_ids[:, 0]]
        ids = np.concatenate([ids, o_ids])
        ts = np.concatenate([ts, other.log_t[:other.n_log]])
        others = np.ones(self.open_run.shape[0], bool)
        others[idx] = False
        o = self.open_run[others]
        if n:  # with no run logged yet no run is open either
            self.open_run[others] = np.where(o >= 0, new_row[np.maximum(o, 0)], -1)
        offset = int(keep.sum())
        self.open_run[idx] = np.where(other.open_run >= 0, other.open_run + offset, -1)
        self.n_log = len(ids)
        cap = max(64, 2 * self.n_log, self.log_t.shape[0])
        self.log_ids, self.log_t = np.zeros((cap, 2), np.int64), np.zeros((cap, 2))
        self.log_ids[:self.n_log], self.log_t[:self.n_log] = ids, ts


class Patrol:
    """The visits and idleness of a simulator's envs: a :class:`PatrolTable` and its :class:`PatrolState`.

    Args:
        table: the points and radii.
        positions: ``(E, N, 2)`` the start positions (time 0 of every env).
    """

    def __init__(self, table: PatrolTable, positions: np.ndarray):
        self.table = table
        self.n_envs = int(positions.shape[0])
        self.state = PatrolState.empty(self.n_envs, table.n_points)
        self._kernel(positions, np.zeros(self.n_envs), sample=False)

    def _kernel(self, positions: np.ndarray, times: np.ndarray, sample: bool) -> None:
        s, tb = self.state, self.table
        pos = np.ascontiguousarray(positions, dtype=float)
        t = np.ascontiguousarray(times, dtype=float)
        while True:
            n = update_visits(pos, t, tb.points, tb.r2, tb.warmup - WARMUP_TOLERANCE, sample, s.now, s.inr, s.last,
                              s.seen, s.visits, s.idle_sum, s.samples, s.worst, s.iv_sum, s.iv_sq, s.iv_n,
                              s.open_run, s.log_ids, s.log_t, s.n_log)
            if n >= 0:
                s.n_log = int(n)
                return
            s.grow(-n)

    def update(self, positions: np.ndarray, times: np.ndarray) -> None:
        """One step: the robots are at ``positions`` ``(E, N, 2)`` at the envs' times ``times`` ``(E,)`` [s]."""
        self._kernel(positions, times, sample=True)

    def take_rows(self, idx: np.ndarray, other: "Patrol") -> None:
        """Make envs ``idx`` the envs of ``other`` (a patrol of the same table; see :meth:`PatrolState.take_rows`)."""
        self.state.take_rows(idx, other.state)

    def idleness(self, times: np.ndarray) -> np.ndarray:
        """``(E, P)`` each point's idleness at the envs' times ``times`` ``(E,)`` [s] (0 while in range)."""
        s = self.state
        return np.where(s.inr, 0.0, np.asarray(times, dtype=float)[:, None] - s.last)

    def runs(self, env: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The visit runs as ``(env, point, first, last)`` arrays (copies; times [s]), in order of their
        first step; only env ``env``'s when given."""
        s = self.state
        ids, ts = s.log_ids[:s.n_log], s.log_t[:s.n_log]
        if env is not None:
            pick = ids[:, 0] == env
            ids, ts = ids[pick], ts[pick]
        return ids[:, 0].copy(), ids[:, 1].copy(), ts[:, 0].copy(), ts[:, 1].copy()

    def mean_idleness_by_point(self, env: int = 0) -> np.ndarray:
        """``(P,)`` each point's idleness averaged over the sample steps of env ``env`` (NaN before any)."""
        n = self.state.samples[env]
        return self.state.idle_sum[env] / n if n else np.full(self.table.n_points, np.nan)

    def metrics(self, envs=None) -> dict:
        """The idleness metrics, pooled over the envs ``envs`` (default: all).

        Returns:
            ``{"idleness_mean", "idleness_worst", "visits" (per point, summed over the envs),
            "interval_mean", "interval_std", "interval_cv", "intervals"}`` (seconds; ``None`` where there
            is no sample or no interval; the std is the population one).
        """
        s, P = self.state, self.table.n_points
        rows = np.arange(self.n_envs) if envs is None else np.atleast_1d(np.asarray(envs, dtype=np.int64))
        n_samples = int(s.samples[rows].sum())
        mean = float(s.idle_sum[rows].sum() / (n_samples * P)) if n_samples and P else None
        worst = float(s.worst[rows].max()) if n_samples and P else None
        n_iv = int(s.iv_n[rows].sum())
        iv_mean = iv_std = cv = None
        if n_iv:
            iv_mean = float(s.iv_sum[rows].sum() / n_iv)
            iv_std = float(np.sqrt(max(float(s.iv_sq[rows].sum()) / n_iv - iv_mean * iv_mean, 0.0)))
            cv = iv_std / iv_mean if iv_mean > 0 else None
        return {"idleness_mean": mean, "idleness_worst": worst, "visits": s.visits[rows].sum(axis=0).tolist(),
                "interval_mean": iv_mean, "interval_std": iv_std, "interval_cv": cv, "intervals": n_iv}
