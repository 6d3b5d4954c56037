"""``swarmsearch tune``: search a chaotic planner's knobs for a scenario, keeping only chaotic settings.

Knobs: the oscillator's ``time_scale`` (how fast the oscillator runs against the robot), the heading
``gain`` and ``mode`` (state / phase / velocity), and the team strategy ``coverage_bias`` with its
``bias_lookahead`` (:mod:`swarmsearch.team.steering`). Candidates are drawn from a generator seeded by ``--seed`` (the first
is the planner's defaults), so a tuning run is deterministic; each is scored by the benchmark's own
metrics over ``--seeds`` runs with common random numbers (the same job seeds for every candidate):
the median time to 90 % coverage (``t90``) or to all targets (``targets``).

Over team sizes (``robots`` a list, ``--robots 4,8,16,32``): every candidate runs ``seeds`` runs on
each team size, and its score is the mean over the sizes of the median time in units of Koopman's
T90 for that team (:func:`swarmsearch.bench.metrics.koopman_time`), so that every size weighs the
same; the preset written names the sizes (``team_sizes``).

Chaos constraint: the driving oscillator's largest Lyapunov exponent λ1 is measured (Benettin/QR,
:func:`swarmsearch.dynamics.lyapunov.lyapunov_spectrum`) and must be clearly positive, λ1 > 0.02, and in robot
time the run must last at least ten Lyapunov times, ``λ1 · time_scale · duration ≥ 10``, so that the
path is unpredictable over the mission. Candidates that fail are reported and never run.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .dynamics import oscillators as osc
from .bench.executors import execute
from .bench.jobs import Job, with_robots
from .bench.suite import MAX_JOBS
from .errors import ScenarioError, SwarmsearchError
from .files import write_text
from .dynamics.heading import HEADING_MODES
from .config.presets import PlannerSpec, Preset, apply_preset, preset_toml
from .schema.spec import HeadingSpec, Scenario

__all__ = ["Candidate", "TuneResult", "candidates", "chaos_rate", "preset_candidate", "team_sizes", "tune", "MIN_LAMBDA",
           "MIN_LYAPUNOV_TIMES"]

#: Largest Lyapunov exponent (oscillator time) below which a system counts as not chaotic.
MIN_LAMBDA = 0.02
#: Lyapunov times the run must span, λ1 · time_scale · duration.
MIN_LYAPUNOV_TIMES = 10.0
#: Most candidates of one tuning run (each is validated like a scenario before it runs).
MAX_CANDIDATES = 1000


@dataclass(frozen=True)
class Candidate:
    """One setting of the knobs."""

    time_scale: float
    gain: float
    mode: str
    coverage_bias: float
    bias_lookahead: float = 1.0

    def heading(self) -> HeadingSpec:
        return HeadingSpec(mode=self.mode, gain=self.gain, time_scale=self.time_scale)


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes:
        best: the winning preset (``None`` when no candidate was chaotic).
        rows: one dict per candidate (knobs, ``lambda1``, ``lyapunov_times``, ``chaotic``, ``score``,
            ``t90``, ``t_all_targets``, ``coverage``, ``entropy_rate``, ``reached``, ``invalid``: the
            first validation problem of a setting whose scenario is invalid, never run and counted as
            failed, else ``""``), best first.
        lambda1: the oscillator's measured λ1 (oscillator time).
        team_sizes: the team sizes scored (``()``: the scenario's team, scored in seconds).
    """

    best: Preset | None
    rows: list[dict]
    lambda1: float
    team_sizes: tuple[int, ...] = ()


@lru_cache(maxsize=64)
def _lambda1(name: str, params: tuple) -> float:
    from .dynamics.lyapunov import lyapunov_spectrum

    system = osc.make(name, **dict(params))
    return float(lyapunov_spectrum(system, dt=0.01, t_transient=50.0, t_total=400.0, n_exponents=1)[0])


def chaos_rate(name: str, params: dict) -> float:
    """Measured λ1 of an oscillator in its own time [1/s] (cached)."""
    return _lambda1(name, tuple(sorted(params.items())))


