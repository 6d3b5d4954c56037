"""The compiled oscillator fields, Runge-Kutta step and coupled networks against plain references."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oracles import oscillator_reference as ref
from swarmsearch.dynamics import oscillators as osc
from numba import njit

from swarmsearch.dynamics.fields import KINDS, deriv_rows, field, scroll_h1
from swarmsearch.dynamics.kinds import LORENZ, NSCROLL, VANDERPOL
from swarmsearch.dynamics.integrate import TABLEAUX, integrate, step
from swarmsearch.dynamics.network import coupling_rows, network_field, network_rk_step
from swarmsearch.dynamics.oscillators.base import pack
from swarmsearch.dynamics.oscillators.scroll import scroll_row
from swarmsearch.dynamics.rk import is_classical_rk4, rk_rows, rk_step, rk_step4
from swarmsearch.errors import IntegrationError, OscillatorError

#: (name, params, typical state scale) of every family with a per-robot compiled field.
FAMILIES = [
    ("lorenz", {}, 20.0),
    ("lorenz", {"sigma": 16.0, "rho": 45.92, "beta": 4.0}, 30.0),
    ("arnold", {}, 6.0),
    ("arnold", {"A": 1.0, "B": 0.5, "C": 0.5}, 6.0),
    ("rossler", {}, 10.0),
    ("chua", {}, 2.0),
    ("nscroll", {}, 2.0),
    ("nscroll", {"n": 2}, 10.0),
    ("nscroll", {"n": 3, "alpha": 8.0}, 20.0),
    ("nscroll", {"n": 1, "m": (-0.5, 0.3), "c": (0.7,)}, 3.0),
    ("hamilton", {}, 0.5),
    ("hamilton", {"lam": 0.7}, 0.5),
    ("vanderpol", {}, 3.0),
    ("vanderpol", {"mu": 2.5}, 3.0),
]
FIDS = [f"{n}-{'-'.join(f'{k}={v}' for k, v in p.items())}" for n, p, _ in FAMILIES]

NETWORKS = [
    {},
    {"cells": 3, "graph": "ring", "coupling": "x", "strength": 0.3},
    {"cells": 4, "graph": "complete", "strength": 0.2, "n": 2},
    {"cells": 5, "graph": [(0, 2), (3, 1), (4, 0)], "strength": 0.5},
    {"cells": 3, "strength": 0.0},
]
NIDS = [",".join(f"{k}={v}" for k, v in p.items()) or "paper" for p in NETWORKS]


def close(actual, expected, scale, rtol=1e-12):
    """Equal to rounding: ``rtol`` relative to each entry and to the state scale."""
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale**3)


@pytest.mark.parametrize("name,params,scale", FAMILIES, ids=FIDS)
def test_deriv_equals_the_plain_formula(name, params, scale):
    system = osc.make(name, **params)
    x = np.random.default_rng(2).uniform(-scale, scale, size=(7, 11, system.dim))
    expected = ref.reference_field(system)(x)
    close(system.deriv(x), expected, scale)
    close(system.deriv(x[3, 4]), expected[3, 4], scale)  # a single state
    close(system.deriv(x[:, ::2]), expected[:, ::2], scale)  # not contiguous
    close(system.deriv(x.tolist()), expected, scale)  # a nested list
    assert system.deriv(np.zeros((0, system.dim))).shape == (0, system.dim)
    np.testing.assert_array_equal(system(x), system.deriv(x))


@pytest.mark.parametrize("name,params,scale", FAMILIES, ids=FIDS)
def test_field_dispatch_and_rows_are_the_deriv(name, params, scale):
    system = osc.make(name, **params)
    kind, p = pack(system)
    assert kind == KINDS[name]
    x = np.random.default_rng(4).uniform(-scale, scale, size=(20, system.dim))
    expected = system.deriv(x)
    out = np.empty_like(x)
    deriv_rows(kind, p, x, out)
    np.testing.assert_array_equal(out, expected)
    for r in range(5):
        y = np.zeros(4)
        y[: system.dim] = x[r]
        got = np.array(field(kind, p, *y))
        np.testing.assert_array_equal(got[: system.dim], expected[r])
        np.testing.assert_array_equal(got[system.dim:], 0.0)


@njit
def _literal_fields(p_lorenz, p_scroll, p_vdp, y):
    """The field called with constant family codes inside compiled code (chosen at compile time)."""
    a = field(LORENZ, p_lorenz, y[0], y[1], y[2], 0.0)
    b = field(NSCROLL, p_scroll, y[0], y[1], y[2], 0.0)
    c = field(VANDERPOL, p_vdp, y[0], y[1], 0.0, 0.0)
    d = field(7, p_vdp, y[0], y[1], 0.0, 0.0)
    return a, b, c, d


def test_a_constant_family_code_selects_the_family_in_compiled_code():
    y = np.array([0.3, -1.7, 2.2])
    systems = [osc.make("lorenz"), osc.make("nscroll", n=2), osc.make("vanderpol", mu=1.3)]
    rows = [pack(s)[1] for s in systems]
    got = _literal_fields(*rows, y)
    for s, g in zip(systems, got[:3]):
        np.testing.assert_array_equal(np.array(g)[: s.dim], s.deriv(y[: s.dim]))
    assert np.all(np.isnan(got[3]))
    np.testing.assert_array_equal(field(KINDS["lorenz"], rows[0], *y, 0.0), got[0])


def test_wrong_state_length_is_an_error():
    for name in ("lorenz", "vanderpol", "hamilton", "hyperchaos"):
        system = osc.make(name)
        with pytest.raises(OscillatorError, match=rf"{name}: states of shape \(5, {system.dim + 1}\)"):
            system.deriv(np.zeros((5, system.dim + 1)))
        with pytest.raises(OscillatorError, match=name):
            system.deriv(1.0)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_scroll_h_equals_the_sum_formula_at_breakpoints_and_between(n):
    system = osc.make("nscroll", n=n)
    c = np.asarray(system.c)
    x = np.concatenate([np.linspace(-1.5 * c[-1], 1.5 * c[-1], 2001), c, -c, [0.0, -0.0, 1e300, -1e300]])
    expected = ref.scroll_h(x, system.m, system.c)
    np.testing.assert_allclose(system.h(x), expected, rtol=1e-13, atol=1e-13 * c[-1])
    np.testing.assert_allclose(osc.scroll_h(x, np.array(system.m), c), expected, rtol=1e-13, atol=1e-13 * c[-1])
    row = scroll_row(system.alpha, system.beta, system.m, system.c)
    np.testing.assert_array_equal([scroll_h1(row, v) for v in x[::97]], system.h(x[::97]))
    assert system.h(0.0) == 0.0 and np.isnan(system.h(np.nan))


def test_pack_reads_public_parameters_and_returns_a_fresh_row():
    lorenz = osc.make("lorenz", rho=30.0)
    kind, p = pack(lorenz)
    assert kind == KINDS["lorenz"] and p.tolist() == [10.0, 30.0, 8.0 / 3.0]
    p[0] = 99.0
    assert pack(lorenz)[1][0] == 10.0 and lorenz.deriv(lorenz.initial)[0] == pytest.approx(1.65)
    scroll = osc.make("nscroll", n=2)
    kind, p = pack(scroll)
    assert kind == KINDS["nscroll"] == KINDS["chua"]
    assert p[:3].tolist() == [9.0, 12.787, 4.0] and p[3:7].tolist() == list(scroll.m)
    assert p[7:10].tolist() == list(scroll.c)
    assert pack(osc.make("chua"))[0] == KINDS["chua"]


def test_systems_without_a_compiled_field_say_so():
    @dataclass(frozen=True)
    class Decay(osc.System):
        name: ClassVar[str] = "decay_pack_test"
        k: float = 2.0

        @property
        def dim(self) -> int:
            return 1

        @property
        def initial(self) -> np.ndarray:
            return np.array([1.0])

        def deriv(self, x):
            return -self.k * np.asarray(x, dtype=float)

    @dataclass(frozen=True)
    class Twisted(osc.Lorenz):
        name: ClassVar[str] = "twisted_pack_test"

        def deriv(self, x):
            return 2.0 * super().deriv(x)

    with pytest.raises(OscillatorError, match="decay_pack_test: no compiled vector field"):
        pack(Decay())
    with pytest.raises(OscillatorError, match="replaces the deriv of Lorenz"):
        pack(Twisted())
    with pytest.raises(OscillatorError, match="pack_network"):
        pack(osc.make("hyperchaos"))
    # both still integrate through their own deriv, on the numpy loop
    traj = integrate(Decay(k=0.5).deriv, [1.0], 0.01, 100)
    assert traj[-1, 0] == pytest.approx(np.exp(-0.5), rel=1e-9)
    twisted = Twisted()
    np.testing.assert_array_equal(integrate(twisted.deriv, twisted.initial, 0.01, 50),
                                  integrate(lambda x: twisted.deriv(x), twisted.initial, 0.01, 50))
    np.testing.assert_array_equal(twisted.deriv(twisted.initial), 2.0 * osc.Lorenz().deriv(twisted.initial))


@pytest.mark.parametrize("tab", sorted(TABLEAUX))
@pytest.mark.parametrize("name,params,scale", FAMILIES, ids=FIDS)
def test_compiled_rk_step_is_the_numpy_step(name, params, scale, tab):
    system = osc.make(name, **params)
    tableau = TABLEAUX[tab]
    kind, p = pack(system)
    a, b = np.ascontiguousarray(tableau.a), np.ascontiguousarray(tableau.b)
    rk4 = is_classical_rk4(a, b)
    assert rk4 == (tab == "rk4")
    rng = np.random.default_rng(5)
    k = np.empty((len(b), 4))
    for _ in range(10):
        x = rng.uniform(-scale, scale, size=system.dim) * 0.2
        h = float(rng.uniform(1e-3, 2e-2))
        expected = step(system.deriv, x, h, tableau)
        out = np.empty_like(x)
        rk_step(kind, p, h, a, b, rk4, x, out, k)
        np.testing.assert_array_equal(out, expected)  # the same operations in the same order
        if rk4:
            y = np.zeros(4)
            y[: system.dim] = x
            general = np.array(rk_step4(kind, p, h, a, b, False, *y, k))
            np.testing.assert_array_equal(general[: system.dim], expected)
        plain = ref.rk_step(ref.reference_field(system), x, h, tableau.a, tableau.b)
        close(out, plain, scale, rtol=1e-11)


def test_rk_step_in_place():
    lorenz = osc.make("lorenz")
    kind, p = pack(lorenz)
    x = lorenz.initial.copy()
    expected = step(lorenz.deriv, x, 0.01)
    rk_step(kind, p, 0.01, TABLEAUX["rk4"].a, TABLEAUX["rk4"].b, True, x, x, np.empty((4, 4)))
    np.testing.assert_array_equal(x, expected)


@pytest.mark.parametrize("tab", ["euler", "rk3", "rk4", "rk38"])
@pytest.mark.parametrize("name", ["lorenz", "arnold", "chua", "hamilton", "vanderpol"])
def test_integrate_through_the_compiled_loop_equals_the_numpy_loop(name, tab):
    system = osc.make(name)
    x0 = system.initial + np.linspace(0.0, 0.01, 6)[:, None]
    compiled = integrate(system.deriv, x0, 0.01, 503, tab, every=10)
    numpy_loop = integrate(lambda x: system.deriv(x), x0, 0.01, 503, tab, every=10)
    np.testing.assert_array_equal(compiled, numpy_loop)
    np.testing.assert_array_equal(integrate(system, x0[0], 0.01, 40, tab), integrate(lambda x: system(x), x0[0], 0.01, 40, tab))
    kind, p = pack(system)
    flat = x0.copy()
    out = np.empty((51,) + x0.shape)
    a, b = TABLEAUX[tab].a, TABLEAUX[tab].b
    rk_rows(kind, p, 0.01, a, b, is_classical_rk4(a, b), flat, 503, 10, out)
    np.testing.assert_array_equal(out, compiled)
    np.testing.assert_array_equal(flat, integrate(system.deriv, x0, 0.01, 503, tab, every=503)[-1])


def test_blow_up_is_reported_at_the_same_time_on_both_loops():
    lorenz = osc.make("lorenz")
    messages = []
    for f in (lorenz.deriv, lambda x: lorenz.deriv(x)):
        with pytest.raises(IntegrationError) as err:
            integrate(f, lorenz.initial, 0.5, 200, every=7, system_name="lorenz")
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "lorenz: state became non-finite at t=" in messages[0]


@pytest.mark.parametrize("name", ["euler", "heun", "rk3", "rk4"])
def test_observed_convergence_order_of_the_numpy_loop(name):
    system = osc.make("vanderpol", mu=1.0)
    f = lambda x: system.deriv(x)  # noqa: E731  (not a system: the numpy loop)
    reference = integrate(system.deriv, [2.0, 0.0], 2e-4, 20_000, "rk4", every=20_000)[-1]
    order = TABLEAUX[name].order
    dts = [0.04, 0.02, 0.01] if order >= 3 else [0.01, 0.005, 0.0025]
    errors = [np.linalg.norm(integrate(f, [2.0, 0.0], dt, int(round(4.0 / dt)), name)[-1] - reference) for dt in dts]
    slopes = np.diff(np.log(errors)) / np.diff(np.log(dts))
    assert slopes == pytest.approx([order, order], abs=0.3)


# ---------------------------------------------------------------------------------- networks
def _cells(system: osc.Hyperchaos, envs: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(envs, system.cells, 3)) * 1.5


@pytest.mark.parametrize("params", NETWORKS, ids=NIDS)
def test_network_deriv_equals_the_laplacian_formula(params):
    system = osc.make("hyperchaos", **params)
    x = _cells(system, 9, 1).reshape(3, 3, -1)
    close(system.deriv(x), ref.reference_field(system)(x), 2.0)
    net = system.pack_network()
    out = np.empty((9, system.cells, 3))
    network_field(net.params, net.strength, net.comp, net.law, net.scale, net.edges, net.weights,
                  x.reshape(9, system.cells, 3), out)
    np.testing.assert_array_equal(out.reshape(x.shape), system.deriv(x))
    assert net.weights.shape == (1, len(system.edges)) and net.comp == (0 if system.coupling == "x" else 1)


@pytest.mark.parametrize("tab", ["euler", "heun", "rk3", "rk4", "rk38"])
@pytest.mark.parametrize("params", NETWORKS, ids=NIDS)
def test_network_step_on_a_fixed_graph_is_the_numpy_step(params, tab):
    system = osc.make("hyperchaos", **params)
    net = system.pack_network()
    x = _cells(system, 4, 2)
    h = 0.01
    tableau = TABLEAUX[tab]
    out = np.empty_like(x)
    for _ in range(20):
        expected = step(system.deriv, x.reshape(4, -1), h, tableau).reshape(x.shape)
        network_rk_step(net.params, net.strength, net.comp, net.law, net.scale, net.edges, net.weights, h, tableau.a,
                        tableau.b, x, out)
        np.testing.assert_array_equal(out, expected)
        plain = ref.rk_step(ref.reference_field(system), x.reshape(4, -1), h, tableau.a, tableau.b)
        close(out.reshape(4, -1), plain, 2.0, rtol=1e-11)
        x = out.copy()


def _live_numpy_step(system, strength, weights, x, h, tableau):
    """The simulator's numpy path of a live-coupled group: the uncoupled network plus the coupling term."""
    comp = 0 if system.coupling == "x" else 1

    def f(z):
        d = system.deriv(z.reshape(z.shape[0], -1)).reshape(z.shape)
        term = np.zeros_like(z)
        term[..., comp] = osc.diffusive_coupling(z, system.edges, weights, strength)
        return d + term

    return step(f, x, h, tableau)


