"""Policies as planners of the bench: ``policy:FILE.py:CALLABLE``, ``policy:package.module:CALLABLE`` and
``policy:MODEL.zip:ALGORITHM`` (a saved Stable-Baselines3 model, e.g. ``policy:runs/ppo.zip:PPO``).

A policy is a callable ``act(obs) -> actions`` over the :func:`~swarmsearch.environment.vector.vector_env`'s
arrays: ``obs`` ``(E, N, D)`` float32 (the observation layout of
:mod:`swarmsearch.environment.observation`), ``actions`` ``(E, N, 2)`` ``(speed scale, turn)``, clipped
to the action box. The bench runs it on the scenario's own robots — the policy modulates their chaotic
controllers — for the job's duration, and measures it like every planner.

A policy is user code, run in the bench's worker processes: it is accepted from the command line
(``--planners``) and from suite files, never from scenario files (whose ``oscillator`` names only
built-in systems and planners).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import SwarmsearchError

__all__ = ["PREFIX", "SB3_ALGORITHMS", "IMPORT_TIMEOUT", "chaotic", "check_policies", "is_policy", "load_policy",
           "policy_target", "resolve_policy"]

#: The planner names that are policies start with this.
PREFIX = "policy:"


def is_policy(name: str | None) -> bool:
    """Whether a planner name names a policy."""
    return isinstance(name, str) and name.startswith(PREFIX)


def policy_target(name: str) -> tuple[str, str]:
    """``(file or module, callable name)`` of ``policy:TARGET:CALLABLE``.

    Raises:
        SwarmsearchError: not of that form.
    """
    body = name[len(PREFIX):]
    target, sep, attr = body.rpartition(":")
    if not sep or not target or not attr.isidentifier():
        raise SwarmsearchError(f"planner {name!r}: expected policy:FILE.py:CALLABLE or policy:package.module:CALLABLE")
    return target, attr


def resolve_policy(name: str, base: str | os.PathLike | None) -> str:
    """``name`` with a relative ``FILE.py`` made relative to ``base`` (a suite file's folder)."""
    if not is_policy(name) or base is None:
        return name
    target, attr = policy_target(name)
    if target.endswith((".py", ".zip")) and not os.path.isabs(target):
        return f"{PREFIX}{Path(base) / target}:{attr}"
    return name


def load_policy(name: str) -> Callable[[np.ndarray], np.ndarray]:
    """The callable a ``policy:`` planner names (importing its file or module runs its top level).

    Raises:
        SwarmsearchError: malformed name, no such file or module, an import that fails, or no
            callable of that name — one line, naming the planner.
    """
    target, attr = policy_target(name)
    if target.endswith(".zip"):
        return _sb3_policy(name, target, attr)
    if target.endswith(".py"):
        path = Path(target)
        if not os.path.lexists(path):
            raise SwarmsearchError(f"planner {name!r}: no such file {target}")
        mod_name = f"_swarmsearch_policy_{abs(hash(str(path.resolve())))}"
        module = sys.modules.get(mod_name)
        if module is None:
            from ..config.budget import limit
            from ..files import read_text

            # read as every file is (a regular file within SWARMSEARCH_MAX_FILE_BYTES); the text checked is run
            source = read_text(path, target, lambda field, msg: SwarmsearchError(f"planner {name!r}: {field}: {msg}"),
                               what="a .py file", max_bytes=limit("file_bytes"))
            spec = importlib.util.spec_from_file_location(mod_name, path)
            module = importlib.util.module_from_spec(spec)
            try:
                exec(compile(source, str(path), "exec"), module.__dict__)
            except (Exception, SystemExit) as exc:  # a module that calls sys.exit() must not end the bench
                raise SwarmsearchError(f"planner {name!r}: importing {target} failed: "
                                       f"{type(exc).__name__}: {exc}") from None
            sys.modules[mod_name] = module
    else:
        _refuse_stdlib(name, target)  # before any import
        try:
            module = importlib.import_module(target)
        except ImportError as exc:
            raise SwarmsearchError(f"planner {name!r}: cannot import module {target!r} ({exc})") from None
        except (Exception, SystemExit) as exc:
            raise SwarmsearchError(f"planner {name!r}: importing {target} failed: {type(exc).__name__}: {exc}") from None
    act = getattr(module, attr, None)
    if not callable(act):
        raise SwarmsearchError(f"planner {name!r}: {target} has no callable {attr!r}")
    _check_protocol(name, target, module, attr, act)
    return act


def _refuse_stdlib(name: str, target: str) -> None:
    """Refuse ``policy:os:system`` and every other module of the standard library (no policy lives there)."""
    top = target.split(".")[0]
    if not target.endswith((".py", ".zip")) and (top in sys.stdlib_module_names or top in sys.builtin_module_names):
        raise SwarmsearchError(f"planner {name!r}: {top} is a module of Python's standard library, not a policy; "
                               f"a policy is a function act(obs) -> actions defined in a file or module of yours")


def _check_protocol(name: str, target: str, module, attr: str, act) -> None:
    """Refuse what cannot be a policy: a builtin (``os.system``), a module, a callable imported from
    elsewhere (``from subprocess import run``), or one that does not take one argument ``obs``."""
    import inspect

    if inspect.isfunction(act) or inspect.isclass(act):
        kind, home = ("function" if inspect.isfunction(act) else "class"), getattr(act, "__module__", None)
    elif inspect.isfunction(getattr(type(act), "__call__", None)):  # an instance of a class with __call__
        kind, home = "callable object", type(act).__module__
    else:
        what = "a module" if inspect.ismodule(act) else "a builtin" if inspect.isbuiltin(act) else type(act).__name__
        raise SwarmsearchError(f"planner {name!r}: {target}:{attr} is {what}, not a policy; a policy is a "
                               f"function act(obs) -> actions (or a class) defined in {target}")
    if home != module.__name__:
        raise SwarmsearchError(f"planner {name!r}: {target}:{attr} is a {kind} of {home}, imported into "
                               f"{target}; a policy must be defined in the file or module it is named by")
    try:
        inspect.signature(act).bind(None)
    except (TypeError, ValueError):
        raise SwarmsearchError(f"planner {name!r}: {target}:{attr} does not take one argument; a policy is "
                               f"act(obs) -> actions, obs (E, N, D), actions (E, N, 2)") from None


#: Seconds a policy's file or module may take to import when the bench checks it (``check_policies``).
IMPORT_TIMEOUT = 60.0


def _check_child(conn, names: list[str], parent: int) -> None:
    """In a child process: load each policy, reporting ``("ready"|"ok"|"error", value)``."""
    from .executors import _watch_parent

    _watch_parent(parent)
    conn.send(("ready", None))
    for name in names:
        try:
            load_policy(name)
        except SwarmsearchError as exc:
            conn.send(("error", str(exc)))
            return
        except BaseException as exc:  # KeyboardInterrupt raised by the module, and the like
            conn.send(("error", f"planner {name!r}: loading it failed: {type(exc).__name__}: {exc}"))
            return
        conn.send(("ok", name))


def check_policies(names: list[str], timeout: float = IMPORT_TIMEOUT) -> None:
    """Load each policy of ``names`` in a child process, so that a bad one is a one-line error before
    anything runs, and a module that calls ``os._exit`` or sleeps at import cannot end or hang this
    process. A child that dies without a word (``os._exit``) is no verdict: the jobs' workers die the
    same way and are reported as dead workers.

    Raises:
        SwarmsearchError: a policy that cannot be loaded, or whose import took over ``timeout`` s.
    """
    import multiprocessing

    pending = list(dict.fromkeys(names))
    if not pending:
        return
    for name in pending:  # what the name alone refuses needs no child
        _refuse_stdlib(name, policy_target(name)[0])
    ctx = multiprocessing.get_context("spawn")
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_check_child, args=(send, pending, os.getpid()), daemon=True,
                        name="swarmsearch-policy-check")
    child.start()
    send.close()
    try:
        ready = False
        while pending:
            if not recv.poll(timeout if ready else max(timeout, IMPORT_TIMEOUT)):
                if not ready:
                    return  # the child did not even start: left to the jobs' supervision
                raise SwarmsearchError(f"planner {pending[0]!r}: loading it did not finish within {timeout:g} s")
            try:
                kind, value = recv.recv()
            except (EOFError, OSError):
                return  # the child died (os._exit): no verdict
            if kind == "ready":
                ready = True
            elif kind == "error":
                raise SwarmsearchError(value)
            else:
                pending.remove(value)
    finally:
        if child.is_alive():
            child.kill()
        child.join(5)
        recv.close()