def candidates(budget: int, rng: np.random.Generator, modes=HEADING_MODES,
               first: Candidate | None = None) -> list[Candidate]:
    """``budget`` distinct candidates: ``first`` (a preset being retuned) if given, the defaults, then
    seeded random draws (the same draws with or without ``first``)."""
    out = [Candidate(1.0, 1.0, "state", 0.0)]
    if first is not None and first != out[0]:
        out.insert(0, first)
    out = out[:budget]
    seen = set(out)
    tries = 0
    while len(out) < budget and tries < 100 * budget:
        tries += 1
        bias = float(rng.choice([0.0, 0.0, 2.0, 5.0, 10.0]))
        look = float(rng.choice([0.5, 1.0, 2.0]))
        c = Candidate(time_scale=float(np.round(10 ** rng.uniform(-2.5, 0.3), 4)),
                      gain=float(np.round(2 ** rng.uniform(-2, 1.5), 3)),
                      mode=str(rng.choice(list(modes))),
                      coverage_bias=bias, bias_lookahead=look if bias > 0 else 1.0)
        if c not in seen:
            seen.add(c)
            out.append(c)
    return out


def _preset(name: str, oscillator: str, params: dict, c: Candidate, description: str,
            team_sizes: tuple[int, ...] = ()) -> Preset:
    planner = PlannerSpec(oscillator=oscillator, params=dict(params), heading=c.heading(),
                          coverage_bias=c.coverage_bias, bias_lookahead=c.bias_lookahead)
    return Preset(name=name, planner=planner, description=description, team_sizes=tuple(team_sizes))


def preset_candidate(preset: Preset) -> Candidate:
    """The knobs of a preset, as a candidate (to retune it: ``tune(..., start=preset)``)."""
    h = preset.heading
    return Candidate(h.time_scale, h.gain, h.mode, preset.coverage_bias, preset.bias_lookahead)


def team_sizes(robots: int | Sequence[int] | None) -> tuple[int, ...]:
    """The team sizes of a multi-size tuning run (``()`` for a single team: ``None`` or an int).

    Raises:
        SwarmsearchError: an empty list, or a size below 1.
    """
    if robots is None or isinstance(robots, (int, np.integer)):
        return ()
    sizes = tuple(sorted({int(n) for n in robots}))
    if not sizes or sizes[0] < 1:
        raise SwarmsearchError(f"tune: --robots must list team sizes >= 1, got {list(robots)!r}")
    return sizes