@settings(max_examples=25, deadline=None)
@given(cells=st.integers(2, 6), envs=st.integers(1, 5), coupling=st.sampled_from(["x", "y"]),
       strength=st.floats(0.0, 1.0), seed=st.integers(0, 2**31 - 1), tab=st.sampled_from(["euler", "rk3", "rk4"]))
def test_network_step_on_the_live_graph_is_the_numpy_step(cells, envs, coupling, strength, seed, tab):
    system = osc.make("hyperchaos", cells=cells, coupling=coupling, strength=0.0, graph="complete")
    net = system.pack_network()
    rng = np.random.default_rng(seed)
    weights = rng.integers(0, 2, size=(envs, len(system.edges))).astype(float)
    x = rng.normal(size=(envs, cells, 3))
    tableau = TABLEAUX[tab]
    out = np.empty_like(x)
    network_rk_step(net.params, strength, net.comp, net.law, net.scale, net.edges, weights, 0.02, tableau.a, tableau.b,
                    x, out)
    np.testing.assert_array_equal(out, _live_numpy_step(system, strength, weights, x, 0.02, tableau))
    # env by env, the same as the fixed graph of the live edges
    for e in range(envs):
        live = system.edges[weights[e] == 1]
        fixed = osc.make("hyperchaos", cells=cells, coupling=coupling, strength=strength, graph=[tuple(p) for p in live])
        close(out[e].reshape(-1), step(fixed.deriv, x[e].reshape(-1), 0.02, tableau), 2.0)


