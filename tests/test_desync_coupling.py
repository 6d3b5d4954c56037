"""Desynchronising (repulsive) coupling of hyperchaos cells: ``[coupling] law = "repulsive"``."""

from __future__ import annotations

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.integrate import TABLEAUX, step
from swarmsearch.dynamics.lyapunov import lyapunov_spectrum
from swarmsearch.dynamics.network import network_field, network_rk_step
from swarmsearch.dynamics.oscillators.coupled import MAX_REPULSION, repulsion_bound
from swarmsearch.dynamics.oscillators.scroll import scroll_h


def _reference(x: np.ndarray, system) -> np.ndarray:
    """Edge by edge: every cell's n-double scroll plus D (x_j - x_l) exp(-(x_j - x_l)^2 / (2 l^2))."""
    cells = x.reshape(x.shape[:-1] + (system.cells, 3))
    out = np.empty_like(cells)
    out[..., 0] = system.alpha * (cells[..., 1] - scroll_h(cells[..., 0], system._m, system._c))
    out[..., 1] = cells[..., 0] - cells[..., 1] + cells[..., 2]
    out[..., 2] = -system.beta * cells[..., 1]
    k = 0 if system.coupling == "x" else 1
    for a, b in system.edges:
        d = cells[..., a, 0] - cells[..., b, 0]
        push = system.strength * d * np.exp(-d * d / (2 * system.width ** 2))
        out[..., a, k] += push
        out[..., b, k] -= push
    return out.reshape(x.shape)


@pytest.mark.parametrize("graph,comp", [("path", "y"), ("ring", "x"), ("complete", "y")])
def test_repulsive_field_and_jacobian(graph, comp):
    system = osc.make("hyperchaos", cells=5, coupling=comp, strength=0.7, graph=graph, law="repulsive", width=0.4)
    x = np.random.default_rng(3).normal(size=(7, 15)) * 0.5
    np.testing.assert_allclose(system.deriv(x), _reference(x, system), rtol=1e-13, atol=1e-13)
    net = system.pack_network()
    out = np.empty((7, 5, 3))
    network_field(net.params, net.strength, net.comp, net.law, net.scale, net.edges, net.weights, x.reshape(7, 5, 3),
                  out)
    np.testing.assert_array_equal(out.reshape(x.shape), system.deriv(x))
    jac = system.jacobian(x)
    eps = 1e-6
    fd = np.stack([(system.deriv(x + eps * e) - system.deriv(x - eps * e)) / (2 * eps) for e in np.eye(15)], axis=-1)
    np.testing.assert_allclose(jac, fd, atol=2e-7)
    # near synchrony the law is the diffusive coupling with the sign of D reversed (what the step check sees)
    sync = np.tile([0.3, -0.2, 0.1], 5)
    flipped = osc.make("hyperchaos", cells=5, coupling=comp, strength=-0.7, graph=graph)
    np.testing.assert_allclose(system.jacobian(sync), flipped.jacobian(sync), atol=1e-15)


def test_repulsive_term_is_bounded_and_sums_to_zero():
    system = osc.make("hyperchaos", cells=6, coupling="y", strength=0.9, graph="ring", law="repulsive", width=0.1)
    x = np.random.default_rng(5).normal(size=(2000, 6, 3)) * 0.3
    term = osc.diffusive_coupling(x, system.edges, 1.0, 0.9, "repulsive", 0.1)
    np.testing.assert_allclose(term.sum(axis=-1), 0.0, atol=1e-14)
    bound = repulsion_bound(0.9, 0.1, 2)
    assert np.abs(term).max() <= bound * (1 + 1e-12)
    assert np.abs(term).max() > 0.8 * bound  # the bound is reached where two differences sit at +-width
    assert bound == pytest.approx(0.9 * 0.1 * np.exp(-0.5) * 2)


