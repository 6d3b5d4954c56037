"""Intruders against a patrol, evaluated exactly on a run's record of visits (``[[intruders]]``).

An intruder strikes at a point of interest ``p`` (the ``[patrol]`` points; without a ``[patrol]`` table
the free coverage cells' centres, visited within the sensor radius) from a time ``t0`` and needs
``dwell`` seconds there. The attempt is *detected* iff some robot is within the visit radius of ``p``
at some step time in ``[t0, t0 + dwell]`` (to 1e-9 of a step) — read from the run's visit runs
(:meth:`swarmsearch.world.idleness.Patrol.runs`), so the outcome is exact for the run. Strategies:

* ``random``: a uniformly random point, ``t0`` uniform in ``[warmup, T - dwell]`` (``T`` the env's time);
* ``watching``: starts watching at a uniformly random step in ``[warmup, T - watch - dwell]``, watches
  ``watch`` seconds, picks the point whose longest idle stretch within the watch was longest (ties at
  random) and strikes at the first step after the next visit to that point ends (at the end of the
  watch when no visit comes again; at ``T - dwell`` at the latest);
* ``predicting``: at a uniformly random step ``t0`` in ``[warmup, T - dwell]`` it knows every robot's
  position and controller state up to ``±precision`` per component (uniform errors; a position whose
  error would leave the free space is known exactly; so are the discrete components of a planner's
  state, its ``exact_state``: waypoint and target indices), but not the robots' future random draws
  (controller noise, radio drops: the forecast draws its own). It copies the simulator at ``t0``,
  perturbs it, simulates ``dwell`` forward, and strikes at ``t0`` at the point its forecast leaves
  unvisited longest within the dwell (ties at random). Its copies come from a *replay* of the run
  from its start (same seed, same bits; checked at the end against the run's positions and visit
  record), so it needs a run stepped without actions and without
  :meth:`~swarmsearch.sim.simulator.Simulator.reset_envs`.

Cost: ``random`` and ``watching`` read the record only (``O(attempts × visit runs)``); ``predicting``
replays the run once and simulates ``attempts × E × ceil(dwell / dt)`` steps of an E-env batch (one
forecast per attempt, all envs stepped), plus one deep copy of the simulator per attempt.

Draws come from child 6 of the simulator's seed sequence (children 0–5 are the initial conditions,
noise, radio, sensing, reports and the targets' motion: no existing stream shifts), one stream per
intruder entry and env: ``SeedSequence(seed, spawn_key=(6, i, e))`` for a batch seeded ``seed``, and
``(6, i, 0)`` of env ``e``'s own seed when seeded per env (so env ``e`` is evaluated as a one-env
simulator of that seed is).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from ..errors import SwarmsearchError
from ..team.streams import EnvStreams
from .seeds import generator

__all__ = ["INTRUDER_STREAM", "IntruderOutcome", "STRATEGIES", "caught", "evaluate_intruders", "forget_draws",
           "intruder_rng", "longest_idle", "perturb", "wilson"]

#: The child of the simulator's seed sequence the intruders draw from.
INTRUDER_STREAM = 6

#: The strategies evaluated on a run's record (``agent`` intruders live in the PettingZoo env).
STRATEGIES = ("random", "watching", "predicting")

_EPS = 1e-9  # a step time within 1e-9 of a step of a bound counts as on it
_Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = _Z95) -> tuple[float, float] | None:
    """Wilson's score interval of a binomial proportion ``k / n`` (95 % for the default ``z``); ``None`` for n = 0."""
    if n <= 0:
        return None
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (0.0 if k == 0 else max(0.0, mid - half)), (1.0 if k == n else min(1.0, mid + half))


def intruder_rng(sim, index: int, env: int) -> np.random.Generator:
    """The generator of intruder entry ``index`` in env ``env`` (see the module's notes on streams)."""
    children = sim.state.seeds.children
    if isinstance(children, list):
        return generator(np.random.SeedSequence(children[env][0].seed, spawn_key=(INTRUDER_STREAM, index, 0)))
    seq = sim.state.seeds.seq
    return generator(np.random.SeedSequence(seq.entropy,
                                            spawn_key=tuple(seq.spawn_key) + (INTRUDER_STREAM, index, env)))


