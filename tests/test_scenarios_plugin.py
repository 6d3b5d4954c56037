"""The pytest plugin: ``--swarmsearch-scenarios=DIR`` collects a check per scenario file, and the
``swarmsearch_scenario`` fixture parametrises users' own tests over the same files."""

from __future__ import annotations

import shutil
from importlib import metadata
from pathlib import Path

import pytest

pytest_plugins = ("pytester",)

ROOT = Path(__file__).resolve().parents[1]
KEPT = ("fig10c-lorenz-target", "office")


def _plugin_args() -> list[str]:
    """``-p`` the plugin unless it is already loaded from its entry point."""
    loaded = any(ep.value == "swarmsearch.testing.plugin" for ep in metadata.entry_points(group="pytest11"))
    return [] if loaded else ["-p", "swarmsearch.testing.plugin"]


@pytest.fixture
def scenario_dir(pytester: pytest.Pytester) -> Path:
    d = pytester.path / "worlds"
    d.mkdir()
    for name in KEPT:
        shutil.copy(ROOT / "scenarios" / f"{name}.toml", d)
    (d / "notes.txt").write_text("not a scenario\n")
    return d


def test_one_passing_check_per_scenario_file(pytester: pytest.Pytester, scenario_dir: Path):
    result = pytester.runpytest_subprocess(*_plugin_args(), f"--swarmsearch-scenarios={scenario_dir}",
                                "--swarmsearch-steps=30", "-v", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*fig10c-lorenz-target.toml::check_scenario PASSED*",
                                 "*office.toml::check_scenario PASSED*"])


def test_a_broken_scenario_fails_with_its_problems(pytester: pytest.Pytester, scenario_dir: Path):
    (scenario_dir / "broken.toml").write_text('name = "broken"\n[sim]\ndt = -0.01\n')
    result = pytester.runpytest_subprocess(*_plugin_args(), f"--swarmsearch-scenarios={scenario_dir}",
                                "--swarmsearch-steps=20", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines(["*broken.toml: invalid scenario*", "*sim.dt: must be > 0*"])


def test_fixture_parametrises_user_tests(pytester: pytest.Pytester, scenario_dir: Path):
    pytester.makepyfile(test_mine="""
        import swarmsearch as ss

        def test_robots_move(swarmsearch_scenario):
            sim = ss.Simulator(ss.load_scenario(swarmsearch_scenario), seed=0)
            start = sim.positions.copy()
            sim.step(10)
            assert (sim.positions != start).any()
    """)
    result = pytester.runpytest_subprocess(*_plugin_args(), f"--swarmsearch-scenarios={scenario_dir}",
                                "--swarmsearch-steps=10", "-v", "-p", "no:cacheprovider", "test_mine.py")
    result.stdout.fnmatch_lines(["*test_robots_move?fig10c-lorenz-target? PASSED*",
                                 "*test_robots_move?office? PASSED*"])
    # the two scenario checks are collected as well
    result.assert_outcomes(passed=4)


def test_without_the_option_fixture_tests_skip_and_nothing_is_added(pytester: pytest.Pytester):
    pytester.makepyfile(test_mine="""
        def test_uses(swarmsearch_scenario):
            raise AssertionError("must not run")
    """)
    result = pytester.runpytest_subprocess(*_plugin_args(), "-p", "no:cacheprovider", "-rs")
    result.assert_outcomes(skipped=1)
    result.stdout.fnmatch_lines(["*no --swarmsearch-scenarios=DIR given*"])


def test_a_missing_directory_is_a_usage_error(pytester: pytest.Pytester):
    result = pytester.runpytest_subprocess(*_plugin_args(), "--swarmsearch-scenarios=nowhere", "-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*--swarmsearch-scenarios=nowhere: not a directory*"])
