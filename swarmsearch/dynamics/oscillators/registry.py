"""Registry of oscillator families: look up, construct and register systems by name."""

from __future__ import annotations

import dataclasses
from typing import Any

from ...errors import OscillatorError, did_you_mean
from .base import System
from .coupled import Hyperchaos
from .families import FAMILIES

__all__ = ["names", "make", "register", "unregister", "get_class"]

#: The systems of the compiled families, then the coupled network.
_BUILTIN: tuple[type[System], ...] = (*(cls for fam in FAMILIES for cls in fam.systems), Hyperchaos)
_REGISTRY: dict[str, type[System]] = {cls.name: cls for cls in _BUILTIN}


def names() -> list[str]:
    """Registered system names, sorted."""
    return sorted(_REGISTRY)


def get_class(name: str) -> type[System]:
    """The class registered under ``name``.

    Raises:
        OscillatorError: unknown name (with a did-you-mean hint).
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise OscillatorError(
            f"unknown oscillator {name!r}{did_you_mean(name, _REGISTRY)}; choose from {', '.join(names())}"
        )
    return _REGISTRY[name]


def make(name: str, **params: Any) -> System:
    """Construct a registered system with parameters by name.

    Args:
        name: registered name, e.g. ``"lorenz"``.
        **params: parameter overrides, e.g. ``rho=28``.

    Returns:
        The system instance.

    Raises:
        OscillatorError: unknown name, unknown parameter name, or an invalid value.
    """
    cls = get_class(name)
    valid = cls.param_names()
    for key in params:
        if key not in valid:
            listing = ", ".join(valid) if valid else "(none)"
            raise OscillatorError(
                f"{name}: unknown parameter {key!r}{did_you_mean(key, valid)}; valid parameters: {listing}"
            )
    try:
        return cls(**params)
    except OscillatorError:
        raise
    except (TypeError, ValueError) as exc:
        raise OscillatorError(f"{name}: {exc}") from None


def register(name: str, cls: type[System], *, overwrite: bool = False) -> None:
    """Register a user system.

    Args:
        name: the name to use with :func:`make`.
        cls: a frozen dataclass subclass of :class:`System`.
        overwrite: allow replacing an existing entry.

    Raises:
        OscillatorError: ``cls`` is not a System dataclass, or the name is taken.
    """
    if not isinstance(name, str) or not name:
        raise OscillatorError(f"oscillator name must be a non-empty string, got {name!r}")
    if not (isinstance(cls, type) and issubclass(cls, System) and dataclasses.is_dataclass(cls)):
        raise OscillatorError(f"{name}: {cls!r} is not a dataclass subclass of swarmsearch.dynamics.oscillators.System")
    if name in _REGISTRY and _REGISTRY[name] in _BUILTIN and _REGISTRY[name] is not cls:
        raise OscillatorError(f"oscillator {name!r} is built in and cannot be replaced")
    if name in _REGISTRY and _REGISTRY[name] is not cls and not overwrite:
        raise OscillatorError(f"oscillator {name!r} is already registered (pass overwrite=True to replace it)")
    _REGISTRY[name] = cls


def unregister(name: str) -> None:
    """Remove a user-registered system (built-in systems cannot be removed).

    Raises:
        OscillatorError: unknown name, or a built-in system.
    """
    cls = get_class(name)
    if cls in _BUILTIN:
        raise OscillatorError(f"oscillator {name!r} is built in and cannot be unregistered")
    del _REGISTRY[name]
