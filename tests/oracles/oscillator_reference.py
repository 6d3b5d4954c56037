"""Plain numpy vector fields of the oscillator families and a plain Runge-Kutta step (for tests only).

Each function is the textbook formula written array by array, with the parameters passed by name,
independent of the package's compiled fields. The hyperchaos field couples the cells through the
graph Laplacian (``-D * x @ laplacian``), the form the equations are printed in; the live coupling
term is the edge-by-edge sum.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = [
    "lorenz",
    "arnold",
    "rossler",
    "scroll_h",
    "nscroll",
    "henon_heiles",
    "vanderpol",
    "hyperchaos",
    "live_coupling",
    "rk_step",
    "reference_field",
]


def lorenz(x: np.ndarray, sigma: float, rho: float, beta: float) -> np.ndarray:
    """Lorenz, ``(..., 3) -> (..., 3)``."""
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([sigma * (x2 - x1), x1 * (rho - x3) - x2, x1 * x2 - beta * x3], axis=-1)


def arnold(x: np.ndarray, A: float, B: float, C: float) -> np.ndarray:
    """Arnold (ABC) flow, ``(..., 3) -> (..., 3)``."""
    s, c = np.sin(x), np.cos(x)
    return np.stack([A * s[..., 2] + C * c[..., 1], B * s[..., 0] + A * c[..., 2], C * s[..., 1] + B * c[..., 0]],
                    axis=-1)


def rossler(x: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    """Rössler, ``(..., 3) -> (..., 3)``."""
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([-x2 - x3, x1 + a * x2, b + x3 * (x1 - c)], axis=-1)


def scroll_h(x: np.ndarray, m: tuple[float, ...], c: tuple[float, ...]) -> np.ndarray:
    """``h(x) = m_{2n-1} x + 1/2 sum_i (m_{i-1} - m_i)(|x + c_i| - |x - c_i|)``, elementwise."""
    m, c = np.asarray(m, dtype=float), np.asarray(c, dtype=float)
    x = np.asarray(x, dtype=float)
    out = m[-1] * x
    for i in range(len(c)):
        out = out + 0.5 * (m[i] - m[i + 1]) * (np.abs(x + c[i]) - np.abs(x - c[i]))
    return out


def nscroll(x: np.ndarray, alpha: float, beta: float, m: tuple[float, ...], c: tuple[float, ...]) -> np.ndarray:
    """n-double scroll, ``(..., 3) -> (..., 3)``."""
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([alpha * (x2 - scroll_h(x1, m, c)), x1 - x2 + x3, -beta * x2], axis=-1)


def henon_heiles(x: np.ndarray, lam: float) -> np.ndarray:
    """Hénon-Heiles, state ``(x, y, px, py)``, ``(..., 4) -> (..., 4)``."""
    q1, q2, p1, p2 = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    return np.stack([p1, p2, -q1 - 2.0 * lam * q1 * q2, -q2 - lam * (q1 * q1 - q2 * q2)], axis=-1)


def vanderpol(x: np.ndarray, mu: float) -> np.ndarray:
    """Van der Pol, ``(..., 2) -> (..., 2)``."""
    x1, x2 = x[..., 0], x[..., 1]
    return np.stack([x2, mu * (1.0 - x1 * x1) * x2 - x1], axis=-1)


def laplacian(edges: np.ndarray, cells: int) -> np.ndarray:
    """``deg - adjacency`` of an undirected edge list, ``(L, L)``."""
    lap = np.zeros((cells, cells))
    for i, j in np.asarray(edges).reshape(-1, 2):
        lap[i, j] -= 1.0
        lap[j, i] -= 1.0
        lap[i, i] += 1.0
        lap[j, j] += 1.0
    return lap


def hyperchaos(x: np.ndarray, cells: int, edges: np.ndarray, strength: float, coupling: str, alpha: float,
               beta: float, m: tuple[float, ...], c: tuple[float, ...]) -> np.ndarray:
    """L coupled n-double-scroll cells, ``(..., 3 L) -> (..., 3 L)``, coupling ``-D * x @ laplacian``."""
    xc = np.asarray(x, dtype=float).reshape(x.shape[:-1] + (cells, 3))
    out = nscroll(xc, alpha, beta, m, c)
    k = 0 if coupling == "x" else 1
    out[..., k] -= strength * (xc[..., 0] @ laplacian(edges, cells))
    return out.reshape(x.shape)


def live_coupling(x_cells: np.ndarray, edges: np.ndarray, weights: np.ndarray, strength: float) -> np.ndarray:
    """``D * sum_{l in N(j)} w_jl (x_l - x_j)`` edge by edge, ``(E, L, 3), (E, M) -> (E, L)``."""
    out = np.zeros(x_cells.shape[:-1])
    for e in range(x_cells.shape[0]):
        for m, (i, j) in enumerate(np.asarray(edges).reshape(-1, 2)):
            flux = weights[e, m] * (x_cells[e, j, 0] - x_cells[e, i, 0])
            out[e, i] += strength * flux
            out[e, j] -= strength * flux
    return out


def rk_step(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """One explicit Runge-Kutta step, stage by stage with full sums (zeros included)."""
    ks: list[np.ndarray] = []
    for i in range(len(b)):
        inc = np.zeros_like(x)
        for j in range(i):
            inc = inc + a[i, j] * ks[j]
        ks.append(f(x + h * inc))
    acc = np.zeros_like(x)
    for bi, k in zip(b, ks):
        acc = acc + bi * k
    return x + h * acc


def reference_field(system) -> Callable[[np.ndarray], np.ndarray]:
    """The plain field of a built-in system, by its registry name and public parameters."""
    p = system.params
    name = system.name
    if name == "lorenz":
        return lambda x: lorenz(x, p["sigma"], p["rho"], p["beta"])
    if name == "arnold":
        return lambda x: arnold(x, p["A"], p["B"], p["C"])
    if name == "rossler":
        return lambda x: rossler(x, p["a"], p["b"], p["c"])
    if name in ("nscroll", "chua"):
        return lambda x: nscroll(x, p["alpha"], p["beta"], p["m"], p["c"])
    if name == "hamilton":
        return lambda x: henon_heiles(x, p["lam"])
    if name == "vanderpol":
        return lambda x: vanderpol(x, p["mu"])
    if name == "hyperchaos":
        return lambda x: hyperchaos(x, p["cells"], system.edges, p["strength"], p["coupling"], p["alpha"], p["beta"],
                                    p["m"], p["c"])
    raise KeyError(name)
