"""A GIF of a team's mission: robots moving, the ground they cover, targets found and the word spreading.

Drawn from a recorded :class:`~swarmsearch.sim.recording.Trajectory` after the run, with the arena and
target drawing of :mod:`swarmsearch.environment.render` (matplotlib, Agg; pillow writes the GIF).
Each frame shows, at one recorded time:

* the free cells covered so far (green), marked from the recorded positions with the simulator's own
  footprint law (:meth:`swarmsearch.world.coverage.CoverageGrid.footprint`) — between two samples
  the path is not marked, so the shading can lag the title's exact coverage by a little;
* each robot's last ``tail`` seconds of path, coloured by its group (oscillator);
* the pairs of robots within radio range (the graph the finding spreads over, and the graph that
  couples hyperchaos cells when ``[coupling] graph = "comms"``);
* each robot as a dot whose fill says how many of the targets found so far it knows (white: none,
  red: all);
* targets: a dashed outline while hidden and not found, filled once found, labelled with the finder
  and the time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .render import draw_arena, frame_path

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.simulator import Simulator, Trajectory

__all__ = ["robot_labels", "write_gif"]


def robot_labels(sim: "Simulator") -> list[str]:
    """``(N,)`` the oscillator or planner name of each robot's group."""
    labels = [""] * sim.n_robots
    for g, sl in zip(sim.scenario.robots, sim.group_slices):
        for n in range(sl.start, sl.stop):
            labels[n] = g.oscillator
    return labels


def _coverage_frames(sim: "Simulator", traj: "Trajectory", env: int, idx: np.ndarray) -> np.ndarray:
    """``(F, ny, nx)`` float, 1 where a free cell was covered by the sample of frame f, NaN off the free
    space, marked with the simulator's footprint of every recorded position up to that sample."""
    g = sim.grid
    covered = np.zeros(g.n_cells, dtype=bool)
    out = np.empty((len(idx), g.ny, g.nx))
    radius = np.asarray(sim.sensor_radius, dtype=float)
    start = 0
    for f, s in enumerate(idx):
        pos = traj.positions[start: s + 1, env]  # (S, N, 2): the samples since the last frame
        if len(pos):
            fp = g.footprint(pos, radius).ravel()
            covered[fp[fp >= 0]] = True
        start = s + 1
        out[f] = np.where(g.free_mask, covered.astype(float), np.nan).reshape(g.ny, g.nx)
    return out


