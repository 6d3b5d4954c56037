"""Fixed-step explicit Runge-Kutta integrators given by Butcher tableaux, vectorised.

Every function works on states of shape ``(..., dim)`` with a vector field ``f`` that maps
``(..., dim) -> (..., dim)`` (an oscillator's ``deriv``, or the system itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import IntegrationError, OscillatorError, SwarmsearchError, did_you_mean

__all__ = [
    "Tableau",
    "TABLEAUX",
    "RK4",
    "get_tableau",
    "step",
    "integrate",
    "check_finite",
    "blowup_error",
    "max_stable_dt",
    "BOUND",
]

#: Magnitude beyond which a state counts as overflowing.
BOUND = 1e100


@dataclass(frozen=True, eq=False)
class Tableau:
    """Butcher tableau of an explicit Runge-Kutta method.

    Attributes:
        name: identifier, e.g. ``"rk4"``.
        a: stage matrix, shape ``(s, s)``, strictly lower triangular.
        b: weights, shape ``(s,)``, summing to 1.
        c: nodes, shape ``(s,)``, ``c_i = sum_j a_ij``.
        order: classical order of accuracy.
    """

    name: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int
    _rows: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        a = np.array(self.a, dtype=float)
        b = np.array(self.b, dtype=float)
        c = np.array(self.c, dtype=float)
        s = b.shape[0]
        if a.shape != (s, s) or c.shape != (s,):
            raise SwarmsearchError(f"tableau {self.name}: a must be ({s}, {s}) and c ({s},)")
        if np.any(np.triu(a) != 0.0):
            raise SwarmsearchError(f"tableau {self.name}: a must be strictly lower triangular (explicit)")
        if not math.isclose(b.sum(), 1.0, abs_tol=1e-12) or not np.allclose(a.sum(axis=1), c, atol=1e-12):
            raise SwarmsearchError(f"tableau {self.name}: needs sum(b) = 1 and rows of a summing to c")
        for arr in (a, b, c):
            arr.setflags(write=False)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)
        rows = tuple(tuple((j, a[i, j]) for j in range(i) if a[i, j] != 0.0) for i in range(s))
        object.__setattr__(self, "_rows", rows)

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return self.b.shape[0]

    def stability_function(self, z: np.ndarray) -> np.ndarray:
        """``R(z) = 1 + z b^T (I - z A)^{-1} 1`` for the test equation ``y' = z y / dt``.

        For an explicit method this is the polynomial ``sum_k z^k b^T A^{k-1} 1``.

        Args:
            z: complex or real array of any shape.

        Returns:
            ``R(z)``, same shape.
        """
        z = np.asarray(z)
        coeffs = [1.0]
        vec = np.ones(self.stages)
        for _ in range(self.stages):
            coeffs.append(float(self.b @ vec))
            vec = self.a @ vec
        return sum(cf * z**k for k, cf in enumerate(coeffs))

    @property
    def real_stability_limit(self) -> float:
        """Largest ``r`` with ``|R(-x)| <= 1`` for all ``0 <= x <= r`` (euler 2, rk4 2.785)."""
        xs = np.linspace(0.0, 8.0, 80001)
        bad = np.abs(self.stability_function(-xs)) > 1.0 + 1e-12
        if not bad.any():
            return float(xs[-1])
        lo, hi = xs[np.argmax(bad) - 1], xs[np.argmax(bad)]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if abs(self.stability_function(-mid)) > 1.0 + 1e-12:
                hi = mid
            else:
                lo = mid
        return float(lo)


def _tab(name: str, a: list, b: list, order: int) -> Tableau:
    a_arr = np.array(a, dtype=float)
    return Tableau(name, a_arr, np.array(b, dtype=float), a_arr.sum(axis=1), order)


TABLEAUX: dict[str, Tableau] = {
    "euler": _tab("euler", [[0.0]], [1.0], 1),
    "heun": _tab("heun", [[0, 0], [1, 0]], [0.5, 0.5], 2),
    "midpoint": _tab("midpoint", [[0, 0], [0.5, 0]], [0.0, 1.0], 2),
    "ralston": _tab("ralston", [[0, 0], [2 / 3, 0]], [0.25, 0.75], 2),
    "rk3": _tab("rk3", [[0, 0, 0], [0.5, 0, 0], [-1, 2, 0]], [1 / 6, 2 / 3, 1 / 6], 3),
    "rk4": _tab(
        "rk4",
        [[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]],
        [1 / 6, 1 / 3, 1 / 3, 1 / 6],
        4,
    ),
    "rk38": _tab(
        "rk38",
        [[0, 0, 0, 0], [1 / 3, 0, 0, 0], [-1 / 3, 1, 0, 0], [1, -1, 1, 0]],
        [1 / 8, 3 / 8, 3 / 8, 1 / 8],
        4,
    ),
}

#: The default integrator, classical fourth-order Runge-Kutta.
RK4 = TABLEAUX["rk4"]


def get_tableau(name: str | Tableau) -> Tableau:
    """A tableau by name (a :class:`Tableau` passes through).

    Raises:
        SwarmsearchError: unknown name, with a did-you-mean hint.
    """
    if isinstance(name, Tableau):
        return name
    if not isinstance(name, str) or name not in TABLEAUX:
        raise SwarmsearchError(
            f"unknown integrator {name!r}{did_you_mean(name, TABLEAUX)}; choose from {', '.join(sorted(TABLEAUX))}"
        )
    return TABLEAUX[name]


def _as_dt(dt: Any, x: np.ndarray) -> Any:
    """Scalar dt as a float; an array of the batch shape ``(...)`` gets a trailing axis."""
    if np.ndim(dt) == 0:
        return float(dt)
    dt = np.asarray(dt, dtype=float)
    if dt.ndim == x.ndim - 1:
        dt = dt[..., None]
    return dt


def step(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, dt: Any, tableau: str | Tableau = RK4) -> np.ndarray:
    """One explicit Runge-Kutta step.

    Args:
        f: vector field, ``(..., dim) -> (..., dim)``.
        x: states, shape ``(..., dim)``.
        dt: step size: a scalar, an array of ``x.ndim`` axes broadcastable to
            ``x[..., :1]``, or an array of ``x.ndim - 1`` axes broadcastable to the batch
            shape ``x.shape[:-1]`` (a trailing axis is then added).
        tableau: a :class:`Tableau` or its name.

    Returns:
        The new states, shape ``(..., dim)``.
    """
    tab = get_tableau(tableau)
    x = np.asarray(x, dtype=float)
    h = _as_dt(dt, x)
    ks: list[np.ndarray] = []
    for row in tab._rows:
        if row:
            inc = row[0][1] * ks[row[0][0]]
            for j, aij in row[1:]:
                inc = inc + aij * ks[j]
            ks.append(f(x + h * inc))
        else:
            ks.append(f(x))
    acc = None
    for bi, k in zip(tab.b, ks):
        if bi != 0.0:
            acc = bi * k if acc is None else acc + bi * k
    return x + h * acc


def check_finite(x: np.ndarray, *, system_name: str, dt: Any, t: float, integrator: str = "the integrator") -> None:
    """Raise if any entry of ``x`` is non-finite or beyond :data:`BOUND` in magnitude.

    Args:
        x: states of any shape.
        system_name: for the message.
        dt: step size, for the message.
        t: time reached, for the message.
        integrator: tableau name, for the message.

    Raises:
        IntegrationError: ``"lorenz: state became non-finite at t=3, step size dt=1 too large for rk4?"``.
    """
    with np.errstate(invalid="ignore"):
        ok = bool(np.all(np.abs(x) < BOUND))
    if not ok:
        raise blowup_error(system_name=system_name, dt=dt, t=t, integrator=integrator)


def blowup_error(*, system_name: str, dt: Any, t: float, integrator: str = "the integrator") -> IntegrationError:
    """The error of :func:`check_finite`: the state left ``|x| < BOUND`` at time ``t``."""
    dt_text = f"{float(dt):g}" if np.ndim(dt) == 0 else f"up to {float(np.max(dt)):g}"
    return IntegrationError(
        f"{system_name}: state became non-finite at t={t:g}, step size dt={dt_text} too large for {integrator}?"
    )


def integrate(
    f: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    dt: Any,
    n_steps: int,
    tableau: str | Tableau = RK4,
    *,
    every: int = 1,
    system_name: str = "system",
) -> np.ndarray:
    """Integrate ``x' = f(x)`` with a fixed step and record every ``every``-th state.

    Args:
        f: vector field, ``(..., dim) -> (..., dim)``.
        x0: initial states, shape ``(..., dim)``.
        dt: step size (see :func:`step`).
        n_steps: number of steps.
        tableau: a :class:`Tableau` or its name.
        every: record stride.
        system_name: name used in error messages.

    Returns:
        Trajectory of shape ``(n_steps // every + 1, ..., dim)``; row 0 is ``x0``.

    Raises:
        IntegrationError: the state became non-finite or overflowed.
    """
    tab = get_tableau(tableau)
    n_steps, every = int(n_steps), int(every)
    if n_steps < 0 or every < 1:
        raise SwarmsearchError(f"integrate: need n_steps >= 0 and every >= 1, got {n_steps}, {every}")
    x = np.array(x0, dtype=float)
    scale = float(np.max(dt)) if np.ndim(dt) else float(dt)
    check_finite(x, system_name=system_name, dt=dt, t=0.0)
    packed = _compiled_form(f, x, dt)
    if packed is not None:
        return _integrate_compiled(packed, x, float(dt), n_steps, every, tab, system_name, scale)
    out = np.empty((n_steps // every + 1,) + x.shape)
    out[0] = x
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(1, n_steps + 1):
            x = step(f, x, dt, tab)
            if i % every == 0 or i == n_steps:
                check_finite(x, system_name=system_name, dt=dt, t=i * scale, integrator=tab.name)
                if i % every == 0:
                    out[i // every] = x
    return out


def _compiled_form(f: Any, x: np.ndarray, dt: Any) -> tuple[int, np.ndarray] | None:
    """``(kind, params)`` where ``f`` is a built-in system (or its ``deriv``) with a compiled field and
    a scalar step; ``None`` otherwise (the numpy loop then runs ``f``)."""
    from .oscillators.base import System, pack

    system = getattr(f, "__self__", f)
    if not isinstance(system, System) or np.ndim(dt) != 0 or x.ndim == 0 or x.shape[-1] != system.dim:
        return None
    if f is not system and getattr(f, "__func__", None) is not type(system).deriv:
        return None
    if system.dim > 4:
        return None
    try:
        return pack(system)
    except OscillatorError:
        return None


def _integrate_compiled(packed: tuple[int, np.ndarray], x: np.ndarray, h: float, n_steps: int, every: int,
                        tab: Tableau, system_name: str, scale: float) -> np.ndarray:
    """:func:`integrate` through the compiled step :func:`swarmsearch.dynamics.rk.rk_rows` (same results)."""
    from .rk import is_classical_rk4, rk_rows

    flat = np.ascontiguousarray(x.reshape(-1, x.shape[-1]))
    rows = n_steps // every + 1
    out = np.empty((rows,) + flat.shape)
    a, b = np.ascontiguousarray(tab.a), np.ascontiguousarray(tab.b)
    rk_rows(packed[0], packed[1], h, a, b, is_classical_rk4(a, b), flat, n_steps, every, out)
    # the checks of the numpy loop, at the same steps and in the same order
    for r in range(1, rows):
        check_finite(out[r], system_name=system_name, dt=h, t=r * every * scale, integrator=tab.name)
    if n_steps % every:
        check_finite(flat, system_name=system_name, dt=h, t=n_steps * scale, integrator=tab.name)
    return out.reshape((rows,) + x.shape)


def max_stable_dt(system: Any, tableau: str | Tableau = RK4, x0: Any = None, t_probe: float = 20.0) -> float:
    """Estimate the largest step size for which ``tableau`` keeps ``system`` finite and bounded.

    Method: integrate a reference trajectory of length ``t_probe`` from ``x0`` with RK4 at a
    small step, take the largest spectral radius ``rho`` of the Jacobian along it, and set
    ``dt = r / rho`` where ``r`` is the tableau's stability limit on the negative real axis
    (:attr:`Tableau.real_stability_limit`: 2 for euler and heun, 2.785 for rk4). The
    estimate is then verified by a probe integration with ``tableau`` over ``t_probe``:
    while the probe blows up or leaves ten times the reference trajectory's extent, the
    step is shrunk by 10 %. It is an estimate for fixed-step use, not a guarantee of
    accuracy: chaotic systems have Jacobian eigenvalues off the real axis.

    Args:
        system: an oscillator (``deriv``, ``jacobian``, ``initial``).
        tableau: a :class:`Tableau` or its name.
        x0: start, shape ``(dim,)`` (default ``system.initial``).
        t_probe: probe horizon.

    Returns:
        The step size estimate.
    """
    tab = get_tableau(tableau)
    x = np.asarray(system.initial if x0 is None else system.check_state(x0), dtype=float)
    rho0 = max(float(np.max(np.abs(np.linalg.eigvals(system.jacobian(x))))), 1e-6)
    dt_ref = min(0.05 / rho0, t_probe / 1000.0)
    n_ref = int(math.ceil(t_probe / dt_ref))
    ref = integrate(system.deriv, x, dt_ref, n_ref, RK4, every=max(1, n_ref // 2000), system_name=system.name)
    rho = max(float(np.max(np.abs(np.linalg.eigvals(system.jacobian(ref))))), 1e-6)
    extent = 10.0 * float(np.max(np.abs(ref))) + 1.0
    dt = tab.real_stability_limit / rho
    for _ in range(200):
        try:
            probe = integrate(system.deriv, x, dt, max(1, int(math.ceil(t_probe / dt))), tab, system_name=system.name)
            if float(np.max(np.abs(probe))) <= extent:
                return float(dt)
        except IntegrationError:
            pass
        dt *= 0.9
    return float(dt)
