"""Plain numpy reference of the baseline planners' steps, the coverage-bias turn rule and the heading
maps (for tests only).

Array by array, in the order of the original vectorised code; the compiled per-robot laws of
:mod:`swarmsearch.team.planner_kernels`, :mod:`swarmsearch.team.steering_kernels` and
:mod:`swarmsearch.dynamics.heading` are tested against these with the same seeds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["coverage_bias_turn", "embed", "lawnmower_advance", "lawnmower_raw_heading", "levy_advance",
           "levy_initial_state", "levy_runs", "random_walk_advance", "raw_heading"]


def random_walk_advance(state: np.ndarray, dt: float, rng: np.random.Generator, diffusion: float) -> np.ndarray:
    """Brownian heading step of states ``(..., 1)``."""
    return state + np.sqrt(2.0 * diffusion * dt) * rng.standard_normal(state.shape)


def levy_runs(rng: np.random.Generator, shape, alpha: float, t_min: float) -> np.ndarray:
    """Pareto run durations."""
    return t_min * (1.0 - rng.random(shape)) ** (-1.0 / alpha)


def levy_initial_state(rng: np.random.Generator, n_envs: int, count: int, alpha: float, t_min: float) -> np.ndarray:
    """Initial (heading, time left) ``(E, Ng, 2)``."""
    shape = (n_envs, count)
    return np.stack([rng.uniform(-np.pi, np.pi, shape), levy_runs(rng, shape, alpha, t_min)], axis=-1)


def levy_advance(state: np.ndarray, dt: float, rng: np.random.Generator, alpha: float, t_min: float) -> np.ndarray:
    """One Lévy-flight step of states ``(..., 2)``."""
    heading, left = state[..., 0], state[..., 1] - dt
    new_heading = rng.uniform(-np.pi, np.pi, heading.shape)
    new_runs = levy_runs(rng, heading.shape, alpha, t_min)
    turn = left <= 0
    return np.stack([np.where(turn, new_heading, heading), np.where(turn, new_runs, left)], axis=-1)


def _target(plan: np.ndarray, idx: np.ndarray) -> np.ndarray:
    return plan[np.arange(idx.shape[-1])[None, :], idx]


def lawnmower_advance(plan: np.ndarray, count: np.ndarray, speed: float, patience: float, slack: float,
                      state: np.ndarray, dt: float, positions: np.ndarray) -> np.ndarray:
    """One waypoint-following step; ``plan`` ``(Ng, W, 2)``, ``count`` ``(Ng,)``, ``state`` ``(E, Ng, 3)``."""
    idx = state[..., 0].astype(np.int64)
    elapsed = state[..., 1] + dt
    dist = np.linalg.norm(_target(plan, idx) - positions, axis=-1)
    switch = (dist <= 0.5001 * speed * dt) | (elapsed > state[..., 2])
    nxt = np.where(switch, (idx + 1) % count[None, :], idx)
    d_next = np.linalg.norm(_target(plan, nxt) - positions, axis=-1)
    budget = np.where(switch, patience * d_next / speed + slack, state[..., 2])
    return np.stack([nxt.astype(float), np.where(switch, 0.0, elapsed), budget], axis=-1)


def lawnmower_raw_heading(plan: np.ndarray, state: np.ndarray, positions: np.ndarray | None) -> np.ndarray:
    """Bearing ``(E, Ng)`` of each robot's current waypoint."""
    if positions is None:
        return np.zeros(state.shape[:-1])
    d = _target(plan, state[..., 0].astype(np.int64)) - positions
    return np.arctan2(d[..., 1], d[..., 0])


def raw_heading(mode: str, index: int, plane: tuple[int, int], x: np.ndarray, dx: np.ndarray | None = None) -> np.ndarray:
    """Raw heading of states ``(..., d)`` in mode ``state``, ``phase`` or ``velocity``."""
    if mode == "state":
        return x[..., index]
    i, j = plane
    if mode == "phase":
        return np.arctan2(x[..., j], x[..., i])
    return np.arctan2(dx[..., j], dx[..., i])


def embed(sigma: np.ndarray, gain: np.ndarray, raw: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Heading ``theta = sigma * gain * raw + phi``."""
    return sigma * gain * raw + phi


def coverage_bias_turn(grid, robot_map: np.ndarray, positions: np.ndarray, headings: np.ndarray,
                       gain: np.ndarray, lookahead: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Turn rates ``(E, N)`` toward uncovered ground of each robot's own map ``(E, N, n_cells)``."""
    E, N = headings.shape
    env = np.arange(E)[:, None]
    robot = np.arange(N)[None, :]
    uncovered = []
    for side in (1.0, 0.0, -1.0):
        th = headings + side * angle
        probe = positions + lookahead[:, None] * np.stack([np.cos(th), np.sin(th)], axis=-1)
        ij = np.floor((probe - grid.origin) / grid.cell_size).astype(np.int64)
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < grid.nx) & (ij[..., 1] >= 0) & (ij[..., 1] < grid.ny)
        flat = np.where(inside, ij[..., 1] * grid.nx + ij[..., 0], 0)
        uncovered.append(inside & grid.free_mask[flat] & ~robot_map[env, robot, flat])
    left, ahead, right = (u.astype(float) for u in uncovered)
    return gain * (left - right) * (1.0 - ahead)
