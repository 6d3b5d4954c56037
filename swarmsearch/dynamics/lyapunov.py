"""Lyapunov spectra by the Benettin / QR method, Kaplan-Yorke dimension and a verdict."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import OscillatorError, SwarmsearchError
from .integrate import blowup_error, check_finite, get_tableau, integrate, step

__all__ = ["lyapunov_spectrum", "kaplan_yorke_dimension", "classify", "CHAOS_TOL"]

#: Default threshold above which an exponent counts as positive [1/time].
CHAOS_TOL = 0.02


def lyapunov_spectrum(
    system: Any,
    x0: Any = None,
    *,
    dt: float = 0.01,
    t_transient: float = 100.0,
    t_total: float = 1000.0,
    tableau: Any = "rk4",
    renorm_every: int = 1,
    n_exponents: int | None = None,
) -> np.ndarray:
    """Lyapunov exponents by integrating the variational equation with QR re-orthonormalisation.

    The state ``x`` and ``k`` tangent vectors ``Q`` are advanced together with the same
    Runge-Kutta tableau, ``x' = f(x)``, ``Q' = J(x) Q`` (``J`` is the system's analytic
    Jacobian). Every ``renorm_every`` steps ``Q = Q' R`` is factorised, ``log |R_ii|`` is
    accumulated and ``Q'`` replaces ``Q``. The exponents are the accumulated logs divided
    by the elapsed time ``t_total`` (after a transient of ``t_transient`` on the state only).

    Built-in systems (the families with a compiled field, and coupled networks) run the compiled
    loop of :mod:`swarmsearch.dynamics.benettin`: the same state trajectory to the last bit, the
    tangent vectors re-orthonormalised by Gram-Schmidt. Any other system (a user's own, or a
    subclass that replaces ``deriv`` or ``jacobian``) runs this loop in numpy with its own
    ``deriv`` and ``jacobian``, about a thousand times slower.

    Args:
        system: an oscillator (``dim``, ``deriv``, ``jacobian``, ``initial``, ``name``).
        x0: start, shape ``(dim,)`` or a batch ``(..., dim)`` (default ``system.initial``).
        dt: step size.
        t_transient: time integrated before measuring.
        t_total: measuring time.
        tableau: integrator name or :class:`~swarmsearch.dynamics.integrate.Tableau`.
        renorm_every: steps between re-orthonormalisations.
        n_exponents: how many leading exponents (default all ``dim``).

    Returns:
        Exponents in descending order, shape ``(k,)`` (``(..., k)`` for a batch of starts).

    Raises:
        SwarmsearchError: invalid horizons or counts.
        IntegrationError: the integration blew up (``dt`` too large).
    """
    tab = get_tableau(tableau)
    dim = int(system.dim)
    x = np.asarray(system.initial if x0 is None else system.check_state(x0), dtype=float)
    k = dim if n_exponents is None else int(n_exponents)
    if not 1 <= k <= dim:
        raise SwarmsearchError(f"{system.name}: n_exponents must be in 1..{dim}, got {n_exponents}")
    if not (np.isfinite(dt) and dt > 0 and np.isfinite(t_total) and t_total > 0 and t_transient >= 0):
        raise SwarmsearchError(
            f"{system.name}: need dt > 0, t_total > 0, t_transient >= 0 (got {dt}, {t_total}, {t_transient})"
        )
    renorm = int(renorm_every)
    if renorm < 1:
        raise SwarmsearchError(f"{system.name}: renorm_every must be >= 1, got {renorm_every}")

    n_tr = int(round(t_transient / dt))
    n_blocks = max(1, int(round(t_total / (dt * renorm))))
    compiled = _compiled_tangent(system)
    if compiled is not None:
        return _spectrum_compiled(compiled, system, x, dt, tab, k, n_tr, n_blocks, renorm, t_transient)
    if n_tr:
        x = integrate(system.deriv, x, dt, n_tr, tab, every=n_tr, system_name=system.name)[-1]

    lead = x.shape[:-1]
    y = np.empty(lead + (dim, 1 + k))
    y[..., 0] = x
    y[..., 1:] = np.eye(dim)[:, :k]
    deriv, jacobian = system.deriv, system.jacobian

    def field(state: np.ndarray) -> np.ndarray:
        out = np.empty_like(state)
        xs = state[..., 0]
        out[..., 0] = deriv(xs)
        out[..., 1:] = jacobian(xs) @ state[..., 1:]
        return out

    sums = np.zeros(lead + (k,))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for block in range(n_blocks):
            for _ in range(renorm):
                y = step(field, y, dt, tab)
            q, r = np.linalg.qr(y[..., 1:])
            sums += np.log(np.abs(np.diagonal(r, axis1=-2, axis2=-1)))
            y[..., 1:] = q
            if block % 64 == 63 or block == n_blocks - 1:
                check_finite(y, system_name=system.name, dt=dt, t=t_transient + (block + 1) * renorm * dt, integrator=tab.name)
                check_finite(sums, system_name=system.name, dt=dt, t=t_transient + (block + 1) * renorm * dt, integrator=tab.name)
    spectrum = sums / (n_blocks * renorm * dt)
    return -np.sort(-spectrum, axis=-1)


def _compiled_tangent(system: Any) -> tuple[Any, tuple] | None:
    """``(kernel, args)`` of the compiled Benettin loop for a built-in system, ``None`` for another.

    A coupled network (``pack_network``) takes :func:`~swarmsearch.dynamics.benettin.network_spectrum`, a
    family with a compiled field (``pack``, at most four components) takes
    :func:`~swarmsearch.dynamics.benettin.family_spectrum`; anything else integrates through its own
    ``deriv`` and ``jacobian`` in numpy.
    """
    from .oscillators.base import System, pack

    if not isinstance(system, System):
        return None
    cls = type(system)
    if hasattr(system, "pack_network"):
        owner = next(c for c in cls.__mro__ if "pack_network" in vars(c))
        if cls.deriv is not owner.deriv or cls.jacobian is not owner.jacobian:
            return None
        from .benettin import network_spectrum
        from .network import tangent_args

        return network_spectrum, tangent_args(system.pack_network(), system.dim // 3)
    if system.dim > 4:
        return None
    try:
        kind, params = pack(system)
    except OscillatorError:
        return None
    owner = next(c for c in cls.__mro__ if "pack" in vars(c))
    if cls.jacobian is not owner.jacobian:
        return None
    from .benettin import family_spectrum

    return family_spectrum, (int(kind), np.ascontiguousarray(params, dtype=float), np.zeros((4, 4)))


def _spectrum_compiled(compiled: tuple[Any, tuple], system: Any, x: np.ndarray, dt: float, tab: Any, k: int,
                       n_tr: int, n_blocks: int, renorm: int, t_transient: float) -> np.ndarray:
    """:func:`lyapunov_spectrum` through the compiled loop (the same checks at the same steps)."""
    kernel, args = compiled
    lead = x.shape[:-1]
    flat = np.ascontiguousarray(x.reshape(-1, system.dim))
    sums = np.empty((flat.shape[0], k))
    a, b = np.ascontiguousarray(tab.a, dtype=float), np.ascontiguousarray(tab.b, dtype=float)
    bad = kernel(args, a, b, float(dt), flat, k, n_tr, n_blocks, renorm, sums)
    if bad >= 0:
        t = bad * dt if bad == n_tr else t_transient + (bad - n_tr) * dt
        raise blowup_error(system_name=system.name, dt=dt, t=t, integrator=tab.name)
    spectrum = sums.reshape(lead + (k,)) / (n_blocks * renorm * dt)
    return -np.sort(-spectrum, axis=-1)


def kaplan_yorke_dimension(spectrum: Any) -> float:
    """Kaplan-Yorke (Lyapunov) dimension ``j + S_j / |lambda_{j+1}|``.

    ``j`` is the largest count of leading exponents whose sum ``S_j`` is non-negative.

    Args:
        spectrum: exponents, shape ``(dim,)`` (any order).

    Returns:
        0 when the largest exponent is negative, ``dim`` when every partial sum is
        non-negative (e.g. a conservative system's noisy spectrum).
    """
    lam = -np.sort(-np.asarray(spectrum, dtype=float).ravel())
    sums = np.cumsum(lam)
    nonneg = np.nonzero(sums >= 0.0)[0]
    if nonneg.size == 0:
        return 0.0
    j = int(nonneg[-1]) + 1
    if j >= lam.size:
        return float(lam.size)
    return float(j + sums[j - 1] / abs(lam[j]))


def classify(spectrum: Any, tol: float = CHAOS_TOL) -> str:
    """Verdict from the number of clearly positive exponents.

    Args:
        spectrum: exponents, shape ``(dim,)``.
        tol: an exponent counts as positive when it exceeds ``tol`` [1/time]. The default
            0.02 is above the finite-time scatter of the zero exponent(s) at ``t_total`` of
            a few hundred to a few thousand time units (weakly coupled cells have several
            near-zero exponents of the order of the coupling, about 0.01 at D = 0.01), and
            below the weakest chaos shipped (the ABC flow at (0.5, 0.25, 0.25), about 0.045).

    Returns:
        ``"regular"`` (none), ``"chaotic"`` (one) or ``"hyperchaotic"`` (two or more).
    """
    n_pos = int(np.sum(np.asarray(spectrum, dtype=float) > tol))
    return "regular" if n_pos == 0 else "chaotic" if n_pos == 1 else "hyperchaotic"
