"""Fixtures shared by test modules."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def cluster_sweep(tmp_path_factory):
    """The cluster tests' sweep: ``(scenario, policy file, marks folder, serial table)`` (see ``_cluster``)."""
    from _cluster import rows, sweep_args, write_sweep
    from swarmsearch.cli import main

    folder = tmp_path_factory.mktemp("cluster-sweep")
    scenario, policy, marks = write_sweep(folder)
    assert main(sweep_args(scenario, policy, folder / "serial") + ["--executor", "serial"]) == 0
    return scenario, policy, marks, rows(folder / "serial")
