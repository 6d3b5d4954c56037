"""The command line: run writes what it promises; every bad input is one line and exit 2."""

import json
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from swarmsearch.cli import main


def test_run_writes_trajectory_and_summary(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["run", "fig6-lorenz-walls", "--duration", "20", "--seed", "3", "--out", str(out),
                 "--plot", str(tmp_path / "fig.png"), "--quiet"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "trajectory.npz")
    T = data["t"].shape[0]
    assert data["positions"].shape == (T, 1, 1, 2)
    assert data["headings"].shape == (T, 1, 1)
    assert data["t"][-1] == pytest.approx(20.0)
    assert summary["steps"] == 2000 and summary["seed"] == 3
    assert summary["scenario"] == "fig6-lorenz-walls" and len(summary["scenario_hash"]) == 16
    # the coverage reported is the grid's
    covered, free = data["covered"], data["free"]
    assert summary["coverage"][0] == pytest.approx(covered[0][free].sum() / free.sum())
    assert summary["covered_cells"][0] == covered[0][free].sum()
    assert (tmp_path / "fig.png").stat().st_size > 10_000
    assert "coverage" in capsys.readouterr().out


def test_run_animates(tmp_path):
    assert main(["run", "fig2-lorenz", "--duration", "5", "--out", str(tmp_path), "--animate",
                 str(tmp_path / "a.gif"), "--quiet"]) == 0
    assert (tmp_path / "a.gif").read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("argv,fragment", [
    (["run", "no-such-scenario"], "no-such-scenario"),
    (["run", "fig2-lorenz", "--duration", "-1"], "--duration"),
    (["run", "fig2-lorenz", "--envs", "0"], "--envs"),
    (["frobnicate"], "frobnicate"),
    (["chaos", "lorenz", "--param", "sigma"], "k=v"),
])
def test_bad_input_is_one_line_and_exit_2(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0]


def test_validate_exit_codes(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[sim]\ndt = -1.0\n')
    assert main(["validate", "scenarios/fig2-lorenz.toml"]) == 0
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all("bad.toml" in line for line in err)
    assert any("sim.dt" in line for line in err)


def test_console_entry_point_never_prints_a_traceback(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[arena\nboundary = 3\n")
    proc = subprocess.run([sys.executable, "-m", "swarmsearch", "run", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "broken.toml" in proc.stderr


def test_list_names_scenarios_oscillators_planners(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for word in ("fig6-lorenz-walls", "lorenz", "hyperchaos", "random_walk"):
        assert word in out


def test_the_readme_main_job_shows_the_mission(tmp_path):
    """``swarmsearch run yard-team --plot ... --animate ...`` (the README's first command), run as a
    user runs it: eight robots, six of them hyperchaos coupled over the live radio graph, find the
    three hidden targets well inside the 300 s, the report says when, by whom and how many robots
    knew, and the numbers it prints are the run's own."""
    from PIL import Image

    root = pathlib.Path(__file__).resolve().parents[1]
    run, png, gif = tmp_path / "run", tmp_path / "yard-team.png", tmp_path / "yard-team.gif"
    proc = subprocess.run([sys.executable, "-m", "swarmsearch", "run", "yard-team", "--out", str(run),
                           "--plot", str(png), "--animate", str(gif)], cwd=root, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    summary = json.loads((run / "summary.json").read_text())
    assert summary["n_robots"] == 8 and summary["targets"] == 3 and summary["duration"] == pytest.approx(300.0)
    assert "team: 6 hyperchaos (robots 0-5, one cell each, coupled on y across robots over the live radio graph, " \
           "D = 0.01), 2 arnold (robots 6, 7); radio range 6 m" in out
    assert "targets found: 3/3" in out
    lines = re.findall(r"target (\d) at \(([-\d.]+), ([-\d.]+)\), hidden: found at t = ([\d.]+) s by robot (\d+) "
                       r"\((\w+)\); (\d+)/8 robots knew, all by t = ([\d.]+) s", out)
    assert [int(k) for k, *_ in lines] == [0, 1, 2], out
    traj = np.load(run / "trajectory.npz")
    step = traj["t"][1] - traj["t"][0]
    for k, x, y, t_found, robot, kind, knew, t_all in lines:
        t_found, t_all, robot = float(t_found), float(t_all), int(robot)
        assert t_found < 200.0  # well inside the 300 s
        assert summary["time_to_find"][0][int(k)] == pytest.approx(t_found, abs=0.05)
        assert kind == ("hyperchaos" if robot < 6 else "arnold")
        assert int(knew) == 8 and t_found <= t_all < 300.0
        # the finder was there: within the target's 0.5 m radius (plus one sample's travel at 1 m/s)
        i = int(np.argmin(np.abs(traj["t"] - t_found)))
        assert np.hypot(*(traj["positions"][i, 0, robot] - [float(x), float(y)])) <= 0.5 + step + 1e-9
    coverage = float(re.search(r"coverage ([\d.]+)% of", out).group(1))
    assert coverage == pytest.approx(100 * summary["coverage"][0], abs=0.05) and coverage > 90.0
    bounces = re.search(r"bounces off walls and obstacles: (\d+) \((.*)\), mean path", out)
    assert int(bounces.group(1)) == summary["bounces"] > 100
    # one count per reflecting object, the outer wall and every obstacle hit, summing to the total
    by_wall = dict(item.rsplit(" ", 1) for item in bounces.group(2).split(", "))
    assert by_wall == {k: str(v) for k, v in summary["envs"][0]["bounces"]["by_wall"].items()}
    assert sum(int(v) for v in by_wall.values()) == summary["bounces"]
    assert int(by_wall["boundary"]) > 50 and sum(int(v) > 0 for k, v in by_wall.items() if k != "boundary") >= 9
    assert png.stat().st_size > 10_000
    with Image.open(gif) as im:
        assert im.n_frames >= 60
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=int)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=int)
    # the run is drawn: the end differs from the start over a good part of the picture (covered ground)
    assert first.shape == last.shape and (np.abs(first - last).sum(axis=-1) > 30).mean() > 0.2
    assert f"wrote {run / 'trajectory.npz'}, {run / 'summary.json'}, {png}, {gif}" in out


def test_the_run_picture_states_how_many_targets_were_found():
    """The title of ``--plot``'s figure counts the targets found in the drawn env, as the report does;
    a scenario without targets says nothing of them."""
    import swarmsearch as ss
    from swarmsearch.environment.render import plot_run

    sim = ss.Simulator(ss.load_scenario("yard-team"), 1, seed=0)
    seen = []
    for _ in range(2):
        title = plot_run(sim, None).axes[0].get_title()
        assert title.startswith(f"yard-team  t = {sim.time:.0f} s  coverage {sim.coverage[0]:.1%}")
        assert title.endswith(f"  targets found {int(sim.found[0].sum())}/3")
        seen.append(int(sim.found[0].sum()))
        sim.step(int(round(70.0 / sim.dt)))
    assert seen[0] == 0 and seen[1] > 0
    plain = ss.Simulator(ss.load_scenario("open-square"), 1, seed=0)
    assert "targets" not in plot_run(plain, None).axes[0].get_title()


def test_the_run_picture_has_a_legend_of_its_colours_and_marks(recwarn):
    """``--plot``'s figure explains what it draws, as the GIF does: the groups' colours (and sizes), the
    covered cells, the targets (dashed while hidden), the search circles and the influence radii; a
    scenario without targets lists none of them; no layout warning."""
    import matplotlib.pyplot as plt

    import swarmsearch as ss
    from swarmsearch.environment.render import plot_run

    def texts(name):
        fig = plot_run(ss.Simulator(ss.load_scenario(name), 1, seed=0), None)
        try:
            (legend,) = fig.legends
            return [t.get_text() for t in legend.get_texts()]
        finally:
            plt.close(fig)

    yard = texts("yard-team")
    assert yard[:2] == ["hyperchaos (6): path, dot at the end", "arnold (2): path, dot at the end"]
    for entry in ("covered cells (the team's)", "target (filled once found)", "dashed: hidden target",
                  "search circle", "dotted: influence radius"):
        assert entry in yard
    plain = texts("open-square")
    assert len([t for t in plain if "dot at the end" in t]) == 1 and "covered cells (the team's)" in plain
    assert not [t for t in plain if "target" in t or "search" in t]
    assert not [w for w in recwarn if "layout" in str(w.message).lower()]


def test_version_prints_the_installed_version():
    import swarmsearch

    proc = subprocess.run([sys.executable, "-m", "swarmsearch", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout == f"swarmsearch {swarmsearch.__version__}\n", proc.stderr


@pytest.mark.parametrize("columns", [60, 100])
def test_list_wraps_each_description_to_the_terminal(capsys, monkeypatch, columns):
    """``list`` fits the terminal: no line wider than it, each description's continuation lines under its
    text, the whole description kept (the longest is a few hundred characters)."""
    import swarmsearch as ss

    monkeypatch.setenv("COLUMNS", str(columns))
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert max(map(len, lines)) <= columns
    start = next(i for i, line in enumerate(lines) if line.split()[:1] == ["patrol-yard"])
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith("   "))
    indent = 37 if columns == 100 else 4  # beside the name; under it when 30 columns do not fit beside
    assert end - start > 3 and all(line.startswith(" " * indent) and line[indent] != " "
                                   for line in lines[start + 1:end])
    text = " ".join(" ".join(lines[start:end]).split()).removeprefix("patrol-yard ")
    assert text == " ".join(ss.load_scenario("patrol-yard").description.split())


def test_a_cold_step_cache_is_told_from_a_warm_one(tmp_path):
    """What ``run`` reads before it builds anything to say, on a fresh cache, that it compiles first:
    an empty ``NUMBA_CACHE_DIR`` is cold, one holding a step body's index is warm, and this suite's
    own cache is warm."""
    import os
    import pathlib
    import subprocess
    import sys

    from swarmsearch.compiled import step_cache_is_cold

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    (tmp_path / "cache").mkdir()
    assert step_cache_is_cold.__module__ == "swarmsearch.compiled"
    code = ("import os, sys; from swarmsearch.compiled import step_cache_is_cold as c; print(c())")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
    place = subprocess.run([sys.executable, "-c", "from swarmsearch.compiled import _step_cache_place as p; print(p())"],
                           env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert place.startswith(str(tmp_path / "cache" / "sim_"))  # numba's folder for sim/ under NUMBA_CACHE_DIR
    pathlib.Path(place).mkdir(parents=True)
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    (pathlib.Path(place) / f"kernels._core_lorenz-1.{tag}.nbi").write_bytes(b"")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert not step_cache_is_cold()  # this suite's own cache holds the step (other tests ran it)


def test_a_cold_first_run_says_what_it_compiles_and_how_long_it_took(tmp_path, capsys, monkeypatch):
    """On a cold cache ``run`` names the oscillators it compiles the step for, then the seconds it took,
    and the run is the one a warm cache gives (the compile steps a copy, not the run)."""
    import swarmsearch.compiled as compiled

    args = ["run", "fig6-lorenz-walls", "--duration", "2", "--seed", "3"]
    assert main(args + ["--out", str(tmp_path / "warm")]) == 0
    monkeypatch.setattr(compiled, "step_cache_is_cold", lambda: True)
    capsys.readouterr()
    assert main(args + ["--out", str(tmp_path / "cold")]) == 0
    err = capsys.readouterr().err
    assert re.search(r"compiling the step for lorenz \(first run only; .*\) \.\.\. \d+ s\n", err), err
    warm, cold = np.load(tmp_path / "warm" / "trajectory.npz"), np.load(tmp_path / "cold" / "trajectory.npz")
    assert all(np.array_equal(warm[k], cold[k]) for k in warm.files if k != "scenario")
