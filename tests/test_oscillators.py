"""Oscillator families: Jacobians, vectorisation, physics, registry and bad input."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.errors import OscillatorError
from swarmsearch.dynamics.integrate import integrate

#: (name, params, typical state scale) of every system checked numerically.
CASES = [
    ("lorenz", {}, 20.0),
    ("arnold", {}, 6.0),
    ("chua", {}, 2.0),
    ("nscroll", {}, 2.0),
    ("nscroll", {"n": 2}, 10.0),
    ("nscroll", {"n": 3}, 20.0),
    ("hamilton", {}, 0.5),
    ("rossler", {}, 10.0),
    ("vanderpol", {"mu": 1.5}, 3.0),
    ("hyperchaos", {}, 2.0),
    ("hyperchaos", {"cells": 3, "graph": "ring", "coupling": "x", "strength": 0.3}, 2.0),
    ("hyperchaos", {"cells": 4, "graph": "complete", "strength": 0.2, "n": 2}, 8.0),
    ("hyperchaos", {"cells": 4, "graph": [(0, 2), (3, 1)], "strength": 0.5}, 2.0),
]
IDS = [f"{n}-{'-'.join(f'{k}={v}' for k, v in p.items())}" for n, p, _ in CASES]


def central_jacobian(system: osc.System, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite differences, (P, dim) -> (P, dim, dim), vectorised over columns."""
    dim = x.shape[-1]
    eye = np.eye(dim) * h
    plus = system.deriv(x[:, None, :] + eye)  # (P, j, i)
    minus = system.deriv(x[:, None, :] - eye)
    return np.swapaxes((plus - minus) / (2 * h), -1, -2)


@pytest.mark.parametrize("name,params,scale", CASES, ids=IDS)
def test_jacobian_matches_central_differences(name, params, scale):
    system = osc.make(name, **params)
    rng = np.random.default_rng(7)
    x = rng.uniform(-scale, scale, size=(200, system.dim))
    jac = system.jacobian(x)
    assert jac.shape == (200, system.dim, system.dim)
    fd = central_jacobian(system, x)
    # piecewise-linear systems: a point whose FD stencil straddles a breakpoint is skipped
    if name in ("chua", "nscroll", "hyperchaos"):
        c = np.asarray(system.c)
        near = np.abs(np.abs(x[..., 0::3][..., None]) - c).min(axis=(-1, -2)) < 1e-5
        jac, fd = jac[~near], fd[~near]
        assert len(jac) > 190
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * scale**2)


@pytest.mark.parametrize("name,params,scale", CASES, ids=IDS)
def test_batched_deriv_and_jacobian_equal_per_element(name, params, scale):
    system = osc.make(name, **params)
    x = np.random.default_rng(1).uniform(-scale, scale, size=(3, 5, system.dim))
    batched, jac = system.deriv(x), system.jacobian(x)
    assert batched.shape == x.shape and jac.shape == x.shape + (system.dim,)
    for e in range(3):
        for n in range(5):
            # equal up to the summation order of a batched matrix product
            np.testing.assert_allclose(batched[e, n], system.deriv(x[e, n]), rtol=1e-14, atol=1e-13)
            np.testing.assert_array_equal(jac[e, n], system.jacobian(x[e, n]))


@pytest.mark.parametrize("name", osc.names())
def test_metadata(name):
    system = osc.make(name)
    assert type(system).name == name and system.citation
    assert system.initial.shape == (system.dim,)
    assert np.all(np.isfinite(system.deriv(system.initial)))
    assert 0 <= system.heading_index < system.dim
    i, j = system.heading_plane
    assert 0 <= i < system.dim and 0 <= j < system.dim and i != j
    assert set(system.params) == set(type(system).param_names())
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(system, type(system).param_names()[0], 1.0)


def test_required_systems_and_defaults():
    assert {"lorenz", "arnold", "chua", "nscroll", "hamilton", "rossler", "vanderpol", "hyperchaos"} <= set(
        osc.names()
    )
    assert osc.names() == sorted(osc.names())
    lorenz = osc.make("lorenz")
    assert lorenz.params == {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0}
    np.testing.assert_array_equal(lorenz.initial, [0.10, 0.265, 0.27])
    assert lorenz.heading_index == 2
    assert osc.make("arnold").params == {"A": 0.5, "B": 0.25, "C": 0.25}
    chua = osc.make("chua")
    assert chua.beta == pytest.approx(100 / 7) and chua.m == pytest.approx((-1 / 7, 2 / 7)) and chua.c == (1.0,)
    assert osc.make("nscroll").beta == 12.787
    assert osc.make("hamilton").heading_plane == (2, 3)
    hyper = osc.make("hyperchaos")
    assert (hyper.cells, hyper.coupling, hyper.strength, hyper.graph, hyper.dim) == (2, "y", 0.01, "path", 6)
    cells = hyper.initial.reshape(2, 3)
    assert not np.allclose(cells[0], cells[1])
    assert osc.make("lorenz", rho=20).params["rho"] == 20.0


