"""Benchmark suites (TOML) and the job list of a ``swarmsearch bench`` command.

A suite file::

    name = "paper"                      # optional, default: the file stem
    description = "..."                 # optional
    scenarios = ["fig6-lorenz-walls"]   # packaged names, or paths relative to the suite file
    planners = ["lorenz", "levy"]       # optional, default: each scenario's own controllers
    robots = [1, 4]                     # optional, default: each scenario's own team
    seeds = 3                           # optional, default 3
    duration = 120.0                    # optional, default: each scenario's [sim] duration
    durations = [600.0, 200.0]          # optional: one per team size of robots, instead of duration
    dt = 0.05                           # optional, default: each scenario's [sim] dt (validated as there)
    [[bodies]]                          # optional: body variants, every run once per variant
    name = "diff-drive"
    radius = 0.1
    collisions = "reflect"

Unknown keys are errors. Packaged suites are the ``*.toml`` files of :data:`SUITE_DIR`.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from ..errors import ScenarioError, SwarmsearchError, did_you_mean
from ..schema.suite import Suite
from .jobs import Job
from .policy import IMPORT_TIMEOUT, check_policies, is_policy, resolve_policy

__all__ = ["SUITE_DIR", "Suite", "SuiteError", "list_suites", "load_suite", "build_jobs", "DEFAULT_SEEDS"]

#: Directory of the packaged suites.
SUITE_DIR: Path = Path(__file__).resolve().parents[2] / "benchmarks" / "suites"
#: Seeds per configuration when neither the suite nor ``--seeds`` says.
DEFAULT_SEEDS = 3
#: Most jobs one bench command builds (scenarios x planners x team sizes x seeds).
MAX_JOBS = 100_000
#: Most distinct entries of one list of a suite file (scenarios, planners, robots, durations, bodies).
MAX_LIST = 10_000


class SuiteError(SwarmsearchError):
    """A suite file or a bench argument is invalid.

    Attributes:
        problems: every problem found, one line each.
    """

    def __init__(self, message: str, problems: list[str] | None = None):
        super().__init__(message)
        self.problems = list(problems) if problems else [message]


def list_suites() -> list[str]:
    """Names of the packaged suites."""
    return sorted(p.stem for p in SUITE_DIR.glob("*.toml")) if SUITE_DIR.is_dir() else []


def _suite_file(arg: str) -> Path | None:
    """The suite file ``arg`` names, or ``None`` when it names a scenario."""
    found = _suite_data(arg)
    return None if found is None else found[0]


def _suite_data(arg: str) -> tuple[Path, dict] | None:
    """``(file, tables)`` of the suite ``arg`` names (read once), or ``None`` when it names a scenario."""
    if (SUITE_DIR / f"{arg}.toml").is_file() and not (arg.endswith(".toml") or os.sep in arg):
        return SUITE_DIR / f"{arg}.toml", _read(SUITE_DIR / f"{arg}.toml", arg)
    p = Path(arg)
    if p.suffix == ".toml" and p.is_file():
        data = _read(p, arg)
        return (p, data) if "scenarios" in data and "arena" not in data else None
    return None


def _read(path: Path, where: str) -> dict:
    """The tables of a suite file, read as every file is (:func:`swarmsearch.files.read_toml`: a regular
    file within ``SWARMSEARCH_MAX_FILE_BYTES``, nesting and integers bounded)."""
    from ..config.budget import limit
    from ..files import read_toml

    def fail(field: str, message: str) -> SuiteError:
        return SuiteError(f"{where}: {field}: {message}")

    return read_toml(path, where, fail, what="a suite .toml file", max_bytes=limit("file_bytes"))


def _bounded(data: dict, where: str) -> tuple[dict, list[str]]:
    """``data`` with duplicate entries of its lists removed, and the problems found before any
    per-entry validation: a scenario or planner name holding a NUL byte or a control character, a
    list longer than :data:`MAX_LIST`."""
    problems: list[str] = []
    data = dict(data)
    for key in ("scenarios", "planners"):
        items = data.get(key)
        if not isinstance(items, list):
            continue
        for i, item in enumerate(items):
            if isinstance(item, str) and any(ord(c) < 0x20 or ord(c) == 0x7F for c in item):
                what = "a NUL byte" if "\x00" in item else "a control character"
                expected = "a scenario name or path" if key == "scenarios" else "a planner name"
                problems.append(f"{where}: {key}[{i}]: holds {what}; expected {expected}")
                break
        if all(isinstance(x, str) for x in items):
            data[key] = list(dict.fromkeys(items))
    robots, durations = data.get("robots"), data.get("durations")
    plain = lambda xs: isinstance(xs, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    if plain(robots) and durations is None:
        data["robots"] = list(dict.fromkeys(robots))
    elif plain(robots) and plain(durations) and len(robots) == len(durations):
        pairs = list(dict.fromkeys(zip(robots, durations)))
        data["robots"], data["durations"] = [r for r, _ in pairs], [d for _, d in pairs]
    for key in ("scenarios", "planners", "robots", "durations", "bodies"):
        items = data.get(key)
        if isinstance(items, list) and len(items) > MAX_LIST:
            problems.append(f"{where}: {key}: {len(items)} distinct entries, over the limit of {MAX_LIST}")
    return data, problems


def load_suite(name_or_path: str, _found: tuple[Path, dict] | None = None) -> Suite:
    """Read and check a suite file (schema: :class:`swarmsearch.schema.suite.Suite`).

    Raises:
        SuiteError: unreadable file; else one line ``<file>: <field>: <problem>`` per problem
            (unknown keys, wrong types, out of range).
    """
    found = _found or _suite_data(name_or_path)
    if found is None:
        raise SuiteError(f"{name_or_path}: no such suite{did_you_mean(name_or_path, list_suites())}")
    path, data = found
    where = str(name_or_path)
    data, problems = _bounded(data, where)  # bounded and without duplicates before validation
    if problems:
        n = len(problems)
        more = f" (and {n - 1} more problem{'s' if n > 2 else ''})" if n > 1 else ""
        raise SuiteError(problems[0] + more, problems)
    from ..schema.problems import validate

    problems = [f"{where}: source: unknown key 'source' (set by the loader)"] if "source" in data else []
    suite, found = validate(Suite, {"name": path.stem, **{k: v for k, v in data.items() if k != "source"}}, where)
    problems += found
    if suite is not None and suite.durations is not None and len(suite.durations) != len(suite.robots or ()):
        problems.append(f"{where}: durations: {len(suite.durations)} durations for "
                        f"{len(suite.robots or ())} team sizes (give one per entry of robots)")
    if problems:
        n = len(problems)
        more = f" (and {n - 1} more problem{'s' if n > 2 else ''})" if n > 1 else ""
        raise SuiteError(problems[0] + more, problems)
    base = path.parent
    scenarios = tuple(str(base / s) if (s.endswith(".toml") or "/" in s) and not os.path.isabs(s) else s
                      for s in suite.scenarios)
    planners = None if suite.planners is None else tuple(resolve_policy(p, base) for p in suite.planners)
    return dataclasses.replace(suite, scenarios=scenarios, planners=planners, source=str(path))


def build_jobs(targets: list[str], planners: list[str] | None = None, robots: list[int] | None = None,
               seeds: int | None = None, duration: float | None = None, *, allow_code: bool = False,
               import_timeout: float | None = None) -> tuple[list[Job], list[Suite]]:
    """The jobs of a bench command; flags override the suites' settings.

    Args:
        targets: suite names/paths and scenario names/paths.
        planners, robots, seeds, duration: overrides (``None``: the suite's, else the scenario's own).
        allow_code: whether a suite file (other than a packaged one) may name ``policy:`` planners,
            which run code (``bench --allow-code``); policies given in ``planners`` are always allowed.
        import_timeout: seconds each policy may take to load when checked (default
            :data:`~swarmsearch.bench.policy.IMPORT_TIMEOUT`).

    Returns:
        ``(jobs, suites)``: jobs in a stable order without duplicate keys, and the suites read.

    Raises:
        SuiteError: bad suites; ScenarioError: bad scenarios; SwarmsearchError: unknown planners.
    """
    from ..config.scenario import load_scenario
    from .jobs import _check_planner

    groups: list[tuple[str, list[str], Suite | None]] = []
    suites: list[Suite] = []
    loose: list[str] = []
    for t in targets:
        found = _suite_data(t)
        if found is not None:
            s = load_suite(t, found)
            suites.append(s)
            groups.append((s.name, list(s.scenarios), s))
        else:
            loose.append(t)
    if loose:
        groups.append(("", list(dict.fromkeys(loose)), None))
    planners = None if planners is None else list(dict.fromkeys(planners))
    for suite in suites:  # code named by a shared data file runs only when the command line says so
        code = [p for p in (suite.planners or ()) if is_policy(p)]
        packaged = Path(suite.source).resolve().parent == SUITE_DIR
        if code and planners is None and not allow_code and not packaged:
            raise SuiteError(f"{suite.source}: planners: {code[0]!r} runs code (a policy); a suite file runs code "
                             f"only with bench --allow-code (or give the policy with --planners)")
    robots = None if robots is None else list(dict.fromkeys(robots))
    total = 0
    for _, names, suite in groups:  # the job count, before any scenario is loaded
        p_list = planners or (list(suite.planners) if suite and suite.planners else [None])
        r_list = robots or (list(suite.robots) if suite and suite.robots else [None])
        b_list = list(suite.bodies) if suite and suite.bodies else [None]
        n_seeds = seeds or (suite.seeds if suite and suite.seeds else DEFAULT_SEEDS)
        n = len(names) * len(p_list) * len(r_list) * len(b_list) * n_seeds
        total += n
        if n > MAX_JOBS or total > MAX_JOBS:
            where = f"{suite.source}: seeds" if suite else "--seeds"
            bodies = f" x {len(b_list)} body variants" if len(b_list) > 1 else ""
            over = "" if n > MAX_JOBS else f" (with the {total - n} jobs of the targets before it)"
            raise SuiteError(f"{where}: {len(names)} scenarios x {len(p_list)} planners x {len(r_list)} team sizes"
                             f"{bodies} x {n_seeds} seeds{over} is over the limit of {MAX_JOBS} jobs per bench")
    used = list(dict.fromkeys(p for _, _, suite in groups
                              for p in (planners or (list(suite.planners) if suite and suite.planners else []))))
    for p in used:
        if not is_policy(p):
            _check_planner(p)  # unknown names fail before anything runs
    # policies are loaded in a child process: one whose import exits or hangs cannot end or hang this one
    check_policies([p for p in used if is_policy(p)],
                   **({"timeout": min(import_timeout, IMPORT_TIMEOUT)} if import_timeout else {}))
    loaded: list[tuple[str, list, Suite | None]] = []
    for suite_name, names, suite in groups:
        scs = [load_scenario(name, **({"sim__dt": suite.dt} if suite and suite.dt else {})) for name in names]
        loaded.append((suite_name, scs, suite))
    labels = _labels([sc for _, scs, _ in loaded for sc in scs])
    jobs: list[Job] = []
    seen: set = set()
    for suite_name, scs, suite in loaded:
        p_list = planners or (list(suite.planners) if suite and suite.planners else [None])
        r_list = robots or (list(suite.robots) if suite and suite.robots else [None])
        b_list = list(suite.bodies) if suite and suite.bodies else [None]
        n_seeds = seeds or (suite.seeds if suite and suite.seeds else DEFAULT_SEEDS)
        for scenario in scs:
            label = labels[_identity(scenario)]
            dur_all = duration or (suite.duration if suite and suite.duration else None) or scenario.sim.duration
            per_size = not duration and not robots and suite is not None and suite.durations is not None
            for ri, r in enumerate(r_list):
                dur = suite.durations[ri] if per_size else dur_all
                for p in p_list:
                    for b in b_list:
                        _check_variant(Job(suite_name, scenario, p, r, 0, float(dur), body=b))  # so do invalid variants
                        for k in range(n_seeds):
                            job = Job(suite_name, scenario, p, r, k, float(dur), keep_visits=(k == 0), label=label,
                                      body=b)
                            if job.key not in seen:
                                seen.add(job.key)
                                jobs.append(job)
    return jobs, suites


def _identity(sc) -> tuple[str, str | None]:
    """What tells two scenarios of a bench apart: their content hash and their file."""
    return (sc.hash, sc.source)


def _labels(scenarios: list) -> dict[tuple, str | None]:
    """The row label of each scenario identity: ``None`` (its name) when its name is its own, else
    ``name@<first 8 hex digits of its hash>`` (``-2``, ``-3``, ... added for the same content in
    several files)."""
    by_name: dict[str, list[tuple]] = {}
    for sc in scenarios:
        ids = by_name.setdefault(sc.name, [])
        if _identity(sc) not in ids:
            ids.append(_identity(sc))
    out: dict[tuple, str | None] = {}
    for name, ids in by_name.items():
        if len(ids) == 1:
            out[ids[0]] = None
            continue
        count: dict[str, int] = {}
        for h, src in ids:
            count[h] = count.get(h, 0) + 1
            out[(h, src)] = f"{name}@{h[:8]}" + (f"-{count[h]}" if count[h] > 1 else "")
    return out


def _check_variant(job: Job) -> None:
    """Raise the problems of the scenario a job would run, naming its planner and team size."""
    try:
        job.variant()
    except ScenarioError as exc:
        what = ", ".join(x for x in (f"planner {job.planner}" if job.planner else "",
                                     f"{job.robots} robots" if job.robots else "",
                                     f"body {job.body_name}" if job.body is not None else "") if x)
        lines = [f"{line} ({what})" if what else line for line in exc.problems]
        n = len(lines)
        more = f" (and {n - 1} more problem{'s' if n > 2 else ''})" if n > 1 else ""
        raise ScenarioError(lines[0] + more, lines) from None
