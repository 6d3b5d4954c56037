"""`swarmsearch tune` end to end on a small budget: deterministic, chaos constraint enforced, a preset
that loads and drives the bench."""

import math

import numpy as np
import pytest

from swarmsearch.cli import main
from swarmsearch.config.presets import apply_preset, load_preset
from swarmsearch.config.scenario import load_scenario
from swarmsearch.tune import MIN_LYAPUNOV_TIMES, candidates, chaos_rate, tune


def small():
    return load_scenario("open-square", sim__dt=0.05, robots__0__count=2)


def test_candidates_are_deterministic_and_start_with_the_defaults():
    a = candidates(12, np.random.default_rng(3))
    b = candidates(12, np.random.default_rng(3))
    c = candidates(12, np.random.default_rng(4))
    assert a == b and a != c
    assert len(set(a)) == 12
    assert (a[0].time_scale, a[0].gain, a[0].mode, a[0].coverage_bias) == (1.0, 1.0, "state", 0.0)


def test_tune_is_deterministic_and_enforces_chaos():
    kw = dict(budget=6, seeds=2, duration=40.0, seed=1, executor="serial")
    r1 = tune(small(), "lorenz", **kw)
    r2 = tune(small(), "lorenz", **kw)
    assert r1.rows == r2.rows
    assert r1.best == r2.best and r1.best is not None
    lam = chaos_rate("lorenz", {})
    assert lam == pytest.approx(0.906, abs=0.05)
    for row in r1.rows:
        chaotic = lam * row["time_scale"] * 40.0 >= MIN_LYAPUNOV_TIMES
        assert row["chaotic"] == chaotic
        if not chaotic:
            assert row["reached"] == 0 and math.isinf(row["score"])  # never run
    assert any(not row["chaotic"] for row in r1.rows)
    assert lam * r1.best.heading.time_scale * 40.0 >= MIN_LYAPUNOV_TIMES
    # best first among the chaotic rows
    scores = [row["score"] for row in r1.rows if row["chaotic"]]
    assert scores == sorted(scores)


def test_a_regular_system_yields_nothing():
    # Arnold with A = B = C = 1 from Nakamura's start lies on a regular orbit
    r = tune(small(), "arnold", budget=3, seeds=1, duration=20.0, params={"A": 1.0, "B": 1.0, "C": 1.0},
             executor="serial")
    assert r.best is None and not any(row["chaotic"] for row in r.rows)


def test_tune_cli_writes_a_preset_that_the_bench_can_use(tmp_path, capsys):
    out = tmp_path / "p.toml"
    code = main(["tune", "open-square", "--planner", "lorenz", "--budget", "3", "--seeds", "1", "--duration", "30",
                 "--dt", "0.05", "--robots", "2", "--executor", "serial", "--out", str(out), "--name", "lz"])
    assert code == 0
    preset = load_preset(out)
    assert preset.name == "lz" and preset.oscillator == "lorenz"
    assert "Made by: swarmsearch tune" in preset.description
    sc = apply_preset(small(), preset)
    assert all(g.oscillator == "lorenz" and g.heading == preset.heading for g in sc.robots)
    bench = tmp_path / "bench"
    assert main(["bench", "open-square", "--planners", str(out), "--seeds", "1", "--duration", "5",
                 "--executor", "serial", "--out", str(bench), "--no-plots", "--quiet"]) == 0
    assert (bench / "results.csv").read_text().count("\n") == 2


def test_bad_tune_input(capsys):
    assert main(["tune", "open-square", "--planner", "lorentz", "--executor", "serial"]) == 2
    assert "did you mean 'lorenz'" in capsys.readouterr().err
    assert main(["tune", "open-square", "--planner", "lorenz", "--objective", "targets"]) == 2
    assert main(["tune", "open-square", "--planner", "lorenz", "--budget", "0"]) == 2


def test_a_setting_whose_runs_fail_is_never_chosen():
    # at dt = 0.3 the fast settings blow up (a failed run); slow time scales survive
    from dataclasses import replace

    sc = load_scenario("open-square", sim__dt=0.05, robots__0__count=2)
    sc = replace(sc, sim=replace(sc.sim, dt=0.3))
    r = tune(sc, "lorenz", budget=5, seeds=1, duration=200.0, executor="serial")
    failed = [row for row in r.rows if row["failed"]]
    assert failed and all(math.isinf(row["score"]) for row in failed)
    assert r.best is not None
    chosen = next(row for row in r.rows if row["time_scale"] == r.best.heading.time_scale
                  and row["mode"] == r.best.heading.mode and row["gain"] == r.best.heading.gain)
    assert chosen["failed"] == 0 and chosen["chaotic"]
