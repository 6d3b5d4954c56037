"""A run as a Rerun recording (``.rrd``): what ``swarmsearch run SCENARIO --rerun FILE`` writes.

:func:`write_recording` reads a run's folder (``trajectory.npz`` and ``summary.json``, through
:func:`swarmsearch.replay.load_run`) and logs env 0 of it to a recording saved to a file, on one
timeline ``time`` (a duration, in simulated seconds). It needs the ``rerun`` extra
(``pip install "swarmsearch[rerun]"``, the ``rerun-sdk`` package); nothing else in the package imports it.

Entities (all positions in metres, in the scenario's frame):

* ``world``: a static transform that flips y, so that the 2D view (y down on screen) shows y up;
* ``world/arena/boundary``, ``world/arena/obstacles``: static line strips, the outer wall and each
  obstacle polygon and circle (a circle as a 64-gon); ``world/arena/vdp_obstacles``: static points
  with the VDP obstacles' radii;
* ``world/robots``: points, one per robot, at every recorded sample (labels ``robot n``, coloured by
  robot group); ``world/headings``: arrows of 0.5 m along each robot's heading;
* ``world/paths/done``, ``world/paths/recent``, ``world/paths/now``: the robots' paths as line strips
  that grow with time, in three parts that together, each at its latest value, are the path from the
  start to the current sample (:func:`_path_levels`);
* ``world/targets``: points with the targets' radii (labels ``T0``, ``T1``, …), red until found and
  green after, where each target is at each sample (a moving target moves);
* ``coverage``: the covered fraction as a scalar series;
* ``events``: text logs at their times: sensed, field entered, found and by whom, each robot coming to
  know each target, known by all, each search's start and end (:func:`swarmsearch.replay.run_events`).

A run of more than :data:`MAX_SAMPLES` samples, or whose growing paths would hold more than
:data:`MAX_PATH_POINTS` points, is logged at every k-th sample (the last kept); the logged values are
the recorded ones, unrounded (as float32, Rerun's type for positions).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .replay import load_run, run_events, run_scenario

__all__ = ["MAX_PATH_POINTS", "MAX_SAMPLES", "rerun_missing", "write_recording"]

#: Samples a recording holds at most.
MAX_SAMPLES = 10_000
#: Points the growing paths hold at most, over all their rows (about 8 bytes each).
MAX_PATH_POINTS = 4_000_000

#: Colours of the robot groups (RGB).
_GROUP_COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75),
                  (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
_LEVELS = {"found": "INFO", "all_known": "INFO", "sensed": "DEBUG", "absorbed": "DEBUG", "known": "DEBUG",
           "search_start": "DEBUG", "search_end": "DEBUG"}


def rerun_missing() -> str | None:
    """``None`` when the Rerun SDK imports, else why not (the exception's type)."""
    try:
        import rerun  # noqa: F401
    except Exception as exc:  # ImportError, or a broken install
        return type(exc).__name__
    return None


def _stride(samples: int, robots: int) -> int:
    """Every how many recorded samples one is logged (see :data:`MAX_SAMPLES`, :data:`MAX_PATH_POINTS`)."""
    # the growing paths hold about 1.5 * robots * samples^(4/3) points (_path_levels)
    most = min(MAX_SAMPLES, int((MAX_PATH_POINTS / (1.5 * max(robots, 1))) ** 0.75))
    return max(1, math.ceil(samples / max(most, 2)))


def _path_levels(samples: int) -> dict[str, tuple[int, int]]:
    """``{entity: (logged every k samples, span)}`` of the growing paths: at sample i, ``now`` holds
    the path from sample ``i // s * s`` to i, ``recent`` (logged at the multiples of s) from
    ``j // s² * s²`` to that multiple j, ``done`` (at the multiples of s²) from the start; the three
    shown together (latest-at) are the path from the start to i. s = samples^(1/3), so that each level
    holds about ``samples^(4/3) / 2`` points per robot, not ``samples² / 2`` as a whole path per sample."""
    s = max(2, round(samples ** (1 / 3)))
    return {"done": (s * s, samples + 1), "recent": (s, s * s), "now": (1, s)}


def _circle(x: float, y: float, r: float, n: int = 64) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    return np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1)


def _closed(poly) -> np.ndarray:
    p = np.asarray(poly, dtype=float)
    return np.vstack([p, p[:1]])