def test_repulsive_cells_stay_chaotic():
    """λ1 > 0 (and well above the tuner's 0.02) for 4 cells kept apart on the chain at the study's strongest D."""
    system = osc.make("hyperchaos", cells=4, coupling="y", strength=0.9, graph="path", law="repulsive", width=0.1)
    x0 = np.array([0.1, -0.1, 0.1] * 4) + 0.05 * np.sin(np.arange(12))
    lam = lyapunov_spectrum(system, x0, dt=0.01, t_transient=20.0, t_total=100.0, n_exponents=1)[0]
    assert lam > 0.2


def test_the_live_radio_graph_couples_repulsively_like_the_numpy_step():
    system = osc.make("hyperchaos", cells=5, coupling="y", strength=0.0, graph="complete", law="repulsive", width=0.3)
    net = system.pack_network()
    rng = np.random.default_rng(8)
    weights = rng.integers(0, 2, size=(6, len(system.edges))).astype(float)
    x = rng.normal(size=(6, 5, 3)) * 0.3
    tab = TABLEAUX["rk4"]
    out = np.empty_like(x)
    network_rk_step(net.params, 0.4, net.comp, net.law, net.scale, net.edges, weights, 0.02, tab.a, tab.b, x, out)

    def f(z):
        d = system.deriv(z.reshape(6, -1)).reshape(z.shape)
        d[..., 1] += osc.diffusive_coupling(z, system.edges, weights, 0.4, "repulsive", 0.3)
        return d

    np.testing.assert_allclose(out, step(f, x, 0.02, tab), rtol=1e-13, atol=1e-15)
    for e in range(6):  # env by env, the fixed graph of its live edges
        fixed = osc.make("hyperchaos", cells=5, coupling="y", strength=0.4, law="repulsive", width=0.3,
                         graph=[tuple(p) for p in system.edges[weights[e] == 1]])
        np.testing.assert_allclose(out[e].reshape(-1), step(fixed.deriv, x[e].reshape(-1), 0.02, tab), atol=1e-13)


def _team(**coupling):
    return load_scenario_dict({
        "name": "t", "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]]}, "sim": {"dt": 0.05},
        "robots": [{"count": 4, "oscillator": "hyperchaos", "state": [0.1, -0.1, 0.1], "state_jitter": 0.05,
                    "heading": {"mode": "state", "index": 0, "gain": 0.307, "time_scale": 0.1758}}],
        "coupling": coupling, **({"comms": {"range": 4.0}} if coupling.get("graph") == "comms" else {})})


@pytest.mark.parametrize("graph", ["path", "comms"])
def test_simulator_steps_a_repulsive_team(graph):
    sim = ss.Simulator(_team(graph=graph, law="repulsive", strength=0.5, width=0.1), n_envs=3, seed=2)
    sim.step(400)
    x = sim.oscillator_state(0)
    assert np.isfinite(x).all() and np.abs(x[..., 0]).max() < 3.0  # still on the double scroll
    ref = ss.Simulator(_team(graph=graph, strength=0.5), n_envs=3, seed=2)
    ref.step(400)
    assert not np.array_equal(ref.oscillator_state(0), x)  # the law is used


def test_defaults_keep_the_hash_and_bad_values_are_named():
    plain = _team(strength=0.2)
    assert _team(strength=0.2, law="diffusive", width=0.1).hash == plain.hash
    assert _team(strength=0.2, law="repulsive").hash != plain.hash
    with pytest.raises(ss.ScenarioError, match="coupling.law"):
        _team(law="attract")
    with pytest.raises(ss.ScenarioError, match="coupling.width"):
        _team(law="repulsive", width=0.0)
    # the bound on the repulsive term (path: degree 2; the live graph counts as complete, degree 3)
    _team(law="repulsive", strength=0.95, width=0.1)
    with pytest.raises(ss.ScenarioError, match=r"coupling.strength: 1.* bounds the repulsive term by 0.121"):
        _team(law="repulsive", strength=1.0, width=0.1)
    with pytest.raises(ss.ScenarioError, match="coupling.strength"):
        _team(law="repulsive", strength=0.7, width=0.1, graph="comms")
    assert repulsion_bound(0.95, 0.1, 2) <= MAX_REPULSION < repulsion_bound(1.0, 0.1, 2)
