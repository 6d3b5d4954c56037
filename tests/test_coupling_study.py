"""The coupling study's key claims on a small case (benchmarks/coupling_study.py, docs/coupling.md): on the
paper's chain of 4 hyperchaos robots, strong y-diffusive coupling synchronises the cells, the repulsive law
at the same strength keeps them as far apart as uncoupled cells, and synchronised cells still do not
sweep in parallel (the mirror mapping gives each robot its own heading map)."""

import pytest

import swarmsearch as ss
from swarmsearch.bench.coupling import coupled_team, measure_coupling


@pytest.fixture(scope="module")
def runs():
    base = ss.load_scenario("open-square", sim__dt=0.05)
    out = {}
    for label, law, d in (("uncoupled", "diffusive", 0.0), ("sync", "diffusive", 0.9), ("repel", "repulsive", 0.9)):
        out[label] = measure_coupling(coupled_team(base, 4, law=law, component="y", strength=d),
                                      n_envs=4, seed=0, duration=200.0, transient=100.0)
    return out


def test_strong_y_coupling_synchronises_and_repulsion_keeps_cells_apart(runs):
    free = runs["uncoupled"]["sync_error"]
    assert free > 2.0  # independent cells on the double scroll (|x| < 2.5)
    assert runs["sync"]["sync_error"] < free / 100.0
    assert runs["repel"]["sync_error"] > 0.9 * free
    assert all(r["escaped"] == 0.0 for r in runs.values())


def test_synchronised_cells_do_not_align_the_headings(runs):
    assert runs["sync"]["heading_alignment"] < 0.5
    assert abs(runs["sync"]["heading_alignment"] - runs["uncoupled"]["heading_alignment"]) < 0.25
