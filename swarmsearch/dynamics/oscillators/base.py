"""The :class:`System` base: an autonomous ODE ``x' = f(x)`` with its metadata.

A system is a small frozen dataclass whose fields are its parameters, by name. Subclasses
implement :meth:`System.deriv` and :meth:`System.jacobian` in pure numpy, vectorised over
any number of leading axes, and give a default start (:attr:`System.initial`) and the
state components that drive a robot's heading.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np

from ...errors import OscillatorError

__all__ = ["System", "CompiledSystem", "as_float", "as_int", "as_float_tuple", "pack", "compiled_deriv",
           "compiled_jacobian"]


def as_float(system: str, key: str, value: Any) -> float:
    """A finite float parameter, or :class:`OscillatorError` naming it.

    Args:
        system: registered name of the system, for the message.
        key: parameter name.
        value: the user's value.

    Returns:
        ``float(value)``.
    """
    if isinstance(value, bool) or not isinstance(value, (Real, np.number, str)):
        raise OscillatorError(f"{system}: parameter {key!r} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise OscillatorError(f"{system}: parameter {key!r} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise OscillatorError(f"{system}: parameter {key!r} must be finite, got {value!r}")
    return out


def as_int(system: str, key: str, value: Any, minimum: int) -> int:
    """An integer parameter ``>= minimum`` (an integral float such as ``2.0`` is accepted).

    Args:
        system: registered name of the system, for the message.
        key: parameter name.
        value: the user's value.
        minimum: smallest valid value.

    Returns:
        ``int(value)``.
    """
    number = as_float(system, key, value)
    if number != int(number):
        raise OscillatorError(f"{system}: parameter {key!r} must be an integer, got {value!r}")
    out = int(number)
    if out < minimum:
        raise OscillatorError(f"{system}: parameter {key!r} must be >= {minimum}, got {out}")
    return out


def as_float_tuple(system: str, key: str, value: Any, length: int) -> tuple[float, ...]:
    """A tuple of ``length`` finite floats.

    Args:
        system: registered name of the system, for the message.
        key: parameter name.
        value: a sequence of numbers.
        length: required length.

    Returns:
        The values as a tuple of floats.
    """
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise OscillatorError(f"{system}: parameter {key!r} must be a sequence of {length} numbers")
    if len(value) != length:
        raise OscillatorError(f"{system}: parameter {key!r} has {len(value)} values, expected {length}")
    return tuple(as_float(system, f"{key}[{i}]", v) for i, v in enumerate(value))


@dataclass(frozen=True)
class System:
    """Base class of every oscillator: an autonomous vector field with metadata.

    Parameters are the dataclass fields of the subclass, looked up by name (never by
    position). Float fields are checked to be finite at construction; subclasses that
    need more validation override :meth:`_validate` and call ``super()._validate()``.

    Class attributes:
        name: registry name.
        citation: where the equations and default parameters come from.
        heading_index: default state component for the "state" heading mode.
        heading_plane: default ``(i, j)`` plane for the "phase" / "velocity" modes.
        heading_mode: the embedding this system is meant for ("state" unless noted).
    """

    name: ClassVar[str] = "system"
    citation: ClassVar[str] = ""
    heading_index: ClassVar[int] = 0
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)
    heading_mode: ClassVar[str] = "state"

    def __post_init__(self) -> None:
        self._validate()

    def _validate(self) -> None:
        """Coerce plain numeric fields to finite floats (in place, on the frozen instance)."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", float):
                object.__setattr__(self, f.name, as_float(self.name, f.name, value))

    # ------------------------------------------------------------------ metadata
    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        """Names of the parameters (the dataclass fields), in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @property
    def params(self) -> dict[str, Any]:
        """Parameters by name."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @property
    def dim(self) -> int:
        """Dimension of the state."""
        raise NotImplementedError

    @property
    def initial(self) -> np.ndarray:
        """Default initial state, shape ``(dim,)``."""
        raise NotImplementedError

    # ------------------------------------------------------------------ dynamics
    def deriv(self, x: np.ndarray) -> np.ndarray:
        """The vector field.

        Args:
            x: states, shape ``(..., dim)``.

        Returns:
            ``f(x)``, shape ``(..., dim)``.
        """
        raise NotImplementedError

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """The analytic Jacobian ``J[..., i, j] = d f_i / d x_j``.

        Args:
            x: states, shape ``(..., dim)``.

        Returns:
            Shape ``(..., dim, dim)``.
        """
        raise NotImplementedError

    def pack(self) -> tuple[int, np.ndarray]:
        """The compiled form of the vector field: a family code and a flat parameter row.

        Built-in systems return ``(kind, params)`` with ``kind`` a code of
        :data:`swarmsearch.dynamics.kinds.KINDS` and ``params`` the row laid out as in
        :data:`swarmsearch.dynamics.kinds.ROWS` (a fresh float64 array), the arguments of
        :func:`swarmsearch.dynamics.fields.field` and :func:`swarmsearch.dynamics.rk.rk_step`.

        Raises:
            OscillatorError: the system has no compiled field (a user system, which integrates
                through its own :meth:`deriv`).
        """
        raise OscillatorError(f"{self.name}: no compiled vector field; {type(self).__name__} is integrated "
                              f"through its own deriv")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Alias of :meth:`deriv`, so a system can be passed wherever ``f`` is expected."""
        return self.deriv(x)

    # ------------------------------------------------------------------ checks
    def check_state(self, x0: Any) -> np.ndarray:
        """Validate an initial state.

        Args:
            x0: array-like of shape ``(dim,)`` or ``(..., dim)``.

        Returns:
            A float64 copy of ``x0``.

        Raises:
            OscillatorError: wrong last-axis length or a non-finite entry.
        """
        try:
            x = np.array(x0, dtype=float)
        except (TypeError, ValueError):
            raise OscillatorError(f"{self.name}: initial state must be numbers, got {x0!r}") from None
        length = x.shape[-1] if x.ndim else 1
        if x.ndim == 0 or length != self.dim:
            raise OscillatorError(f"{self.name}: initial state of length {length}, expected {self.dim}")
        if not np.all(np.isfinite(x)):
            raise OscillatorError(f"{self.name}: initial state must be finite, got {x0!r}")
        return x


class CompiledSystem(System):
    """A system of a compiled family (:data:`swarmsearch.dynamics.oscillators.families.FAMILIES`): its
    field and Jacobian are the family's compiled laws, its dimension the family's.

    A subclass is a frozen dataclass whose fields are its parameters; its parameter row is the
    parameters in declaration order (override :meth:`row` for another layout).
    """

    @property
    def dim(self) -> int:
        """The family's state dimension."""
        return _family(self).dim

    def row(self) -> np.ndarray:
        """The flat parameter row of the compiled laws ``(P,)`` float64 (a fresh array): the parameters
        in declaration order."""
        return np.array([getattr(self, f.name) for f in dataclasses.fields(self)], dtype=float)

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., dim) -> (..., dim)`` (the family's compiled field, :func:`compiled_deriv`)."""
        return compiled_deriv(self, x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., dim) -> (..., dim, dim)`` (the family's compiled Jacobian, :func:`compiled_jacobian`)."""
        return compiled_jacobian(self, x)

    def pack(self) -> tuple[int, np.ndarray]:
        """``(family code, row())``, see :meth:`System.pack`."""
        return _family(self).code, self.row()


def _family(system: System):
    """The family entry of a system (its class's, looked up in the table)."""
    from .families import family_of

    fam = family_of(type(system))
    if fam is None:
        raise OscillatorError(f"{system.name}: {type(system).__name__} is in no compiled family")
    return fam


def pack(system: System) -> tuple[int, np.ndarray]:
    """The compiled form ``(kind, params (P,))`` of a system's vector field.

    Args:
        system: an oscillator.

    Returns:
        See :meth:`System.pack`.

    Raises:
        OscillatorError: no compiled field, or a subclass that replaces the ``deriv`` of the class
            that defines the packing (its own equations are then not the packed ones).
    """
    from .families import family_of

    cls = type(system)
    fam = family_of(cls)
    owner = next((c for c in cls.__mro__ if "pack" in vars(c) and c is not CompiledSystem
                  or fam is not None and c in fam.systems), System)
    if owner is not System and cls.deriv is not owner.deriv:
        raise OscillatorError(f"{system.name}: {cls.__name__} replaces the deriv of {owner.__name__}; "
                              f"it has no compiled vector field")
    return system.pack()


def compiled_deriv(system: System, x: Any) -> np.ndarray:
    """The vector field of a built-in system through its compiled form (see :func:`pack`).

    Args:
        system: a system with a compiled field.
        x: states, shape ``(..., dim)``.

    Returns:
        ``f(x)``, shape ``(..., dim)``.

    Raises:
        OscillatorError: the last axis is not ``dim`` long.
    """
    kind, params, x = _packed_states(system, x)
    return _evaluate()(kind, params, x)


def compiled_jacobian(system: System, x: Any) -> np.ndarray:
    """The Jacobian of a built-in system through its compiled form
    (:func:`swarmsearch.dynamics.jacobians.evaluate_jacobian`).

    Args:
        system: a system with a compiled field.
        x: states, shape ``(..., dim)``.

    Returns:
        ``J[..., i, j] = d f_i / d x_j``, shape ``(..., dim, dim)``.

    Raises:
        OscillatorError: the last axis is not ``dim`` long.
    """
    from ..jacobians import evaluate_jacobian

    kind, params, x = _packed_states(system, x)
    return evaluate_jacobian(kind, params, x)


def _packed_states(system: System, x: Any) -> tuple[int, np.ndarray, np.ndarray]:
    """The system's compiled form (packed once, kept on the instance) and ``x`` as float64 states.

    Raises:
        OscillatorError: the last axis of ``x`` is not ``dim`` long.
    """
    packed = system.__dict__.get("_packed")
    if packed is None:
        packed = system.pack() + (system.dim,)
        object.__setattr__(system, "_packed", packed)
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != packed[2]:
        raise OscillatorError(f"{system.name}: states of shape {x.shape}, expected (..., {system.dim})")
    return packed[0], packed[1], x


def _evaluate():
    """:func:`swarmsearch.dynamics.fields.evaluate`, imported on first use (numba loads then)."""
    global _EVALUATE
    if _EVALUATE is None:
        from ..fields import evaluate

        _EVALUATE = evaluate
    return _EVALUATE


_EVALUATE = None