def tune(scenario: Scenario, planner: str, *, budget: int = 16, seeds: int = 3,
         robots: int | Sequence[int] | None = None,
         duration: float | None = None, objective: str = "t90", seed: int = 0, params: dict | None = None,
         executor: str = "serial", workers: int | None = None, scheduler: str | None = None,
         name: str | None = None, on_progress=None, start: Preset | None = None) -> TuneResult:
    """Tune ``planner``'s knobs on ``scenario``.

    Args:
        scenario: the world.
        planner: an oscillator name.
        budget: number of candidates.
        seeds: runs per candidate.
        robots: team size (default: the scenario's), or a list of team sizes, scored by the mean ratio
            to Koopman's T90 over them (see the module docstring).
        duration: simulated seconds per run (default: the scenario's).
        objective: ``"t90"`` or ``"targets"``.
        seed: seed of the candidate draws.
        params: oscillator parameters (default: the system's).
        executor, workers, scheduler: as for ``swarmsearch bench``.
        name: name of the resulting preset (default ``<planner>-<scenario>``).
        on_progress: called with each finished row.
        start: a preset to retune: its knobs are the first candidate, so the result scores at least
            as well as it on these seeds (its oscillator must be ``planner``).

    Raises:
        SwarmsearchError: unknown planner, bad objective, budget or seeds < 1, more than
            :data:`MAX_CANDIDATES` candidates or :data:`~swarmsearch.bench.suite.MAX_JOBS` runs.
    """
    if planner not in osc.names():
        from .errors import did_you_mean

        raise SwarmsearchError(f"tune: --planner must be an oscillator{did_you_mean(planner, osc.names())}; "
                               f"got {planner!r}")
    if objective not in ("t90", "targets"):
        raise SwarmsearchError(f"tune: --objective must be t90 or targets, got {objective!r}")
    if objective == "targets" and not scenario.targets:
        raise SwarmsearchError(f"tune: {scenario.name} has no targets; use --objective t90")
    if budget < 1 or seeds < 1:
        raise SwarmsearchError("tune: --budget and --seeds must be at least 1")
    sizes = team_sizes(robots)
    if budget * seeds * max(1, len(sizes)) > MAX_JOBS or budget > MAX_CANDIDATES:
        per = f" x {len(sizes)} team sizes" if sizes else ""
        raise SwarmsearchError(f"tune: --budget {budget} x --seeds {seeds}{per}: over the limit of {MAX_CANDIDATES} "
                               f"candidates and {MAX_JOBS} runs")
    if start is not None and start.oscillator != planner:
        raise SwarmsearchError(f"tune: --from {start.name} drives {start.oscillator}, not --planner {planner}")
    params = dict(params or (start.params if start is not None else {}))
    duration = float(duration if duration is not None else scenario.sim.duration)
    if sizes:
        bases = [with_robots(scenario, n) for n in sizes]
    else:
        bases = [with_robots(scenario, robots) if robots is not None else scenario]
    base = bases[0]
    lam = chaos_rate(planner, params)
    cands = candidates(budget, np.random.default_rng(seed), first=None if start is None else preset_candidate(start))
    rows: list[dict] = []
    jobs: list[Job] = []
    by_hash: dict[str, dict] = {}
    for c in cands:
        times = lam * c.time_scale * duration
        row = {"time_scale": c.time_scale, "gain": c.gain, "mode": c.mode, "coverage_bias": c.coverage_bias,
               "bias_lookahead": c.bias_lookahead, "lambda1": lam, "lyapunov_times": times,
               "chaotic": bool(lam > MIN_LAMBDA and times >= MIN_LYAPUNOV_TIMES), "runs": [],
               "invalid": ""}
        rows.append(row)
        if not row["chaotic"]:
            continue
        try:
            variants = [apply_preset(b, _preset("candidate", planner, params, c, "")) for b in bases]
        except ScenarioError as exc:  # e.g. sim.dt beyond the stability limit at this time scale
            row["expected"], row["invalid"] = seeds * len(bases), exc.problems[0]
            continue
        row["expected"] = 0
        for variant in variants:
            new = [Job("tune", variant, None, None, s, duration) for s in range(seeds)]
            by_hash[new[0].variant().hash] = row
            row["expected"] += len(new)
            jobs += new

    def finished(r: dict) -> None:
        if r.get("scenario_hash") in by_hash:  # a row whose worker died carries no hash: it counts as lost
            by_hash[r["scenario_hash"]]["runs"].append(r)
        if on_progress is not None:
            on_progress(r)

    execute(jobs, finished, executor=executor, workers=workers, scheduler=scheduler)
    for row in rows:
        _score(row, objective, duration, sizes)
    rows.sort(key=lambda r: (not r["chaotic"], r["score"], -np.nan_to_num(r["coverage"], nan=-1.0)))
    # eligible: chaotic, and every run of it finished (a setting that blows up is no setting)
    best_row = next((r for r in rows if r["chaotic"] and r["failed"] == 0 and math.isfinite(r["score"])), None)
    best = None
    if best_row is not None:
        c = Candidate(best_row["time_scale"], best_row["gain"], best_row["mode"], best_row["coverage_bias"],
                      best_row["bias_lookahead"])
        if sizes:
            per = ", ".join(f"{n}: {_ratio(v)}" for n, v in zip(sizes, best_row["ratios"]))
            desc = (f"Tuned for {scenario.name} over team sizes {', '.join(map(str, sizes))} ({duration:g} s, "
                    f"{seeds} seeds per size, budget {budget}, seed {seed}, objective {objective}): mean ratio to "
                    f"Koopman's T90 {best_row['score']:.3f} (median per team size {per}), mean coverage "
                    f"{best_row['coverage']:.3f}, entropy rate {best_row['entropy_rate']:.3f} bits; ")
        else:
            desc = (f"Tuned for {scenario.name} ({base.n_robots} robots, {duration:g} s, {seeds} seeds, budget "
                    f"{budget}, seed {seed}, objective {objective}): median t90 {_fmt(best_row['t90'])} s, "
                    f"median time to all targets {_fmt(best_row['t_all_targets'])} s, mean coverage "
                    f"{best_row['coverage']:.3f}, entropy rate {best_row['entropy_rate']:.3f} bits; ")
        desc += f"lambda1 {lam:.3f} 1/s x time_scale {c.time_scale:g} = {lam * c.time_scale:.4f} 1/s of robot time."
        best = _preset(name or f"{planner}-{scenario.name}", planner, params, c, desc,
                       sizes or (base.n_robots,))
    return TuneResult(best, rows, lam, sizes)


