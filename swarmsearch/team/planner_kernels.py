"""The per-step laws of the baseline planners, compiled, one robot at a time.

Each baseline keeps a small state row per robot and reads a raw heading off it:

* ``random_walk`` (state ``(heading,)``): ``heading += sqrt(2 D dt) z`` with a standard normal ``z``;
* ``billiard`` (state ``(heading,)``): the heading never changes;
* ``levy`` (state ``(heading, time left)``): the run clock counts down by ``dt``; when it reaches 0
  the robot takes the new heading and the new run ``t_min (1 - u)^(-1/alpha)`` (Pareto law; both are
  drawn every step for every robot and used only when the run ends);
* ``lawnmower`` (state ``(waypoint index, time on this leg, time allowed)``): the robot heads for its
  waypoint; it switches to the next one of its cycle when it is within ``0.5001 v dt`` of it or the
  leg took longer than allowed, and the new leg is allowed ``patience d / v + slack`` seconds.

Random numbers are never drawn here: the caller draws them from its generator (``standard_normal`` for
a random walk; ``uniform(-pi, pi)`` then ``random`` for a Lévy flight) and passes them in, so a
compiled step and :mod:`swarmsearch.team.planners` consume one stream in one order.

The scalar functions (:func:`random_walk_advance`, :func:`levy_run_length`, :func:`levy_advance`,
:func:`lawnmower_advance`, :func:`lawnmower_heading`) and the dispatchers by planner code
(:func:`advance_one`, :func:`raw_heading_one`, :data:`PLANNER_KINDS`) can be called from other compiled
code; :func:`advance_batch` and :func:`raw_heading_batch` loop the scalar laws over a group
``(E, Ng)`` for the controllers. The loops hand scalars, not array rows, to the laws: a row view per
robot costs more than the law itself.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["PLANNER_KINDS", "advance_batch", "advance_one", "lawnmower_advance", "lawnmower_heading",
           "levy_advance", "levy_run_length", "levy_run_lengths", "random_walk_advance", "raw_heading_batch",
           "raw_heading_one"]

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
def levy_advance(heading: float, left: float, dt: float, new_heading: float, u: float, alpha: float,
                 t_min: float) -> tuple[float, float]:
    """Lévy-flight state after one step.

    Args:
        heading: raw heading [rad].
        left: time left in the run [s].
        dt: robot time step [s].
        new_heading: the heading taken if the run ends (a ``uniform(-pi, pi)`` draw).
        u: the uniform draw in [0, 1) of the next run (:func:`levy_run_length`; only used if the run ends).
        alpha, t_min: the Pareto law.

    Returns:
        ``(heading, left)``: unchanged but ``left - dt`` while ``left - dt > 0``, else the new run.
    """
    left = left - dt
    if left <= 0:
        return new_heading, levy_run_length(u, alpha, t_min)
    return heading, left


@njit(cache=True, error_model="numpy")
def lawnmower_advance(index: float, elapsed: float, allowed: float, px: float, py: float, dt: float,
                      plans: np.ndarray, robot: int, count: int, speed: float, patience: float,
                      slack: float) -> tuple[float, float, float]:
    """Waypoint-following state after one step.

    Args:
        index: current waypoint index (a whole number stored as a float).
        elapsed: time on this leg [s].
        allowed: time allowed for this leg [s].
        px, py: the robot's position after the step [m].
        dt: robot time step [s].
        plans: ``(Ng, W, 2)`` waypoints; the robot's are ``plans[robot]``, the first ``count`` of them
            its cycle.
        robot: the robot's index in the group.
        count: length of its cycle.
        speed: v [m/s].
        patience: factor on the straight travel time of a leg.
        slack: seconds added to the time allowed for a leg.

    Returns:
        ``(index, elapsed, allowed)``.
    """
    idx = int(index)
    elapsed = elapsed + dt
    dx, dy = plans[robot, idx, 0] - px, plans[robot, idx, 1] - py
    dist = math.sqrt(dx * dx + dy * dy)
    if not (dist <= 0.5001 * speed * dt or elapsed > allowed):
        return float(idx), elapsed, allowed
    nxt = (idx + 1) % count
    dx, dy = plans[robot, nxt, 0] - px, plans[robot, nxt, 1] - py
    d_next = math.sqrt(dx * dx + dy * dy)
    return float(nxt), 0.0, patience * d_next / speed + slack


@njit(cache=True, error_model="numpy")
def lawnmower_heading(index: float, px: float, py: float, plans: np.ndarray, robot: int) -> float:
    """Bearing [rad] from ``(px, py)`` to waypoint ``index`` of robot ``robot``'s ``plans[robot]`` (``plans`` ``(Ng, W, 2)``)."""
    idx = int(index)
    return math.atan2(plans[robot, idx, 1] - py, plans[robot, idx, 0] - px)