def write_recording(run_dir, out, *, application_id: str = "swarmsearch") -> Path:
    """Log env 0 of the run folder ``run_dir`` to the Rerun recording file ``out`` (through a temporary
    file); return ``out``.

    Raises:
        swarmsearch.replay.ReplayError: ``run_dir`` is not a run folder.
        ImportError: the Rerun SDK is not installed.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    from .files import replacing

    summary, traj = load_run(Path(run_dir))
    scenario = run_scenario(summary, traj)
    t_all = np.asarray(traj["t"], dtype=float)
    pos_all = np.asarray(traj["positions"][:, 0], dtype=float)  # (T, N, 2)
    T, N = pos_all.shape[:2]
    idx = np.arange(0, T, _stride(T, N))
    if idx[-1] != T - 1:
        idx = np.r_[idx, T - 1]
    t, pos = t_all[idx], pos_all[idx]
    head = np.asarray(traj["headings"][idx, 0], dtype=float)
    S = len(idx)
    colours = []
    for gi, g in enumerate(scenario.robots):
        colours += [_GROUP_COLOURS[gi % len(_GROUP_COLOURS)]] * g.count
    labels = [f"robot {n}" for n in range(N)]
    colours = np.asarray(colours[:N] + [_GROUP_COLOURS[0]] * (N - len(colours)), dtype=np.uint8)

    blueprint = rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial2DView(origin="/", contents="/world/**", name="arena"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/coverage", name="coverage"),
                     rrb.TextLogView(origin="/events", name="events")),
        column_shares=[3, 2]))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        rec = rr.RecordingStream(application_id)
        rec.save(tmp, default_blueprint=blueprint)
        time = [rr.TimeColumn("time", duration=t)]

        rec.log("world", rr.Transform3D(mat3x3=[[1, 0, 0], [0, -1, 0], [0, 0, 1]]), static=True)
        a = scenario.arena
        if a.boundary is not None and not a.unbounded:
            rec.log("world/arena/boundary", rr.LineStrips2D([_closed(a.boundary)], colors=[(60, 60, 60)]),
                    static=True)
        walls = [_closed(p) for p in a.obstacles] + [_circle(*map(float, c)) for c in a.circles]
        if walls:
            rec.log("world/arena/obstacles", rr.LineStrips2D(walls, colors=[(110, 110, 110)]), static=True)
        if scenario.vdp_obstacles:
            rec.log("world/arena/vdp_obstacles", rr.Points2D(
                [o.position for o in scenario.vdp_obstacles], radii=[o.radius for o in scenario.vdp_obstacles],
                colors=[(70, 110, 200)]), static=True)

        rec.log("world/robots", rr.Points2D.from_fields(labels=labels, colors=colours,
                                                        radii=rr.Radius.ui_points(5.0)), static=True)
        rec.send_columns("world/robots", indexes=time,
                         columns=rr.Points2D.columns(positions=pos.reshape(-1, 2)).partition([N] * S))
        vec = 0.5 * np.stack([np.cos(head), np.sin(head)], axis=-1)
        rec.log("world/headings", rr.Arrows2D.from_fields(colors=colours), static=True)
        rec.send_columns("world/headings", indexes=time,
                         columns=rr.Arrows2D.columns(origins=pos.reshape(-1, 2),
                                                     vectors=vec.reshape(-1, 2)).partition([N] * S))

        for name, (every, span) in _path_levels(S).items():
            rows = np.arange(0, S, every)
            strips = [pos[(i // span) * span:i + 1, n] for i in rows for n in range(N)]
            path = f"world/paths/{name}"
            rec.log(path, rr.LineStrips2D.from_fields(colors=colours), static=True)
            rec.send_columns(path, indexes=[rr.TimeColumn("time", duration=t[rows])],
                             columns=rr.LineStrips2D.columns(strips=strips).partition([N] * len(rows)))

        K = len(scenario.targets)
        if K:
            tp = traj.get("target_positions")
            where = (np.asarray(tp[idx, 0], dtype=float) if tp is not None and tp.ndim == 4 else
                     np.broadcast_to(np.asarray([tg.position for tg in scenario.targets], dtype=float), (S, K, 2)))
            found = np.asarray(traj["found"][idx, 0], dtype=bool) if "found" in traj else np.zeros((S, K), bool)
            tcol = np.where(found[..., None], np.array([40, 170, 60], np.uint8), np.array([210, 40, 40], np.uint8))
            rec.log("world/targets", rr.Points2D.from_fields(
                labels=[f"T{k}" for k in range(K)], radii=[float(tg.radius) for tg in scenario.targets]),
                static=True)
            rec.send_columns("world/targets", indexes=time,
                             columns=rr.Points2D.columns(positions=where.reshape(-1, 2),
                                                         colors=tcol.reshape(-1, 3)).partition([K] * S))

        rec.send_columns("coverage", indexes=time,
                         columns=rr.Scalars.columns(scalars=np.asarray(traj["coverage"][idx, 0], dtype=float)))

        events = run_events(summary, traj, 0, t_all)
        if events:
            rec.send_columns("events", indexes=[rr.TimeColumn("time", duration=[e["t"] for e in events])],
                             columns=rr.TextLog.columns(text=[e["text"] for e in events],
                                                        level=[_LEVELS.get(e["kind"], "INFO") for e in events]))
        rec.flush()
        rec.disconnect()
    return out