@dataclass(frozen=True)
class IntruderOutcome:
    """The attempts of one ``[[intruders]]`` entry in every env.

    Attributes:
        index: the entry's place in ``scenario.intruders``; strategy, dwell: as in the entry.
        evaluated: ``(E,)`` bool, the env's run was long enough (``T >= dwell``, and ``T >= watch + dwell``
            for ``watching``).
        point: ``(E, A)`` int, where each attempt struck; t0: ``(E, A)`` when [s];
        window: ``(E, A, 2)`` int, the first and last step of ``[t0, t0 + dwell]``;
        detected: ``(E, A)`` bool (all ``False`` in envs not evaluated).
    """

    index: int
    strategy: str
    dwell: float
    evaluated: np.ndarray
    point: np.ndarray
    t0: np.ndarray
    window: np.ndarray
    detected: np.ndarray

    def result(self, env: int | None = None) -> dict:
        """``{"strategy", "dwell", "attempts", "detected", "probability", "ci95"}`` of env ``env``, or
        pooled over the envs (``None``); ``probability`` and ``ci95`` (Wilson, ``[lo, hi]``) are
        ``None`` without attempts."""
        rows = np.arange(len(self.evaluated)) if env is None else np.array([env])
        rows = rows[self.evaluated[rows]]
        n = int(len(rows) * self.detected.shape[1])
        k = int(self.detected[rows].sum())
        ci = wilson(k, n)
        return {"strategy": self.strategy, "dwell": self.dwell, "attempts": n, "detected": k,
                "probability": k / n if n else None, "ci95": None if ci is None else [ci[0], ci[1]]}


def _steps(times: np.ndarray, dt: float) -> np.ndarray:
    return np.rint(np.asarray(times, dtype=float) / dt).astype(np.int64)


class _Record:
    """One env's visit runs in steps, sorted by (point, first step)."""

    def __init__(self, patrol, env: int, dt: float):
        _, point, first, last = patrol.runs(env)
        order = np.lexsort((first, point))
        self.point, self.first, self.last = point[order], _steps(first[order], dt), _steps(last[order], dt)
        self.span = int(self.last.max(initial=0)) + 2
        self.keys = self.point * self.span + self.first
        self.n_points = patrol.table.n_points


