"""Chaos report of an oscillator: Lyapunov spectrum, Kaplan-Yorke dimension and a verdict."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import oscillators as osc
from ..errors import OscillatorError, SwarmsearchError
from .lyapunov import CHAOS_TOL, classify, kaplan_yorke_dimension, lyapunov_spectrum

__all__ = ["chaos_report", "format_report", "DEFAULTS", "MIN_STEPS", "MIN_TIME", "SUM_TOL", "UntrustedIntegration"]

#: Defaults of ``swarmsearch chaos``.
DEFAULTS: dict[str, float] = {"dt": 0.01, "t_transient": 100.0, "t_total": 2000.0}


def _plain(value: Any) -> Any:
    """A JSON-friendly copy of a parameter value."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "edges") and callable(value.edges):  # a networkx graph
        return [list(e) for e in value.edges()]
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(v) for v in value]
    return repr(value)


def chaos_report(
    name: str,
    params: Mapping[str, Any] | None = None,
    *,
    cells: int | None = None,
    x0: Any = None,
    dt: float = DEFAULTS["dt"],
    t_transient: float = DEFAULTS["t_transient"],
    t_total: float = DEFAULTS["t_total"],
    tol: float = CHAOS_TOL,
) -> dict[str, Any]:
    """Measure the Lyapunov spectrum of a registered oscillator.

    Args:
        name: registered oscillator name.
        params: parameters by name (e.g. ``{"strength": 0.01}``).
        cells: number of cells, for systems with a ``cells`` parameter (``hyperchaos``).
        x0: start, shape ``(dim,)`` (default: the system's).
        dt, t_transient, t_total: see :func:`swarmsearch.dynamics.lyapunov.lyapunov_spectrum`.
        tol: positivity threshold of the verdict.

    Returns:
        ``{"name", "params", "dim", "x0", "dt", "t_transient", "t_total", "spectrum",
        "sum", "kaplan_yorke", "n_positive", "verdict"}`` with plain Python values.

    A verdict needs an integration that can be trusted, so before integrating this refuses a
    ``t_total`` shorter than :data:`MIN_STEPS` steps or :data:`MIN_TIME` time units, a network over
    ``SWARMSEARCH_MAX_COUPLED_CELLS`` cells and a ``dt`` past the integrator's stable step (the
    loader's check); after, a spectrum whose sum differs from the mean divergence of the field
    (the trace of the Jacobian along the orbit) by more than :data:`SUM_TOL`.

    Raises:
        OscillatorError: unknown system or parameter, or ``cells`` for a system without cells.
        UntrustedIntegration: (a ``SwarmsearchError``) the horizon, the step, the cells or the
            spectrum's sum, naming ``t_total`` / ``dt`` / ``cells``.
    """
    kwargs = dict(params or {})
    if cells is not None:
        cls = osc.get_class(name)
        if "cells" not in cls.param_names():
            raise OscillatorError(f"{name}: has no cells (only coupled systems such as 'hyperchaos' do)")
        kwargs["cells"] = cells
    if "cells" in kwargs:
        _check_cells(kwargs["cells"], "cells" if cells is not None else "params.cells")
    system = osc.make(name, **kwargs)
    _check_horizon(dt, t_transient, t_total)
    start = system.initial if x0 is None else system.check_state(x0)
    _check_stable(system, dt, None if x0 is None else start)
    spectrum = lyapunov_spectrum(system, start, dt=dt, t_transient=t_transient, t_total=t_total)
    _check_divergence(system, start, spectrum, dt, t_transient, t_total)
    return {
        "name": name,
        "params": {k: _plain(v) for k, v in system.params.items()},
        "dim": int(system.dim),
        "x0": [float(v) for v in start],
        "dt": float(dt),
        "t_transient": float(t_transient),
        "t_total": float(t_total),
        "spectrum": [float(v) for v in spectrum],
        "sum": float(np.sum(spectrum)),
        "kaplan_yorke": kaplan_yorke_dimension(spectrum),
        "n_positive": int(np.sum(spectrum > tol)),
        "verdict": classify(spectrum, tol),
    }


#: The shortest measuring time of a verdict, in steps of ``dt`` and in the system's time units.
MIN_STEPS = 1000
MIN_TIME = 10.0
#: ``|sum of the spectrum - mean divergence| <= SUM_TOL[0] + SUM_TOL[1] * |mean divergence|``.
SUM_TOL = (0.05, 0.05)
#: Steps of the orbit over which the mean divergence is measured (at most; after the transient).
DIVERGENCE_STEPS = 20_000


