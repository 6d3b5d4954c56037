"""The one schema: round trips, validated derivations, strict fields, generated docs."""

from __future__ import annotations

import pickle
import subprocess
import sys

import pytest

import swarmsearch as ss
from swarmsearch.bench.jobs import Job, with_planner, with_robots
from swarmsearch.bench.suite import SuiteError, list_suites, load_suite
from swarmsearch.config.doc_tables import DOC, rewrite
from swarmsearch.config.presets import PlannerSpec, Preset, apply_preset, list_presets, load_preset
from swarmsearch.config.scenario import derive, load_scenario, load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.schema.spec import HeadingSpec, RobotGroupSpec, Scenario, SimSpec

SCENARIOS = ss.list_scenarios()


# -- round trips ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", SCENARIOS)
def test_to_dict_round_trips_for_every_packaged_scenario(name):
    sc = load_scenario(name)
    assert load_scenario_dict(sc.to_dict()) == sc
    assert load_scenario_dict(sc.to_dict()).hash == sc.hash


@pytest.mark.parametrize("preset", list_presets())
def test_to_dict_round_trips_for_every_preset_applied(preset):
    for name in ("open-square", "office", "fig12a-hyperchaos-target-obstacle"):
        sc = apply_preset(load_scenario(name), load_preset(preset))
        assert load_scenario_dict(sc.to_dict()) == sc


def test_hashes_keep_their_values():
    # content hashes key the committed benchmark results
    assert load_scenario("fig2-lorenz").hash == "c885c4fb91521158"
    assert load_scenario("office").hash == "99de756340b9f32c"
    assert apply_preset(load_scenario("open-square"), load_preset("lorenz-search-team")).hash == "d60567af9ce5712d"
    assert with_robots(with_planner(load_scenario("office"), "levy"), 4).hash == "ed9470b36232952f"


def test_scenarios_pickle_and_compare_by_value():
    sc = load_scenario("office")
    again = pickle.loads(pickle.dumps(sc))
    assert again == sc and again.hash == sc.hash and again.source == sc.source
    assert load_scenario_dict(sc.to_dict()) == sc          # the file is not part of the content
    assert derive(sc, sim__duration=sc.sim.duration + 1.0) != sc


def test_to_dict_leaves_unset_fields_out():
    d = load_scenario("fig2-lorenz").to_dict()
    assert "boundary" in d["arena"] or d["arena"]["unbounded"]
    assert "boundary" not in d["arena"] and "source" not in d
    assert all(v is not None for v in d["robots"][0]["heading"].values())


# -- every derived scenario is validated ---------------------------------------------------------


def test_derive_validates_like_a_file():
    sc = load_scenario("open-square")
    assert derive(sc, sim__duration=50.0).sim.duration == 50.0
    assert derive(sc, comms={"range": 5.0}).comms.range == 5.0
    with pytest.raises(ScenarioError) as info:
        derive(sc, sim__duration=-1.0, robots__0__speed=-2.0, sim__dtt=0.1)
    fields = [p.split(": ")[1] for p in info.value.problems]
    assert fields == ["sim.duration", "sim.dtt", "robots[0].speed"]
    assert "did you mean 'dt'" in info.value.problems[1]


def test_derive_takes_schema_tables():
    sc = load_scenario("open-square")
    group = RobotGroupSpec(count=3, oscillator="levy")
    assert derive(sc, robots=(group,)).robots == (group,)
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.start\[0\]: start point .* outside the arena"):
        derive(sc, robots=(RobotGroupSpec(start=((-50.0, 0.0),)),))


def test_a_preset_that_makes_the_step_unstable_is_rejected():
    fast = Preset(name="fast", planner=PlannerSpec(oscillator="lorenz", heading=HeadingSpec(time_scale=50.0)))
    with pytest.raises(ScenarioError, match=r"sim\.dt: .*time_scale 50"):
        apply_preset(load_scenario("open-square"), fast)


def test_a_preset_bias_angle_follows_the_scenario_rule(tmp_path):
    path = tmp_path / "flat.toml"
    path.write_text('[planner]\noscillator = "lorenz"\nbias_angle = 0.0\n')
    with pytest.raises(ScenarioError, match=r"flat\.toml: planner\.bias_angle: must be > 0"):
        load_preset(path)
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.bias_angle: must be > 0"):
        load_scenario("open-square", robots__0__bias_angle=0.0)