def test_scroll_characteristic_is_piecewise_linear_with_the_given_slopes():
    system = osc.make("nscroll", n=2)
    m, c = np.array(system.m), np.array(system.c)
    edges = np.concatenate([[0.0], c, [c[-1] + 3.0]])
    for k in range(len(m)):
        a, b = edges[k] + 1e-3, edges[k + 1] - 1e-3
        slope = (system.h(b) - system.h(a)) / (b - a)
        assert slope == pytest.approx(m[k], abs=1e-12)
        assert system.h(-b) == pytest.approx(-system.h(b))  # odd


@pytest.mark.parametrize("n", [1, 2, 3])
def test_scroll_characteristic_equals_the_sum_formula(n):
    from swarmsearch.dynamics.oscillators.scroll import scroll_h_sum

    system = osc.make("nscroll", n=n)
    x = np.linspace(-30.0, 30.0, 20001)
    np.testing.assert_allclose(system.h(x), scroll_h_sum(x, np.array(system.m), np.array(system.c)), atol=1e-13)


def test_vanderpol_limit_cycle_amplitude():
    system = osc.make("vanderpol")
    traj = integrate(system.deriv, system.initial, 0.01, 10_000)
    amplitude = np.abs(traj[5000:, 0]).max()
    assert amplitude == pytest.approx(2.00, abs=0.02)


@pytest.mark.slow
def test_henon_heiles_energy_is_conserved_by_rk4():
    system = osc.make("hamilton")
    assert system.energy(system.initial) == pytest.approx(0.14, abs=1e-12)
    assert system.energy(system.initial) < 1 / 6
    starts = system.initial + np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.05, 0.0, 0.05], [0.05, 0.0, -0.05, 0.0]])
    traj = integrate(system.deriv, starts, 0.01, 100_000, every=100)
    energy = system.energy(traj)
    assert np.abs(energy - energy[0]).max() < 1e-6
    assert np.abs(traj).max() < 1.0  # bounded below the escape energy


def test_henon_heiles_docstring_explains_the_stand_in():
    doc = osc.HenonHeiles.__doc__
    assert "Poincaré-Bendixson" in doc and "2-D" in doc


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-50, 50), min_size=3, max_size=3), st.floats(0.1, 2.0), st.floats(0.1, 2.0))
def test_abc_flow_is_divergence_free(x, a, b):
    system = osc.make("arnold", A=a, B=b, C=0.3)
    assert np.trace(system.jacobian(np.array(x))) == 0.0


def test_hyperchaos_graphs_and_laplacian():
    path = osc.make("hyperchaos", cells=4)
    np.testing.assert_array_equal(path.edges, [[0, 1], [1, 2], [2, 3]])
    ring = osc.make("hyperchaos", cells=4, graph="ring")
    assert ring.edges.shape == (4, 2)
    complete = osc.make("hyperchaos", cells=4, graph="complete")
    assert complete.edges.shape == (6, 2)
    np.testing.assert_array_equal(complete.laplacian, 4 * np.eye(4) - np.ones((4, 4)))
    star = osc.make("hyperchaos", cells=4, graph=nx.star_graph(3))
    np.testing.assert_array_equal(star.edges, [[0, 1], [0, 2], [0, 3]])
    single = osc.make("hyperchaos", cells=1, graph="ring")
    assert single.edges.shape == (0, 2) and single.dim == 3
    for system in (path, ring, complete, star):
        np.testing.assert_allclose(system.laplacian.sum(axis=1), 0.0)
        np.testing.assert_array_equal(system.laplacian, system.laplacian.T)


def test_uncoupled_hyperchaos_cells_follow_nscroll():
    hyper = osc.make("hyperchaos", cells=3, strength=0.0)
    cell = osc.make("nscroll")
    x = np.random.default_rng(3).normal(size=(10, 9))
    np.testing.assert_allclose(hyper.deriv(x).reshape(10, 3, 3), cell.deriv(x.reshape(10, 3, 3)))


def test_paper_chain_coupling_term():
    """Middle cell of a 3-cell path: D (x_0 - 2 x_1 + x_2) added to y' only."""
    d = 0.7
    hyper = osc.make("hyperchaos", cells=3, strength=d)
    free = osc.make("hyperchaos", cells=3, strength=0.0)
    x = np.random.default_rng(5).normal(size=9)
    diff = (hyper.deriv(x) - free.deriv(x)).reshape(3, 3)
    xs = x.reshape(3, 3)[:, 0]
    np.testing.assert_allclose(diff[:, 1], d * np.array([xs[1] - xs[0], xs[0] - 2 * xs[1] + xs[2], xs[1] - xs[2]]))
    np.testing.assert_array_equal(diff[:, [0, 2]], 0.0)


