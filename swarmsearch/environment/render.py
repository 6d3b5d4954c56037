"""Matplotlib pictures of arenas, trajectories, coverage, targets and the communication graph.

Everything draws onto an ``Axes`` with the Agg backend unless the caller chose another; nothing opens
a window unless ``show`` is asked for. Style: the paper's figures — the robot's path as a thin line,
walls and obstacles black, targets with their detection disk, influence radius and search circle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.simulator import Simulator, Trajectory

__all__ = ["draw_arena", "draw_patrol", "draw_targets", "plot_run", "animate_run", "frame_rgb"]


def _plt():
    """pyplot, leaving the backend as the user (or matplotlib's headless default, Agg) chose it."""
    import matplotlib.pyplot as plt

    return plt


def draw_arena(ax, sim: "Simulator", coverage: bool = True, env: int = 0) -> None:
    """Walls, obstacles and (optionally) the covered cells of one env."""
    from matplotlib.patches import Polygon as MplPolygon

    arena = sim.arena
    x0, y0, x1, y1 = arena.bounds
    if coverage:
        g = sim.grid
        img = np.where(g.free_mask, sim.covered[env].astype(float), np.nan).reshape(g.ny, g.nx)
        ax.imshow(img, origin="lower", extent=(g.origin[0], g.origin[0] + g.nx * g.cell_size,
                                                g.origin[1], g.origin[1] + g.ny * g.cell_size),
                  cmap="Greens", vmin=0, vmax=3, alpha=0.6, interpolation="nearest", zorder=0)
    geoms = getattr(arena.free, "geoms", [arena.free])
    for poly in geoms:
        if not arena.unbounded:
            ax.plot(*poly.exterior.xy, color="black", lw=1.5, zorder=3)
        for ring in poly.interiors:
            ax.add_patch(MplPolygon(np.asarray(ring.coords), closed=True, facecolor="0.35",
                                    edgecolor="black", lw=1.0, zorder=3))
    if arena.unbounded:
        for poly in geoms:
            ext = np.asarray(poly.exterior.coords)
            # obstacles touching the window edge appear as notches of the exterior; draw the window faintly
            ax.plot(ext[:, 0], ext[:, 1], color="0.7", lw=0.5, ls=":", zorder=1)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_patrol(ax, sim: "Simulator", env: int = 0, colorbar: bool = True):
    """The points of interest of ``[patrol]`` coloured by their mean idleness in env ``env`` (the idleness
    map; :mod:`swarmsearch.world.idleness`), each with its visit radius; nothing without ``[patrol]``.

    Returns:
        The scatter of the points (``None`` when there are none).
    """
    patrol = sim.patrol
    if patrol is None or sim.scenario.patrol is None or not patrol.table.n_points:
        return None
    from matplotlib.patches import Circle

    pts, table = patrol.table.points, patrol.table
    idle = patrol.mean_idleness_by_point(env)
    if not table.cells:
        r = float(table.radius.max(initial=0.0))
        for x, y in pts:
            ax.add_patch(Circle((x, y), r, fill=False, lw=0.5, ls="--", color="0.4", zorder=4))
    size = 6 if table.cells else 60
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=np.nan_to_num(idle), s=size, cmap="magma_r", marker="s" if table.cells
                    else "D", edgecolors="none" if table.cells else "black", vmin=0.0, zorder=5)
    if colorbar:
        ax.figure.colorbar(sc, ax=ax, fraction=0.046, pad=0.02, label="mean idleness [s]")
    return sc


def draw_targets(ax, sim: "Simulator", env: int = 0) -> None:
    """Targets (found: filled), VDP obstacles, influence radii and search circles."""
    from matplotlib.patches import Circle

    d = sim.discovery
    for k in range(d.n_targets + d.n_obstacles):
        c, r, infl = d.positions[env, k], d.radii[k], d.influence[k]  # where it is now (targets move)
        is_target = k < d.n_targets
        colour = "tab:red" if is_target else "tab:blue"
        hidden = d.hidden[k]
        filled = is_target and d.found[env, k]
        ax.add_patch(Circle(c, r, facecolor=colour if filled or not is_target else "none", edgecolor=colour,
                            lw=1.5, ls="--" if hidden else "-", alpha=0.9, zorder=4))
        ax.add_patch(Circle(c, infl, facecolor="none", edgecolor=colour, lw=0.6, ls=":", zorder=4))
        if is_target and sim.scenario.search.on_found != "release":
            # a search is centred where the target was found (where it is, for a static one)
            where = d.found_position[env, k] if filled and sim.motion is not None else c
            ax.add_patch(Circle(where, sim.scenario.search.radius, facecolor="none", edgecolor="tab:orange",
                                lw=0.8, ls="-.", zorder=4))


