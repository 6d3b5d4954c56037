"""The per-step laws of the baseline planners, compiled, one robot at a time.

Each baseline keeps a small state row per robot and reads a raw heading off it:

* ``random_walk`` (state ``(heading,)``): ``heading += sqrt(2 D dt) z`` with a standard normal ``z``;
* ``billiard`` (state ``(heading,)``): the heading never changes;
* ``levy`` (state ``(heading, time left)``): the run clock counts down by ``dt``; when it reaches 0
  the robot takes the new heading and the new run ``t_min (1 - u)^(-1/alpha)`` (Pareto law);
* ``lawnmower`` (state ``(waypoint index, time on this leg, time allowed)``): the robot heads for its
  waypoint; it switches to the next one of its cycle when it is within ``0.5001 v dt`` of it or the
  leg took longer than allowed, and the new leg is allowed ``patience d / v + slack`` seconds.

Random numbers are never drawn here: the caller draws them from its generator (``standard_normal`` for
a random walk; ``uniform(-pi, pi)`` then ``random`` for a Lévy flight) and passes them in, so a
compiled step and :mod:`swarmsearch.team.planners` consume one stream in one order.

The scalar functions (:func:`random_walk_advance`, :func:`levy_run_length`, :func:`levy_advance`,
:func:`lawnmower_advance`, :func:`lawnmower_heading`) and the row dispatchers
(:func:`advance_row`, :func:`raw_heading_row`, by planner code :data:`PLANNER_KINDS`) can be called
from other compiled code; :func:`advance_batch` and :func:`raw_heading_batch` loop them over a group
``(E, Ng)`` for the controllers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["PLANNER_KINDS", "advance_batch", "advance_row", "lawnmower_advance", "lawnmower_heading",
           "levy_advance", "levy_run_length", "levy_run_lengths", "random_walk_advance", "raw_heading_batch",
           "raw_heading_row"]

#: Baseline planners with a compiled step, by registry name. Their parameter rows ``params``:
#: random_walk ``(diffusion,)``, billiard ``()``, levy ``(alpha, t_min)``,
#: lawnmower ``(speed, patience, slack)``.
PLANNER_KINDS = {"random_walk": 0, "billiard": 1, "levy": 2, "lawnmower": 3}


@njit(cache=True, error_model="numpy")
def random_walk_advance(heading: float, dt: float, diffusion: float, z: float) -> float:
    """Brownian heading after one step.

    Args:
        heading: raw heading [rad].
        dt: robot time step [s].
        diffusion: rotational diffusion ``D`` [rad²/s].
        z: a standard normal draw.

    Returns:
        ``heading + sqrt(2 D dt) z``.
    """
    return heading + math.sqrt(2.0 * diffusion * dt) * z


@njit(cache=True, error_model="numpy")
def levy_run_length(u: float, alpha: float, t_min: float) -> float:
    """Duration of a Lévy run, ``P(T > t) = (t / t_min)^(-alpha)``, from a uniform draw ``u`` in [0, 1)."""
    return t_min * (1.0 - u) ** (-1.0 / alpha)


@njit(cache=True, error_model="numpy")
def levy_advance(heading: float, left: float, dt: float, new_heading: float, new_run: float) -> tuple[float, float]:
    """Lévy-flight state after one step.

    Args:
        heading: raw heading [rad].
        left: time left in the run [s].
        dt: robot time step [s].
        new_heading: the heading taken if the run ends (a ``uniform(-pi, pi)`` draw).
        new_run: the next run's duration (:func:`levy_run_length`) [s].

    Returns:
        ``(heading, left)``: unchanged but ``left - dt`` while ``left - dt > 0``, else the new run.
    """
    left = left - dt
    if left <= 0:
        return new_heading, new_run
    return heading, left


@njit(cache=True, error_model="numpy")
def lawnmower_advance(index: float, elapsed: float, allowed: float, px: float, py: float, dt: float,
                      plan: np.ndarray, count: int, speed: float, patience: float,
                      slack: float) -> tuple[float, float, float]:
    """Waypoint-following state after one step.

    Args:
        index: current waypoint index (a whole number stored as a float).
        elapsed: time on this leg [s].
        allowed: time allowed for this leg [s].
        px, py: the robot's position after the step [m].
        dt: robot time step [s].
        plan: ``(W, 2)`` the robot's waypoints (the first ``count`` form its cycle).
        count: length of the cycle.
        speed: v [m/s].
        patience: factor on the straight travel time of a leg.
        slack: seconds added to the time allowed for a leg.

    Returns:
        ``(index, elapsed, allowed)``.
    """
    idx = int(index)
    elapsed = elapsed + dt
    dx, dy = plan[idx, 0] - px, plan[idx, 1] - py
    dist = math.sqrt(dx * dx + dy * dy)
    if not (dist <= 0.5001 * speed * dt or elapsed > allowed):
        return float(idx), elapsed, allowed
    nxt = (idx + 1) % count
    dx, dy = plan[nxt, 0] - px, plan[nxt, 1] - py
    d_next = math.sqrt(dx * dx + dy * dy)
    return float(nxt), 0.0, patience * d_next / speed + slack


@njit(cache=True, error_model="numpy")
def lawnmower_heading(index: float, px: float, py: float, plan: np.ndarray) -> float:
    """Bearing [rad] from ``(px, py)`` to waypoint ``index`` of ``plan`` ``(W, 2)``."""
    idx = int(index)
    return math.atan2(plan[idx, 1] - py, plan[idx, 0] - px)


@njit(cache=True, error_model="numpy")
def advance_row(kind: int, params: np.ndarray, x: np.ndarray, dt: float, draw0: float, draw1: float,
                px: float, py: float, plan: np.ndarray, count: int, out: np.ndarray) -> None:
    """One robot's planner state after one step, written to ``out``.

    Args:
        kind: planner code (:data:`PLANNER_KINDS`).
        params: the planner's parameter row (see :data:`PLANNER_KINDS`).
        x: ``(d,)`` state row.
        dt: robot time step [s].
        draw0: random walk: the normal draw; Lévy: the new heading.
        draw1: Lévy: the uniform draw of the new run.
        px, py: the robot's position after the step (lawnmower).
        plan: ``(W, 2)`` the robot's waypoints (lawnmower).
        count: its cycle length (lawnmower).
        out: ``(d,)`` the new state row (may be ``x``).
    """
    if kind == 0:
        out[0] = random_walk_advance(x[0], dt, params[0], draw0)
    elif kind == 1:
        out[0] = x[0]
    elif kind == 2:
        out[0], out[1] = levy_advance(x[0], x[1], dt, draw0, levy_run_length(draw1, params[0], params[1]))
    else:
        out[0], out[1], out[2] = lawnmower_advance(x[0], x[1], x[2], px, py, dt, plan, count,
                                                   params[0], params[1], params[2])


@njit(cache=True, error_model="numpy")
def raw_heading_row(kind: int, x: np.ndarray, px: float, py: float, plan: np.ndarray) -> float:
    """Raw heading [rad] of one robot's planner state ``x`` ``(d,)`` at ``(px, py)``."""
    if kind == 3:
        return lawnmower_heading(x[0], px, py, plan)
    return x[0]


