"""Position reports: ``[[robots]] report_noise``, the true position plus seeded normal noise, drawn anew
every step from a stream of its own (child 4), the other streams untouched."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

#: Each statistical test below fails by chance with this probability (two-sided); the file has 4 of them (below 4e-6 in all).
ALPHA = 1e-6

SIGMA = 0.3


def _team(noise: float = SIGMA, **sim) -> dict:
    return {"name": "reports", "arena": {"boundary": [[0, 0], [6, 0], [6, 6], [0, 6]]},
            "sim": {"dt": 0.05, **sim},
            "robots": [{"count": 3, "oscillator": "lorenz", "state_jitter": 1.0, "report_noise": noise},
                       {"count": 2, "oscillator": "billiard"}],
            "comms": {"range": 3.0}}


def test_reports_spread_as_the_normal_law() -> None:
    sim = ss.Simulator(load_scenario_dict(_team()), n_envs=400, seed=5)
    res, prev = [], None
    for _ in range(25):
        sim.step()
        r = sim.reported_positions - sim.positions
        assert np.array_equal(r[:, 3:], np.zeros_like(r[:, 3:]))  # the group without noise reports the truth
        r = r[:, :3].reshape(-1)
        res.append(r)
    z = np.concatenate(res) / SIGMA  # 60,000 draws, both axes
    n = z.size
    assert stats.ttest_1samp(z, 0.0).pvalue > ALPHA  # no bias
    chi2 = float(np.sum(z * z))  # sum of n squared standard normals: chi-square with n degrees of freedom
    assert 2 * min(stats.chi2.cdf(chi2, n), stats.chi2.sf(chi2, n)) > ALPHA
    assert stats.kstest(z, "norm").pvalue > ALPHA  # normal, not only the right variance
    # drawn anew every step: successive reports of a robot are uncorrelated (Fisher's z of the correlation)
    before, after = np.concatenate(res[:-1]), np.concatenate(res[1:])
    rho = np.corrcoef(before, after)[0, 1]
    assert 2 * stats.norm.sf(abs(np.arctanh(rho)) * np.sqrt(before.size - 3)) > ALPHA


def test_reports_are_seeded_and_leave_the_run_as_it_was() -> None:
    scenario = load_scenario_dict(_team())
    a, b = (ss.Simulator(scenario, n_envs=3, seed=[7, 8, 9]) for _ in range(2))
    one = ss.Simulator(scenario, n_envs=1, seed=8)
    quiet = ss.Simulator(load_scenario_dict(_team(0.0)), n_envs=3, seed=[7, 8, 9])
    assert not np.array_equal(a.reported_positions, a.positions)  # the reports of the start positions
    for _ in range(40):
        for s in (a, b, one, quiet):
            s.step()
        assert np.array_equal(a.reported_positions, b.reported_positions)
        assert np.array_equal(a.reported_positions[1], one.reported_positions[0])  # env 1 = its own seed
        # the noise is drawn from a stream of its own: the run itself is bit for bit the noiseless one
        assert np.array_equal(a.positions, quiet.positions) and np.array_equal(a.headings, quiet.headings)
    assert quiet.reported_positions is quiet.positions  # nothing drawn without noise
    # a reset env draws its reports as a fresh simulator of its seed does
    a.reset_envs([2], [8])
    fresh = ss.Simulator(scenario, n_envs=1, seed=8)
    assert np.array_equal(a.reported_positions[2], fresh.reported_positions[0])
    a.step(3)
    fresh.step(3)
    assert np.array_equal(a.reported_positions[2], fresh.reported_positions[0])


def test_default_is_today() -> None:
    d = _team(0.0)
    quiet = load_scenario_dict(d)
    for g in d["robots"]:
        g.pop("report_noise", None)
    assert load_scenario_dict(d).hash == quiet.hash  # left out of the hash at its default
    with pytest.raises(ss.ScenarioError, match=r"robots\[0\].report_noise"):
        load_scenario_dict(_team(-0.1))