def test_diffusive_coupling_with_live_weights():
    rng = np.random.default_rng(11)
    cells, envs = 5, 4
    hyper = osc.make("hyperchaos", cells=cells, graph="complete", strength=0.3)
    edges = hyper.edges
    x_cells = rng.normal(size=(envs, cells, 3))
    full = osc.diffusive_coupling(x_cells, edges, 1.0, 0.3)
    np.testing.assert_allclose(full, -0.3 * x_cells[..., 0] @ hyper.laplacian, atol=1e-14)
    weights = rng.integers(0, 2, size=(envs, edges.shape[0])).astype(float)
    live = osc.diffusive_coupling(x_cells, edges, weights, 0.3)
    assert live.shape == (envs, cells)
    for e in range(envs):
        kept = edges[weights[e] == 1]
        ref = np.zeros(cells)
        for i, j in kept:
            ref[i] += 0.3 * (x_cells[e, j, 0] - x_cells[e, i, 0])
            ref[j] += 0.3 * (x_cells[e, i, 0] - x_cells[e, j, 0])
        np.testing.assert_allclose(live[e], ref, atol=1e-14)
    np.testing.assert_allclose(live.sum(axis=-1), 0.0, atol=1e-13)
    np.testing.assert_array_equal(osc.diffusive_coupling(x_cells, edges, 0.0, 0.3), 0.0)
    assert osc.diffusive_coupling(x_cells, np.zeros((0, 2), int), 1.0, 0.3).shape == (envs, cells)


def test_register_user_system():
    @dataclass(frozen=True)
    class Decay(osc.System):
        name: ClassVar[str] = "decay_test"
        citation: ClassVar[str] = "x' = -k x"
        k: float = 2.0

        @property
        def dim(self) -> int:
            return 1

        @property
        def initial(self) -> np.ndarray:
            return np.array([1.0])

        def deriv(self, x):
            return -self.k * np.asarray(x, dtype=float)

        def jacobian(self, x):
            return np.full(np.shape(x) + (1,), -self.k)

    osc.register("decay_test", Decay)
    try:
        assert "decay_test" in osc.names() and osc.get_class("decay_test") is Decay
        system = osc.make("decay_test", k=0.5)
        traj = integrate(system.deriv, system.initial, 0.01, 100)
        assert traj[-1, 0] == pytest.approx(np.exp(-0.5), rel=1e-9)
        with pytest.raises(OscillatorError, match="unknown parameter 'kk'"):
            osc.make("decay_test", kk=1.0)
    finally:
        osc.unregister("decay_test")
    assert "decay_test" not in osc.names()
    with pytest.raises(OscillatorError, match="not a dataclass subclass"):
        osc.register("bad", dict)
    with pytest.raises(OscillatorError, match="built in"):
        osc.register("lorenz", Decay)


def test_unknown_oscillator_suggests_a_name():
    with pytest.raises(OscillatorError, match=r"unknown oscillator 'lornez' \(did you mean 'lorenz'\?\)"):
        osc.make("lornez")
    with pytest.raises(OscillatorError, match="unknown oscillator"):
        osc.get_class("nothing_like_it")


def test_unknown_parameter_names_valid_ones():
    with pytest.raises(OscillatorError, match=r"unknown parameter 'b'.*valid parameters: sigma, rho, beta"):
        osc.make("lorenz", b=2.0)
    with pytest.raises(OscillatorError, match=r"'strenght' \(did you mean 'strength'\?\)"):
        osc.make("hyperchaos", strenght=0.1)


@pytest.mark.parametrize(
    "name,params,message",
    [
        ("lorenz", {"rho": float("nan")}, "'rho' must be finite"),
        ("arnold", {"A": float("inf")}, "'A' must be finite"),
        ("lorenz", {"sigma": "ten"}, "'sigma' must be a number"),
        ("hyperchaos", {"cells": 0}, "'cells' must be >= 1"),
        ("hyperchaos", {"cells": 2.5}, "'cells' must be an integer"),
        ("hyperchaos", {"strength": float("nan")}, "'strength' must be finite"),
        ("hyperchaos", {"coupling": "z"}, "coupling must be 'x' or 'y'"),
        ("hyperchaos", {"graph": "rign"}, "did you mean 'ring'"),
        ("hyperchaos", {"cells": 3, "graph": [(0, 3)]}, "outside 0..2"),
        ("hyperchaos", {"graph": [(1, 1)]}, "self-loop"),
        ("nscroll", {"m": (0.1, 0.2, 0.3)}, "'m' has 3 values, expected 2"),
        ("nscroll", {"c": (float("nan"),)}, r"'c\[0\]' must be finite"),
        ("nscroll", {"n": 5}, "no default breakpoints for n=5"),
    ],
)
def test_bad_parameters(name, params, message):
    with pytest.raises(OscillatorError, match=message):
        osc.make(name, **params)


def test_check_state():
    lorenz = osc.make("lorenz")
    with pytest.raises(OscillatorError, match="initial state of length 2, expected 3"):
        lorenz.check_state([0.1, 0.2])
    with pytest.raises(OscillatorError, match="must be finite"):
        lorenz.check_state([0.1, np.nan, 0.0])
    out = lorenz.check_state([1, 2, 3])
    assert out.dtype == float and out.tolist() == [1.0, 2.0, 3.0]
    assert osc.make("hyperchaos", cells=3).check_state(np.zeros((4, 9))).shape == (4, 9)
