"""Body variants of a bench suite (``[[bodies]]``): every run once per variant, the rows' ``body``
column, paired seeds, the limited robot's numbers and the report's side-by-side table."""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.bench import build_jobs
from swarmsearch.bench.report import mean_ci
from swarmsearch.bench.suite import SuiteError, load_suite
from swarmsearch.cli import main

SCENARIO = """
name = "room"
[arena]
boundary = [[0, 0], [4, 0], [4, 4], [0, 4]]
[sim]
dt = 0.05
duration = 15.0
cell_size = 0.25
[[robots]]
count = 1
oscillator = "lorenz"
speed = 1.0
sensor_radius = 0.25
[[targets]]
position = [1.0, 3.0]
radius = 0.3
field = "none"
[search]
on_found = "release"
"""

SUITE = """
name = "bodies-tiny"
scenarios = ["room.toml"]
planners = ["billiard", "lorenz-search"]
robots = [3]
seeds = 2
duration = 15.0

[[bodies]]
name = "ideal"

[[bodies]]
name = "dd"
speed = 0.22
radius = 0.1
collisions = "reflect"
drive = { max_turn_rate = 2.84, max_speed = 0.22, wheel_base = 0.16, max_wheel_speed = 0.26 }
"""


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    d = tmp_path_factory.mktemp("bodies")
    (d / "room.toml").write_text(SCENARIO)
    (d / "suite.toml").write_text(SUITE)
    out = d / "out"
    assert main(["bench", str(d / "suite.toml"), "--executor", "serial", "--out", str(out), "--quiet",
                 "--no-plots"]) == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    runs = json.loads((out / "results.json").read_text())["runs"]
    return d, out, rows, runs


def test_every_run_once_per_variant_with_paired_seeds(bench):
    _, _, rows, runs = bench
    assert len(rows) == 2 * 2 * 2  # planners x variants x seeds
    assert {(r["planner"], r["body"]) for r in rows} == {
        ("billiard[ideal]", "ideal"), ("billiard[dd]", "dd"),
        ("lorenz-search[ideal]", "ideal"), ("lorenz-search[dd]", "dd")}
    seeds = {(r["planner"], r["seed"]): r["seed_value"] for r in runs}
    for p in ("billiard", "lorenz-search"):
        for k in (0, 1):  # the variants of a planner run the same seeds; the seeds differ
            assert seeds[(f"{p}[ideal]", k)] == seeds[(f"{p}[dd]", k)]
        assert seeds[(f"{p}[dd]", 0)] != seeds[(f"{p}[dd]", 1)]


def test_the_variant_is_what_runs(bench):
    _, _, _, runs = bench
    for r in runs:
        assert r["status"] == "ok", r["error"]
        if r["body"] == "ideal":  # the scenario's robot: 1 m/s, no limits, no bodies
            assert r["path_length"] == pytest.approx(3 * 15.0, rel=1e-9)
            assert r["contacts"] == 0 and r["turn_limit_time"] == 0.0
            assert r["koopman_t90"] == pytest.approx(16.0 * math.log(10) / (3 * 0.5 * 1.0))
        else:  # at most 0.22 m/s, slower where it turns at the wheels' bound; the reference at 0.22 m/s
            assert 0.5 * 3 * 15.0 * 0.22 < r["path_length"] <= 3 * 15.0 * 0.22 + 1e-9
            assert r["koopman_t90"] == pytest.approx(16.0 * math.log(10) / (3 * 0.5 * 0.22))
    # a billiard robot turns only by mirror mappings, which reflect its own heading with the reference:
    # never at the turn bound; the coverage bias of lorenz-search turns at up to 10 rad/s: it is
    at_bound = {p: sum(r["turn_limit_time"] for r in runs if r["planner"] == f"{p}[dd]")
                for p in ("billiard", "lorenz-search")}
    assert at_bound["billiard"] == 0.0 and at_bound["lorenz-search"] > 0.0


def test_report_side_by_side(bench):
    _, out, rows, runs = bench
    text = (out / "report.md").read_text()
    assert "### room: body variants side by side" in text
    assert "`dd`: radius 0.1 m, speed 0.22 m/s, turn rate <= 2.84 rad/s" in text
    table = text.split("### room: body variants side by side")[1]
    head = next(line for line in table.splitlines() if line.startswith("| planner"))
    assert head.split(" | ")[2:4] == ["coverage ideal", "t90 [s] ideal"]
    assert "coverage dd" in head and "t first [s] dd" in head and "t all [s] dd" in head
    line = next(line for line in table.splitlines() if line.startswith("| billiard | 3 |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    n = (len(cells) - 2) // 2  # metrics per variant
    for b, at in (("ideal", 2), ("dd", 2 + n)):
        cov = [r["coverage"] for r in runs if r["planner"] == f"billiard[{b}]"]
        mean, half, _ = mean_ci(cov)
        assert cells[at] == f"{mean:.3f} ± {half:.3f}"


def test_bad_variants_are_named(tmp_path):
    (tmp_path / "room.toml").write_text(SCENARIO)
    (tmp_path / "dup.toml").write_text(SUITE.replace('name = "dd"', 'name = "ideal"'))
    with pytest.raises(SuiteError, match=r"dup.toml: bodies: .*'ideal' is named twice"):
        load_suite(str(tmp_path / "dup.toml"))
    (tmp_path / "typo.toml").write_text(SUITE.replace("radius = 0.1", "radis = 0.1"))
    with pytest.raises(SuiteError, match=r"typo.toml: bodies\[1\].radis: unknown key 'radis' \(did you mean 'radius'\?\)"):
        load_suite(str(tmp_path / "typo.toml"))
    # a variant the scenario refuses fails before anything runs, naming the variant
    (tmp_path / "fast.toml").write_text(SUITE.replace("speed = 0.22\n", "speed = 3.0\n", 1)
                                        .replace("max_speed = 0.22", "max_speed = 3.0"))
    from swarmsearch.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"body dd"):
        build_jobs([str(tmp_path / "fast.toml")])
    assert main(["bench", str(tmp_path / "dup.toml"), "--quiet"]) == 2
