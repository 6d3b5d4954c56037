"""Packaged scenarios, the loader's conversions, overrides, the registry and the content hash."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from shapely.geometry import Point

from swarmsearch.world.arena import free_space
from swarmsearch.errors import ScenarioError
from swarmsearch.config.scenario import (
    SCENARIO_DIR,
    list_scenarios,
    load_scenario,
    load_scenario_dict,
    scenario_path,
    validate_file,
)
from swarmsearch.schema.spec import RobotGroupSpec, Scenario

PAPER = [
    "fig2-lorenz", "fig3-hamilton", "fig4-hyperchaos",
    "fig6-lorenz-walls", "fig7-hamilton-walls", "fig8-hyperchaos-walls",
    "fig10a-lorenz-target-obstacle", "fig10b-lorenz-hidden", "fig10c-lorenz-target",
    "fig11a-hamilton-target-obstacle", "fig11b-hamilton-hidden", "fig11c-hamilton-target",
    "fig12a-hyperchaos-target-obstacle", "fig12b-hyperchaos-hidden", "fig12c-hyperchaos-target",
]
REALISTIC = ["warehouse", "office", "open-square", "cluttered"]

MINIMAL = {
    "arena": {"boundary": [[0, 0], [4, 0], [4, 3], [0, 3]]},
    "robots": [{"oscillator": "arnold", "start": [[1, 1]]}],
}


def test_every_listed_scenario_is_packaged():
    names = list_scenarios()
    assert names == sorted(names)
    assert set(PAPER + REALISTIC) <= set(names)
    assert {p.stem for p in SCENARIO_DIR.glob("*.toml")} <= set(names)


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
def test_packaged_scenario_loads_and_validates(name):
    path = scenario_path(name)
    assert validate_file(path) == []
    sc = load_scenario(name)
    assert sc.name == name
    assert len(sc.description) > 40
    assert sc.n_robots >= 1
    assert sc.sim.steps > 1000
    assert load_scenario(path) == sc
    # the validated spec describes a world the simulator can start: starts and targets in free space
    free = free_space(sc.arena, tuple((*o.position, o.radius) for o in sc.vdp_obstacles))
    for g in sc.robots:
        if isinstance(g.start, tuple):
            assert len(g.start) == g.count
            assert all(free.contains(Point(p)) for p in g.start)
    for t in sc.targets:
        assert free.contains(Point(t.position))


def test_fig2_matches_the_paper():
    sc = load_scenario("fig2-lorenz")
    (g,) = sc.robots
    assert sc.arena.unbounded and sc.arena.boundary is None
    assert g.oscillator == "lorenz" and g.speed == 1.0
    assert g.state == (0.10, 0.265, 0.27)
    assert g.start == ((0.0, 0.5),)
    assert g.heading.mode == "state" and g.heading.index == 2
    assert dict(g.params) == {"sigma": 10.0, "rho": 28.0, "beta": pytest.approx(8.0 / 3.0)}
    (x0, y0), (x1, y1) = sc.arena.extent
    assert x0 < 0.0 < x1 and y0 < 0.5 < y1


def test_fig3_heading_is_the_velocity_angle_at_energy_below_escape():
    sc = load_scenario("fig3-hamilton")
    (g,) = sc.robots
    assert g.oscillator == "hamilton" and g.start == ((0.1, 0.1),)
    assert g.heading.mode == "phase" and g.heading.indices == (2, 3)
    x, y, px, py = g.state
    energy = 0.5 * (px * px + py * py) + 0.5 * (x * x + y * y) + x * x * y - y**3 / 3.0
    assert energy == pytest.approx(0.14, abs=1e-6)
    assert energy < 1.0 / 6.0


def test_fig4_one_robot_two_coupled_cells():
    sc = load_scenario("fig4-hyperchaos")
    (g,) = sc.robots
    assert g.count == 1 and g.cells == 2 and g.oscillator == "hyperchaos"
    assert dict(g.params) == {"alpha": 9.0, "beta": 12.787}
    assert g.state == (0.1, -0.1, 0.1)
    assert g.start == ((0.0, 0.0),)
    assert (sc.coupling.graph, sc.coupling.component, sc.coupling.strength) == ("path", "y", 0.01)


@pytest.mark.parametrize("fig, family", [("6", "lorenz"), ("7", "hamilton"), ("8", "hyperchaos")])
def test_wall_figures_keep_the_free_plane_robots(fig, family):
    free_plane = {"lorenz": "fig2-lorenz", "hamilton": "fig3-hamilton", "hyperchaos": "fig4-hyperchaos"}
    walls = load_scenario(f"fig{fig}-{family}-walls")
    plane = load_scenario(free_plane[family])
    if family == "hamilton":  # fig. 7 bridges the literal fig. 3 robot by its time scale
        assert walls.robots[0].heading.time_scale == 0.3 and plane.robots[0].heading.time_scale == 1.0
        plane = load_scenario(free_plane[family], robots__0__heading__time_scale=0.3)
    assert walls.robots == plane.robots
    assert not walls.arena.unbounded and len(walls.arena.obstacles) == 2


@pytest.mark.parametrize("family, n", [("lorenz", 10), ("hamilton", 11), ("hyperchaos", 12)])
def test_target_figures(family, n):
    a = load_scenario(f"fig{n}a-{family}-target-obstacle")
    b = load_scenario(f"fig{n}b-{family}-hidden")
    c = load_scenario(f"fig{n}c-{family}-target")
    assert len(a.targets) == 1 and len(a.vdp_obstacles) == 1
    assert [t.hidden for t in b.targets] == [False, True]
    assert [o.hidden for o in b.vdp_obstacles] == [True] and len(b.arena.obstacles) == 1
    assert len(c.targets) == 1 and not c.vdp_obstacles and not c.arena.obstacles
    for sc in (a, b, c):
        assert sc.search.radius > max(t.radius for t in sc.targets)


def test_minimal_dict_gets_the_defaults():
    sc = load_scenario_dict(MINIMAL)
    assert isinstance(sc, Scenario)
    assert sc.name == "scenario" and sc.source is None
    assert sc.sim.dt == 0.01 and sc.sim.integrator == "rk4"
    assert sc.robots == (RobotGroupSpec(oscillator="arnold", start=((1.0, 1.0),)),)
    assert sc.arena.boundary == ((0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0))


def test_integers_become_floats_where_floats_are_expected():
    sc = load_scenario_dict({**MINIMAL, "sim": {"duration": 50, "cell_size": 1}})
    assert sc.sim.duration == 50.0 and isinstance(sc.sim.duration, float)
    assert all(isinstance(v, float) for p in sc.arena.boundary for v in p)
    assert isinstance(sc.sim.max_bounces, int)


def test_name_defaults_to_the_file_stem(tmp_path):
    path = tmp_path / "my-room.toml"
    path.write_text('[arena]\nboundary = [[0, 0], [4, 0], [4, 3], [0, 3]]\n'
                    '[[robots]]\noscillator = "arnold"\nstart = [[1, 1]]\n')
    sc = load_scenario(path)
    assert sc.name == "my-room" and sc.source == str(path)
    assert load_scenario(str(path)) == sc


def test_load_never_mutates_its_input():
    data = {**MINIMAL, "sim": {"dt": 0.02}}
    before = repr(data)
    load_scenario_dict(data)
    assert repr(data) == before


# -- overrides -----------------------------------------------------------------------------------


def test_scalar_overrides():
    sc = load_scenario("open-square", sim__duration=50.0, robots__0__count=6, comms__range=3.0)
    assert sc.sim.duration == 50.0 and sc.robots[0].count == 6 and sc.comms.range == 3.0
    base = load_scenario("open-square")
    assert sc.arena == base.arena and sc.robots[0].oscillator == base.robots[0].oscillator


def test_table_override_is_merged():
    sc = load_scenario("fig2-lorenz", sim={"dt": 0.02})
    base = load_scenario("fig2-lorenz")
    assert sc.sim.dt == 0.02
    assert sc.sim.duration == base.sim.duration and sc.sim.cell_size == base.sim.cell_size


def test_nested_table_override_and_removal():
    sc = load_scenario("fig2-lorenz", robots__0__heading={"gain": 2.0}, robots__0__state=None)
    (g,) = sc.robots
    assert g.heading.gain == 2.0 and g.heading.index == 2 and g.state is None


def test_override_creates_missing_tables_and_entries():
    sc = load_scenario("fig10c-lorenz-target", comms__range=2.5,
                       targets__1={"position": [-1.0, -1.0], "hidden": True})
    assert sc.comms.range == 2.5
    assert len(sc.targets) == 2 and sc.targets[1].hidden and sc.targets[1].position == (-1.0, -1.0)


def test_override_values_from_numpy():
    sc = load_scenario("fig2-lorenz", sim__duration=np.float64(20.0), robots__0__start=np.array([[0.2, 0.3]]))
    assert sc.sim.duration == 20.0 and sc.robots[0].start == ((0.2, 0.3),)


def test_override_is_validated():
    with pytest.raises(ScenarioError) as info:
        load_scenario("fig2-lorenz", robots__0__speed=-2.0)
    assert ": robots[0].speed: " in str(info.value)


@pytest.mark.parametrize("key, field", [("sim__dtt", "sim.dtt"), ("simm__dt", "simm"),
                                         ("robots__0__heading__gian", "robots[0].heading.gian")])
def test_unknown_override_key(key, field):
    with pytest.raises(ScenarioError) as info:
        load_scenario("fig2-lorenz", **{key: 0.1})
    message = str(info.value)
    assert f"fig2-lorenz.toml: {field}: unknown key" in message and "did you mean" in message


def test_override_of_missing_array_entry():
    with pytest.raises(ScenarioError) as info:
        load_scenario("fig2-lorenz", robots__3__count=2)
    assert ": robots[3]: " in str(info.value) and "1 entries (0..0)" in str(info.value)


def test_override_through_a_number():
    with pytest.raises(ScenarioError) as info:
        load_scenario("fig2-lorenz", sim__dt__x=1.0)
    assert ": sim.dt.x: " in str(info.value)


# -- registry ------------------------------------------------------------------------------------


def test_unknown_name_suggests_a_close_one():
    with pytest.raises(ScenarioError, match="did you mean 'fig2-lorenz'"):
        load_scenario("fig2-lorentz")
    with pytest.raises(ScenarioError, match="unknown scenario"):
        scenario_path("no-such-world")


def test_scenario_path_env_var(tmp_path, monkeypatch):
    extra = tmp_path / "mine"
    extra.mkdir()
    shutil.copy(scenario_path("open-square"), extra / "my-square.toml")
    monkeypatch.setenv("SWARMSEARCH_SCENARIO_PATH", os.pathsep.join([str(tmp_path / "absent"), str(extra)]))
    assert "my-square" in list_scenarios() and "fig2-lorenz" in list_scenarios()
    assert scenario_path("my-square") == extra / "my-square.toml"
    sc = load_scenario("my-square")
    assert sc.name == "open-square" and sc.robots == load_scenario("open-square").robots


# -- hash ----------------------------------------------------------------------------------------


def test_hash_is_stable_and_ignores_the_source(tmp_path):
    a = load_scenario("cluttered")
    copy = tmp_path / "elsewhere.toml"
    shutil.copy(scenario_path("cluttered"), copy)
    b = load_scenario(copy)
    assert a.source != b.source
    assert a.hash == b.hash == load_scenario("cluttered").hash
    assert len(a.hash) == 16 and int(a.hash, 16) >= 0


def test_hash_changes_with_content():
    base = load_scenario("cluttered").hash
    changed = {
        load_scenario("cluttered", sim__duration=601.0).hash,
        load_scenario("cluttered", robots__1__speed=0.9).hash,
        load_scenario("cluttered", targets__0__position=[18.5, 11.0]).hash,
        load_scenario("cluttered", description="another yard").hash,
    }
    assert base not in changed and len(changed) == 4


def test_all_packaged_hashes_differ():
    hashes = [load_scenario(n).hash for n in list_scenarios()]
    assert len(set(hashes)) == len(hashes)


def test_the_documented_example_is_valid():
    import tomllib
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "scenario-format.md").read_text()
    block = page.split("## A full example", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    sc = load_scenario_dict(tomllib.loads(block), source="docs/scenario-format.md")
    assert sc.name == "yard" and sc.n_robots == 3
    assert [g.oscillator for g in sc.robots] == ["hyperchaos", "levy"]


def test_override_removes_an_array_entry():
    sc = load_scenario("fig10b-lorenz-hidden", targets__0=None)
    assert [t.hidden for t in sc.targets] == [True]


def test_override_into_an_absent_array():
    with pytest.raises(ScenarioError) as info:
        load_scenario("fig2-lorenz", targets__0__radius=1.0)
    assert ": targets[0]: " in str(info.value) and "no entries" in str(info.value)
