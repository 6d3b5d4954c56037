"""The compiled Benettin loop against the numpy loop it replaces for built-in systems.

The numpy loop still runs every system without a compiled form; here it runs a wrapper that hides
a built-in system's compiled form, so both loops integrate the same equations from the same start.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.lyapunov import _compiled_tangent, lyapunov_spectrum
from swarmsearch.errors import IntegrationError


@dataclass(frozen=True)
class Hidden(osc.System):
    """A built-in system seen through its numpy ``deriv`` and ``jacobian`` only (no compiled form)."""

    name: ClassVar[str] = "hidden"
    inner: Any = None

    @property
    def dim(self) -> int:
        return self.inner.dim

    @property
    def initial(self) -> np.ndarray:
        return self.inner.initial

    def deriv(self, x: np.ndarray) -> np.ndarray:
        return self.inner.deriv(x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self.inner.jacobian(x)


CASES = [
    ("lorenz", {}),
    ("arnold", {}),
    ("rossler", {}),
    ("chua", {}),
    ("nscroll", {"n": 2}),
    ("hamilton", {}),
    ("vanderpol", {"mu": 1.5}),
    ("hyperchaos", {"cells": 3, "graph": "ring", "coupling": "x", "strength": 0.3}),
    ("hyperchaos", {"cells": 4, "graph": "path", "law": "repulsive", "width": 0.5, "strength": 0.05}),
]


@pytest.mark.parametrize("name,params", CASES, ids=[f"{n}-{len(p)}" for n, p in CASES])
def test_compiled_loop_equals_the_numpy_loop(name, params):
    system = osc.make(name, **params)
    assert _compiled_tangent(system) is not None and _compiled_tangent(Hidden(inner=system)) is None
    starts = system.initial + 1e-3 * np.random.default_rng(0).standard_normal((2, system.dim))
    for tableau, renorm in (("rk4", 1), ("heun", 3)):
        fast = lyapunov_spectrum(system, starts, t_transient=2, t_total=10, tableau=tableau, renorm_every=renorm)
        slow = lyapunov_spectrum(Hidden(inner=system), starts, t_transient=2, t_total=10, tableau=tableau,
                                 renorm_every=renorm)
        assert fast.shape == slow.shape == (2, system.dim)
        # the same trajectory; the tangent vectors differ by rounding (Gram-Schmidt against Householder QR)
        np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-11)


def test_a_subclass_with_its_own_equations_is_integrated_through_them():
    @dataclass(frozen=True)
    class FastLorenz(osc.Lorenz):
        """Lorenz run twice as fast: every exponent doubles."""

        def deriv(self, x):
            return 2.0 * super().deriv(x)

        def jacobian(self, x):
            return 2.0 * super().jacobian(x)

    lorenz, fast = osc.make("lorenz"), FastLorenz()
    assert _compiled_tangent(fast) is None
    base = lyapunov_spectrum(lorenz, t_transient=5, t_total=20, dt=0.01)
    doubled = lyapunov_spectrum(fast, t_transient=2.5, t_total=10, dt=0.005)
    # RK4 on 2 f with step h is RK4 on f with step 2 h: the same path in half the time, so exactly
    # twice the exponents (to rounding, amplified by the chaos over 2,000 steps)
    np.testing.assert_allclose(doubled, 2.0 * base, rtol=1e-6, atol=1e-6)


def test_a_blow_up_is_reported_at_the_same_time_as_by_the_numpy_loop():
    lorenz = osc.make("lorenz")
    messages = []
    for system in (lorenz, Hidden(inner=lorenz)):
        with pytest.raises(IntegrationError) as info:
            lyapunov_spectrum(system, dt=0.5, t_transient=0, t_total=50)
        messages.append(str(info.value).split(": ", 1)[1])
    assert messages[0] == messages[1] and "t=32" in messages[0]
    with pytest.raises(IntegrationError, match=r"lorenz: state became non-finite at t=10, step size dt=0.5"):
        lyapunov_spectrum(lorenz, dt=0.5, t_transient=10, t_total=50)
    # in a batch, the earliest blow-up over the starts (a start that never blows up comes first here)
    with pytest.raises(IntegrationError, match=r"at t=10, "):
        lyapunov_spectrum(lorenz, np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 20.0]]), dt=0.5, t_transient=10, t_total=50)


def test_the_lorenz_spectrum_converges_with_the_step_at_fourth_order():
    """Same start, same horizon; the error of the finite-time exponents falls as dt^4 (RK4)."""
    lorenz = osc.make("lorenz")
    x0 = np.array([1.0, 1.0, 20.0])
    runs = {dt: lyapunov_spectrum(lorenz, x0, dt=dt, t_transient=0, t_total=2.0) for dt in (0.004, 0.002, 0.001, 0.0005)}
    e1 = np.max(np.abs(runs[0.004] - runs[0.0005]))
    e2 = np.max(np.abs(runs[0.002] - runs[0.0005]))
    e3 = np.max(np.abs(runs[0.001] - runs[0.0005]))
    order = np.log2((e1 - e2) / (e2 - e3))
    assert 3.5 < order < 4.5, (e1, e2, e3, order)
