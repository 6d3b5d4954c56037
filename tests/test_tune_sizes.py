"""`swarmsearch tune --robots 2,4`: candidates scored by the mean ratio to Koopman's T90 over team sizes,
and presets that name the team sizes they were tuned for."""

import math
import statistics

import pytest

from swarmsearch.bench.jobs import Job, run_job, with_robots
from swarmsearch.cli import main
from swarmsearch.config.presets import apply_preset, list_presets, load_preset, preset_toml
from swarmsearch.config.scenario import load_scenario
from swarmsearch.errors import ScenarioError, SwarmsearchError
from swarmsearch.schema.preset import Preset
from swarmsearch.tune import team_sizes, tune

SMALL = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]]  # 36 m^2: Koopman's T90 83 s for 2 robots, 41 s for 4


def small():
    return load_scenario("open-square", sim__dt=0.05, arena__boundary=SMALL)


def test_tune_over_team_sizes_scores_the_mean_ratio_to_koopman():
    sc = small()
    r = tune(sc, "lorenz", budget=3, seeds=2, robots=[4, 2], duration=120.0, seed=1, executor="serial")
    assert r.team_sizes == (2, 4) and r.best is not None and r.best.team_sizes == (2, 4)
    ran = [row for row in r.rows if row["chaotic"] and not row["invalid"]]
    assert len(ran) >= 2
    for row in ran:
        assert row["score"] == pytest.approx(sum(row["ratios"]) / 2)
    assert [row["score"] for row in ran] == sorted(row["score"] for row in ran)
    # the winner's per-size medians, recomputed from its own bench runs
    best = ran[0]
    plain = Preset(name="candidate", planner=r.best.planner)
    for n, ratio in zip((2, 4), best["ratios"]):
        rows = [run_job(Job("tune", apply_preset(with_robots(sc, n), plain), None, None, s, 120.0)) for s in range(2)]
        koop = rows[0]["koopman_t90"]
        assert koop == pytest.approx(36.0 * math.log(10.0) / (n * 0.5))
        vals = [row["t90"] / koop if row["t90"] is not None else 2.0 * max(120.0, koop) / koop for row in rows]
        assert ratio == pytest.approx(statistics.median(vals))
    assert "over team sizes 2, 4" in r.best.description and "mean ratio to Koopman's T90" in r.best.description


def test_team_sizes_field_round_trips_and_is_validated(tmp_path):
    p = load_preset("lorenz-search")
    assert p.team_sizes == (4,) and p.team_range == "4 robots"
    wide = Preset(name="w", planner=p.planner, description="d", team_sizes=(4, 8, 16, 32))
    assert wide.team_range == "4-32 robots (4, 8, 16, 32)"
    path = tmp_path / "w.toml"
    path.write_text(preset_toml(wide))
    assert "team_sizes = [4, 8, 16, 32]" in path.read_text() and load_preset(path) == wide
    for bad in ("[8, 4]", "[0, 4]", '"four"', "[4, 4]"):
        path.write_text(f"team_sizes = {bad}\n[planner]\noscillator = \"lorenz\"\n")
        with pytest.raises(ScenarioError, match=r"w\.toml: team_sizes"):
            load_preset(path)
    tuned = ("arnold-search", "chua-search", "hamilton-search", "lorenz-plain", "lorenz-search", "lorenz-search-team")
    assert all(load_preset(n).team_sizes == (4,) for n in tuned)  # the presets tuned on 4 robots say so
    assert load_preset("lorenz-search-sizes").team_sizes == (4, 8, 16, 32)
    assert set(tuned) < set(list_presets())
    with pytest.raises(SwarmsearchError, match="--robots"):
        team_sizes([])
    assert team_sizes(None) == () and team_sizes(4) == () and team_sizes([8, 4, 8]) == (4, 8)


def test_cli_lists_the_tuned_sizes_and_parses_size_lists(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "lorenz-search " in out and "[tuned for 4 robots]" in out
    assert main(["tune", "open-square", "--planner", "lorenz", "--robots", "4,x"]) == 2
    assert "not an integer" in capsys.readouterr().err


def test_a_preset_to_retune_is_the_first_candidate():
    import numpy as np

    from swarmsearch.tune import candidates, preset_candidate

    p = load_preset("lorenz-search")
    first = preset_candidate(p)
    assert (first.time_scale, first.gain, first.mode, first.coverage_bias, first.bias_lookahead) == \
        (0.0491, 1.126, "phase", 10.0, 0.5)
    with_first = candidates(6, np.random.default_rng(3), first=first)
    plain = candidates(5, np.random.default_rng(3))
    assert with_first[0] == first and with_first[1:] == plain  # the same draws after it
    with pytest.raises(SwarmsearchError, match="--from lorenz-search drives lorenz"):
        tune(small(), "chua", start=p, budget=2, seeds=1, executor="serial")
