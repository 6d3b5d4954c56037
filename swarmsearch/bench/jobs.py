"""One benchmark job: a scenario variant (planner, team size), one seed, its metrics.

A job's seed comes from its identity alone (suite, scenario, planner, robots, seed index) through
:class:`numpy.random.SeedSequence`, so every executor gives the same numbers.
"""

from __future__ import annotations

import hashlib
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import SwarmsearchError, did_you_mean
from ..schema.spec import HeadingSpec, Scenario, table_dict
from ..sim.summary import bench_events, bench_patrol
from . import metrics as mx
from .policy import is_policy, load_policy

__all__ = ["Job", "COLUMNS", "KEY", "derive_seed", "with_planner", "with_robots", "with_body", "own_planner",
           "run_job", "CURVE_POINTS"]

#: Identity columns of a row, then the metrics.
KEY: tuple[str, ...] = ("scenario", "planner", "robots", "seed")
COLUMNS: tuple[str, ...] = KEY + (
    "body", "coverage", "t50", "t90", "t99", "targets_found", "t_first_target", "t_all_targets", "t_all_known",
    "redundancy", "redundancy_90", "uniformity", "entropy_rate", "path_length", "wall_time", "koopman_t90",
    "sweep_t90", "components", "connectivity", "bounces", "status", "error")
#: Points of the recorded coverage curve C(t).
CURVE_POINTS = 200
#: Side of the entropy rate's coarse cells, in sensor radii (4 r: two footprint widths).
COARSE_RADII = 4.0


def derive_seed(suite: str, scenario: str, planner: str, robots: int, seed_index: int) -> int:
    """The simulator seed of a job: a 64-bit draw of a SeedSequence whose entropy is the sha256 of
    ``"suite|scenario|planner|robots|seed_index"``."""
    ident = f"{suite}|{scenario}|{planner}|{int(robots)}|{int(seed_index)}".encode()
    entropy = int.from_bytes(hashlib.sha256(ident).digest()[:16], "big")
    return int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0])


def _check_planner(name: str) -> None:
    from ..team.planners import planner_names
    from ..config.presets import list_presets
    from .policy import check_policies, is_policy

    if is_policy(name):
        check_policies([name])  # a bad file, module or callable fails before anything runs (in a child process)
        return

    names = planner_names() + list_presets()
    if name not in names and not name.endswith(".toml"):
        raise SwarmsearchError(f"unknown planner {name!r}{did_you_mean(name, names)}; "
                               f"expected one of {', '.join(names)} or a preset file")


def own_planner(scenario: Scenario) -> str:
    """The planner name of a scenario as written: its groups' oscillators joined by ``+``."""
    return "+".join(dict.fromkeys(g.oscillator for g in scenario.robots))


def with_planner(scenario: Scenario, name: str) -> Scenario:
    """Every robot group driven by planner ``name`` (a planner, or a preset of :mod:`swarmsearch.config.presets`).

    A group already using ``name`` keeps its settings; the others get ``oscillator = name`` with the
    system's default parameters, state and heading embedding (``HeadingSpec()``) and no planner
    parameters. Hyperchaos groups are coupled as the scenario's ``[coupling]`` says.

    Raises:
        SwarmsearchError: unknown planner name.
    """
    _check_planner(name)
    from ..team.planners import planner_names

    if name not in planner_names():  # a tuned preset (a packaged name or a .toml path)
        from ..config.presets import apply_preset, load_preset

        return apply_preset(scenario, load_preset(name))
    from ..config.scenario import derive

    groups = []
    for g in scenario.robots:
        d = table_dict(g)
        if g.oscillator != name:
            d.pop("state", None)
            d.pop("cells", None)  # the cells of a hyperchaos robot belong to its oscillator
            d.update(oscillator=name, params={}, heading=table_dict(HeadingSpec()), planner_params={})
        groups.append(d)
    return derive(scenario, robots=groups)


def with_robots(scenario: Scenario, count: int) -> Scenario:
    """A team of ``count`` robots: the first group's settings with ``count`` robots started at random
    free points; other groups are dropped. A group of several robots whose ``state_jitter`` is 0 gets
    ``1e-3`` so that their oscillators start apart."""
    if count < 1:
        raise SwarmsearchError(f"robots: team size must be at least 1, got {count}")
    g = scenario.robots[0]
    jitter = g.state_jitter if (g.state_jitter > 0 or count == 1) else 1e-3
    from ..config.scenario import derive

    return derive(scenario, robots=[{**table_dict(g), "count": int(count), "start": "random", "state_jitter": jitter}])


