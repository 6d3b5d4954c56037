"""What a run did, as numbers that can be checked: the ``summary.json`` of ``swarmsearch run`` and the
event columns of a bench row.

Everything is read from the simulator's own bookkeeping, written by the compiled step and the
discovery kernel (no per-step Python here):

* bounces per env and per reflecting object (``sim.wall_bounces``, counted by the mirror mapping in
  :func:`swarmsearch.world.mirror.bounce_walls`), named as in the scenario (``boundary`` for the
  outer wall, ``obstacles[i]``, ``circles[i]``, ``vdp_obstacles[i]``);
* per target: when a robot's sensor first reached it (*sensed*), when a robot it acts on first entered
  its Van der Pol field (*absorbed*, distance <= influence radius), when it was *found* and by whom,
  when every robot knew of it, and each concentric search around it (start, end);
* per VDP obstacle: when it was sensed and when its field first acted on a robot;
* robots with bodies, drive limits and imperfect sensors (docs/bodies.md): robot-robot contacts (count
  and robot-seconds in contact, ``state.contacts``, ``state.contact_steps``), robot-seconds at the
  turn-rate bound (``state.drive.limited_steps``) and detections missed by chance
  (``discovery.missed``); all zero for the paper's ideal robots;
* with ``[patrol]``: the idleness metrics of the points of interest (:mod:`swarmsearch.world.idleness`),
  and with ``[[intruders]]`` their detection probabilities (:mod:`swarmsearch.sim.intruders`).

Times are seconds of simulated time, ``None`` where the thing did not happen.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SwarmsearchError
from .intruders import STRATEGIES, evaluate_intruders

__all__ = ["AGENT_KEYS", "agent_counts", "bench_events", "body_counts", "counts_bodies", "env_summary",
           "bench_patrol", "patrol_summary", "run_summary"]

#: The per-robot entries of :func:`agent_counts` (the env's infos), in order.
AGENT_KEYS = ("contacts", "contact_time", "turn_limit_time", "missed_detections")


def _t(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def patrol_summary(sim, envs=None) -> dict | None:
    """The ``patrol`` section: ``{"points", "radius", "warmup", "idleness_mean", "idleness_worst",
    "visits", "interval_mean", "interval_std", "interval_cv"}`` over the envs ``envs`` (default all;
    :meth:`~swarmsearch.world.idleness.Patrol.metrics`), ``None`` without a ``[patrol]`` table. ``radius``
    is one number when every robot's visit radius is the same, else the list per robot."""
    if sim.patrol is None or sim.scenario.patrol is None:
        return None
    table = sim.patrol.table
    radius = table.radius.tolist()
    m = sim.patrol.metrics(envs)
    m.pop("intervals")
    return {"points": table.points.tolist(), "radius": radius[0] if len(set(radius)) == 1 else radius,
            "warmup": table.warmup, **m}