def _median(values) -> float:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(vals) if vals else math.nan


def _mean(values) -> float:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(vals)) if vals else math.nan


def _score(row: dict, objective: str, duration: float, sizes: tuple[int, ...] = ()) -> None:
    runs = [r for r in row["runs"] if r.get("status") == "ok"]
    key = "t90" if objective == "t90" else "t_all_targets"
    penalty = 2.0 * duration  # not reached within the run
    vals = [r[key] if r.get(key) is not None else penalty for r in runs]
    row["reached"] = sum(r.get(key) is not None for r in runs)
    row["score"] = statistics.median(vals) if vals else math.inf
    if sizes:  # the mean over the team sizes of the median time in Koopman T90s of that team
        # not reached: twice the longer of the run and Koopman's T90, above every ratio reached
        by_size = {n: [r[key] / r["koopman_t90"] if r.get(key) is not None else
                       2.0 * max(duration, r["koopman_t90"]) / r["koopman_t90"]
                       for r in runs if r["robots"] == n] for n in sizes}
        row["ratios"] = [statistics.median(v) if v else math.inf for v in by_size.values()]
        row["score"] = float(np.mean(row["ratios"])) if runs and row["ratios"] else math.inf
    row["t90"] = _median(r.get("t90") for r in runs)
    row["t_all_targets"] = _median(r.get("t_all_targets") for r in runs)
    row["coverage"] = _mean(r["coverage"] for r in runs)
    row["entropy_rate"] = _mean(r["entropy_rate"] for r in runs)  # None (NaN) in a run too short for it
    # failed or lost (a worker died and no row came back) runs; 0 for candidates never run
    row["failed"] = row.pop("expected", 0) - len(runs)
    del row["runs"]


def _ratio(v: float) -> str:
    return "—" if not math.isfinite(v) else f"{v:.3f}"


def _fmt(v: float) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v:.0f}"


def format_table(result: TuneResult, top: int = 10) -> str:
    """A few human lines: the best candidates and the rejected ones."""
    lines = [f"lambda1 = {result.lambda1:.3f} 1/s (oscillator time); chaos needs lambda1 > {MIN_LAMBDA} and "
             f"lambda1 * time_scale * duration >= {MIN_LYAPUNOV_TIMES:g}"]
    if result.team_sizes:
        lines.append(f"score: the mean over team sizes {', '.join(map(str, result.team_sizes))} of the median time "
                     f"in Koopman T90s (per size: {'/'.join(map(str, result.team_sizes))})")
    lines += [
             f"{'time_scale':>10} {'gain':>6} {'mode':>8} {'bias':>5} {'look':>5} {'Ly-times':>8} {'score':>7} {'t90':>6} "
             f"{'t_all':>6} {'cov':>5} {'H':>5}"]
    for r in result.rows[:top]:
        if not r["chaotic"]:
            continue
        score = f"{r['score']:>7.3f}" if result.team_sizes else f"{r['score']:>7.0f}"
        line = (f"{r['time_scale']:>10g} {r['gain']:>6g} {r['mode']:>8} {r['coverage_bias']:>5g} "
                f"{r['bias_lookahead']:>5g} "
                f"{r['lyapunov_times']:>8.0f} {score} {_fmt(r['t90']):>6} {_fmt(r['t_all_targets']):>6} "
                f"{r['coverage']:>5.2f} {r['entropy_rate']:>5.2f}")
        if result.team_sizes and "ratios" in r:
            line += "  " + "/".join(_ratio(v) for v in r["ratios"])
        lines.append(line)
    rejected = sum(not r["chaotic"] for r in result.rows)
    if rejected:
        lines.append(f"{rejected} candidate(s) rejected by the chaos constraint (not run)")
    return "\n".join(lines)


def write_preset(result: TuneResult, path: Path, command: str) -> Path:
    """Write the best preset as TOML (with the command that made it in its description)."""
    if result.best is None:
        raise SwarmsearchError("tune: no candidate satisfied the chaos constraint; nothing to write")
    best = result.best
    preset = Preset(name=best.name, planner=best.planner, comms=best.comms, team_sizes=best.team_sizes,
                    description=best.description + f" Made by: {command}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, preset_toml(preset))
    return path
