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

__all__ = ["PREFIX", "SB3_ALGORITHMS", "chaotic", "is_policy", "load_policy", "policy_target", "resolve_policy"]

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
        try:
            module = importlib.import_module(target)
        except ImportError as exc:
            raise SwarmsearchError(f"planner {name!r}: cannot import module {target!r} ({exc})") from None
        except (Exception, SystemExit) as exc:
            raise SwarmsearchError(f"planner {name!r}: importing {target} failed: {type(exc).__name__}: {exc}") from None
    act = getattr(module, attr, None)
    if not callable(act):
        raise SwarmsearchError(f"planner {name!r}: {target} has no callable {attr!r}")
    return act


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