@njit(cache=True, error_model="numpy")
def advance_one(kind: int, p0: float, p1: float, p2: float, x0: float, x1: float, x2: float, dt: float,
                draw0: float, draw1: float, px: float, py: float, plans: np.ndarray, robot: int,
                count: int) -> tuple[float, float, float]:
    """One robot's planner state after one step, any baseline.

    Args:
        kind: planner code (:data:`PLANNER_KINDS`).
        p0, p1, p2: the planner's parameters (see :data:`PLANNER_KINDS`; unused ones 0).
        x0, x1, x2: the state row (unused components 0).
        dt: robot time step [s].
        draw0: random walk: the normal draw; Lévy: the new heading.
        draw1: Lévy: the uniform draw of the new run.
        px, py: the robot's position after the step (lawnmower).
        plans: ``(Ng, W, 2)`` waypoints (lawnmower; else any 3-D float array).
        robot: the robot's index in the group (lawnmower).
        count: its cycle length (lawnmower).

    Returns:
        The new state row ``(x0, x1, x2)``.
    """
    if kind == 0:
        return random_walk_advance(x0, dt, p0, draw0), x1, x2
    if kind == 1:
        return x0, x1, x2
    if kind == 2:
        h, left = levy_advance(x0, x1, dt, draw0, draw1, p0, p1)
        return h, left, x2
    return lawnmower_advance(x0, x1, x2, px, py, dt, plans, robot, count, p0, p1, p2)


@njit(cache=True, error_model="numpy")
def raw_heading_one(kind: int, x0: float, px: float, py: float, plans: np.ndarray, robot: int) -> float:
    """Raw heading [rad] of one robot's planner state (first component ``x0``) at ``(px, py)``."""
    if kind == 3:
        return lawnmower_heading(x0, px, py, plans, robot)
    return x0


@njit(cache=True, error_model="numpy")
def advance_batch(kind: int, params: np.ndarray, state: np.ndarray, dt: float, draw0: np.ndarray,
                  draw1: np.ndarray, positions: np.ndarray, plans: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The planner's step over a group (the scalar laws, robot by robot).

    Args:
        kind: planner code (:data:`PLANNER_KINDS`).
        params: parameter row.
        state: ``(E, Ng, d)``.
        dt: robot time step [s].
        draw0, draw1: ``(E, Ng)`` draws; only those the planner needs are read (random walk: ``draw0``;
            Lévy: both), the others may be any 2-D array.
        positions: ``(E, Ng, 2)`` positions after the step (lawnmower; else any 3-D array).
        plans: ``(Ng, W, 2)`` waypoints (lawnmower; else any 3-D array).
        counts: ``(Ng,)`` int64 cycle lengths (lawnmower; else any 1-D int64 array).

    Returns:
        ``(E, Ng, d)`` the new states.
    """
    n_env, n_rob = state.shape[0], state.shape[1]
    out = state.copy()
    if kind == 0:
        for e in range(n_env):
            for j in range(n_rob):
                out[e, j, 0] = random_walk_advance(state[e, j, 0], dt, params[0], draw0[e, j])
    elif kind == 2:
        for e in range(n_env):
            for j in range(n_rob):
                out[e, j, 0], out[e, j, 1] = levy_advance(state[e, j, 0], state[e, j, 1], dt, draw0[e, j],
                                                          draw1[e, j], params[0], params[1])
    elif kind == 3:
        for e in range(n_env):
            for j in range(n_rob):
                out[e, j, 0], out[e, j, 1], out[e, j, 2] = lawnmower_advance(
                    state[e, j, 0], state[e, j, 1], state[e, j, 2], positions[e, j, 0], positions[e, j, 1], dt,
                    plans, j, counts[j], params[0], params[1], params[2])
    return out


@njit(cache=True, error_model="numpy")
def raw_heading_batch(kind: int, state: np.ndarray, positions: np.ndarray, plans: np.ndarray) -> np.ndarray:
    """The raw headings ``(E, Ng)`` [rad] of a group's states ``(E, Ng, d)``."""
    n_env, n_rob = state.shape[0], state.shape[1]
    out = np.empty((n_env, n_rob))
    for e in range(n_env):
        for j in range(n_rob):
            if kind == 3:
                out[e, j] = lawnmower_heading(state[e, j, 0], positions[e, j, 0], positions[e, j, 1], plans, j)
            else:
                out[e, j] = state[e, j, 0]
    return out


@njit(cache=True, error_model="numpy")
def levy_run_lengths(u: np.ndarray, alpha: float, t_min: float) -> np.ndarray:
    """:func:`levy_run_length` of every uniform draw of ``u`` (any shape, C-contiguous)."""
    out = np.empty_like(u)
    flat_u, flat_out = u.reshape(-1), out.reshape(-1)
    for i in range(flat_u.size):
        flat_out[i] = levy_run_length(flat_u[i], alpha, t_min)
    return out
