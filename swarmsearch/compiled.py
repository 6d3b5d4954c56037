"""Calling compiled code: a numba kernel bound to the machine code of its first call's types."""

from __future__ import annotations

import hashlib
import os
import pathlib
import sys

__all__ = ["BoundKernel", "step_cache_is_cold"]


def step_cache_is_cold() -> bool:
    """Whether numba's disk cache holds no compiled step kernel yet (a fresh install or cache): the first
    run then compiles for a minute or so before it moves. Reads the cache folder only; compiles nothing.

    The step's bodies are cached as ``kernels._core_<family>-<line>.py<ver>.nbi`` beside
    ``swarmsearch/sim/kernels.py``, or, under ``NUMBA_CACHE_DIR`` when that is set (by the user, or by
    ``import swarmsearch`` for a read-only install), in numba's folder for that source folder,
    ``<NUMBA_CACHE_DIR>/sim_<sha1 of the folder's path>``."""
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    try:
        return not any(_step_cache_place().glob(f"kernels._core_*.{tag}.nbi"))
    except OSError:
        return True


def _step_cache_place() -> pathlib.Path:
    """The folder numba caches ``swarmsearch/sim/kernels.py``'s kernels in."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sim")
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root:  # numba's UserProvidedCacheLocator: the folder's name, then the sha1 of its absolute path
        return pathlib.Path(root) / f"sim_{hashlib.sha1(here.encode()).hexdigest()}"
    return pathlib.Path(here) / "__pycache__"


class BoundKernel:
    """A compiled kernel called without numba's per-call type dispatch.

    The first call goes through the dispatcher (which compiles, or loads from the disk cache, and
    checks the types); later calls go straight to the machine code compiled for those argument types
    (about 3 µs instead of 10 µs per call for the step's nested tuples of arrays). The caller owns
    every array it passes and keeps their dtypes, dimensions and C layout from call to call; the
    simulator does (its setters make arrays C-contiguous float64).

    Attributes:
        call: the callable to call in a hot loop: this object until the first call, then the machine
            code's entry point itself (``kernel.call(...)`` then skips even this object's Python call,
            about 0.1 µs).
    """

    def __init__(self, dispatcher) -> None:
        self.dispatcher = dispatcher
        self._entry = None
        self.call = self.__call__

    def __getstate__(self) -> dict:
        """Pickled and copied without the entry point (bound again on the first call), and the kernel by
        its import path where it has one.

        numba pickles a dispatcher by value: in another process it is rebuilt as a new function whose
        name (a closure's, such as a step body's) need not be the one its disk cache is filed under, and
        the first call compiled the step again (about 25 s). By name, the other process imports the
        module's own kernel, which loads from the cache.
        """
        func = getattr(self.dispatcher, "py_func", None)
        module, name = getattr(func, "__module__", None), getattr(func, "__qualname__", "")
        if module and "<" not in name and _resolve(module, name) is self.dispatcher:
            return {"kernel": (module, name)}
        return {"dispatcher": self.dispatcher}

    def __setstate__(self, state: dict) -> None:
        self.__init__(_resolve(*state["kernel"]) if "kernel" in state else state["dispatcher"])

    def __call__(self, *args):
        if self._entry is not None:
            return self._entry(*args)
        result = self.dispatcher(*args)
        from numba import typeof

        compiled = self.dispatcher.overloads.get(tuple(typeof(a) for a in args))
        self._entry = self.call = getattr(compiled, "entry_point", None) or self.dispatcher
        return result


def _resolve(module: str, qualname: str):
    """The object ``module.qualname`` (``None`` where the module has no such name)."""
    import importlib

    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    return obj