#: The Stable-Baselines3 algorithms a saved model may be loaded with (``policy:MODEL.zip:PPO``).
SB3_ALGORITHMS = ("A2C", "DDPG", "PPO", "SAC", "TD3")


def _sb3_policy(name: str, target: str, algorithm: str) -> Callable[[np.ndarray], np.ndarray]:
    """A saved Stable-Baselines3 model as a policy: one shared policy for every robot of every env
    (the layout of :func:`swarmsearch.rl.to_sb3`), deterministic actions."""
    path = Path(target)
    if not os.path.lexists(path):
        raise SwarmsearchError(f"planner {name!r}: no such file {target}")
    from ..files import check_regular

    check_regular(path, target, lambda field, msg: SwarmsearchError(f"planner {name!r}: {field}: {msg}"),
                  what="a .zip file", max_bytes=None)  # a model may be large; a FIFO or device is refused
    if algorithm not in SB3_ALGORITHMS:
        raise SwarmsearchError(f"planner {name!r}: a saved model names its algorithm, one of "
                               f"{', '.join(SB3_ALGORITHMS)} (policy:MODEL.zip:PPO)")
    try:
        import stable_baselines3
    except ImportError:
        raise SwarmsearchError(f"planner {name!r}: loading a saved model needs stable-baselines3: "
                               f'pip install "swarmsearch[rl]"') from None
    try:
        model = getattr(stable_baselines3, algorithm).load(str(path), device="cpu")
    except Exception as exc:
        raise SwarmsearchError(f"planner {name!r}: cannot load {target} as {algorithm}: "
                               f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None
    shape = tuple(model.observation_space.shape or ())

    def act(obs: np.ndarray) -> np.ndarray:
        E, N, D = obs.shape
        if shape != (D,) or tuple(model.action_space.shape or ()) != (2,):
            raise SwarmsearchError(f"planner {name!r}: the model takes observations of shape {shape} and "
                                   f"actions of shape {model.action_space.shape}; the env's are ({D},) and (2,)")
        actions, _ = model.predict(obs.reshape(E * N, D), deterministic=True)
        return np.asarray(actions).reshape(E, N, 2)

    return act


def chaotic(obs: np.ndarray) -> np.ndarray:
    """The neutral policy: full speed, no turn, for every robot — the pure chaotic robots
    (``policy:swarmsearch.bench.policy:chaotic``, a reference and an example)."""
    out = np.zeros(obs.shape[:2] + (2,), dtype=np.float32)
    out[..., 0] = 1.0
    return out
