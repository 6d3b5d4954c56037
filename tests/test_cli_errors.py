"""Every class of bad scenario: `swarmsearch validate` and `run` exit 2 with one line naming file and field."""

import pytest

from swarmsearch.cli import main

BASE = """name = "bad"
[arena]
boundary = [[0, 0], [10, 0], [10, 10], [0, 10]]
obstacles = [[[4, 4], [6, 4], [6, 6], [4, 6]]]
[sim]
dt = 0.01
duration = 10.0
cell_size = 0.5
[[robots]]
count = 2
oscillator = "lorenz"
start = [[1.0, 1.0], [2.0, 2.0]]
"""

CASES = {
    "unknown key": (BASE.replace("dt = 0.01", "dt = 0.01\nstepsize = 3"), "sim.stepsize"),
    "wrong type": (BASE.replace("duration = 10.0", 'duration = "long"'), "sim.duration"),
    "bool for number": (BASE.replace("count = 2", "count = true"), "robots[0].count"),
    "non-finite": (BASE.replace("duration = 10.0", "duration = inf"), "sim.duration"),
    "dt <= 0": (BASE.replace("dt = 0.01", "dt = 0.0"), "sim.dt"),
    "dt unstable": (BASE.replace("dt = 0.01", "dt = 0.5"), "sim.dt"),
    "duration <= 0": (BASE.replace("duration = 10.0", "duration = -1.0"), "sim.duration"),
    "polygon < 3 points": (BASE.replace("[[0, 0], [10, 0], [10, 10], [0, 10]]", "[[0, 0], [10, 0]]"), "arena.boundary"),
    "self-intersecting": (BASE.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[4, 4], [6, 6], [6, 4], [4, 6]]"),
                          "arena.obstacles[0]"),
    "obstacle outside": (BASE.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[14, 4], [16, 4], [16, 6], [14, 6]]"),
                         "arena.obstacles[0]"),
    "no free space": (BASE.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[-1, -1], [11, -1], [11, 11], [-1, 11]]"),
                      "arena.obstacles"),
    "start outside": (BASE.replace("[[1.0, 1.0], [2.0, 2.0]]", "[[1.0, 1.0], [12.0, 2.0]]"), "robots[0].start[1]"),
    "start in obstacle": (BASE.replace("[[1.0, 1.0], [2.0, 2.0]]", "[[1.0, 1.0], [5.0, 5.0]]"), "robots[0].start[1]"),
    "start length": (BASE.replace("[[1.0, 1.0], [2.0, 2.0]]", "[[1.0, 1.0]]"), "robots[0].start"),
    "unknown oscillator": (BASE.replace('"lorenz"', '"lorentz"'), "robots[0].oscillator"),
    "negative speed": (BASE.replace("count = 2", "count = 2\nspeed = -1.0"), "robots[0].speed"),
    "negative count": (BASE.replace("count = 2", "count = -2"), "robots[0].count"),
    "zero sensor": (BASE.replace("count = 2", "count = 2\nsensor_radius = 0.0"), "robots[0].sensor_radius"),
    "cell larger than arena": (BASE.replace("cell_size = 0.5", "cell_size = 50.0"), "sim.cell_size"),
    "target in obstacle": (BASE + "[[targets]]\nposition = [5.0, 5.0]\n", "targets[0].position"),
    "target outside": (BASE + "[[targets]]\nposition = [50.0, 5.0]\n", "targets[0].position"),
    "influence < radius": (BASE + "[[targets]]\nposition = [8.0, 8.0]\nradius = 1.0\ninfluence = 0.5\n",
                           "targets[0].influence"),
    "negative dwell": (BASE + "[search]\ndwell = -3.0\n", "search.dwell"),
    "unknown on_found": (BASE + '[search]\non_found = "linger"\n', "search.on_found"),
    "toml syntax": (BASE.replace("[sim]", "[sim"), "line 5"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario_is_one_line_naming_file_and_field(case, tmp_path, capsys):
    text, field = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "bad.toml" in err[0] and field in err[0], err[0]
    assert "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()          # nothing written for a bad scenario
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines and all("bad.toml" in line for line in lines)
    assert any(field in line for line in lines)


def test_the_base_scenario_is_valid(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(BASE)
    assert main(["validate", str(path)]) == 0


@pytest.mark.parametrize("kind", ["missing", "binary", "directory"])
def test_unreadable_files(kind, tmp_path, capsys):
    path = tmp_path / "x.toml"
    if kind == "binary":
        path.write_bytes(b"\x00\xff\xfe\x00" * 20)
    elif kind == "directory":
        path.mkdir()
    assert main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "x.toml" in err[0]