def test_preset_reports_every_problem(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[planner]\noscillator = "lorenz"\ncoverage_bias = -1\nheading = { gian = 1 }\n'
                    '[comms]\nrange = "far"\n')
    with pytest.raises(ScenarioError) as info:
        load_preset(path)
    assert [p.split(": ")[1] for p in info.value.problems] == [
        "planner.heading.gian", "planner.coverage_bias", "comms.range"]


def test_bench_variations_are_validated():
    coarse = derive(with_planner(load_scenario("open-square"), "random_walk"), sim__dt=0.2)
    with pytest.raises(ScenarioError, match=r"sim\.dt: .*lorenz"):
        with_planner(coarse, "lorenz")
    with pytest.raises(ScenarioError, match=r"sim\.duration: must be > 0"):
        Job("", load_scenario("open-square"), None, None, 0, -5.0).variant()
    edges = load_scenario("fig4-hyperchaos", coupling__graph=[[0, 1]], robots__0__cells=1, robots__0__count=2,
                          robots__0__start=[[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ScenarioError, match=r"coupling\.graph\[0\]: .*outside the 1-robot"):
        with_robots(edges, 1)


def test_constructing_a_table_checks_its_fields():
    with pytest.raises(ValueError):
        SimSpec(dt=-1.0)
    with pytest.raises(ValueError):
        RobotGroupSpec(count="3")


# -- strict fields -------------------------------------------------------------------------------


@pytest.mark.parametrize("override, field, text", [
    ({"robots__0__count": "3"}, "robots[0].count", "expected an integer, got string '3'"),
    ({"sim__duration": True}, "sim.duration", "expected a number, got boolean True"),
    ({"robots__0__count": 2.0}, "robots[0].count", "expected an integer, got float 2.0"),
    ({"comms__share_coverage": 1}, "comms.share_coverage", "expected a boolean, got integer 1"),
    ({"robots__0__start": 5}, "robots[0].start", 'expected "random" or a list of [x, y] points'),
    ({"coupling__graph": "star"}, "coupling.graph", "unknown value 'star'"),
    ({"robots__0__heading__indices": [1, 1], "robots__0__heading__mode": "phase"},
     "robots[0].heading.indices", "the two indices must differ"),
])
def test_no_silent_coercion(override, field, text):
    with pytest.raises(ScenarioError) as info:
        load_scenario("open-square", **override)
    assert any(p.split(": ", 2)[1] == field and text in p for p in info.value.problems), info.value.problems


def test_integers_are_stored_as_floats_and_arrays_as_tuples():
    sc = load_scenario("open-square", sim__duration=50, robots__0__count=1, robots__0__start=[[1, 1]])
    assert isinstance(sc.sim.duration, float) and sc.robots[0].start == ((1.0, 1.0),)


# -- suites --------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list_suites())
def test_packaged_suites_load(name):
    s = load_suite(name)
    assert s.name == name and s.scenarios


def test_suite_reports_every_problem(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('scenarios = ["open-square"]\nseed = 3\nrobots = [0]\ndt = "small"\n')
    with pytest.raises(SuiteError) as info:
        load_suite(str(path))
    fields = [p.split(": ")[1] for p in info.value.problems]
    assert fields == ["robots[0]", "dt", "seed"]
    assert "did you mean 'seeds'" in info.value.problems[2]


# -- docs and imports ----------------------------------------------------------------------------


def test_docs_field_tables_are_generated_from_the_schema():
    text = DOC.read_text(encoding="utf-8")
    assert rewrite(text) == text, "run: python -m swarmsearch.config.doc_tables"
    robots = text[text.index("<!-- schema:RobotGroupSpec -->"):text.index("<!-- /schema:RobotGroupSpec -->")]
    for key in ("coverage_bias", "bias_lookahead", "bias_angle"):
        assert f"| `{key}` |" in robots


def test_docs_drift_is_detected():
    text = DOC.read_text(encoding="utf-8")
    drifted = text.replace("| `max_bounces` | integer | `8` |", "| `max_bounces` | integer | `9` |")
    assert drifted != text and rewrite(drifted) == text


def test_import_swarmsearch_does_not_import_pydantic():
    code = "import sys, swarmsearch; assert 'pydantic' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_scenario_is_a_schema_type():
    assert isinstance(load_scenario("office"), Scenario)
