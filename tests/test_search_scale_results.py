"""The committed search-scale results: the code reproduces them, and they say what the docs claim.

``docs/results/search-scale`` (the suite's seeds) and ``docs/results/search-scale-fresh`` (the same
suite under another name, so other seeds, none of them used to choose the preset's settings):
lorenz-swarm finds all eight targets sooner than both billiard and random walk at every team size in
every arena (medians over the seeds, a run that did not find them all counted as the horizon).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.bench.jobs import run_job
from swarmsearch.bench.suite import build_jobs

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
HORIZON = {1: 2000.0, 4: 800.0, 8: 400.0, 16: 250.0, 32: 150.0}
COMPARED = ("t_all_targets", "t90", "coverage", "targets_found", "redundancy_90", "path_length", "bounces")


def _rows(name: str) -> list[dict]:
    with open(RESULTS / name / "results.csv") as fh:
        return list(csv.DictReader(fh))


def _all_targets(row: dict) -> float:
    t = row["t_all_targets"]
    return float(t) if t not in ("", "nan") else HORIZON[int(row["robots"])]


@pytest.mark.parametrize("name", ["search-scale", "search-scale-fresh"])
def test_lorenz_swarm_finds_every_target_before_billiard_and_random_walk(name):
    rows = [r for r in _rows(name) if r["status"] == "ok"]
    arenas = sorted({r["scenario"] for r in rows})
    assert len(arenas) == 3
    for arena in arenas:
        for robots in HORIZON:
            med = {}
            for planner in ("lorenz-swarm", "billiard", "random_walk"):
                times = [_all_targets(r) for r in rows
                         if r["scenario"] == arena and r["planner"] == planner and int(r["robots"]) == robots]
                assert len(times) == 4, (arena, planner, robots)
                med[planner] = float(np.median(times))
            assert med["lorenz-swarm"] < min(med["billiard"], med["random_walk"]), (name, arena, robots, med)


@pytest.mark.parametrize("robots", [16, 32])
def test_the_fresh_rows_are_what_the_code_computes(robots):
    """Seed 0 of lorenz-swarm in the open square, run again, gives its committed row."""
    jobs, _ = build_jobs(["search-scale-fresh"])  # the suite's own horizons per team size
    job = next(j for j in jobs if j.key == ("open-square-targets", "lorenz-swarm", robots, 0))
    row = run_job(job)
    ref = next(r for r in _rows("search-scale-fresh") if r["scenario"] == "open-square-targets"
               and r["planner"] == "lorenz-swarm" and int(r["robots"]) == robots and r["seed"] == "0")
    for col in COMPARED:
        got, want = row[col], ref[col]
        if want in ("", "nan"):
            assert got is None or (isinstance(got, float) and math.isnan(got)), col
        else:
            assert float(got) == pytest.approx(float(want), rel=1e-12, abs=1e-12), col
