"""Lyapunov spectra against literature values, Kaplan-Yorke, verdicts and the chaos report.

Short horizons keep the suite fast; each estimate averages a small ensemble of nearby
starts (integrated together, vectorised), and the tolerances are the finite-time scatter
measured at these horizons, not the long-run accuracy.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.chaos import chaos_report, format_report
from swarmsearch.errors import IntegrationError, OscillatorError, SwarmsearchError
from swarmsearch.dynamics.lyapunov import classify, kaplan_yorke_dimension, lyapunov_spectrum


def ensemble(system: osc.System, n: int = 4, spread: float = 1e-3, seed: int = 0) -> np.ndarray:
    """The default start and ``n - 1`` perturbed copies, shape (n, dim)."""
    kicks = spread * np.random.default_rng(seed).standard_normal((n - 1, system.dim))
    return system.initial + np.concatenate([np.zeros((1, system.dim)), kicks])


@pytest.mark.slow
def test_lorenz_spectrum():
    lorenz = osc.make("lorenz")
    spectra = lyapunov_spectrum(lorenz, ensemble(lorenz), t_transient=50, t_total=300)
    assert spectra.shape == (4, 3)
    lam = spectra.mean(axis=0)
    assert lam[0] == pytest.approx(0.906, abs=0.03)
    assert lam[1] == pytest.approx(0.0, abs=0.02)
    assert lam[2] == pytest.approx(-14.572, abs=0.05)
    # the sum is the time average of the Jacobian's trace, -(sigma + 1 + beta)
    np.testing.assert_allclose(spectra.sum(axis=1), -(10 + 1 + 8 / 3), atol=2e-3)
    assert classify(lam) == "chaotic"
    assert kaplan_yorke_dimension(lam) == pytest.approx(2.062, abs=0.003)


@pytest.mark.slow
def test_chua_double_scroll():
    chua = osc.make("chua")
    lam = lyapunov_spectrum(chua, ensemble(chua), t_transient=50, t_total=300).mean(axis=0)
    assert lam[0] == pytest.approx(0.33, abs=0.03)
    assert lam[1] == pytest.approx(0.0, abs=0.02)
    assert classify(lam) == "chaotic"


@pytest.mark.slow
def test_arnold_abc_flow():
    abc = osc.make("arnold")  # (0.5, 0.25, 0.25) from (4, 3.5, 0)
    spectra = lyapunov_spectrum(abc, ensemble(abc), t_transient=50, t_total=300)
    lam = spectra.mean(axis=0)
    # weak chaos: about 0.045 at long horizons; finite-time scatter at t = 300 is +-0.02
    assert lam[0] == pytest.approx(0.045, abs=0.02)
    # divergence-free: the spectrum sums to zero (up to integration error only)
    np.testing.assert_allclose(spectra.sum(axis=1), 0.0, atol=1e-6)
    assert classify(lam) == "chaotic"


@pytest.mark.slow
def test_henon_heiles_conservative_chaos():
    hh = osc.make("hamilton")
    spectra = lyapunov_spectrum(hh, ensemble(hh), t_transient=50, t_total=300)
    np.testing.assert_allclose(spectra.sum(axis=1), 0.0, atol=1e-6)  # volume-preserving
    lam = spectra.mean(axis=0)
    assert lam[0] > 0.04  # chaotic orbit at E = 0.14
    assert lam[0] + lam[3] == pytest.approx(0.0, abs=0.01)  # symplectic pairing
    assert classify(lam) == "chaotic"


def test_vanderpol_limit_cycle_is_regular():
    vdp = osc.make("vanderpol")
    lam = lyapunov_spectrum(vdp, t_transient=50, t_total=200)
    assert lam[0] == pytest.approx(0.0, abs=0.01)
    assert lam[1] < -0.9  # about -1.06 for mu = 1
    assert classify(lam) == "regular"


@pytest.mark.slow
def test_paper_hyperchaos_two_cells_has_two_positive_exponents():
    hyper = osc.make("hyperchaos", cells=2, coupling="y", strength=0.01, alpha=9, beta=12.787)
    lam = lyapunov_spectrum(hyper, ensemble(hyper, n=2), t_transient=50, t_total=200).mean(axis=0)
    assert lam[0] > 0.2 and lam[1] > 0.15  # about 0.33 and 0.26 at t_total = 2000
    assert lam[2] < 0.03
    assert classify(lam) == "hyperchaotic"


@pytest.mark.slow
def test_paper_hyperchaos_three_cells_on_a_path_has_three_positive_exponents():
    hyper = osc.make("hyperchaos", cells=3, graph="path")
    lam = lyapunov_spectrum(hyper, ensemble(hyper, n=2), t_transient=50, t_total=200, n_exponents=5).mean(axis=0)
    assert lam.shape == (5,)
    assert np.all(lam[:3] > 0.15)
    assert np.all(lam[3:] < 0.04)
    assert classify(lam) == "hyperchaotic"


def test_leading_exponent_alone_equals_the_full_spectrum_leader():
    lorenz = osc.make("lorenz")
    full = lyapunov_spectrum(lorenz, t_transient=10, t_total=20)
    first = lyapunov_spectrum(lorenz, t_transient=10, t_total=20, n_exponents=1)
    assert first.shape == (1,)
    assert first[0] == pytest.approx(full[0], rel=1e-9)


def test_batch_equals_individual_runs_and_renorm_stride():
    rossler = osc.make("rossler")
    starts = ensemble(rossler, n=2, spread=0.1)
    batch = lyapunov_spectrum(rossler, starts, t_transient=10, t_total=20)
    for i in range(2):
        np.testing.assert_allclose(batch[i], lyapunov_spectrum(rossler, starts[i], t_transient=10, t_total=20), rtol=1e-9, atol=1e-12)
    strided = lyapunov_spectrum(rossler, starts[0], t_transient=10, t_total=20, renorm_every=5)
    np.testing.assert_allclose(strided, batch[0], atol=1e-6)  # re-orthonormalising less often is exact in exact arithmetic


def test_bad_arguments():
    lorenz = osc.make("lorenz")
    with pytest.raises(SwarmsearchError, match="n_exponents"):
        lyapunov_spectrum(lorenz, n_exponents=4, t_total=1)
    with pytest.raises(SwarmsearchError, match="dt > 0"):
        lyapunov_spectrum(lorenz, dt=-0.1, t_total=1)
    with pytest.raises(OscillatorError, match="length 2, expected 3"):
        lyapunov_spectrum(lorenz, [0.1, 0.2], t_total=1)
    with pytest.raises(SwarmsearchError, match="unknown integrator"):
        lyapunov_spectrum(lorenz, tableau="rk45", t_total=1)
    with pytest.raises(IntegrationError, match="lorenz"):
        lyapunov_spectrum(lorenz, dt=0.5, t_transient=0, t_total=50)


def test_kaplan_yorke_and_classify():
    assert kaplan_yorke_dimension([0.906, 0.0, -14.572]) == pytest.approx(2 + 0.906 / 14.572)
    assert kaplan_yorke_dimension([-0.1, -1.0]) == 0.0
    assert kaplan_yorke_dimension([-14.572, 0.906, 0.0]) == pytest.approx(2.0622, abs=1e-4)  # any order
    assert kaplan_yorke_dimension([0.1, 0.0, -0.1]) == 3.0
    assert kaplan_yorke_dimension([0.0, -1.0]) == 1.0
    assert classify([0.005, -0.005, -1.0]) == "regular"
    assert classify([0.3, 0.005, -2.0]) == "chaotic"
    assert classify([0.3, 0.25, 0.0, -2.0]) == "hyperchaotic"
    assert classify([0.015, 0.0, -1.0], tol=0.01) == "chaotic"


def test_chaos_report():
    report = chaos_report("hyperchaos", {"strength": 0.01}, cells=2, t_transient=10, t_total=20)
    assert report["name"] == "hyperchaos" and report["dim"] == 6
    assert report["params"]["cells"] == 2 and report["params"]["strength"] == 0.01
    assert len(report["spectrum"]) == 6 and report["spectrum"] == sorted(report["spectrum"], reverse=True)
    assert report["sum"] == pytest.approx(sum(report["spectrum"]))
    assert report["verdict"] in ("regular", "chaotic", "hyperchaotic")
    text = format_report(report)
    assert text.splitlines()[0].startswith("hyperchaos (") and "verdict: " in text
    with pytest.raises(OscillatorError, match="has no cells"):
        chaos_report("lorenz", {}, cells=2, t_total=1)
    with pytest.raises(OscillatorError, match="unknown parameter"):
        chaos_report("lorenz", {"r": 28}, t_total=1)
