"""The paper's hyperchaos robot: one robot driven by a 2-cell y-coupled network (eq. 10, figs. 4, 8, 12)."""

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict

PAPER = {"alpha": 9.0, "beta": 12.787}


def robot(count=1, cells=2, start=None, **extra):
    data = {"name": "h", "arena": {"unbounded": True, "extent": [[-30, -30], [30, 30]]},
            "sim": {"dt": 0.01, "duration": 20.0, "cell_size": 0.5},
            "robots": [{"count": count, "cells": cells, "oscillator": "hyperchaos", "params": PAPER,
                        "state": [0.1, -0.1, 0.1], "heading": {"mode": "state", "index": 2},
                        "start": start or [[float(i), 0.0] for i in range(count)]}],
            "coupling": {"graph": "path", "component": "y", "strength": 0.01}}
    data.update(extra)
    return load_scenario_dict(data)


def test_one_robot_carries_both_cells_and_steers_by_the_first_cells_z():
    sim = ss.Simulator(robot(), seed=0)
    x = sim.states[0]
    assert x.shape == (1, 1, 6)
    np.testing.assert_allclose(x[0, 0], [0.1, -0.1, 0.1, 0.101, -0.099, 0.101])  # cell 1 offset by 1e-3
    sim.step(500)
    x = sim.states[0][0, 0]
    assert np.isclose(sim.headings[0, 0], x[2])  # theta = x3 of cell 0 (no wall, so sigma = 1, phi = 0)
    # the two cells are coupled, not synchronised: they drift apart from their 1e-3 offset
    assert np.abs(x[:3] - x[3:]).max() > 0.05


def test_the_network_inside_the_robot_is_eq_10_integrated():
    """The robot's cells equal the 2-cell network integrated on its own (RK4, same step)."""
    sim = ss.Simulator(robot(), seed=0)
    sim.step(300)
    net = ss.oscillators.make("hyperchaos", cells=2, coupling="y", strength=0.01, graph="path", **PAPER)
    from swarmsearch.dynamics.integrate import integrate

    want = integrate(net.deriv, np.array([0.1, -0.1, 0.1, 0.101, -0.099, 0.101]), 0.01, 300)
    np.testing.assert_allclose(sim.states[0][0, 0], want[-1], rtol=1e-9, atol=1e-12)


def test_robots_with_their_own_networks_are_independent():
    two = ss.Simulator(robot(count=2, start=[[0.0, 0.0], [5.0, 0.0]]), seed=0)
    one = ss.Simulator(robot(count=1, start=[[5.0, 0.0]]), seed=0)
    two.step(1000)
    one.step(1000)
    np.testing.assert_array_equal(two.positions[0, 1], one.positions[0, 0])
    np.testing.assert_allclose(two.positions[0, 0], two.positions[0, 1] - [5.0, 0.0], atol=1e-9)


def test_two_positive_exponents_for_the_robots_network():
    net = ss.oscillators.make("hyperchaos", cells=2, coupling="y", strength=0.01, **PAPER)
    lam = ss.lyapunov_spectrum(net, np.array([0.1, -0.1, 0.1, 0.101, -0.099, 0.101]), dt=0.01, t_transient=50,
                               t_total=300)
    assert lam[0] > 0.15 and lam[1] > 0.15 and abs(lam[2]) < 0.05


@pytest.mark.parametrize("change, field", [
    ({"robots": [{"oscillator": "lorenz", "cells": 2}]}, "robots[0].cells"),
    ({"coupling": {"graph": "comms"}}, "coupling.graph"),
    ({"coupling": {"graph": [[0, 2]]}}, "coupling.graph[0]"),
])
def test_bad_cells_settings_name_the_field(change, field):
    data = robot().to_dict()
    for key, value in change.items():
        if key == "robots":
            data["robots"][0].update(value[0])
        else:
            data[key] = {**data[key], **value}
    with pytest.raises(ss.ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_scenario_dict(data)