def with_body(scenario: Scenario, body) -> Scenario:
    """Every robot group given a suite's body variant (:class:`~swarmsearch.schema.suite.BodyVariant`):
    its ``radius``, ``drive``, ``detection_probability``, ``report_noise``, ``speed`` and ``odometry_noise`` where
    it sets them, and ``[sim] collisions``."""
    from ..config.scenario import derive

    fields = {k: getattr(body, k) for k in ("radius", "drive", "detection_probability", "report_noise", "speed",
                                            "odometry_noise")
              if getattr(body, k) is not None}
    changes: dict = {}
    if fields:
        changes["robots"] = [{**table_dict(g), **fields} for g in scenario.robots]
    if body.collisions is not None:
        changes["sim__collisions"] = body.collisions
    return derive(scenario, **changes) if changes else scenario


@dataclass(frozen=True)
class Job:
    """A benchmark job.

    Attributes:
        suite: suite name ("" for scenarios named directly).
        scenario: the base scenario.
        planner: planner name, ``None`` for the scenario's own controllers.
        robots: team size, ``None`` for the scenario's own team.
        seed_index: 0, 1, ...
        duration: simulated seconds.
        keep_visits: whether the row keeps its visit grid (for heatmaps).
        label: the row's scenario column; ``None`` for the scenario's name. A bench gives scenarios
            that share a name but not their content or file ``name@<hash8>`` labels, so that their
            rows are told apart (:func:`swarmsearch.bench.suite.build_jobs`).
        body: a suite's body variant (:class:`~swarmsearch.schema.suite.BodyVariant`), ``None`` for
            the robots as they are. The row's planner column is then ``planner[variant]``, and its seed
            that of the planner without the variant (the variants of a planner run the same seeds).
    """

    suite: str
    scenario: Scenario
    planner: str | None
    robots: int | None
    seed_index: int
    duration: float
    keep_visits: bool = False
    label: str | None = None
    body: object = None

    @property
    def name(self) -> str:
        """The scenario column of its row: ``label``, else the scenario's name."""
        return self.label if self.label is not None else self.scenario.name

    def variant(self) -> Scenario:
        """The scenario actually run."""
        s = self.scenario
        if self.robots is not None:
            s = with_robots(s, self.robots)
        if self.planner is not None and not is_policy(self.planner):
            s = with_planner(s, self.planner)
        if self.body is not None:
            s = with_body(s, self.body)
        from ..config.scenario import derive

        return derive(s, sim__duration=float(self.duration))

    @property
    def base_planner(self) -> str:
        """The planner's name without the body variant."""
        return self.planner if self.planner is not None else own_planner(self.scenario)

    @property
    def body_name(self) -> str:
        """The body variant's name (``""``: none)."""
        return self.body.name if self.body is not None else ""

    @property
    def planner_name(self) -> str:
        """The row's planner column: ``planner[variant]`` with a body variant."""
        return self.base_planner + (f"[{self.body.name}]" if self.body is not None else "")

    @property
    def team(self) -> int:
        return int(self.robots) if self.robots is not None else self.scenario.n_robots

    @property
    def key(self) -> tuple[str, str, int, int]:
        """``(scenario, planner, robots, seed)`` of its row."""
        return (self.name, self.planner_name, self.team, int(self.seed_index))

    @property
    def seed(self) -> int:
        return derive_seed(self.suite, self.name, self.base_planner, self.team, self.seed_index)