def draw_target_tracks(ax, sim: "Simulator", traj: "Trajectory", env: int = 0) -> None:
    """The recorded paths of the moving targets (red, dashed), their start marked; nothing when all are static."""
    if sim.motion is None or traj.target_positions is None:
        return
    moving = sim.motion.table.code != 0
    for k in np.nonzero(moving)[0]:
        track = traj.target_positions[:, env, k]
        ax.plot(track[:, 0], track[:, 1], color="tab:red", lw=0.8, ls="--", alpha=0.8, zorder=3)
        ax.plot(*track[0], marker="x", color="tab:red", ms=5, zorder=4)


def _draw_links(ax, sim: "Simulator", env: int) -> None:
    pairs = getattr(sim.comms, "last_pairs", None)
    if pairs is None:
        return
    e, i, j = pairs
    sel = e == env
    p = sim.positions[env]
    for a, b in zip(i[sel], j[sel]):
        ax.plot(*np.stack([p[a], p[b]]).T, color="tab:purple", lw=0.7, alpha=0.7, zorder=5)


def frame_path(ax, sim: "Simulator", traj: "Trajectory", env: int = 0) -> None:
    """Set the axes' limits to frame the arena's bounds and the whole recorded path of env ``env`` (for a
    free plane, where the path may leave any drawn extent)."""
    p = traj.positions[:, env].reshape(-1, 2)
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.05 * (hi - lo).max() + 0.5
    x0, y0, x1, y1 = sim.arena.bounds
    ax.set_xlim(min(x0, lo[0] - pad), max(x1, hi[0] + pad))
    ax.set_ylim(min(y0, lo[1] - pad), max(y1, hi[1] + pad))


def robot_colours(sim: "Simulator") -> list:
    """Each robot's colour: its group's (oscillator), tab10 in the order the groups come, as the GIF's."""
    from .animation import robot_labels

    plt = _plt()
    labels = robot_labels(sim)
    kinds = list(dict.fromkeys(labels))
    return [plt.cm.tab10(kinds.index(lab) % 10) for lab in labels]


