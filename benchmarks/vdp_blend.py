"""Which weight should blend a Van der Pol field into the robot's velocity (eqs. 14–17)?

Compares the blend readings of :func:`swarmsearch.targets.vdp.blend_weight` — ``force`` (eq. 14's
distracting force, normalised), ``rising`` (1 at the centre, 0 at the influence radius), ``edge`` and
the weights as ``printed`` — against no field at all, on the chaotic robot of the paper's figures
(the Lorenz robot of fig. 10, ``heading.time_scale = 0.05``) in the fig. 10 arena (a 5 m square), with
E robots started at seeded random points (one per env) and a seeded 0.01 jitter of the oscillator.

Targets (radius 0.25 m, influence D0 = 1, 2 and 3 m, mu = 1, at (0.5, 0)):

* ``capture``: of the robots that entered the influence disk, the fraction that found the target
  before first leaving it again (the field drew them in on that pass);
* ``find_median``: median time to find [s] (``inf`` counts as not found in the horizon);
* ``found``: fraction found within the horizon.

VDP obstacles (radius 0.35 m, influence 0.9 m, mu = 0.1, at (0.5, 0)), the same robots:

* ``wall_hits``: bounces on the obstacle's hard wall per robot-minute (the field failed to turn the
  robot before the wall did);
* ``longest_stay``: the longest continuous time a robot spent inside the influence disk [s] (median and
  max over robots; a trapped robot would stay for ever);
* ``inside``: fraction of robot-time inside the influence disk.

Usage: ``python benchmarks/vdp_blend.py [--envs 64] [--duration 120] [--seed 0] [--influence 1 2 3] [--json OUT]``
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

CENTRE = (0.5, 0.0)


def _scenario(duration: float, target: dict | None = None, obstacle: dict | None = None):
    d = ss.load_scenario("fig10c-lorenz-target").to_dict()
    d["name"] = "vdp-blend"
    d["sim"]["duration"] = duration
    robot = d["robots"][0]
    robot.update(start="random", state_jitter=0.01)
    robot["heading"]["time_scale"] = 0.05
    d["targets"] = [target] if target else []
    d["vdp_obstacles"] = [obstacle] if obstacle else []
    d["search"] = {"radius": 0.8, "dwell": 30.0, "on_found": "dwell"}
    return load_scenario_dict(d)


def _runs(intervals: np.ndarray) -> np.ndarray:
    """Longest run of True along axis 0 of ``intervals`` ``(T, E)``, in samples, per column."""
    best = np.zeros(intervals.shape[1], dtype=np.int64)
    cur = np.zeros(intervals.shape[1], dtype=np.int64)
    for row in intervals:
        cur = np.where(row, cur + 1, 0)
        best = np.maximum(best, cur)
    return best


def target_metrics(blend: str, envs: int, duration: float, seed: int, influence: float = 1.0) -> dict:
    tg = {"position": list(CENTRE), "radius": 0.25, "influence": influence, "mu": 1.0}
    tg.update({"field": "none"} if blend == "none" else {"blend": blend})
    sim = ss.Simulator(_scenario(duration, target=tg), n_envs=envs, seed=seed)
    traj = sim.run(sim.scenario.sim.steps, record_every=1)
    d = np.hypot(*(traj.positions[:, :, 0] - CENTRE).transpose(2, 0, 1))  # (T, E)
    found_t = sim.discovery.found_time[:, 0]
    captured, entered = 0, 0
    for e in range(envs):
        inside = d[:, e] <= influence
        if d[0, e] <= influence or not inside.any():
            continue  # started inside, or never came near: no first pass to judge
        entered += 1
        i0 = int(np.argmax(inside))
        out = np.flatnonzero(~inside[i0:])
        leave = traj.t[i0 + out[0]] if len(out) else np.inf
        captured += bool(found_t[e] <= leave)
    ft = np.where(np.isnan(found_t), np.inf, found_t)
    return {"blend": blend, "influence": influence, "entered": entered, "capture": captured / max(entered, 1),
            "find_median": float(np.median(ft)), "found": float(np.isfinite(ft).mean())}


def obstacle_metrics(blend: str, envs: int, duration: float, seed: int) -> dict:
    ob = {"position": list(CENTRE), "radius": 0.35, "influence": 0.9, "mu": 0.1}
    ob.update({"field": "none"} if blend == "none" else {"blend": blend})
    sim = ss.Simulator(_scenario(duration, obstacle=ob), n_envs=envs, seed=seed)
    traj = sim.run(sim.scenario.sim.steps, record_every=1)
    d = np.hypot(*(traj.positions[:, :, 0] - CENTRE).transpose(2, 0, 1))
    inside = d <= 0.9
    stay = _runs(inside) * sim.dt
    hits = sim.wall_bounces[:, sim.arena.wall_names.index("vdp_obstacles[0]")]
    return {"blend": blend, "wall_hits_per_min": float(hits.sum() / (envs * duration / 60.0)),
            "longest_stay_median": float(np.median(stay)), "longest_stay_max": float(stay.max()),
            "inside": float(inside.mean()), "min_distance": float(d.min())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--influence", type=float, nargs="+", default=[1.0, 2.0, 3.0],
                    help="targets' influence radii D0 to compare at [m]")
    ap.add_argument("--json", default=None, help="also write the tables to this file")
    a = ap.parse_args(argv)
    blends = ("force", "rising", "edge", "printed", "none")
    out = {"envs": a.envs, "duration": a.duration, "seed": a.seed,
           "targets": [target_metrics(b, a.envs, a.duration, a.seed, d0) for d0 in a.influence for b in blends],
           "obstacles": [obstacle_metrics(b, a.envs, a.duration, a.seed) for b in blends]}
    text = json.dumps(out, indent=1)
    print(text)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
