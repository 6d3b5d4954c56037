"""Chaos report of an oscillator: Lyapunov spectrum, Kaplan-Yorke dimension and a verdict."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import oscillators as osc
from ..errors import OscillatorError
from .lyapunov import CHAOS_TOL, classify, kaplan_yorke_dimension, lyapunov_spectrum

__all__ = ["chaos_report", "format_report", "DEFAULTS"]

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

    Raises:
        OscillatorError: unknown system or parameter, or ``cells`` for a system without cells.
    """
    kwargs = dict(params or {})
    if cells is not None:
        cls = osc.get_class(name)
        if "cells" not in cls.param_names():
            raise OscillatorError(f"{name}: has no cells (only coupled systems such as 'hyperchaos' do)")
        kwargs["cells"] = cells
    system = osc.make(name, **kwargs)
    start = system.initial if x0 is None else system.check_state(x0)
    spectrum = lyapunov_spectrum(system, start, dt=dt, t_transient=t_transient, t_total=t_total)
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
