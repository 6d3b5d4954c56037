"""pytest plugin: scenario tests for a directory of ``*.toml`` worlds.

Options:

- ``--swarmsearch-scenarios=DIR``: collect one test per ``DIR/*.toml`` that runs
  :func:`swarmsearch.testing.check_scenario` on it (node id ``DIR/name.toml::check_scenario``);
- ``--swarmsearch-steps=N``: steps of each check (default 100).

Fixture ``swarmsearch_scenario``: a test that asks for it is parametrised over the same files (a
``pathlib.Path`` each, test id the file stem), so users write their own checks::

    def test_team_finds_something(swarmsearch_scenario):
        sim = ss.Simulator(ss.load_scenario(swarmsearch_scenario), seed=0)
        ...

Without ``--swarmsearch-scenarios`` such a test is skipped. Nothing heavy is imported until a
scenario test runs.
"""

from __future__ import annotations

import pathlib

import pytest

__all__ = ["pytest_addoption", "pytest_configure", "pytest_collect_file", "pytest_generate_tests",
           "swarmsearch_scenario", "ScenarioFile", "ScenarioItem"]

_OPTION = "--swarmsearch-scenarios"
_KEY = pytest.StashKey[list]()


def pytest_addoption(parser: pytest.Parser) -> None:
    """Register ``--swarmsearch-scenarios`` and ``--swarmsearch-steps``."""
    group = parser.getgroup("swarmsearch", "scenario checks of swarmsearch")
    group.addoption(_OPTION, action="store", default=None, metavar="DIR",
                    help="collect a check_scenario test for every *.toml file in DIR")
    group.addoption("--swarmsearch-steps", action="store", type=int, default=100, metavar="N",
                    help="steps of each scenario check (default 100)")


def _scenario_files(config: pytest.Config) -> list[pathlib.Path]:
    if _KEY in config.stash:
        return config.stash[_KEY]
    option = config.getoption(_OPTION)
    files: list[pathlib.Path] = []
    if option:
        root = pathlib.Path(option)
        if not root.is_dir():
            raise pytest.UsageError(f"{_OPTION}={option}: not a directory")
        files = sorted(p.resolve() for p in root.glob("*.toml") if p.is_file())
    config.stash[_KEY] = files
    return files


def pytest_configure(config: pytest.Config) -> None:
    """Add the scenario files to the collection when the option is given."""
    files = _scenario_files(config)
    if files:
        args = list(config.args)
        known = {pathlib.Path(a).resolve() for a in args if "::" not in a}
        config.args[:] = args + [str(p) for p in files if p not in known]


def pytest_collect_file(file_path: pathlib.Path, parent: pytest.Collector):
    """Collect a :class:`ScenarioFile` for each file of ``--swarmsearch-scenarios``."""
    if file_path.suffix == ".toml" and file_path.resolve() in _scenario_files(parent.config):
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


class ScenarioFile(pytest.File):
    """A scenario file; it holds one :class:`ScenarioItem`."""

    def collect(self):
        yield ScenarioItem.from_parent(self, name="check_scenario")


class ScenarioItem(pytest.Item):
    """Runs :func:`swarmsearch.testing.check_scenario` on its file."""

    def runtest(self) -> None:
        from .checks import check_scenario

        check_scenario(self.path, n_steps=self.config.getoption("--swarmsearch-steps"))

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, AssertionError):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, None, f"check_scenario {self.path.name}"


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise tests that ask for ``swarmsearch_scenario`` over the scenario files."""
    if "swarmsearch_scenario" not in metafunc.fixturenames:
        return
    files = _scenario_files(metafunc.config)
    if files:
        metafunc.parametrize("swarmsearch_scenario", files, ids=[p.stem for p in files], indirect=True)
    else:
        marks = pytest.mark.skip(reason=f"no {_OPTION}=DIR given")
        metafunc.parametrize("swarmsearch_scenario", [pytest.param(None, marks=marks)], ids=["no-scenarios"],
                             indirect=True)


@pytest.fixture
def swarmsearch_scenario(request: pytest.FixtureRequest) -> pathlib.Path:
    """The path of one scenario file of ``--swarmsearch-scenarios`` (the test runs once per file)."""
    return request.param
