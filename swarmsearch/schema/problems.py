"""Validation of raw file data against a schema type, reported as one line per problem.

:func:`validate` runs pydantic on a TOML-shaped dict and turns each error into
``"<file>: <dotted.path>: <message>"`` with the wording of the scenario format
(``robots[0].speed: must be >= 0, got -1.0``, ``sim.dtt: unknown key 'dtt' (did you mean 'dt'?)``).
"""

from __future__ import annotations

import dataclasses
import functools
import re
import typing
from typing import Annotated, Any, Literal, Mapping, Union

from pydantic import Tag, TypeAdapter, ValidationError
from typing_extensions import is_typeddict

from ..errors import did_you_mean

__all__ = ["validate", "field_path", "type_name", "problem_lines"]

_TAG = re.compile(r"^<.+>$")


@functools.lru_cache(maxsize=None)
def _adapter(tp: Any) -> TypeAdapter:
    return TypeAdapter(tp)


def validate(tp: Any, data: Any, file: str) -> tuple[Any, list[str]]:
    """Validate ``data`` as ``tp``.

    Args:
        tp: a schema type (e.g. :class:`~swarmsearch.schema.spec.Scenario`).
        data: the TOML-shaped dict.
        file: how the source is named in messages.

    Returns:
        ``(value, [])`` when valid, else ``(None, problems)``, one line per problem.
    """
    try:
        return _adapter(tp).validate_python(data), []
    except ValidationError as e:
        return None, problem_lines(tp, e, file)


#: Problems worded one by one (a "did you mean" each); the rest of a hostile file are counted in one line.
MAX_PROBLEMS = 200


def problem_lines(tp: Any, error: ValidationError, file: str) -> list[str]:
    """The lines of a pydantic error, in the order pydantic found them (at most :data:`MAX_PROBLEMS`,
    then one line counting the others)."""
    out = []
    errors = error.errors(include_url=False)
    for err in errors[:MAX_PROBLEMS]:
        loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and _TAG.match(p)))
        out.append(f"{file}: {field_path(loc) or '<top>'}: {_message(tp, err)}")
    if len(errors) > MAX_PROBLEMS:
        out.append(f"{file}: <top>: and {len(errors) - MAX_PROBLEMS} more problems")
    return out


def field_path(loc: tuple) -> str:
    """``("robots", 0, "heading", "gain")`` -> ``"robots[0].heading.gain"``."""
    s = ""
    for part in loc:
        s = f"{s}[{part}]" if isinstance(part, int) else (f"{s}.{part}" if s else str(part))
    return s


def type_name(value: Any) -> str:
    """TOML-flavoured name of a Python value's type (for messages)."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple)):
        return "array"
    if isinstance(value, Mapping):
        return "table"
    return type(value).__name__


def _got(value: Any) -> str:
    if isinstance(value, (Mapping, list, tuple)):
        return type_name(value)
    return f"{type_name(value)} {value!r}"


def _message(tp: Any, err: Mapping[str, Any]) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    loc = err["loc"]
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        key = str(loc[-1])
        return f"unknown key {key!r}{did_you_mean(key, _keys_at(tp, loc[:-1]))}"
    if kind == "missing":
        return "required"
    if kind in ("float_type", "float_parsing"):
        return f"expected a number, got {_got(value)}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return f"expected an integer, got {_got(value)}"
    if kind == "bool_type":
        return f"expected a boolean, got {_got(value)}"
    if kind == "string_type":
        return f"expected a string, got {_got(value)}"
    if kind == "finite_number":
        return f"must be finite, got {value!r}"
    if kind == "value_error" and isinstance(ctx.get("error"), ValueError):
        return str(ctx["error"])
    for name, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if kind == {"gt": "greater_than", "ge": "greater_than_equal", "lt": "less_than",
                    "le": "less_than_equal"}[name]:
            return f"must be {op} {ctx[name]:g}, got {value!r}"
    if kind == "literal_error":
        options = _literal_at(tp, loc)
        opts = ", ".join(repr(c) for c in options)
        if not isinstance(value, str):
            return f"expected one of {opts}, got {_got(value)}"
        return f"unknown value {value!r}{did_you_mean(value, options)}; choose one of {opts}"
    if kind in ("dataclass_type", "dict_type", "model_type", "typed_dict_type", "model_attributes_type"):
        return f"expected a table, got {type_name(value)}"
    if kind in ("tuple_type", "list_type"):
        return f"expected an array, got {_got(value)}"
    if kind in ("too_short", "too_long"):
        n = _fixed_length_at(tp, loc)
        actual = len(value) if isinstance(value, (list, tuple)) else ctx.get("actual_length")
        if n is not None:
            return f"expected {n} numbers, got {actual}"
        return err["msg"]
    if kind == "one_of":
        return f"{err['msg']}, got {_got(value)}"
    return err["msg"]


# -- the type at an error location ---------------------------------------------------------------


def _strip(tp: Any) -> Any:
    """``Annotated[T, ...]`` -> ``T``; ``Optional[T]`` -> ``T``."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin is Union:
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) == 1:
                tp = args[0]
            else:
                return tp
        else:
            return tp


def _tag(tp: Any) -> str | None:
    if typing.get_origin(tp) is Annotated:
        for meta in typing.get_args(tp)[1:]:
            if isinstance(meta, Tag):
                return meta.tag
    return None


def _step(tp: Any, part: Any) -> Any:
    tp = _strip(tp)
    if dataclasses.is_dataclass(tp):
        fields = getattr(tp, "__pydantic_fields__", {})
        return fields[part].annotation if part in fields else None
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is Union:
        for member in args:
            if _tag(member) == part:
                return member
        return None
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return args[0]
        return args[part] if isinstance(part, int) and part < len(args) else None
    if origin in (dict, Mapping):
        return args[1] if args else None
    if is_typeddict(tp):
        return typing.get_type_hints(tp, include_extras=True).get(part)
    return None


def _type_at(tp: Any, loc: tuple) -> Any:
    for part in loc:
        if tp is None:
            return None
        tp = _step(tp, part)
    return tp


def _keys_at(tp: Any, loc: tuple) -> list[str]:
    t = _strip(_type_at(tp, loc))
    if dataclasses.is_dataclass(t):
        return [f.name for f in dataclasses.fields(t) if f.name != "source"]
    if t is not None and is_typeddict(t):
        return list(typing.get_type_hints(t))
    return []


def _literal_at(tp: Any, loc: tuple) -> tuple[str, ...]:
    t = _strip(_type_at(tp, loc))
    return typing.get_args(t) if typing.get_origin(t) is Literal else ()


def _fixed_length_at(tp: Any, loc: tuple) -> int | None:
    t = _strip(_type_at(tp, loc))
    if typing.get_origin(t) is tuple:
        args = typing.get_args(t)
        if not (len(args) == 2 and args[1] is Ellipsis):
            return len(args)
    return None