def env_summary(sim, env: int = 0, intruders=None) -> dict:
    """The checkable record of one env of a simulator after (part of) a run.

    Returns:
        ``{"env", "coverage", "bounces": {"total", "by_wall": {name: n}}, "targets": [...],
        "vdp_obstacles": [...], "searches": [...]}``; a target is ``{"index", "position", "hidden",
        "sensed", "absorbed", "found", "found_by", "all_known"}``, an obstacle ``{"index", "position",
        "hidden", "sensed", "absorbed"}``, a search ``{"robot", "target", "start", "end"}`` (``end``
        ``None`` while it lasts); ``"bodies"``: :func:`body_counts`; with ``[patrol]``, ``"patrol"``
        (:func:`patrol_summary` of the env); with ``intruders`` (the
        :func:`~swarmsearch.sim.intruders.evaluate_intruders` of the run, evaluated once for all envs),
        ``"intruders"``: each entry's result in this env.
    """
    d = sim.discovery
    names = sim.arena.wall_names
    by_wall = {name: int(n) for name, n in zip(names, sim.wall_bounces[env])}
    events = [ev for ev in sim.events if ev["env"] == env]
    found_by = {ev["target"]: ev["robot"] for ev in events if ev["kind"] == "found"}
    searches: list[dict] = []
    open_search: dict[int, dict] = {}
    for ev in events:
        if ev["kind"] == "search_start":
            rec = {"robot": ev["robot"], "target": ev["target"], "start": ev["time"], "end": None}
            searches.append(rec)
            open_search[ev["robot"]] = rec
        elif ev["kind"] == "search_end" and ev["robot"] in open_search:
            open_search.pop(ev["robot"])["end"] = ev["time"]
    K = d.n_targets
    targets = [{"index": k, "position": [float(v) for v in d.centres[k]], "hidden": bool(d.hidden[k]),
                "sensed": _t(d.sensed_time[env, k]), "absorbed": _t(d.absorbed_time[env, k]),
                "found": _t(d.found_time[env, k]), "found_by": found_by.get(k),
                "all_known": _t(d.all_known_time[env, k])} for k in range(K)]
    obstacles = [{"index": o, "position": [float(v) for v in d.centres[K + o]], "hidden": bool(d.hidden[K + o]),
                  "sensed": _t(d.sensed_time[env, K + o]), "absorbed": _t(d.absorbed_time[env, K + o])}
                 for o in range(d.n_obstacles)]
    # one env's share of sim.coverage, without building the (E,) array once per env
    coverage = sim.state.n_covered[env] / max(sim.grid.n_free, 1)
    return {"env": int(env), "coverage": float(coverage),
            "bounces": {"total": int(sim.bounces[env].sum()), "by_wall": by_wall},
            "targets": targets, "vdp_obstacles": obstacles, "searches": searches, "bodies": body_counts(sim, env),
            **_patrol_parts(sim, env, intruders)}


def _patrol_parts(sim, env, intruders) -> dict:
    parts = {}
    patrol = patrol_summary(sim, env)
    if patrol is not None:
        parts["patrol"] = patrol
    if intruders:
        parts["intruders"] = [o.result(env) for o in intruders]
    return parts


def body_counts(sim, env: int = 0) -> dict:
    """``{"contacts", "contact_time", "turn_limit_time", "missed_detections"}`` of one env: robot-robot
    contacts (touching pairs separated, one per pair and step), robot-seconds in contact, robot-seconds
    at the turn-rate bound, detections missed by chance."""
    st, dt = sim.state, sim.dt
    limited = st.drive.limited_steps
    return {"contacts": int(st.contacts[env]), "contact_time": float(st.contact_steps[env].sum() * dt),
            "turn_limit_time": float(limited[env].sum() * dt) if limited.shape[0] else 0.0,
            "missed_detections": int(sim.discovery.missed[env].sum())}


def counts_bodies(scenario) -> bool:
    """Whether a scenario has anything :func:`agent_counts` counts: bodies that collide
    (``[sim] collisions = "reflect"``), drive limits or imperfect sensors (``detection_probability < 1``)."""
    return scenario.sim.collisions != "none" or any(
        g.drive is not None or g.detection_probability < 1.0 for g in scenario.robots)


def agent_counts(sim) -> dict[str, np.ndarray]:
    """Per robot, what :func:`body_counts` sums per env: ``{"contacts", "contact_time",
    "turn_limit_time", "missed_detections"}``, each ``(E, N)``.

    ``contacts``: the robot-robot contacts the robot was in (each contact counts for both robots);
    ``contact_time``: seconds in contact; ``turn_limit_time``: seconds at the turn-rate bound;
    ``missed_detections``: detections the robot missed by chance. Read from the simulator's counters
    (fresh arrays; ``turn_limit_time`` zeros where no robot has drive limits).
    """
    st, dt = sim.state, sim.dt
    limited = st.drive.limited_steps
    return {"contacts": st.robot_contacts.copy(), "contact_time": st.contact_steps * dt,
            "turn_limit_time": limited * dt if limited.shape[0] else np.zeros(st.theta.shape),
            "missed_detections": sim.discovery.missed_by_robot.copy()}


