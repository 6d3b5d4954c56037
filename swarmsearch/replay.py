"""The replay page of a run: one self-contained HTML file drawn on a canvas by a small script.

:func:`write_page` reads a run's folder (``trajectory.npz`` and ``summary.json``, as ``swarmsearch run``
writes them) and writes one HTML file that needs nothing else: its script (``replay.js``), its style
(``replay.css``) and the run's data (JSON) are inline, and it makes no request to the network. It is
what ``swarmsearch run ... --html FILE`` and ``swarmsearch view RUN_DIR`` write (docs/replay.md).

This module reads files and imports no numba and nothing compiled: a page can be written where the
simulator cannot run.

Where each layer comes from:

* the arena (boundary, obstacles, circles), the VDP obstacles, the targets' radii, the robots' groups
  and sensor radii, the radio range and the patrol points come from the scenario: the copy that
  ``run`` stores in ``trajectory.npz`` (``scenario``, its :meth:`~swarmsearch.schema.spec.Scenario.to_dict`
  as JSON), else the file or packaged scenario ``summary.json`` names, loaded again and checked against
  the run's ``scenario_hash``;
* robots, headings, moving targets and coverage per sample from ``trajectory.npz``, decimated to at
  most :data:`MAX_VALUES` numbers per page (every ``stride``-th sample, the last one kept);
* the covered ground at time t: each free cell from the first recorded sample whose position puts its
  centre within a robot's sensor radius (the simulator's footprint law), on the recorded samples;
  cells the simulator covered between samples and this misses appear at the end of the run, so the
  final picture is the run's ``covered`` grid exactly;
* the events: from ``summary.json`` (sensed, absorbed, found and by whom, known by all, each search's
  start and end, per env) and, where ``trajectory.npz`` holds ``known``, when each robot came to know
  each target. Bounces are not timed in the run's files: the page gives their count per wall, and the
  intruders' detection results, as text.
"""

from __future__ import annotations

import html
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import SwarmsearchError

__all__ = ["MAX_ENVS", "MAX_VALUES", "load_run", "page_data", "render_page", "run_events", "run_scenario",
           "write_page"]

#: Numbers of per-sample data (positions, headings, moving targets, coverage) a page holds at most:
#: about 7 bytes each as JSON, so a page stays under ~10 MB whatever the run's length.
MAX_VALUES = 1_200_000
#: Envs a page holds at most (the first ones; every env is in summary.json).
MAX_ENVS = 16


class ReplayError(SwarmsearchError):
    """A run folder that cannot be replayed."""


def load_run(run_dir: Path) -> tuple[dict, dict]:
    """``(summary, trajectory arrays)`` of a run folder, checked: a :class:`ReplayError` names the file."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ReplayError(f"{run_dir}: not a run folder (expected the --out folder of swarmsearch run)")
    npz, summ = run_dir / "trajectory.npz", run_dir / "summary.json"
    for f in (npz, summ):
        if not f.is_file():
            raise ReplayError(f"{f}: missing (expected the files swarmsearch run writes)")
    try:
        summary = json.loads(summ.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ReplayError(f"{summ}: not JSON ({exc})") from None
    if not isinstance(summary, dict):
        raise ReplayError(f"{summ}: not a run summary")
    try:
        with np.load(npz, allow_pickle=False) as z:
            traj = {k: z[k] for k in z.files}
    except (ValueError, OSError, EOFError) as exc:
        raise ReplayError(f"{npz}: not a trajectory file ({type(exc).__name__})") from None
    need = ("t", "positions", "headings", "coverage", "covered", "free", "origin", "cell_size")
    missing = [k for k in need if k not in traj]
    if missing:
        raise ReplayError(f"{npz}: no {', '.join(missing)} (not written by swarmsearch run)")
    T, E, N = traj["positions"].shape[:3] if traj["positions"].ndim == 4 else (0, 0, 0)
    if not T or traj["positions"].shape[3:] != (2,) or traj["t"].shape != (T,):
        raise ReplayError(f"{npz}: positions and t do not match")
    return summary, traj


def run_scenario(summary: dict, traj: dict):
    """The run's scenario: the copy in the trajectory, else reloaded from where summary.json says."""
    from .config.scenario import load_scenario, load_scenario_dict

    if "scenario" in traj:
        return load_scenario_dict(json.loads(str(traj["scenario"])), source="<run>")
    name = summary.get("source") or summary.get("scenario")
    if not isinstance(name, str) or not name:
        raise ReplayError("summary.json: no scenario named")
    if not Path(name).is_file():
        name = summary.get("scenario")
    duration = summary.get("duration")
    scenario = load_scenario(name, **({"sim__duration": float(duration)} if duration else {}))
    want = summary.get("scenario_hash")
    if want and scenario.hash != want:
        raise ReplayError(f"{name}: changed since the run (hash {scenario.hash}, the run's {want}); "
                          "run it again to replay it")
    return scenario