def caught(rec: _Record, point: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether point ``point[a]`` is in range at some step of ``[lo[a], hi[a]]`` (arrays of attempts)."""
    point, lo, hi = (np.asarray(v, dtype=np.int64) for v in (point, lo, hi))
    j = np.searchsorted(rec.keys, point * rec.span + np.minimum(hi, rec.span - 1), side="right") - 1
    ok = j >= 0
    jj = np.maximum(j, 0)
    return ok & (rec.point[jj] == point) & (rec.last[jj] >= lo) & (lo <= hi) if len(rec.keys) else np.zeros(
        len(point), bool)


def longest_idle(rec: _Record, lo: int, hi: int) -> np.ndarray:
    """``(P,)`` the longest stretch of steps of ``[lo, hi]`` in which each point was out of every robot's
    range (``hi - lo + 1`` for a point not visited then)."""
    P = rec.n_points
    best = np.full(P, hi - lo + 1, dtype=np.int64)
    m = (rec.last >= lo) & (rec.first <= hi)
    if not m.any():
        return best
    p, a, b = rec.point[m], np.maximum(rec.first[m], lo), np.minimum(rec.last[m], hi)
    best[np.unique(p)] = 0
    lead = np.ones(len(p), bool)
    lead[1:] = p[1:] != p[:-1]
    tail = np.ones(len(p), bool)
    tail[:-1] = p[1:] != p[:-1]
    gaps = np.where(lead, a - lo, a - np.concatenate([[0], b[:-1]]) - 1)
    np.maximum.at(best, p, gaps)
    np.maximum.at(best, p[tail], hi - b[tail])
    return best


def _pick(rng: np.random.Generator, score: np.ndarray) -> int:
    """The index of the largest score, ties broken uniformly at random."""
    top = np.flatnonzero(score == score.max())
    return int(top[0] if len(top) == 1 else top[rng.integers(len(top))])


def evaluate_intruders(sim, strategies: tuple[str, ...] = STRATEGIES) -> list[IntruderOutcome]:
    """Evaluate every ``[[intruders]]`` entry but ``agent`` ones on the run ``sim`` has made so far.

    Args:
        sim: a :class:`~swarmsearch.sim.simulator.Simulator` after its run (it is not changed).
        strategies: only the entries of these strategies.

    Returns:
        One :class:`IntruderOutcome` per evaluated entry, in the scenario's order.

    Raises:
        SwarmsearchError: ``predicting`` intruders on a run that its replay does not reproduce (a run
            stepped with actions, or with envs reset on their own).
    """
    specs = [(i, it) for i, it in enumerate(sim.scenario.intruders)
             if it.strategy in STRATEGIES and it.strategy in strategies]
    if not specs or sim.patrol is None:
        return []
    dt, E = sim.dt, sim.n_envs
    warmup = sim.patrol.table.warmup
    end = np.asarray(sim.env_steps, dtype=np.int64)
    records = [_Record(sim.patrol, e, dt) for e in range(E)]
    out: list[IntruderOutcome | None] = []
    forecasts = []
    for i, it in specs:
        A, dwell = int(it.attempts), float(it.dwell)
        m = int(math.floor(dwell / dt + _EPS))
        point = np.zeros((E, A), np.int64)
        t0 = np.zeros((E, A))
        window = np.zeros((E, A, 2), np.int64)
        evaluated = np.zeros(E, bool)
        rngs = [intruder_rng(sim, i, e) for e in range(E)]
        for e in range(E):
            T, rng, rec = end[e] * dt, rngs[e], records[e]
            k_hi = int(math.floor((T - dwell) / dt + _EPS))
            if it.strategy == "watching":
                w = int(round(float(it.watch) / dt))
                hi = int(math.floor((T - float(it.watch) - dwell) / dt + _EPS))
                if hi < 0:
                    continue
                lo = int(math.ceil(min(warmup, hi * dt) / dt - _EPS))
                for a, s in enumerate(rng.integers(lo, hi + 1, size=A)):
                    w_hi = int(s) + w
                    p = _pick(rng, longest_idle(rec, int(s), w_hi))
                    sel = np.flatnonzero((rec.point == p) & (rec.last >= w_hi))
                    k = int(rec.last[sel[0]]) + 1 if len(sel) else w_hi
                    k = min(k, k_hi)
                    point[e, a], t0[e, a], window[e, a] = p, k * dt, (k, k + m)
            elif it.strategy == "random":
                if k_hi < 0:
                    continue
                lo_t = min(warmup, T - dwell)
                point[e] = rng.integers(0, rec.n_points, size=A)
                t0[e] = rng.uniform(lo_t, T - dwell, size=A)
                window[e, :, 0] = np.ceil(t0[e] / dt - _EPS)
                window[e, :, 1] = np.floor((t0[e] + dwell) / dt + _EPS)
            else:  # predicting: the points come from the forecasts below
                if k_hi < 0:
                    continue
                lo = int(math.ceil(min(warmup, k_hi * dt) / dt - _EPS))
                ks = rng.integers(lo, k_hi + 1, size=A)
                t0[e], window[e, :, 0], window[e, :, 1] = ks * dt, ks, ks + m
            evaluated[e] = True
        if it.strategy == "predicting":
            forecasts.append((len(out), it, m, rngs))
        out.append(IntruderOutcome(index=i, strategy=it.strategy, dwell=dwell, evaluated=evaluated, point=point,
                                   t0=t0, window=window, detected=np.zeros((E, A), bool)))
    if forecasts:
        _forecast(sim, out, forecasts)
    for o in out:
        for e in range(E):
            if o.evaluated[e]:
                o.detected[e] = caught(records[e], o.point[e], o.window[e, :, 0], o.window[e, :, 1])
    return out


def _fresh_streams(rng: np.random.Generator, like):
    """New random streams in the form of ``like`` (a generator or :class:`EnvStreams`), seeded from ``rng``."""
    if isinstance(like, EnvStreams):
        return EnvStreams([np.random.Generator(np.random.PCG64(int(s)))
                           for s in rng.integers(2 ** 63, size=len(like))])
    if isinstance(like, np.random.Generator):
        return np.random.Generator(np.random.PCG64(int(rng.integers(2 ** 63))))
    return like


def _copy(sim):
    """A deep copy of a simulator that shares its static parts (its :class:`~swarmsearch.sim.setup.Setup`)."""
    return copy.deepcopy(sim, {id(sim.setup): sim.setup})


def perturb(snap, env: int, rng: np.random.Generator, precision: float) -> None:
    """What a predicting intruder knows of env ``env`` of ``snap`` (in place): every robot's position and
    controller state plus a uniform error of half-width ``precision`` per component (a position that
    would leave the free space, and a controller's ``exact_state`` components, are kept exact). Call
    :meth:`~swarmsearch.sim.simulator.Simulator.refresh_headings` (or :func:`forget_draws`) after."""
    pos = snap.positions[env] + rng.uniform(-precision, precision, size=snap.positions[env].shape)
    inside = snap.arena.contains(pos)
    snap.positions[env] = np.where(inside[:, None], pos, snap.positions[env])
    for x, ctrl in zip(snap.states, snap.controllers):
        dx = rng.uniform(-precision, precision, size=x[env].shape)
        dx[..., list(ctrl.exact_state)] = 0.0  # indices (waypoint, target) are known exactly
        x[env] = x[env] + dx


def forget_draws(snap, seeder: np.random.Generator) -> None:
    """Give ``snap`` new controller-noise and radio streams seeded from ``seeder`` (a forecast does not
    know the run's future draws) and recompute its headings from its (perturbed) states."""
    snap.noise_rng = _fresh_streams(seeder, snap.noise_rng)
    if getattr(snap.comms, "rng", None) is not None:
        snap.comms.rng = _fresh_streams(seeder, snap.comms.rng)
    snap.refresh_headings()


def _forecast(sim, out: list[IntruderOutcome], forecasts: list) -> None:
    """The predicting intruders' points: replay the run, copy it at each attempt's step, perturb, forecast."""
    if np.any(sim.env_steps != sim.steps_done):
        raise SwarmsearchError("predicting intruders replay the run from its start: some envs were reset on "
                               "their own (reset_envs)")
    replay = _copy(sim)
    replay.reset()
    jobs = sorted((int(o_k), j, e, a) for j, (slot, it, m, rngs) in enumerate(forecasts)
                  for e in range(sim.n_envs) if out[slot].evaluated[e]
                  for a, o_k in enumerate(out[slot].window[e, :, 0]))
    dt = sim.dt
    g = 0
    while g < len(jobs):
        k, j = jobs[g][0], jobs[g][1]
        h = g
        while h < len(jobs) and jobs[h][:2] == (k, j):
            h += 1
        group, g = jobs[g:h], h
        slot, it, m, rngs = forecasts[j]
        replay.step(k - replay.steps_done)
        snap = _copy(replay)
        prec = float(it.precision)
        for _, _, e, _ in group:
            perturb(snap, e, rngs[e], prec)
        forget_draws(snap, rngs[group[0][2]])
        snap.step(m)
        o = out[slot]
        for _, _, e, a in group:
            rec = _Record(snap.patrol, e, dt)
            o.point[e, a] = _pick(rngs[e], longest_idle(rec, k, k + m))
    replay.step(sim.steps_done - replay.steps_done)
    same = np.array_equal(replay.positions, sim.positions) and replay.patrol.state.n_log == sim.patrol.state.n_log \
        and np.array_equal(replay.patrol.runs()[2], sim.patrol.runs()[2])
    if not same:
        raise SwarmsearchError("predicting intruders replay the run from its start, and the replay differs from "
                               "the run: it was stepped with actions (speed_scale, turn) or changed from outside")