class UntrustedIntegration(SwarmsearchError):
    """The integration behind a chaos verdict cannot be trusted (too short, unstable step, or a
    spectrum that disagrees with the field's divergence)."""


def _check_horizon(dt: float, t_transient: float, t_total: float) -> None:
    from ..limits import limit

    dt = _number("dt", dt)
    t_total = _number("t_total", t_total)
    t_transient = _number("t_transient", t_transient)
    if not dt > 0:
        raise UntrustedIntegration(f"dt must be > 0, got {dt:g}")
    steps = (t_transient + t_total) / dt
    if steps > limit("steps"):
        raise UntrustedIntegration(f"t_total: (t_transient {t_transient:g} + t_total {t_total:g}) / dt {dt:g} is "
                                   f"{steps:.3g} steps, over the limit of {limit('steps'):g} (SWARMSEARCH_MAX_STEPS)")
    if t_total / dt < MIN_STEPS or t_total < MIN_TIME:
        raise UntrustedIntegration(f"t_total: {t_total:g} at dt = {dt:g} is {t_total / dt:.3g} steps: a verdict needs "
                                   f"at least {MIN_STEPS} steps and {MIN_TIME:g} time units")


def _number(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0, naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SwarmsearchError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not np.isfinite(v) or v < 0:
        raise SwarmsearchError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def _check_cells(cells: Any, name: str) -> None:
    from ..limits import limit

    if isinstance(cells, (int, float, np.integer, np.floating)) and not isinstance(cells, bool) \
            and cells > limit("coupled_cells"):
        raise UntrustedIntegration(f"{name}: a network of {cells:g} cells, over the limit of "
                                   f"{limit('coupled_cells'):g} (SWARMSEARCH_MAX_COUPLED_CELLS)")


def _check_stable(system: Any, dt: float, x0: Any) -> None:
    """``dt`` within the stable step of RK4 on ``system`` (the loader's check of ``sim.dt``)."""
    from .integrate import get_tableau, max_stable_dt

    stable = float(max_stable_dt(system, get_tableau("rk4"), x0=None if x0 is None else np.asarray(x0, dtype=float)))
    if dt > stable:
        raise UntrustedIntegration(f"dt: {dt:g} is too large for {system.name}: rk4 stays stable only below about "
                                   f"{stable:.3g}")


def _check_divergence(system: Any, start: np.ndarray, spectrum: np.ndarray, dt: float, t_transient: float,
                      t_total: float) -> None:
    """The sum of the spectrum against the time average of ``trace J(x)`` along the orbit (Liouville)."""
    from .integrate import integrate

    n_tr = int(round(t_transient / dt))
    n = min(max(1, int(round(t_total / dt))), DIVERGENCE_STEPS)
    every = max(1, n // 5000)
    x = np.asarray(start, dtype=float)
    if n_tr:
        x = integrate(system.deriv, x, dt, n_tr, "rk4", every=n_tr, system_name=system.name)[-1]
    orbit = integrate(system.deriv, x, dt, n, "rk4", every=every, system_name=system.name)
    with np.errstate(all="ignore"):
        div = float(np.mean(np.trace(system.jacobian(orbit), axis1=-2, axis2=-1)))
    total = float(np.sum(spectrum))
    if not (np.isfinite(div) and abs(total - div) <= SUM_TOL[0] + SUM_TOL[1] * abs(div)):
        raise UntrustedIntegration(f"the spectrum sums to {total:+.4g} but the mean divergence of {system.name} along "
                                   f"the orbit is {div:+.4g}: the integration cannot be trusted (lower dt)")


def format_report(report: Mapping[str, Any]) -> str:
    """A few human-readable lines of a :func:`chaos_report`.

    Args:
        report: the dictionary returned by :func:`chaos_report`.

    Returns:
        Text without a trailing newline.
    """
    params = ", ".join(f"{k}={_short(v)}" for k, v in report["params"].items())
    spectrum = ", ".join(f"{v:+.4f}" for v in report["spectrum"])
    return "\n".join(
        [
            f"{report['name']} ({params})",
            f"  dim {report['dim']}, dt={report['dt']:g}, transient {report['t_transient']:g}, measured over t={report['t_total']:g}",
            f"  Lyapunov spectrum: {spectrum}",
            f"  sum {report['sum']:+.4f}, Kaplan-Yorke dimension {report['kaplan_yorke']:.3f}",
            f"  verdict: {report['verdict']} ({report['n_positive']} positive)",
        ]
    )


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "(" + ", ".join(_short(v) for v in value) + ")"
    return str(value)