def _cover_times(traj: dict, env: int, idx: np.ndarray, radius: np.ndarray) -> list[list[int]]:
    """``[[cell, frame], ...]``: each covered free cell and the first kept frame at which it is covered."""
    covered, free = traj["covered"][env].astype(bool), traj["free"].astype(bool)
    ny, nx = free.shape
    origin, h = np.asarray(traj["origin"], dtype=float), float(traj["cell_size"])
    first = np.full(ny * nx, len(idx) - 1, dtype=np.int64)
    seen = np.zeros(ny * nx, dtype=bool)
    pos = traj["positions"][:, env]  # (T, N, 2)
    frame_of = np.searchsorted(idx, np.arange(pos.shape[0]), side="left")  # sample -> first kept frame at or after
    reach = int(math.ceil(float(radius.max(initial=0.0)) / h)) + 1
    offs = np.arange(-reach, reach + 1)
    for n in range(pos.shape[1]):
        p = pos[:, n]
        ci = np.floor((p[:, 0] - origin[0]) / h).astype(np.int64)
        cj = np.floor((p[:, 1] - origin[1]) / h).astype(np.int64)
        ii = ci[:, None, None] + offs[None, None, :]
        jj = cj[:, None, None] + offs[None, :, None]
        cx, cy = origin[0] + (ii + 0.5) * h, origin[1] + (jj + 0.5) * h
        inside = ((cx - p[:, 0, None, None]) ** 2 + (cy - p[:, 1, None, None]) ** 2 <= radius[n] ** 2) & \
            (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
        s, a, b = np.nonzero(inside)
        cell = (jj[s, a, 0] * nx + ii[s, 0, b])
        frames = frame_of[s]
        order = np.lexsort((frames, cell))
        cell, frames = cell[order], frames[order]
        keep = np.r_[True, cell[1:] != cell[:-1]]
        cell, frames = cell[keep], frames[keep]
        np.minimum.at(first, cell, frames)
        seen[cell] = True
    flat = covered.ravel() & free.ravel()
    cells = np.nonzero(flat)[0]
    return np.stack([cells, first[cells]], axis=1).tolist() if len(cells) else []


def run_events(summary: dict, traj: dict, env: int, t: np.ndarray) -> list[dict]:
    """The env's timeline: ``{"t", "kind", "robot", "target", "text"}`` sorted by time."""
    envs = summary.get("envs") or []
    es = envs[env] if env < len(envs) and isinstance(envs[env], dict) else {}
    out: list[dict] = []

    def add(time, kind, text, robot=None, target=None):
        if time is not None:
            out.append({"t": float(time), "kind": kind, "robot": robot, "target": target, "text": text})

    for tg in es.get("targets", []):
        k = tg.get("index")
        add(tg.get("sensed"), "sensed", f"target {k} sensed", target=k)
        add(tg.get("absorbed"), "absorbed", f"a robot entered target {k}'s field", target=k)
        by = tg.get("found_by")
        add(tg.get("found"), "found", f"target {k} found by robot {by}", robot=by, target=k)
        add(tg.get("all_known"), "all_known", f"every robot knows target {k}", target=k)
    for ob in es.get("vdp_obstacles", []):
        o = ob.get("index")
        add(ob.get("sensed"), "sensed", f"VDP obstacle {o} sensed")
        add(ob.get("absorbed"), "absorbed", f"a robot entered VDP obstacle {o}'s field")
    for s in es.get("searches", []):
        add(s.get("start"), "search_start", f"robot {s.get('robot')} starts searching round target "
                                            f"{s.get('target')}", robot=s.get("robot"), target=s.get("target"))
        add(s.get("end"), "search_end", f"robot {s.get('robot')} ends its search", robot=s.get("robot"),
            target=s.get("target"))
    known = traj.get("known")
    if known is not None and known.ndim == 4 and known.shape[0] == len(t):
        kn = known[:, env].astype(bool)  # (T, N, K)
        any_known = kn.any(axis=0)
        first = kn.argmax(axis=0)
        found_by = {tg.get("index"): tg.get("found_by") for tg in es.get("targets", [])}
        for n, k in zip(*np.nonzero(any_known)):
            if found_by.get(int(k)) == int(n):
                continue  # the finder: its "found" event says it
            add(t[first[n, k]], "known", f"robot {n} knows target {k}", robot=int(n), target=int(k))
    out.sort(key=lambda e: e["t"])
    return out


def _r(a, digits: int = 2) -> list:
    return np.round(np.asarray(a, dtype=float), digits).ravel().tolist()


def page_data(run_dir) -> dict:
    """The data the page draws (what :func:`render_page` embeds as JSON)."""
    summary, traj = load_run(Path(run_dir))
    scenario = run_scenario(summary, traj)
    t = np.asarray(traj["t"], dtype=float)
    pos_all = traj["positions"]
    T, E_all, N = pos_all.shape[:3]
    E = min(E_all, MAX_ENVS)
    tp = traj.get("target_positions")
    moving = [k for k, tg in enumerate(scenario.targets) if tg.motion is not None and tg.motion.kind != "static"]
    if tp is None or tp.ndim != 4:
        moving = []
    per_sample = E * (3 * N + 2 * len(moving) + 1) + 1
    stride = max(1, math.ceil(T * per_sample / MAX_VALUES))
    idx = np.arange(0, T, stride)
    if idx[-1] != T - 1:
        idx = np.r_[idx, T - 1]
    radius, labels, groups, start = [], [], [], 0
    for g in scenario.robots:
        groups.append({"name": g.oscillator, "start": start, "stop": start + g.count})
        radius += [float(g.sensor_radius)] * g.count
        labels += [g.oscillator] * g.count
        start += g.count
    if start != N:
        raise ReplayError(f"the scenario has {start} robots, the trajectory {N}: not this run's scenario")
    radius_arr = np.asarray(radius)
    a = scenario.arena
    free = traj["free"].astype(bool)
    ny, nx = free.shape
    origin, h = [float(v) for v in traj["origin"]], float(traj["cell_size"])
    x0, y0, x1, y1 = origin[0], origin[1], origin[0] + nx * h, origin[1] + ny * h
    if a.boundary is not None:
        bx, by = np.asarray(a.boundary, dtype=float).T
        x0, y0, x1, y1 = min(x0, bx.min()), min(y0, by.min()), max(x1, bx.max()), max(y1, by.max())
    if a.unbounded:  # the free plane: frame the recorded paths too
        p = pos_all[:, :E].reshape(-1, 2)
        x0, y0 = min(x0, float(p[:, 0].min())), min(y0, float(p[:, 1].min()))
        x1, y1 = max(x1, float(p[:, 0].max())), max(y1, float(p[:, 1].max()))
    world = {
        "bounds": [x0, y0, x1, y1], "unbounded": bool(a.unbounded),
        "boundary": None if a.boundary is None or a.unbounded else [list(map(float, q)) for q in a.boundary],
        "obstacles": [[list(map(float, q)) for q in poly] for poly in a.obstacles],
        "circles": [list(map(float, c)) for c in a.circles],
        "vdp": [{"x": float(o.position[0]), "y": float(o.position[1]), "r": float(o.radius),
                 "influence": float(o.influence), "hidden": bool(o.hidden)} for o in scenario.vdp_obstacles],
        "targets": [{"x": float(tg.position[0]), "y": float(tg.position[1]), "r": float(tg.radius),
                     "influence": float(tg.influence), "hidden": bool(tg.hidden), "moving": k in moving,
                     "motion": tg.motion.kind if tg.motion is not None else "static"}
                    for k, tg in enumerate(scenario.targets)],
        "search_radius": float(scenario.search.radius) if scenario.search.on_found != "release" else 0.0,
        "comms_range": float(scenario.comms.range or 0.0),
        "sensor_radius": radius, "labels": labels, "groups": groups,
        "patrol": None,
    }
    patrol = summary.get("patrol")
    if isinstance(patrol, dict) and patrol.get("points"):
        world["patrol"] = {"points": patrol["points"], "radius": patrol.get("radius")}
    envs = []
    K = len(scenario.targets)
    for e in range(E):
        es = (summary.get("envs") or [{}] * E_all)[e] if e < len(summary.get("envs") or []) else {}
        found_time = [tg.get("found") for tg in es.get("targets", [])] or [None] * K
        known_time = None
        known = traj.get("known")
        if known is not None and known.ndim == 4 and known.shape[:3] == (T, E_all, N):
            kn = known[:, e].astype(bool)
            first = np.where(kn.any(axis=0), t[kn.argmax(axis=0)], np.nan)
            known_time = [[None if np.isnan(v) else float(v) for v in row] for row in first]
        env = {
            "pos": _r(pos_all[idx, e]), "head": _r(traj["headings"][idx, e]),
            "cov": _r(traj["coverage"][idx, e], 4),
            "tracks": {str(k): _r(tp[idx, e, k]) for k in moving},
            "cover": _cover_times(traj, e, idx, radius_arr),
            "found_time": found_time, "known_time": known_time,
            "found_at": {},
            "events": run_events(summary, traj, e, t),
            "bounces": es.get("bounces"),
            "patrol": es.get("patrol"), "intruders": es.get("intruders"),
        }
        if moving and "found" in traj:
            fd = traj["found"][:, e].astype(bool)
            for k in moving:
                if fd[:, k].any():
                    env["found_at"][str(k)] = _r(tp[int(fd[:, k].argmax()), e, k])
        envs.append(env)
    meta = {k: summary.get(k) for k in ("scenario", "scenario_hash", "seed", "n_envs", "n_robots", "dt", "steps",
                                        "duration", "record_every", "version", "coverage_mean")}
    meta.update({"description": scenario.description.strip(), "samples": int(T), "stride": int(stride),
                 "envs_shown": E, "targets": K})
    grid = {"origin": origin, "cell": h, "nx": nx, "ny": ny,
            "free": "".join("1" if v else "0" for v in free.ravel())}
    return {"meta": meta, "world": world, "grid": grid, "t": _r(t[idx], 3), "envs": envs}


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def render_page(data: dict) -> str:
    """The HTML text of the page of ``data`` (:func:`page_data`)."""
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    title = html.escape(f"{data['meta'].get('scenario') or 'run'} — swarmsearch replay")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><link rel=\"icon\" href=\"data:,\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<style>\n{_asset('replay.css')}</style></head>\n<body>\n"
            f"<script type=\"application/json\" id=\"run-data\">{blob}</script>\n"
            f"<script>\n{_asset('replay.js')}</script>\n</body></html>\n")


def write_page(run_dir, out) -> Path:
    """Write the replay page of the run folder ``run_dir`` to ``out`` (through a temporary file)."""
    from .files import write_text

    out = Path(out)
    text = render_page(page_data(run_dir))
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text(out, text)
    return out