def run_summary(sim, *, seed=None, record_every: int | None = None, wall_time: float | None = None,
                version: str | None = None) -> dict:
    """The ``summary.json`` of a run: the run's setting, its coverage, and :func:`env_summary` per env.

    Args:
        sim: the simulator after the run.
        seed: the seed it was built with; record_every: the trajectory's sampling; wall_time: [s];
        version: the package version.

    With ``[patrol]``, ``"patrol"`` is :func:`patrol_summary` over all envs; with ``[[intruders]]``,
    ``"intruders"`` lists each entry's result pooled over the envs (every env's own in ``envs``).
    """
    scenario, g = sim.scenario, sim.grid
    intruders = evaluate_intruders(sim)
    extra = {}
    patrol = patrol_summary(sim)
    if patrol is not None:
        extra["patrol"] = patrol
    if intruders:
        extra["intruders"] = [o.result() for o in intruders]
    return {
        "scenario": scenario.name,
        "scenario_hash": scenario.hash,
        "source": scenario.source,
        "seed": seed,
        "n_envs": sim.n_envs,
        "n_robots": sim.n_robots,
        "dt": sim.dt,
        "steps": sim.steps_done,
        "duration": sim.time,
        "record_every": record_every,
        "coverage": sim.coverage.tolist(),
        "coverage_mean": float(sim.coverage.mean()),
        "covered_cells": sim.covered[:, g.free_mask].sum(axis=1).tolist(),
        "free_cells": g.n_free,
        "cell_size": g.cell_size,
        "free_area": sim.arena.area,
        "targets": sim.discovery.n_targets,
        "found": sim.discovery.found.tolist(),
        "time_to_find": [[_t(v) for v in row] for row in sim.discovery.found_time],
        "bounces": int(sim.bounces.sum()),
        "walls": list(sim.arena.wall_names),
        "path_length_mean": float(sim.path_length.mean()),
        "events": len(sim.events),
        **extra,
        "envs": [env_summary(sim, e, intruders) for e in range(sim.n_envs)],
        "wall_time_s": wall_time,
        "version": version,
    }


def bench_events(sim) -> dict:
    """The event columns of a bench row (env 0): ``bounces`` (total), ``wall_bounces`` ``{name: n}``,
    ``target_events``/``obstacle_events`` (the target and obstacle records of :func:`env_summary`) and
    the :func:`body_counts` (``contacts``, ``contact_time``, ``turn_limit_time``, ``missed_detections``)."""
    s = env_summary(sim, 0)
    return {"bounces": s["bounces"]["total"], "wall_bounces": s["bounces"]["by_wall"],
            "target_events": s["targets"], "obstacle_events": s["vdp_obstacles"], **s["bodies"]}



def bench_patrol(sim) -> dict:
    """The patrol columns of a bench row (env 0): ``idleness_mean``, ``idleness_worst``, ``interval_cv``
    with ``[patrol]``, and ``detect_<strategy>`` (the detection probability; ``detect_<strategy>_<i>`` for
    a second entry of a strategy, ``i`` its place in ``intruders``) per evaluated intruder entry. A
    ``predicting`` entry is ``None`` on a run its replay cannot reproduce (a policy's run, with actions)."""
    row: dict = {}
    patrol = patrol_summary(sim, 0)
    if patrol is not None:
        row.update({k: patrol[k] for k in ("idleness_mean", "idleness_worst", "interval_cv")})
    try:
        outcomes = evaluate_intruders(sim)
    except SwarmsearchError:  # only the predicting intruders replay the run
        outcomes = evaluate_intruders(sim, tuple(s for s in STRATEGIES if s != "predicting"))
    done = {o.index: o for o in outcomes}
    for i, it in enumerate(sim.scenario.intruders):
        if it.strategy not in STRATEGIES:
            continue
        key = f"detect_{it.strategy}"
        if key in row:
            key = f"{key}_{i}"
        row[key] = done[i].result(0)["probability"] if i in done else None
    return row
