"""Every packaged scenario loads, validates, and runs 1000 steps with no robot leaving the free space."""

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import scenario_path, validate_file


@pytest.mark.parametrize("name", ss.list_scenarios())
def test_packaged_scenario_runs_1000_steps(name):
    assert validate_file(scenario_path(name)) == []
    sc = ss.load_scenario(name)
    assert sc.description
    sim = ss.Simulator(sc, n_envs=2, seed=0)
    last = sim.coverage
    for _ in range(10):
        sim.step(100)
        assert np.isfinite(sim.positions).all() and np.isfinite(sim.headings).all()
        assert sim.arena.contains(sim.positions).all()
        for o in sc.vdp_obstacles:
            assert (np.linalg.norm(sim.positions - o.position, axis=-1) >= o.radius).all()
        assert (sim.coverage >= last).all()
        last = sim.coverage
    assert sim.steps_done == 1000


def test_the_paper_figures_are_packaged():
    names = set(ss.list_scenarios())
    for fig in ("fig2", "fig3", "fig4", "fig6", "fig7", "fig8", "fig10a", "fig10b", "fig10c", "fig11a", "fig11b",
                "fig11c", "fig12a", "fig12b", "fig12c"):
        assert any(n.startswith(fig + "-") for n in names), fig
