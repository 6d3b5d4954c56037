"""Every class of bad scenario input is rejected with one line naming the file and the field."""

from __future__ import annotations

import pytest

from swarmsearch.errors import ScenarioError
from swarmsearch.config.scenario import load_scenario, validate_file

BASE = """\
name = "t"

[arena]
boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
{arena}
[sim]
dt = 0.01
duration = 10.0
{sim}
[[robots]]
oscillator = "lorenz"
start = [[1.0, 1.0]]
{robot}
{extra}
"""


def write(tmp_path, arena="", sim="", robot="", extra="", replace=(), name="bad.toml"):
    text = BASE.format(arena=arena, sim=sim, robot=robot, extra=extra)
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def expect(path, field, fragment):
    """Load must fail; the one-line message starts with '<file>: <field>: ' and has fragment."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {field}: "), message
    assert fragment in message, message
    assert info.value.problems[0].startswith(f"{path}: {field}: ")
    assert validate_file(path) == info.value.problems
    return info.value


def test_base_is_valid(tmp_path):
    assert validate_file(write(tmp_path)) == []


# -- keys and types ------------------------------------------------------------------------------


def test_unknown_top_level_key(tmp_path):
    expect(write(tmp_path, replace=[('name = "t"', 'nmae = "t"')]), "nmae", "did you mean 'name'")


def test_unknown_table_key(tmp_path):
    expect(write(tmp_path, sim="dtt = 0.1"), "sim.dtt", "did you mean 'dt'")


def test_unknown_nested_key(tmp_path):
    expect(write(tmp_path, robot="heading = { gian = 2.0 }"), "robots[0].heading.gian",
           "did you mean 'gain'")


def test_unknown_key_in_target(tmp_path):
    expect(write(tmp_path, extra="[[targets]]\nposition = [5.0, 5.0]\nradious = 0.5\n"),
           "targets[0].radious", "did you mean 'radius'")


def test_wrong_type_string_for_number(tmp_path):
    expect(write(tmp_path, replace=[("dt = 0.01", 'dt = "fast"')]), "sim.dt", "expected a number")


def test_bool_is_not_a_number(tmp_path):
    expect(write(tmp_path, replace=[("duration = 10.0", "duration = true")]), "sim.duration",
           "expected a number, got boolean")


def test_float_is_not_an_integer(tmp_path):
    expect(write(tmp_path, robot="count = 1.5"), "robots[0].count", "expected an integer")


def test_wrong_type_table(tmp_path):
    path = write(tmp_path, replace=[('name = "t"', 'name = "t"\nsearch = "wide"')])
    expect(path, "search", "expected a table")


def test_non_finite_number(tmp_path):
    expect(write(tmp_path, replace=[("duration = 10.0", "duration = inf")]), "sim.duration", "finite")


def test_nan_in_position(tmp_path):
    expect(write(tmp_path, extra="[[targets]]\nposition = [nan, 5.0]\n"), "targets[0].position[0]",
           "finite")


# -- time stepping -------------------------------------------------------------------------------


@pytest.mark.parametrize("dt", ["0.0", "-0.01"])
def test_dt_not_positive(tmp_path, dt):
    expect(write(tmp_path, replace=[("dt = 0.01", f"dt = {dt}")]), "sim.dt", "must be > 0")


def test_dt_unstable_for_lorenz_rk4(tmp_path):
    # RK4 on Lorenz from the paper start blows up for dt of order 0.1-0.2
    expect(write(tmp_path, replace=[("dt = 0.01", "dt = 0.5")]), "sim.dt", "too large for robots[0]")


def test_dt_limit_depends_on_integrator(tmp_path):
    # 0.05 s is fine for RK4 on Lorenz but beyond explicit Euler's stability limit
    ok = write(tmp_path, replace=[("dt = 0.01", "dt = 0.05")], name="rk4.toml")
    assert validate_file(ok) == []
    bad = write(tmp_path, replace=[("dt = 0.01", "dt = 0.05")], sim='integrator = "euler"',
                name="euler.toml")
    expect(bad, "sim.dt", "lorenz with euler")


def test_dt_limit_scales_with_time_scale(tmp_path):
    path = write(tmp_path, replace=[("dt = 0.01", "dt = 0.05")], robot="heading = { time_scale = 4.0 }")
    expect(path, "sim.dt", "time_scale 4")


def test_baseline_planner_has_no_dt_limit(tmp_path):
    path = write(tmp_path, replace=[("dt = 0.01", "dt = 0.5"), ('"lorenz"', '"levy"')])
    assert validate_file(path) == []


def test_unknown_integrator(tmp_path):
    expect(write(tmp_path, sim='integrator = "rk5"'), "sim.integrator", "rk4")


def test_duration_not_positive(tmp_path):
    expect(write(tmp_path, replace=[("duration = 10.0", "duration = 0.0")]), "sim.duration", "> 0")


def test_max_bounces_below_one(tmp_path):
    expect(write(tmp_path, sim="max_bounces = 0"), "sim.max_bounces", ">= 1")


def test_cell_size_larger_than_arena(tmp_path):
    expect(write(tmp_path, sim="cell_size = 12.0"), "sim.cell_size", "larger than the arena")


# -- arena geometry ------------------------------------------------------------------------------


def test_polygon_with_two_points(tmp_path):
    expect(write(tmp_path, arena="obstacles = [[[1.0, 1.0], [2.0, 2.0]]]"), "arena.obstacles[0]",
           "at least 3 points")


def test_self_intersecting_obstacle(tmp_path):
    arena = ("obstacles = [[[6.0, 6.0], [7.0, 6.0], [7.0, 7.0]], "
             "[[2.0, 2.0], [4.0, 4.0], [4.0, 2.0], [2.0, 4.0]]]")
    expect(write(tmp_path, arena=arena), "arena.obstacles[1]", "self-intersecting polygon")


def test_self_intersecting_boundary(tmp_path):
    path = write(tmp_path, replace=[("[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]",
                                     "[[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]]")])
    expect(path, "arena.boundary", "self-intersecting")


def test_obstacle_outside_arena(tmp_path):
    arena = "obstacles = [[[8.0, 8.0], [12.0, 8.0], [12.0, 9.0], [8.0, 9.0]]]"
    expect(write(tmp_path, arena=arena), "arena.obstacles[0]", "not inside arena.boundary")


def test_obstacles_leave_no_free_space(tmp_path):
    arena = "obstacles = [[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]]"
    expect(write(tmp_path, arena=arena), "arena", "no free space")


def test_unbounded_requires_extent(tmp_path):
    path = write(tmp_path, replace=[("boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]",
                                     "unbounded = true")])
    expect(path, "arena.extent", "required when unbounded")


def test_unbounded_forbids_boundary(tmp_path):
    path = write(tmp_path, arena="unbounded = true\nextent = [[0.0, 0.0], [5.0, 5.0]]")
    expect(path, "arena.boundary", "not allowed when unbounded")


def test_bad_circle_radius(tmp_path):
    expect(write(tmp_path, arena="circles = [[5.0, 5.0, 0.0]]"), "arena.circles[0]", "radius")


# -- robots --------------------------------------------------------------------------------------


def test_robot_starts_inside_obstacle(tmp_path):
    arena = "obstacles = [[[0.5, 0.5], [2.0, 0.5], [2.0, 2.0], [0.5, 2.0]]]"
    expect(write(tmp_path, arena=arena), "robots[0].start[0]", "inside arena.obstacles[0]")


def test_robot_starts_outside_arena(tmp_path):
    path = write(tmp_path, replace=[("start = [[1.0, 1.0]]", "start = [[11.0, 1.0]]")])
    expect(path, "robots[0].start[0]", "outside the arena")


def test_robot_starts_inside_vdp_obstacle(tmp_path):
    path = write(tmp_path, extra="[[vdp_obstacles]]\nposition = [1.5, 1.0]\nradius = 1.0\n")
    expect(path, "robots[0].start[0]", "inside vdp_obstacles[0]")


def test_start_list_length_differs_from_count(tmp_path):
    expect(write(tmp_path, robot="count = 2"), "robots[0].start", "count = 2")


def test_start_bad_string(tmp_path):
    path = write(tmp_path, replace=[("start = [[1.0, 1.0]]", 'start = "randm"')])
    expect(path, "robots[0].start", "random")


def test_unknown_oscillator(tmp_path):
    path = write(tmp_path, replace=[('"lorenz"', '"lorenzz"')])
    expect(path, "robots[0].oscillator", "did you mean 'lorenz'")


def test_unknown_oscillator_parameter(tmp_path):
    expect(write(tmp_path, robot="params = { rh = 28.0 }"), "robots[0].params", "rh")


def test_non_number_oscillator_parameter(tmp_path):
    expect(write(tmp_path, robot='params = { rho = "high" }'), "robots[0].params.rho", "expected a number")


def test_cell_parameters_come_from_the_scenario(tmp_path):
    path = write(tmp_path, replace=[('"lorenz"', '"hyperchaos"')], robot="params = { cells = 3 }")
    expect(path, "robots[0].params", "set by count")


def test_state_of_wrong_length(tmp_path):
    expect(write(tmp_path, robot="state = [0.1, 0.2]"), "robots[0].state", "expected 3")


def test_hyperchaos_state_is_one_cell(tmp_path):
    path = write(tmp_path, replace=[('"lorenz"', '"hyperchaos"'), ("start = [[1.0, 1.0]]",
                                                                   "start = [[1.0, 1.0], [2.0, 2.0]]")],
                 robot="count = 2\nstate = [0.1, -0.1, 0.1, 0.1, -0.1, 0.1]")
    expect(path, "robots[0].state", "expected 3 (one hyperchaos cell)")


def test_baseline_planner_takes_no_oscillator_state(tmp_path):
    path = write(tmp_path, replace=[('"lorenz"', '"random_walk"')], robot="state = [1.0, 2.0]")
    expect(path, "robots[0].state", "baseline planner")


def test_negative_speed(tmp_path):
    expect(write(tmp_path, robot="speed = -1.0"), "robots[0].speed", ">= 0")


def test_count_below_one(tmp_path):
    path = write(tmp_path, replace=[("start = [[1.0, 1.0]]", 'start = "random"')], robot="count = 0")
    expect(path, "robots[0].count", ">= 1")


def test_zero_sensor_radius(tmp_path):
    expect(write(tmp_path, robot="sensor_radius = 0.0"), "robots[0].sensor_radius", "> 0")


def test_negative_state_jitter(tmp_path):
    expect(write(tmp_path, robot="state_jitter = -0.1"), "robots[0].state_jitter", ">= 0")


def test_heading_index_beyond_dim(tmp_path):
    expect(write(tmp_path, robot="heading = { index = 3 }"), "robots[0].heading.index",
           "has 3 components")


def test_heading_index_beyond_cell_dim(tmp_path):
    # the hyperchaos system of 2 cells has dimension 6, but a robot's heading reads its own cell
    path = write(tmp_path, replace=[('"lorenz"', '"hyperchaos"'), ("start = [[1.0, 1.0]]",
                                                                   "start = [[1.0, 1.0], [2.0, 2.0]]")],
                 robot="count = 2\nheading = { index = 4 }")
    expect(path, "robots[0].heading.index", "one hyperchaos cell has 3 components")


def test_heading_indices_beyond_dim(tmp_path):
    path = write(tmp_path, robot='heading = { mode = "phase", indices = [0, 5] }')
    expect(path, "robots[0].heading.indices[1]", "does not exist")


def test_heading_unknown_mode(tmp_path):
    expect(write(tmp_path, robot='heading = { mode = "phse" }'), "robots[0].heading.mode",
           "did you mean 'phase'")


def test_no_robot_groups(tmp_path):
    text = BASE.format(arena="", sim="", robot="", extra="")
    text = "robots = []\n" + text[: text.index("[[robots]]")]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    expect(path, "robots", "at least one")


# -- targets, obstacles, search, comms, coupling -------------------------------------------------


def test_target_inside_obstacle(tmp_path):
    arena = "obstacles = [[[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]]"
    path = write(tmp_path, arena=arena, extra="[[targets]]\nposition = [5.0, 5.0]\n")
    expect(path, "targets[0].position", "inside arena.obstacles[0]")


def test_target_outside_arena(tmp_path):
    expect(write(tmp_path, extra="[[targets]]\nposition = [15.0, 5.0]\n"), "targets[0].position",
           "outside the arena")


def test_target_without_position(tmp_path):
    expect(write(tmp_path, extra="[[targets]]\nradius = 0.5\n"), "targets[0].position", "required")


def test_influence_below_radius(tmp_path):
    path = write(tmp_path, extra="[[targets]]\nposition = [5.0, 5.0]\nradius = 1.0\ninfluence = 0.5\n")
    expect(path, "targets[0].influence", "must be >= radius")


def test_vdp_obstacle_inside_fixed_obstacle(tmp_path):
    arena = "obstacles = [[[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]]"
    path = write(tmp_path, arena=arena, extra="[[vdp_obstacles]]\nposition = [5.0, 5.0]\n")
    expect(path, "vdp_obstacles[0].position", "inside arena.obstacles[0]")


def test_unknown_field_kind(tmp_path):
    path = write(tmp_path, extra='[[targets]]\nposition = [5.0, 5.0]\nfield = "magnetic"\n')
    expect(path, "targets[0].field", "'vdp'")


def test_negative_dwell(tmp_path):
    expect(write(tmp_path, extra="[search]\ndwell = -1.0\n"), "search.dwell", ">= 0")


def test_unknown_on_found(tmp_path):
    expect(write(tmp_path, extra='[search]\non_found = "dwel"\n'), "search.on_found",
           "did you mean 'dwell'")


def test_drop_probability_one(tmp_path):
    expect(write(tmp_path, extra="[comms]\ndrop = 1.0\n"), "comms.drop", "< 1")


def test_negative_latency(tmp_path):
    expect(write(tmp_path, extra="[comms]\nlatency = -1\n"), "comms.latency", ">= 0")


def test_coupling_edge_outside_group(tmp_path):
    path = write(tmp_path, replace=[('"lorenz"', '"hyperchaos"'), ("start = [[1.0, 1.0]]",
                                                                   "start = [[1.0, 1.0], [2.0, 2.0]]")],
                 robot="count = 2", extra="[coupling]\ngraph = [[0, 1], [1, 2]]\n")
    expect(path, "coupling.graph[1]", "outside the 2-robot hyperchaos group")


def test_negative_coupling_strength(tmp_path):
    expect(write(tmp_path, extra="[coupling]\nstrength = -0.01\n"), "coupling.strength", ">= 0")


def test_unknown_coupling_component(tmp_path):
    expect(write(tmp_path, extra='[coupling]\ncomponent = "z"\n'), "coupling.component", "'y'")


# -- the file itself -----------------------------------------------------------------------------


def test_toml_syntax_error_names_the_line(tmp_path):
    path = write(tmp_path, replace=[("duration = 10.0", "duration 10.0")])
    line = BASE.splitlines().index("duration = 10.0") + 1
    err = expect(path, "syntax", f"(at line {line}, column")
    assert len(err.problems) == 1


def test_binary_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    expect(path, "file", "not a text file")


def test_not_utf8(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes('name = "caf\u00e9"\n'.encode("latin-1"))
    expect(path, "file", "not UTF-8")


def test_missing_file(tmp_path):
    expect(tmp_path / "nothing.toml", "file", "no such file")


def test_directory(tmp_path):
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    expect(folder, "file", "is a directory")


# -- many problems at once -----------------------------------------------------------------------


def test_every_problem_is_collected(tmp_path):
    path = write(tmp_path, sim="cell_sise = 0.5", robot="speed = -1.0\nsensor_radius = 0.0",
                 extra="[search]\ndwell = -2.0\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    problems = info.value.problems
    fields = [p.split(": ")[1] for p in problems]
    assert fields == ["sim.cell_sise", "robots[0].speed", "robots[0].sensor_radius", "search.dwell"]
    assert all(p.startswith(f"{path}: ") for p in problems)
    message = str(info.value)
    assert "\n" not in message and message.startswith(problems[0]) and "3 more problems" in message


def test_rules_of_valid_tables_are_reported_with_type_errors(tmp_path):
    path = write(tmp_path, replace=[("dt = 0.01", 'dt = "fast"'), ("start = [[1.0, 1.0]]", "start = [[1.0, 1.0]]\ncount = 2")],
                 extra="[[targets]]\nposition = [5.0, 5.0]\nradius = 1.0\ninfluence = 0.5\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    fields = [p.split(": ")[1] for p in info.value.problems]
    assert fields == ["sim.dt", "robots[0].start", "targets[0].influence"]
