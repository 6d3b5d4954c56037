"""Runge-Kutta tableaux: invariants, order conditions, observed convergence, blow-up."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.errors import IntegrationError, SwarmsearchError
from swarmsearch.dynamics.integrate import RK4, TABLEAUX, Tableau, check_finite, get_tableau, integrate, max_stable_dt, step

REQUIRED = ("euler", "heun", "midpoint", "rk4", "rk38")


@pytest.mark.parametrize("name", sorted(TABLEAUX))
def test_tableau_invariants_and_order_conditions(name):
    tab = TABLEAUX[name]
    a, b, c = tab.a, tab.b, tab.c
    s = tab.stages
    assert a.shape == (s, s) and b.shape == (s,) and c.shape == (s,)
    assert b.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-15)
    assert np.all(np.triu(a) == 0.0)  # explicit
    conditions = {
        1: [(b.sum(), 1.0)],
        2: [(b @ c, 1 / 2)],
        3: [(b @ c**2, 1 / 3), (b @ a @ c, 1 / 6)],
        4: [(b @ c**3, 1 / 4), (b @ (c * (a @ c)), 1 / 8), (b @ a @ c**2, 1 / 12), (b @ a @ a @ c, 1 / 24)],
    }
    for order in range(1, tab.order + 1):
        for got, want in conditions[order]:
            assert got == pytest.approx(want, abs=1e-14)
    if tab.order < 4:  # the next order's conditions fail, so the declared order is the order
        assert any(abs(got - want) > 1e-3 for got, want in conditions[tab.order + 1])


def test_required_tableaux_and_lookup():
    assert set(REQUIRED) <= set(TABLEAUX)
    assert get_tableau("rk4") is RK4 and get_tableau(RK4) is RK4
    assert [TABLEAUX[n].order for n in REQUIRED] == [1, 2, 2, 4, 4]
    with pytest.raises(SwarmsearchError, match=r"unknown integrator 'rk5' \(did you mean 'rk4'\?\)"):
        get_tableau("rk5")


def test_implicit_or_inconsistent_tableau_is_rejected():
    with pytest.raises(SwarmsearchError, match="strictly lower triangular"):
        Tableau("implicit", np.array([[0.5]]), np.array([1.0]), np.array([0.5]), 1)
    with pytest.raises(SwarmsearchError, match="sum"):
        Tableau("bad", np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.5, 0.6]), np.array([0.0, 1.0]), 2)


@pytest.mark.parametrize("name,limit", [("euler", 2.0), ("heun", 2.0), ("midpoint", 2.0), ("rk4", 2.785), ("rk38", 2.785)])
def test_real_axis_stability_limit(name, limit):
    assert TABLEAUX[name].real_stability_limit == pytest.approx(limit, abs=1e-3)


def _vdp_error(tab_name: str, dt: float, ref: np.ndarray, t_end: float) -> float:
    system = osc.make("vanderpol", mu=1.0)
    n = int(round(t_end / dt))
    x = integrate(system.deriv, [2.0, 0.0], dt, n, tab_name, every=n)[-1]
    return float(np.linalg.norm(x - ref))


@pytest.fixture(scope="module")
def vdp_reference():
    system = osc.make("vanderpol", mu=1.0)
    return integrate(system.deriv, [2.0, 0.0], 2e-4, 20_000, "rk4", every=20_000)[-1]  # t = 4


@pytest.mark.parametrize("name", ["euler", "heun", "midpoint", "ralston", "rk3", "rk4", "rk38"])
def test_observed_convergence_order(name, vdp_reference):
    order = TABLEAUX[name].order
    dts = [0.04, 0.02, 0.01] if order >= 3 else [0.01, 0.005, 0.0025]
    errors = [_vdp_error(name, dt, vdp_reference, 4.0) for dt in dts]
    slopes = np.diff(np.log(errors)) / np.diff(np.log(dts))
    assert slopes == pytest.approx([order, order], abs=0.3)


def test_step_is_vectorised_with_per_element_dt():
    lorenz = osc.make("lorenz")
    x = np.random.default_rng(0).normal(size=(4, 6, 3)) * 5
    dt = np.linspace(0.001, 0.01, 24).reshape(4, 6)
    batched = step(lorenz.deriv, x, dt)
    same = step(lorenz.deriv, x, dt[..., None])
    np.testing.assert_array_equal(batched, same)
    for e in range(4):
        for n in range(6):
            np.testing.assert_allclose(batched[e, n], step(lorenz.deriv, x[e, n], dt[e, n]), rtol=1e-15, atol=1e-15)


def test_integrate_shape_and_stride():
    lorenz = osc.make("lorenz")
    x0 = np.stack([lorenz.initial, lorenz.initial + 0.1])
    traj = integrate(lorenz.deriv, x0, 0.01, 100, every=10)
    assert traj.shape == (11, 2, 3)
    np.testing.assert_array_equal(traj[0], x0)
    full = integrate(lorenz.deriv, x0, 0.01, 100)
    np.testing.assert_array_equal(traj, full[::10])
    assert integrate(lorenz.deriv, x0, 0.01, 105, every=10).shape == (11, 2, 3)


def test_blow_up_raises_integration_error():
    lorenz = osc.make("lorenz")
    with pytest.raises(IntegrationError, match=r"lorenz: state became non-finite at t=.*, step size dt=1 too large for rk4\?"):
        integrate(lorenz.deriv, lorenz.initial, 1.0, 200, system_name="lorenz")
    with pytest.raises(IntegrationError):
        check_finite(np.array([1.0, np.inf]), system_name="x", dt=0.1, t=2.0)
    with pytest.raises(IntegrationError):
        check_finite(np.array([np.nan]), system_name="x", dt=0.1, t=2.0)
    check_finite(np.array([1e50]), system_name="x", dt=0.1, t=2.0)


@pytest.mark.parametrize("name,tab", [("lorenz", "rk4"), ("lorenz", "euler"), ("rossler", "rk4"), ("chua", "rk4")])
def test_max_stable_dt_is_near_the_observed_threshold(name, tab):
    system = osc.make(name)
    dt = max_stable_dt(system, tab)
    n = int(np.ceil(20.0 / dt))
    ok = integrate(system.deriv, system.initial, dt, n, tab, system_name=name)
    assert np.abs(ok).max() < 1e3
    # twice the estimate blows up or leaves the attractor: the estimate is not grossly conservative
    try:
        too_big = integrate(system.deriv, system.initial, 2 * dt, n, tab, system_name=name)
        assert np.abs(too_big).max() > 10 * np.abs(ok).max()
    except IntegrationError:
        pass
