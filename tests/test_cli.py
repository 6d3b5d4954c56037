"""The command line: run writes what it promises; every bad input is one line and exit 2."""

import json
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


def test_the_readme_main_job_shows_a_team_finding_targets(tmp_path, capsys):
    """``swarmsearch run cluttered`` (the README's first command): the four robots cover the yard,
    bounce off its obstacles and find both hidden targets within the scenario's 600 s."""
    assert main(["run", "cluttered", "--out", str(tmp_path / "run"), "--plot", str(tmp_path / "cluttered.png")]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["n_robots"] == 4 and summary["targets"] == 2
    assert summary["found"] == [[True, True]]
    assert max(summary["time_to_find"][0]) < 600.0
    assert summary["bounces"] > 50 and summary["coverage"][0] > 0.9
    assert (tmp_path / "cluttered.png").stat().st_size > 10_000
    out = capsys.readouterr().out
    assert "2/2 targets found" in out
