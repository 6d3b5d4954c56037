"""Checks of the Python API's arguments (:class:`~swarmsearch.sim.simulator.Simulator`, the
PettingZoo and vector envs): a :class:`~swarmsearch.errors.SwarmsearchError` naming the argument,
never a numpy or Python error from deep inside, and never a silent conversion (``n_envs=1.5``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import SwarmsearchError

__all__ = ["whole", "bounded_whole", "number", "seed_value", "real_array", "fits_in_memory", "reset_options", "agent_name",
           "generator_hint", "checked_already", "MAX_SEED"]

#: Seeds are whole numbers in ``[0, MAX_SEED)`` (the entropy a SeedSequence keeps without loss).
MAX_SEED = 2**128


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def whole(name: str, value: Any, minimum: int = 0) -> int:
    """``value`` as an int: an int (or a float with an integral value) ``>= minimum``.

    Raises:
        SwarmsearchError: ``"<name> must be a whole number >= <minimum>, got <value>"``.
    """
    ok = _is_int(value) or (isinstance(value, (float, np.floating)) and math.isfinite(value)
                            and float(value).is_integer())
    if not ok or value < minimum:
        raise SwarmsearchError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def bounded_whole(name: str, value: Any, minimum: int, limit_name: str) -> int:
    """:func:`whole`, and at most the limit ``limit_name`` of :data:`swarmsearch.config.budget.LIMITS`
    (a keyword that allocates or loops: ``patch``, ``render_size``, ``substeps``, ``tail``).

    Raises:
        SwarmsearchError: naming ``name`` and ``SWARMSEARCH_MAX_<LIMIT_NAME>``.
    """
    from ..limits import limit

    v = whole(name, value, minimum)
    if v > limit(limit_name):
        raise SwarmsearchError(f"{name} = {v}, over the limit of {limit(limit_name):g} "
                               f"(SWARMSEARCH_MAX_{limit_name.upper()})")
    return v


def number(name: str, value: Any, low: float | None = None, high: float | None = None) -> float:
    """``value`` as a finite float within ``[low, high]``.

    Raises:
        SwarmsearchError: not a real number, not finite or out of range, naming ``name``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SwarmsearchError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (low is not None and v < low) or (high is not None and v > high):
        lo = "" if low is None else f" >= {low:g}"
        hi = "" if high is None else f"{' and' if lo else ''} <= {high:g}"
        raise SwarmsearchError(f"{name} must be a finite number{lo}{hi}, got {value!r}")
    return v


def seed_value(name: str, value: Any) -> int:
    """A seed: a whole number in ``[0, MAX_SEED)``.

    Raises:
        SwarmsearchError: naming ``name``.
    """
    if not _is_int(value) or not 0 <= value < MAX_SEED:
        raise SwarmsearchError(f"{name} must be a whole number in [0, 2**128), got {value!r}")
    return int(value)


def generator_hint(value: Any) -> str:
    """``" (a numpy Generator is not a seed: ...)"`` for a Generator or RandomState, else ``""``.

    Seeds are whole numbers: a Generator would be consumed by every reset that reads it, so it is
    refused rather than drawn from; pass ``int(rng.integers(2**63))`` to seed from one."""
    if isinstance(value, (np.random.Generator, np.random.RandomState, np.random.SeedSequence)):
        return " (a numpy Generator is not a seed: pass one drawn from it, e.g. int(rng.integers(2**63)))"
    return ""


def reset_options(value: Any, strict: bool = True) -> bool:
    """``reset(options=...)``: ``None`` or a dict whose key ``"replay"`` is a bool (or 0 / 1); returns it.
    ``strict``: no other key (the vector env); else other keys are ignored (PettingZoo's api_test
    passes some to the parallel env).

    Raises:
        SwarmsearchError: naming ``options``.
    """
    from collections.abc import Mapping

    if value is None:
        return False
    if not isinstance(value, Mapping):
        raise SwarmsearchError(f"options must be a dict or None, got {type(value).__name__}")
    unknown = [k for k in value if k != "replay"]
    if unknown and strict:
        raise SwarmsearchError(f"reset options: unknown key {unknown[0]!r}; the only option is 'replay'")
    replay = value.get("replay", False)
    if not (isinstance(replay, (bool, np.bool_)) or (_is_int(replay) and replay in (0, 1))):
        raise SwarmsearchError(f"options['replay'] must be True or False, got {replay!r}")
    return bool(replay)


def agent_name(value: Any) -> str:
    """An agent name must be a string (a list or other unhashable value is refused naming ``agent``).

    Raises:
        SwarmsearchError: naming ``agent``.
    """
    if not isinstance(value, str):
        raise SwarmsearchError(f"agent must be an agent name (a string), got {type(value).__name__}")
    return value


def real_array(name: str, value: Any, shape: tuple[int, ...], low: float | None = None,
               high: float | None = None) -> np.ndarray:
    """``value`` as a float array broadcast to ``shape``: real (not string, complex or object),
    finite, within ``[low, high]``.

    Raises:
        SwarmsearchError: naming ``name``.
    """
    a = np.asarray(value)
    if a.dtype.kind not in "biuf":
        raise SwarmsearchError(f"{name} must be an array of real numbers, got dtype {a.dtype}")
    a = a.astype(float, copy=False)
    if a.shape != shape:
        try:
            a = np.ascontiguousarray(np.broadcast_to(a, shape))
        except ValueError:
            raise SwarmsearchError(f"{name} must have shape {shape} (or broadcast to it), got {a.shape}") from None
    if a.size:
        lo, hi = a.min(), a.max()  # NaN fails both comparisons below
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise SwarmsearchError(f"{name} must be finite")
        if (low is not None and lo < low) or (high is not None and hi > high):
            raise SwarmsearchError(f"{name} must lie in [{low:g}, {high:g}], got values in [{lo:g}, {hi:g}]")
    return a


def fits_in_memory(name: str, value: Any, nbytes: float) -> None:
    """Refuse arrays of about ``nbytes`` that this machine's memory cannot hold (before allocating
    them; the scenario's own budget is :func:`swarmsearch.config.budget.check_run`).

    Raises:
        SwarmsearchError: ``"<name>=<value>: the arrays would need about ... GiB, more than ..."``.
    """
    import os

    try:
        total = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return
    if nbytes > total:
        raise SwarmsearchError(f"{name}={value}: the arrays would need about {nbytes / 2**30:.3g} GiB, more than "
                               f"this machine's {total / 2**30:.3g} GiB of memory")


def checked_already(a, n_envs: int, n_robots: int) -> bool:
    """Whether ``a`` has the form :meth:`~swarmsearch.sim.simulator.Simulator.advance` takes: a C-contiguous
    float64 ``(E, N)`` array (its values are the caller's to keep finite and in range; a type check of
    well under a microsecond, no pass over the values)."""
    return type(a) is np.ndarray and a.dtype == np.float64 and a.shape == (n_envs, n_robots) \
        and a.flags.c_contiguous
