"""A deliberately plain, slow simulator of one Lorenz robot (for tests only).

Every law written out literally: the Lorenz field, a classical RK4 step, the heading
``theta = sigma g x_k + phi`` (eqs. 7–10), the chord ``v dt (cos theta, sin theta)``, the shapely mirror
mapping of :mod:`oracles.geometry_reference` (eqs. 11–12) with ``(sigma, phi) -> (parity sigma,
parity phi + offset)``, and coverage as "a free cell whose centre came within the sensor radius of a
position the robot stood on".
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .geometry_reference import reference_move


def lorenz(x: np.ndarray, sigma: float, rho: float, beta: float) -> np.ndarray:
    return np.array([sigma * (x[1] - x[0]), x[0] * (rho - x[2]) - x[1], x[0] * x[1] - beta * x[2]])


def rk4(f, x: np.ndarray, h: float) -> np.ndarray:
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def run(free, start, state, params, *, index: int, gain: float, offset: float, speed: float, dt: float,
        time_scale: float, steps: int, max_bounces: int = 8):
    """Positions ``(steps + 1, 2)``, headings ``(steps + 1,)`` and the number of bounces."""
    pos = np.asarray(start, dtype=float)
    x = np.asarray(state, dtype=float)
    sigma, phi = 1.0, float(offset)
    f = lambda y: lorenz(y, *params)  # noqa: E731
    positions, headings, bounces = [pos.copy()], [sigma * gain * x[index] + phi], 0
    for _ in range(steps):
        theta = sigma * gain * x[index] + phi
        delta = speed * dt * np.array([math.cos(theta), math.sin(theta)])
        pos, parity, off, nb, _ = reference_move(free, pos, delta, max_bounces)
        sigma, phi = parity * sigma, parity * phi + off
        bounces += nb
        x = rk4(f, x, dt * time_scale)
        positions.append(pos.copy())
        headings.append(sigma * gain * x[index] + phi)
    return np.array(positions), np.array(headings), bounces


def covered_cells(free, bounds, cell_size: float, positions: np.ndarray, radius: float) -> np.ndarray:
    """Flat indices (row-major from the lower-left cell) of the free cells whose centres came within
    ``radius`` of one of ``positions`` ``(T, 2)``."""
    x0, y0, x1, y1 = bounds
    nx = max(1, int(math.ceil((x1 - x0) / cell_size - 1e-9)))
    ny = max(1, int(math.ceil((y1 - y0) / cell_size - 1e-9)))
    cells = []
    for iy in range(ny):
        for ix in range(nx):
            c = np.array([x0 + (ix + 0.5) * cell_size, y0 + (iy + 0.5) * cell_size])
            if not shapely.contains_xy(free, c[0], c[1]):
                continue
            if (np.hypot(*(positions - c).T) <= radius).any():
                cells.append(iy * nx + ix)
    return np.array(cells, dtype=np.int64)
