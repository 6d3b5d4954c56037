"""Quiver plot of the VDP field of a target (stable cycle) and an obstacle (unstable cycle), scaled as
the simulator scales it (the whole limit cycle within the object's radius R), and the blend weights of
eq. 17 against the distance.

Run from the repository root: ``python docs/figures/make_field.py`` -> docs/figures/vdp_field.png
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swarmsearch.targets.search import blend_weight, cycle_amplitude, cycle_max_radius, vdp_direction  # noqa: E402


def _cycle(radius: float, mu: float) -> np.ndarray:
    """One loop of the target's limit cycle (RK4 on the scaled field), shape (T, 2)."""
    p = np.array([0.05 * radius, 0.0])
    dt, out = 0.01, []
    for i in range(6000):
        k1 = vdp_direction(p, radius, mu, stable=True)
        k2 = vdp_direction(p + 0.5 * dt * k1, radius, mu, stable=True)
        k3 = vdp_direction(p + 0.5 * dt * k2, radius, mu, stable=True)
        k4 = vdp_direction(p + dt * k3, radius, mu, stable=True)
        p = p + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i >= 5200:
            out.append(p)
    return np.array(out)


def main(path: Path = Path(__file__).with_name("vdp_field.png")) -> None:
    radius, influence, mu = 1.0, 2.5, 1.0
    # the simulator's scale (targets.discovery): the field of an object of radius R is the VDP field
    # scaled to R A / max|u|, so that the whole cycle lies within R (its x extent is 0.71 R at mu = 1)
    field_radius = radius * cycle_amplitude() / cycle_max_radius(mu)
    g = np.linspace(-2.6, 2.6, 27)
    x, y = np.meshgrid(g, g)
    rel = np.stack([x, y], -1)
    d = np.hypot(x, y)
    w = blend_weight(d, influence)
    cyc = _cycle(field_radius, mu)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5), constrained_layout=True)
    for ax, stable, title in zip(axes[:2], (True, False), ("target: stable cycle within R", "obstacle: unstable cycle within R")):
        f = vdp_direction(rel, field_radius, mu, stable=stable)
        n = np.hypot(f[..., 0], f[..., 1])
        n[n == 0] = 1.0
        ax.quiver(x, y, f[..., 0] / n, f[..., 1] / n, w, cmap="viridis", clim=(0, 1), scale=35, width=0.004)
        ax.plot(cyc[:, 0], cyc[:, 1], "r-", lw=2, label="limit cycle")
        t = np.linspace(0, 2 * np.pi, 200)
        ax.plot(radius * np.cos(t), radius * np.sin(t), "k--", lw=1, label="radius R")
        ax.plot(influence * np.cos(t), influence * np.sin(t), "k:", lw=1, label="influence D0")
        ax.set_aspect("equal")
        ax.set_title(f"{title}, R = {radius}, mu = {mu}", fontsize=10)
        ax.set_xlim(-2.7, 2.7)
        ax.set_ylim(-2.7, 2.7)
    axes[0].legend(loc="lower left", fontsize=8)
    fig.colorbar(axes[1].collections[0], ax=axes[:2], shrink=0.8, label="blend weight w (rising)")
    r = np.linspace(0.0, 3.0, 601)
    ax = axes[2]
    for mode in ("force", "rising", "edge", "printed"):
        ax.plot(r, blend_weight(r, influence, mode, radius=radius), label=mode)
    ax.axvline(radius, color="k", ls="--", lw=1, label="radius R")
    ax.axvline(influence, color="k", ls=":", lw=1, label="influence D0")
    ax.set_xlabel("distance d [m]")
    ax.set_ylabel("weight w of the field in eq. 17")
    ax.set_title(f"blend weights, R = {radius}, D0 = {influence}")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
