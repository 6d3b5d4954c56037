"""The predictability horizon of a chaotic robot (DESIGN §7; benchmarks/predictability.py): a forecast from a
state known to ±δ stays within the visit radius of the truth for about ln(a/δ)/λ, so knowing the state
10⁷ times better buys ln(10⁷)/λ ≈ 18 s more, not 10⁷ times more; and the deterministic tour has no horizon."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "predictability.py"


@pytest.fixture(scope="module")
def pred():
    spec = importlib.util.spec_from_file_location("predictability_bench", _PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_forecast_horizon_grows_by_the_log_of_the_precision_over_lambda(pred):
    # free-roaming Lorenz robots (heading = atan2(y, x) of the state, 1 oscillator time unit per second)
    sc = pred.planner_scenario("lorenz-phase", 160.0)
    lam = pred.lyapunov("lorenz") * pred.chaos_scale(sc)["time_scale"]
    assert lam == pytest.approx(0.906, abs=0.05)  # DESIGN §6
    run = pred.forecast_run(sc, 3, (1e-2, 1e-9), attempts=8, dwells=(40.0,))
    coarse, fine = run["horizon"][1e-2], run["horizon"][1e-9]
    # both finite: the perturbation is not lost (a forecast of the exact state would never leave the radius)
    assert np.isfinite(coarse).all() and np.isfinite(fine).all()
    # the same start, 10^7 times better known: later in every attempt
    assert (fine > coarse).all()
    # ... by ln(1e7)/lambda = 17.8 s: the median gain within a factor 1.5 (not 10^7, not 0)
    gain = float(np.median(fine - coarse))
    assert math.log(1e-2 / 1e-9) / lam / 1.5 < gain < 1.5 * math.log(1e-2 / 1e-9) / lam


def test_the_cyclic_tour_has_no_horizon(pred):
    sc = pred.planner_scenario("cyclic", 160.0)
    assert pred.chaos_scale(sc) is None
    run = pred.forecast_run(sc, 3, (1e-2,), attempts=4, dwells=(10.0, 20.0))
    assert np.isinf(run["horizon"][1e-2]).all()  # the forecast never leaves the truth by a radius
    assert (run["success"][1e-2] == run["oracle"]).all()  # it strikes as well as perfect knowledge does
    assert run["success"][1e-2][0].all()  # and within a leg's time, always unseen