@njit(cache=True, error_model="numpy")
def advance_batch(kind: int, params: np.ndarray, state: np.ndarray, dt: float, draw0: np.ndarray,
                  draw1: np.ndarray, positions: np.ndarray, plans: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """:func:`advance_row` over a group.

    Args:
        kind: planner code.
        params: parameter row.
        state: ``(E, Ng, d)``.
        dt: robot time step [s].
        draw0, draw1: ``(E, Ng)`` draws; only those the planner needs are read (random walk: ``draw0``;
            Lévy: both), the others may be any 2-D array.
        positions: ``(E, Ng, 2)`` positions after the step (lawnmower; else any ``(E', Ng', 2)``).
        plans: ``(Ng, W, 2)`` waypoints (lawnmower; else any ``(G, W, 2)``).
        counts: ``(Ng,)`` int64 cycle lengths (lawnmower).

    Returns:
        ``(E, Ng, d)`` the new states.
    """
    n_env, n_rob = state.shape[0], state.shape[1]
    out = np.empty_like(state)
    for e in range(n_env):
        for j in range(n_rob):
            if kind == 3:
                advance_row(kind, params, state[e, j], dt, 0.0, 0.0, positions[e, j, 0], positions[e, j, 1],
                            plans[j], counts[j], out[e, j])
            else:
                d0 = draw0[e, j] if kind != 1 else 0.0
                d1 = draw1[e, j] if kind == 2 else 0.0
                advance_row(kind, params, state[e, j], dt, d0, d1, 0.0, 0.0, plans[0], 1, out[e, j])
    return out


@njit(cache=True, error_model="numpy")
def raw_heading_batch(kind: int, state: np.ndarray, positions: np.ndarray, plans: np.ndarray) -> np.ndarray:
    """:func:`raw_heading_row` over a group: ``state`` ``(E, Ng, d)`` → ``(E, Ng)`` [rad]."""
    n_env, n_rob = state.shape[0], state.shape[1]
    out = np.empty((n_env, n_rob))
    for e in range(n_env):
        for j in range(n_rob):
            if kind == 3:
                out[e, j] = raw_heading_row(kind, state[e, j], positions[e, j, 0], positions[e, j, 1], plans[j])
            else:
                out[e, j] = raw_heading_row(kind, state[e, j], 0.0, 0.0, plans[0])
    return out


@njit(cache=True, error_model="numpy")
def levy_run_lengths(u: np.ndarray, alpha: float, t_min: float) -> np.ndarray:
    """:func:`levy_run_length` of every uniform draw of ``u`` (any shape, C-contiguous)."""
    out = np.empty_like(u)
    flat_u, flat_out = u.reshape(-1), out.reshape(-1)
    for i in range(flat_u.size):
        flat_out[i] = levy_run_length(flat_u[i], alpha, t_min)
    return out