def write_gif(sim: "Simulator", traj: "Trajectory", path, env: int = 0, frames: int = 120, fps: int = 12,
              tail: float = 20.0, inches: float = 5.4, dpi: int = 80) -> int:
    """Write the mission GIF of one env of a finished run.

    Args:
        sim: the simulator after the run (its arena, grid, targets, radio range and events are read).
        traj: the run's trajectory; ``traj.known`` (recorded by :meth:`Simulator.run`) fills the robots
            by what they know, without it every robot is drawn empty.
        path: the GIF to write.
        env: which env.
        frames: at most this many frames, spread evenly over the recorded samples (the last one is
            the end of the run).
        fps: frames per second of the GIF.
        tail: seconds of path drawn behind each robot.
        inches, dpi: the frame's size (``inches * dpi`` pixels square).

    Returns:
        The number of frames written.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle
    from PIL import Image

    T = traj.positions.shape[0]
    idx = np.unique(np.linspace(0, T - 1, max(2, min(frames, T))).round().astype(int))
    N, K = sim.n_robots, sim.discovery.n_targets
    g = sim.grid
    cover = _coverage_frames(sim, traj, env, idx)
    labels = robot_labels(sim)
    kinds = list(dict.fromkeys(labels))
    group_colour = {k: plt.cm.tab10(i % 10) for i, k in enumerate(kinds)}
    colours = [group_colour[lab] for lab in labels]
    comm_range = float(getattr(sim.scenario.comms, "range", 0.0) or 0.0)
    found_by = {ev["target"]: (ev["robot"], ev["time"]) for ev in sim.events
                if ev["env"] == env and ev["kind"] == "found"}
    dt_sample = float(np.median(np.diff(traj.t))) if T > 1 else 1.0
    tail_samples = max(1, int(round(tail / dt_sample)))

    fig, ax = plt.subplots(figsize=(inches, inches * 1.1), dpi=dpi)
    draw_arena(ax, sim, coverage=False, env=env)
    extent = (g.origin[0], g.origin[0] + g.nx * g.cell_size, g.origin[1], g.origin[1] + g.ny * g.cell_size)
    img = ax.imshow(cover[0], origin="lower", extent=extent, cmap="Greens", vmin=0, vmax=3, alpha=0.6,
                    interpolation="nearest", zorder=0)
    # the targets' outlines (found ones are filled frame by frame below)
    d = sim.discovery
    for k in range(d.n_targets, d.n_targets + d.n_obstacles):  # VDP obstacles as render draws them
        ax.add_patch(Circle(d.centres[k], d.radii[k], facecolor="tab:blue", edgecolor="tab:blue", alpha=0.9,
                            ls="--" if d.hidden[k] else "-", zorder=4))
    discs = [ax.add_patch(Circle(d.centres[k], max(d.radii[k], 0.3), facecolor="none", edgecolor="tab:red", lw=1.5,
                                 ls="--" if d.hidden[k] else "-", zorder=4)) for k in range(K)]
    mirrors = []  # the concentric search's virtual mirror: round a moving target's place of find, once found
    if sim.scenario.search.on_found != "release":
        for k in range(K):
            mirrors.append(ax.add_patch(Circle(d.centres[k], sim.scenario.search.radius, facecolor="none",
                                               edgecolor="tab:orange", lw=0.8, ls="-.", zorder=4)))
    notes = [ax.text(d.centres[k][0], d.centres[k][1] + max(d.radii[k], 0.3) + 0.25, "", ha="center", va="bottom",
                     fontsize=7, color="darkred", zorder=7,
                     bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75)) for k in range(K)]
    tracks = traj.target_positions if sim.motion is not None else None  # (T, E, K, 2) of moving targets
    target_trails = [ax.plot([], [], lw=0.8, ls="--", color="tab:red", alpha=0.8, zorder=3)[0]
                     for _ in range(K if tracks is not None else 0)]
    links = LineCollection([], colors="tab:purple", linewidths=0.7, alpha=0.6, zorder=5)
    ax.add_collection(links)
    trails = [ax.plot([], [], lw=0.8, color=colours[n], zorder=2)[0] for n in range(N)]
    dots = ax.scatter(traj.positions[0, env, :, 0], traj.positions[0, env, :, 1], s=45, c=np.zeros(N),
                      edgecolors=colours, linewidths=1.5, zorder=6, cmap="Reds", vmin=0, vmax=max(K, 1))
    handles = [Line2D([], [], color=group_colour[k], lw=1.5, label=f"{k} ({labels.count(k)})") for k in kinds]
    if K:
        handles.append(Line2D([], [], ls="", marker="o", mfc="white", mec="0.3", label="knows no target"))
        handles.append(Line2D([], [], ls="", marker="o", mfc=plt.cm.Reds(1.0), mec="0.3", label=f"knows all {K}"))
    if comm_range > 0:
        handles.append(Line2D([], [], color="tab:purple", lw=0.7, label=f"in radio range ({comm_range:g} m)"))
    if sim.arena.unbounded:  # a free plane: frame the whole recorded path, as plot_run does
        frame_path(ax, sim, traj, env)
    title = ax.set_title("t\nt" if K else "t", fontsize=8.5)  # the lines the frames' titles take
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False)
    known = traj.known

    def update(f: int):
        s = idx[f]
        p = traj.positions[s, env]
        img.set_data(cover[f])
        lo = max(0, s - tail_samples)
        for n, line in enumerate(trails):
            line.set_data(traj.positions[lo: s + 1, env, n, 0], traj.positions[lo: s + 1, env, n, 1])
        if comm_range > 0 and N <= 256:
            dist = np.linalg.norm(p[:, None] - p[None], axis=-1)
            i, j = np.nonzero(np.triu(dist <= comm_range, 1))
            links.set_segments(np.stack([p[i], p[j]], axis=1))
        dots.set_offsets(p)
        for k, line in enumerate(target_trails):  # a moving target: its disc where it is, its recent path
            line.set_data(tracks[lo: s + 1, env, k, 0], tracks[lo: s + 1, env, k, 1])
            discs[k].center = tuple(tracks[s, env, k])
            if mirrors:
                found_k = bool(traj.found[s, env, k])
                mirrors[k].set_visible(found_k)
                if found_k:
                    mirrors[k].center = tuple(d.found_position[env, k])
            notes[k].set_position((tracks[s, env, k, 0], tracks[s, env, k, 1] + max(d.radii[k], 0.3) + 0.25))
        n_known = known[s, env].sum(axis=-1) if known is not None else np.zeros(N)
        dots.set_array(np.asarray(n_known, dtype=float))
        n_found = int(traj.found[s, env].sum()) if K else 0
        for k in range(K):
            if traj.found[s, env, k]:
                discs[k].set_facecolor("tab:red")
                discs[k].set_linestyle("-")
                robot, when = found_by.get(k, (None, None))
                if robot is not None:
                    notes[k].set_text(f"robot {robot}, {when:.0f} s")
            else:
                discs[k].set_facecolor("none")
                notes[k].set_text("")
        all_know = int((n_known == n_found).sum()) if n_found else 0
        txt = f"{sim.scenario.name}   t = {traj.t[s]:.0f} s   coverage {traj.coverage[s, env]:.0%}"
        if K:
            txt += f"\ntargets found {n_found}/{K}; robots that know every one found: {all_know}/{N}"
        title.set_text(txt)
        return (img, *trails, *target_trails, links, dots, title, *discs, *notes)

    # blitting: the axes' frame, ticks, labels and legend are drawn once; what lies inside the axes
    # (coverage, arena, targets, paths, links, robots) and the title are drawn again on every frame
    dynamic = sorted([img, *ax.lines, *ax.patches, *ax.collections, *ax.texts, title], key=lambda a: a.get_zorder())
    for artist in dynamic:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for f in range(len(idx)):  # one frame: the background, the changing artists, straight into pillow
        update(f)
        canvas.restore_region(background)
        for artist in dynamic:
            ax.draw_artist(artist)
        rgb = np.asarray(canvas.buffer_rgba())[..., :3]
        images.append(Image.fromarray(rgb).quantize(colors=128, method=Image.Quantize.FASTOCTREE))
    plt.close(fig)
    duration = max(20, int(round(1000 / fps)))
    images[0].save(path, save_all=True, append_images=images[1:], duration=[duration] * (len(images) - 1) + [2000],
                   loop=0, optimize=True)
    return len(images)