def _num(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _topology(sim) -> dict:
    """Components and algebraic connectivity of env 0's communication graph at this step."""
    from ..team.comms import topology_metrics

    if sim.scenario.comms.range <= 0:
        return {"components": sim.n_robots, "largest_component": 1, "algebraic_connectivity": 0.0}
    env, i, j = sim.comms.last_pairs
    sel = env == 0
    return topology_metrics(sim.n_robots, i[sel], j[sel])


def measure(sim, steps: int, advance: Callable[[], None] | None = None) -> dict:
    """Step a one-env simulator ``steps`` times and compute the metrics of :mod:`.metrics`.

    ``advance`` makes one step (default ``sim.step()``; a policy's env step for ``policy:`` planners).

    Returns:
        A dict with the metric columns and ``curve_t``, ``curve`` (``CURVE_POINTS + 1`` samples),
        ``components_curve`` and ``connectivity_curve`` (the communication graph's components and
        algebraic connectivity at the same times; ``components`` and ``connectivity`` are their
        means), ``visits`` ``(ny, nx)`` and ``free`` masks; with ``[patrol]`` or ``[[intruders]]`` the
        columns of :func:`~swarmsearch.sim.summary.bench_patrol` (``idleness_mean``, ``idleness_worst``,
        ``interval_cv``, ``detect_<strategy>``); Koopman's references for finding one target,
        ``koopman_find`` (static: ``A / Σ 2 r v``) and ``koopman_moving_find`` (``A / Σ 2 r E|v_r − v_t|``,
        the mean relative speed ``relative_speed`` measured over the run and the moving targets).
    """
    g = sim.grid
    coarse = COARSE_RADII * float(np.mean(sim.sensor_radius))
    cov = np.empty(steps + 1)
    cells = np.empty((steps + 1, sim.n_robots), dtype=np.int64)
    cov[0] = sim.coverage[0]
    cells[0] = mx.coarse_cells(sim.positions[0], sim.arena.bounds, coarse)
    pick = np.unique(np.round(np.linspace(0, steps, CURVE_POINTS + 1)).astype(int))
    topo_at = set(pick.tolist())
    topo: list[dict] = [_topology(sim)] if 0 in topo_at else []
    advance = advance or sim.step
    free = g.free_mask
    red90 = math.nan  # redundancy when the coverage first reaches 90 %
    moving = sim.motion is not None
    relative = np.zeros(sim.n_robots)  # sum over steps and moving targets of |v_robot - v_target| [m/s]
    before, targets_before = sim.positions[0].copy(), sim.target_positions[0] if moving else None
    for k in range(1, steps + 1):
        advance()
        if moving:
            now, targets_now = sim.positions[0], sim.target_positions[0]
            rel = (now - before)[:, None] - (targets_now - targets_before)[None, sim.motion.table.code != 0]
            relative += np.hypot(rel[..., 0], rel[..., 1]).sum(axis=1) / sim.dt
            before, targets_before = now.copy(), targets_now
        cov[k] = sim.coverage[0]
        if cov[k] >= 0.9 - 1e-12 and red90 != red90:
            red90 = mx.redundancy(sim.visits[0][free], sim.covered[0][free])
        cells[k] = mx.coarse_cells(sim.positions[0], sim.arena.bounds, coarse)
        if k in topo_at:
            topo.append(_topology(sim))
    t = np.arange(steps + 1) * sim.dt
    visits = sim.visits[0]
    d = sim.discovery
    ft, kt = d.found_time[0], d.all_known_time[0]
    drive = sim.model.drive  # a limited robot moves at most at its speed bound (wheels included)
    rate = mx.reference_rate(sim.sensor_radius, np.minimum(sim.speed, np.minimum(drive.speed, drive.wheel))
                             if drive.on[0] else sim.speed)
    area = sim.arena.area
    # Koopman's reference for a moving target: the sweep width times the mean relative speed (measured)
    n_moving = int((sim.motion.table.code != 0).sum()) if moving else 0
    rel_speed = relative / max(steps * n_moving, 1) if moving else (
        np.minimum(sim.speed, np.minimum(drive.speed, drive.wheel)) if drive.on[0] else sim.speed)
    moving_rate = mx.moving_reference_rate(sim.sensor_radius, rel_speed)
    return {
        "coverage": float(cov[-1]),
        "t50": mx.threshold_time(t, cov, 0.5), "t90": mx.threshold_time(t, cov, 0.9),
        "t99": mx.threshold_time(t, cov, 0.99),
        "targets_found": int(d.found[0].sum()),
        "t_first_target": float(np.nanmin(ft)) if d.found[0].any() else float("nan"),
        "t_all_targets": float(ft.max()) if d.n_targets and d.found[0].all() else float("nan"),
        "t_all_known": float(kt.max()) if d.n_targets and np.isfinite(kt).all() else float("nan"),
        "redundancy": mx.redundancy(visits[free], sim.covered[0][free]),
        "redundancy_90": red90,
        "uniformity": mx.uniformity(visits[free]),
        "entropy_rate": mx.entropy_rate(cells, mx.coarse_shape(sim.arena.bounds, coarse),
                                        mx.coarse_closed(g.centres, free, sim.arena.bounds, coarse)),
        "path_length": float(sim.path_length[0].sum()),
        "koopman_t90": mx.koopman_time(0.9, rate, area),
        "sweep_t90": mx.sweep_time(0.9, rate, area),
        "koopman_find": mx.koopman_find_time(rate, area),
        "koopman_moving_find": mx.koopman_find_time(moving_rate, area),
        "relative_speed": float(np.mean(rel_speed)),
        "components": float(np.mean([m["components"] for m in topo])),
        "connectivity": float(np.mean([m["algebraic_connectivity"] for m in topo])),
        "curve_t": t[pick].tolist(), "curve": cov[pick].tolist(),
        "components_curve": [m["components"] for m in topo],
        "connectivity_curve": [m["algebraic_connectivity"] for m in topo],
        "rate": rate, "area": area, "n_targets": int(d.n_targets),
        "visits": visits.reshape(g.ny, g.nx), "free": free.reshape(g.ny, g.nx),
        "bounds": list(sim.arena.bounds), "cell_size": g.cell_size,
        **bench_events(sim),
        **bench_patrol(sim),
    }


def _policy_run(variant: Scenario, job: Job, steps: int):
    """The simulator of a one-env vector env driven by the job's policy, and its step: the policy sees
    the env's observations ``(1, N, D)`` and its actions ``(1, N, 2)`` are clipped as the env clips them.
    The episode is not cut short: no autoreset, no truncation before ``steps``."""
    from ..environment.vector import SwarmSearchVectorEnv

    act = load_policy(job.planner)
    venv = SwarmSearchVectorEnv(variant, 1, seed=[job.seed], max_cycles=steps + 1, autoreset=False)
    state = {"obs": venv.reset()[0]}

    def advance() -> None:
        state["obs"] = venv.step(act(state["obs"]))[0]

    return venv.sim, advance


def run_job(job: Job) -> dict:
    """Run one job; never raises for a failing simulation.

    Returns:
        The row: the :data:`COLUMNS` (times NaN → ``None``), ``status`` ``"ok"`` or ``"failed"`` with
        a one-line ``error``; plus ``curve_t``, ``curve``, ``scenario_hash``, ``seed_value``,
        ``duration``, ``suite``, and ``visits`` / ``free`` (lists) when ``job.keep_visits``.
    """
    from ..sim.simulator import Simulator

    scenario, planner, robots, seed_index = job.key
    row: dict = {"scenario": scenario, "planner": planner, "robots": robots, "seed": seed_index, "body": job.body_name}
    extra = {"suite": job.suite, "duration": float(job.duration), "seed_value": job.seed}
    t0 = time.perf_counter()
    try:
        variant = job.variant()
        extra["scenario_hash"] = variant.hash
        steps = int(round(job.duration / variant.sim.dt))
        from ..config.budget import check_run

        check_run(variant, 1, steps + 1, flag="duration")  # the job records every step (its curve)
        if is_policy(job.planner):
            sim, advance = _policy_run(variant, job, steps)
        else:
            sim, advance = Simulator(variant, n_envs=1, seed=job.seed), None
        m = measure(sim, steps, advance)
    except BaseException as exc:  # a failing job is a result, not a crash of the benchmark
        if not isinstance(exc, Exception) and not (is_policy(job.planner) and isinstance(exc, (SystemExit, KeyboardInterrupt))):
            raise  # a Ctrl-C of the bench itself (a policy runs in a worker process: its own exits are rows)
        row.update({c: None for c in COLUMNS if c not in row})
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        if not isinstance(exc, Exception):
            msg = f"the policy raised {msg} (sys.exit or KeyboardInterrupt inside a job)"
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" [{tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno}]" if tb else ""
        row.update(status="failed", error=msg + where, wall_time=time.perf_counter() - t0)
        row.update(extra, curve_t=[], curve=[])
        return row
    visits, free = m.pop("visits"), m.pop("free")
    for k in ("coverage", "t50", "t90", "t99", "t_first_target", "t_all_targets", "t_all_known", "redundancy",
              "redundancy_90", "uniformity", "entropy_rate", "path_length", "koopman_t90", "sweep_t90", "components", "connectivity",
              "koopman_find", "koopman_moving_find", "relative_speed"):
        m[k] = _num(m[k])
    row.update(m)
    row.update(status="ok", error="", wall_time=time.perf_counter() - t0)
    row.update(extra)
    if job.keep_visits:
        row["visits"] = visits.tolist()
        row["free"] = free.astype(int).tolist()
    return row