def test_coupling_rows_and_diffusive_coupling_equal_the_edge_sum():
    rng = np.random.default_rng(11)
    system = osc.make("hyperchaos", cells=5, graph="complete")
    edges = np.asarray(system.edges, dtype=np.int64)
    x = rng.normal(size=(4, 5, 3))
    weights = rng.integers(0, 2, size=(4, len(edges))).astype(float)
    expected = ref.live_coupling(x, edges, weights, 0.3)
    np.testing.assert_allclose(osc.diffusive_coupling(x, edges, weights, 0.3), expected, atol=1e-14)
    out = np.empty((4, 5))
    coupling_rows(edges, weights, 0, 0.5, x, out)
    np.testing.assert_allclose(out * 0.3, expected, atol=1e-14)
    # broadcasting: one weight row for every env, leading axes, an array strength
    np.testing.assert_allclose(osc.diffusive_coupling(x[None], edges, weights[:1], 0.3)[0],
                               ref.live_coupling(x, edges, np.repeat(weights[:1], 4, 0), 0.3), atol=1e-14)
    np.testing.assert_allclose(osc.diffusive_coupling(x, edges, 1.0, np.array([0.1, 0.2, 0.3, 0.4, 0.5])),
                               ref.live_coupling(x, edges, np.ones_like(weights), 1.0) * [0.1, 0.2, 0.3, 0.4, 0.5],
                               atol=1e-14)


def test_hyperchaos_cell_is_the_uncoupled_nscroll():
    system = osc.make("hyperchaos", cells=3, n=2, alpha=8.5)
    cell = system.cell()
    assert type(cell) is osc.NScroll and (cell.n, cell.alpha, cell.m, cell.c) == (2, 8.5, system.m, system.c)
    np.testing.assert_array_equal(system.pack_network().params, pack(cell)[1])


# ---------------------------------------------------------------------------------- import
def test_import_compiles_nothing_and_fields_compile_on_first_use():
    code = (
        "import sys, swarmsearch as ss\n"
        "from swarmsearch.dynamics import oscillators as osc\n"
        "systems = [osc.make(n) for n in osc.names()]\n"
        "print('numba' in sys.modules)\n"
        "from swarmsearch.dynamics import fields, network, rk\n"
        "funcs = [*fields.ROWS_BY_KIND.values(), fields.field_any, rk.rk_step, rk.rk_general4, network.network_rk_step]\n"
        "print(sum(len(f.signatures) for f in funcs))\n"
        "osc.make('lorenz').deriv([1.0, 2.0, 3.0])\n"
        "print(sum(len(f.signatures) for f in fields.ROWS_BY_KIND.values()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "0", "1"]
