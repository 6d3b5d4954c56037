"""The former ``backend`` argument: the step is compiled whatever it says."""

from __future__ import annotations

import os
import warnings

from ..errors import SwarmsearchError, did_you_mean

__all__ = ["BACKENDS", "resolve_backend"]

#: Accepted values of the former ``backend`` argument: the step is compiled whatever it says.
BACKENDS = ("numba", "auto", "numpy")


def resolve_backend(backend: str | None = None) -> str:
    """The step backend: always ``"numba"`` (the compiled step is the only step).

    Args:
        backend: one of :data:`BACKENDS` or ``None``; ``"numpy"`` (the removed numpy step) is
            accepted with a ``DeprecationWarning`` and runs the compiled step, which gives the same
            results to rounding.

    Raises:
        SwarmsearchError: an unknown name.
    """
    source = "backend"
    if backend is None:
        backend, source = os.environ.get("SWARMSEARCH_BACKEND", "").strip() or "numba", "SWARMSEARCH_BACKEND"
    if backend not in BACKENDS:
        raise SwarmsearchError(f"{source}: unknown backend {backend!r}{did_you_mean(str(backend), BACKENDS)}; "
                               f"choose from {', '.join(BACKENDS)}")
    if backend == "numpy":
        warnings.warn(f"{source}='numpy': the numpy step was removed; the compiled step runs (same results "
                      "to rounding)", DeprecationWarning, stacklevel=3)
    return "numba"