def legend_handles(sim: "Simulator", traj: "Trajectory | None" = None, links: bool = False) -> list:
    """The legend of :func:`plot_run`: the groups' colours, the covered cells, and each kind of mark the
    picture holds (targets, hidden ones dashed, influence radii, search circles, VDP fields, moving
    targets' tracks, radio links)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .animation import robot_labels

    plt = _plt()
    labels = robot_labels(sim)
    kinds = list(dict.fromkeys(labels))
    handles = [Line2D([], [], color=plt.cm.tab10(i % 10), lw=1.5, marker="o", ms=4, mec="black",
                      label=f"{k} ({labels.count(k)}): path, dot at the end") for i, k in enumerate(kinds)]
    handles.append(Patch(facecolor=plt.cm.Greens(1 / 3), alpha=0.6, label="covered cells (the team's)"))
    d = sim.discovery
    K = d.n_targets
    if K:
        handles.append(Line2D([], [], ls="", marker="o", ms=8, mfc="none", mec="tab:red", mew=1.5,
                              label="target (filled once found)"))
        if d.hidden[:K].any():
            handles.append(Line2D([], [], color="tab:red", lw=1.5, ls="--", label="dashed: hidden target"))
        if sim.scenario.search.on_found != "release":
            handles.append(Line2D([], [], color="tab:orange", lw=0.8, ls="-.", label="search circle"))
        if traj is not None and sim.motion is not None and traj.target_positions is not None \
                and (sim.motion.table.code != 0).any():
            handles.append(Line2D([], [], color="tab:red", lw=0.8, ls="--", marker="x", ms=5,
                                  label="moving target's track (x: start)"))
    if d.n_obstacles:
        handles.append(Patch(facecolor="tab:blue", edgecolor="tab:blue", alpha=0.9, label="VDP obstacle"))
    if K or d.n_obstacles:
        handles.append(Line2D([], [], color="0.3", lw=0.6, ls=":", label="dotted: influence radius"))
    patrol = sim.patrol
    if patrol is not None and sim.scenario.patrol is not None and patrol.table.n_points:
        cells = bool(patrol.table.cells)
        handles.append(Line2D([], [], ls="", marker="s" if cells else "D", ms=4 if cells else 6,
                              mfc=plt.cm.magma_r(0.5), mec="none" if cells else "black",
                              label="point of interest (colour: mean idleness)"))
        if not cells:
            handles.append(Line2D([], [], color="0.4", lw=0.5, ls="--", label="dashed: visit radius"))
    if links and getattr(sim.comms, "last_pairs", None) is not None:
        comm_range = float(getattr(sim.scenario.comms, "range", 0.0) or 0.0)
        handles.append(Line2D([], [], color="tab:purple", lw=0.7, label=f"in radio range ({comm_range:g} m)"))
    return handles


def plot_run(sim: "Simulator", traj: "Trajectory | None", path=None, env: int = 0, title: str | None = None,
             links: bool = False):
    """The paper-style figure of a run: arena, coverage, trajectories, targets, robots.

    Args:
        sim: the simulator after the run (its coverage and discovery state are drawn).
        traj: recorded trajectory (``None``: robots only).
        path: PNG path to save; ``None`` returns the figure.
        env: which env to draw.
        title: figure title (default: the scenario name, the time, the coverage and, with targets, how
            many were found).
        links: draw the communication links of the last step.
    """
    plt = _plt()
    handles = legend_handles(sim, traj, links=links)
    rows = -(-len(handles) // 3)
    below = 0.2 * rows + 0.15  # inches under the axes for the legend
    fig, ax = plt.subplots(figsize=(6.4, 6.4 + below), dpi=110)
    draw_arena(ax, sim, coverage=True, env=env)
    draw_targets(ax, sim, env)
    if traj is not None:
        draw_target_tracks(ax, sim, traj, env)
    draw_patrol(ax, sim, env)
    colours = robot_colours(sim)
    if traj is not None:
        for n in range(sim.n_robots):
            ax.plot(traj.positions[:, env, n, 0], traj.positions[:, env, n, 1], lw=0.6, color=colours[n], zorder=2)
    if links:
        _draw_links(ax, sim, env)
    ax.scatter(sim.positions[env, :, 0], sim.positions[env, :, 1], s=18, c=colours, edgecolors="black", zorder=6)
    if sim.arena.unbounded and traj is not None:
        frame_path(ax, sim, traj, env)
    if title is None:
        title = f"{sim.scenario.name}  t = {sim.time:.0f} s  coverage {sim.coverage[env]:.1%}"
        if sim.discovery.n_targets:
            title += f"  targets found {int(sim.found[env].sum())}/{sim.discovery.n_targets}"
        if sim.patrol is not None and sim.scenario.patrol is not None:
            mean = sim.patrol.metrics(env)["idleness_mean"]
            title += "" if mean is None else f"  mean idleness {mean:.1f} s"
    ax.set_title(title, fontsize=10)
    fig.tight_layout(rect=(0, below / (6.4 + below), 1, 1))
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False)
    if path is None:
        return fig
    fig.savefig(path)
    plt.close(fig)
    return None


#: Smallest ``frame_rgb`` size (pixels) drawn with axes, labels and title; a smaller frame is the arena alone.
FRAME_DECORATED = 160


def frame_rgb(sim: "Simulator", env: int = 0, size: int = 480, tail: np.ndarray | None = None) -> np.ndarray:
    """One frame of the current state as an ``(H, W, 3)`` uint8 array (for ``render_mode="rgb_array"``);
    below :data:`FRAME_DECORATED` pixels, the arena alone (no ticks, labels or title).

    Args:
        sim: the simulator.
        env: which env.
        size: width and height in pixels.
        tail: optional recent positions ``(T, N, 2)`` drawn as paths.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(size / 100, size / 100), dpi=100)
    draw_arena(ax, sim, coverage=True, env=env)
    draw_targets(ax, sim, env)
    _draw_links(ax, sim, env)
    if tail is not None and len(tail) > 1:
        for n in range(sim.n_robots):
            ax.plot(tail[:, n, 0], tail[:, n, 1], lw=0.6, color="tab:gray", zorder=2)
    ax.scatter(sim.positions[env, :, 0], sim.positions[env, :, 1], s=14, c="tab:red", edgecolors="black", zorder=6)
    if size >= FRAME_DECORATED:
        ax.set_title(f"t = {sim.time:.1f} s  coverage {sim.coverage[env]:.1%}", fontsize=8)
        fig.tight_layout()
    else:  # no room for ticks, labels and title (tight_layout could not fit them): the arena alone
        ax.set_axis_off()
        fig.subplots_adjust(left=0, right=1, bottom=0, top=1)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img


def animate_run(sim: "Simulator", traj: "Trajectory", path, env: int = 0, frames: int = 120, fps: int = 15) -> None:
    """A GIF of the robots moving along the recorded trajectory (the coverage shown is the final one)."""
    plt = _plt()
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(5, 5), dpi=80)
    draw_arena(ax, sim, coverage=False, env=env)
    draw_targets(ax, sim, env)
    T = traj.positions.shape[0]
    idx = np.unique(np.linspace(0, T - 1, min(frames, T)).astype(int))
    lines = [ax.plot([], [], lw=0.6)[0] for _ in range(sim.n_robots)]
    dots = ax.scatter(traj.positions[0, env, :, 0], traj.positions[0, env, :, 1], s=16, c="tab:red", zorder=6)
    title = ax.set_title("")

    def update(f):
        s = idx[f]
        for n, line in enumerate(lines):
            line.set_data(traj.positions[: s + 1, env, n, 0], traj.positions[: s + 1, env, n, 1])
        dots.set_offsets(traj.positions[s, env])
        title.set_text(f"t = {traj.t[s]:.1f} s")
        return (*lines, dots, title)

    anim = FuncAnimation(fig, update, frames=len(idx), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
