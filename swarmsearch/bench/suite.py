"""Benchmark suites (TOML) and the job list of a ``swarmsearch bench`` command.

A suite file::

    name = "paper"                      # optional, default: the file stem
    description = "..."                 # optional
    scenarios = ["fig6-lorenz-walls"]   # packaged names, or paths relative to the suite file
    planners = ["lorenz", "levy"]       # optional, default: each scenario's own controllers
    robots = [1, 4]                     # optional, default: each scenario's own team
    seeds = 3                           # optional, default 3
    duration = 120.0                    # optional, default: each scenario's [sim] duration
    dt = 0.05                           # optional, default: each scenario's [sim] dt (validated as there)

Unknown keys are errors. Packaged suites are the ``*.toml`` files of :data:`SUITE_DIR`.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import SwarmsearchError, did_you_mean
from .jobs import Job

__all__ = ["SUITE_DIR", "Suite", "SuiteError", "list_suites", "load_suite", "build_jobs", "DEFAULT_SEEDS"]

#: Directory of the packaged suites.
SUITE_DIR: Path = Path(__file__).resolve().parents[2] / "benchmarks" / "suites"
#: Seeds per configuration when neither the suite nor ``--seeds`` says.
DEFAULT_SEEDS = 3
_KEYS = {"name", "description", "scenarios", "planners", "robots", "seeds", "duration", "dt"}


class SuiteError(SwarmsearchError):
    """A suite file or a bench argument is invalid."""


@dataclass(frozen=True)
class Suite:
    """A parsed suite file (see the module docstring)."""

    name: str
    scenarios: tuple[str, ...]
    planners: tuple[str, ...] | None = None
    robots: tuple[int, ...] | None = None
    seeds: int | None = None
    duration: float | None = None
    description: str = ""
    source: str | None = None
    dt: float | None = None


def list_suites() -> list[str]:
    """Names of the packaged suites."""
    return sorted(p.stem for p in SUITE_DIR.glob("*.toml")) if SUITE_DIR.is_dir() else []


def _suite_file(arg: str) -> Path | None:
    """The suite file ``arg`` names, or ``None`` when it names a scenario."""
    if (SUITE_DIR / f"{arg}.toml").is_file() and not (arg.endswith(".toml") or os.sep in arg):
        return SUITE_DIR / f"{arg}.toml"
    p = Path(arg)
    if p.suffix == ".toml" and p.is_file():
        try:
            data = tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SuiteError(f"{arg}: not valid TOML ({exc})") from None
        return p if "scenarios" in data and "arena" not in data else None
    return None


def load_suite(name_or_path: str) -> Suite:
    """Read and check a suite file.

    Raises:
        SuiteError: unreadable file, unknown keys, wrong types.
    """
    path = _suite_file(name_or_path)
    if path is None:
        raise SuiteError(f"{name_or_path}: no such suite{did_you_mean(name_or_path, list_suites())}")
    where = str(name_or_path)
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SuiteError(f"{where}: not valid TOML ({exc})") from None
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise SuiteError(f"{where}: unknown key {unknown[0]!r}{did_you_mean(unknown[0], _KEYS)}; "
                         f"allowed: {', '.join(sorted(_KEYS))}")

    def strings(key: str) -> tuple[str, ...] | None:
        v = data.get(key)
        if v is None:
            return None
        if not isinstance(v, list) or not v or not all(isinstance(s, str) and s for s in v):
            raise SuiteError(f"{where}: {key}: expected a non-empty list of names")
        return tuple(v)

    scenarios = strings("scenarios")
    if scenarios is None:
        raise SuiteError(f"{where}: scenarios: required")
    base = path.parent
    scenarios = tuple(str(base / s) if (s.endswith(".toml") or "/" in s) and not os.path.isabs(s) else s
                      for s in scenarios)
    robots = data.get("robots")
    if robots is not None and (not isinstance(robots, list) or not robots
                               or not all(isinstance(r, int) and not isinstance(r, bool) and r >= 1 for r in robots)):
        raise SuiteError(f"{where}: robots: expected a non-empty list of positive integers")
    seeds = data.get("seeds")
    if seeds is not None and (not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1):
        raise SuiteError(f"{where}: seeds: expected a positive integer")
    duration = data.get("duration")
    if duration is not None and (isinstance(duration, bool) or not isinstance(duration, (int, float)) or duration <= 0):
        raise SuiteError(f"{where}: duration: expected a positive number of seconds")
    dt = data.get("dt")
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0):
        raise SuiteError(f"{where}: dt: expected a positive number of seconds")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise SuiteError(f"{where}: name: expected a non-empty string")
    return Suite(name=name, scenarios=scenarios, planners=strings("planners"),
                 robots=tuple(robots) if robots else None, seeds=seeds,
                 duration=float(duration) if duration is not None else None,
                 description=str(data.get("description", "")), source=str(path),
                 dt=float(dt) if dt is not None else None)


def build_jobs(targets: list[str], planners: list[str] | None = None, robots: list[int] | None = None,
               seeds: int | None = None, duration: float | None = None) -> tuple[list[Job], list[Suite]]:
    """The jobs of a bench command; flags override the suites' settings.

    Args:
        targets: suite names/paths and scenario names/paths.
        planners, robots, seeds, duration: overrides (``None``: the suite's, else the scenario's own).

    Returns:
        ``(jobs, suites)``: jobs in a stable order without duplicate keys, and the suites read.

    Raises:
        SuiteError: bad suites; ScenarioError: bad scenarios; SwarmsearchError: unknown planners.
    """
    from ..config.scenario import load_scenario
    from .jobs import with_planner

    groups: list[tuple[str, list[str], Suite | None]] = []
    suites: list[Suite] = []
    loose: list[str] = []
    for t in targets:
        if _suite_file(t) is not None:
            s = load_suite(t)
            suites.append(s)
            groups.append((s.name, list(s.scenarios), s))
        else:
            loose.append(t)
    if loose:
        groups.append(("", loose, None))
    jobs: list[Job] = []
    seen: set = set()
    for suite_name, names, suite in groups:
        p_list = planners or (list(suite.planners) if suite and suite.planners else [None])
        r_list = robots or (list(suite.robots) if suite and suite.robots else [None])
        n_seeds = seeds or (suite.seeds if suite and suite.seeds else DEFAULT_SEEDS)
        for name in names:
            scenario = load_scenario(name, **({"sim__dt": suite.dt} if suite and suite.dt else {}))
            for p in p_list:
                if p is not None:
                    with_planner(scenario, p)  # unknown names fail before anything runs
            dur = duration or (suite.duration if suite and suite.duration else None) or scenario.sim.duration
            for r in r_list:
                for p in p_list:
                    for k in range(n_seeds):
                        job = Job(suite_name, scenario, p, r, k, float(dur), keep_visits=(k == 0))
                        if job.key not in seen:
                            seen.add(job.key)
                            jobs.append(job)
    return jobs, suites
