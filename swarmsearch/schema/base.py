"""Building blocks of the schema: the model configuration and the strict scalar types.

Every file table is a frozen pydantic dataclass declared with :func:`spec`: unknown keys are
errors, and scalars are strict (a string is never read as a number, a boolean is never a number,
an integer is accepted where a float is expected and becomes a float). Arrays may be given as
lists or tuples; they are stored as tuples.
"""

from __future__ import annotations

from typing import Annotated, Any, Callable, Literal, Union

from pydantic import AfterValidator, ConfigDict, Discriminator, Field, Tag
from pydantic.dataclasses import dataclass

__all__ = ["CONFIG", "spec", "Number", "Integer", "Bool", "Text", "Point", "Polygon", "Numbers",
           "one_of", "TAG", "at_least", "unit"]

#: The configuration shared by every table.
CONFIG = ConfigDict(extra="forbid")

#: A finite number; an integer is accepted and stored as a float; a boolean is rejected.
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
def _int64(value: int) -> int:
    """An integer within 64 bits (what TOML holds; a dict given in code may carry more)."""
    if not -2**63 <= value < 2**63:
        raise ValueError(f"an integer of {value.bit_length()} bits, beyond the 64-bit range")
    return value


#: An integer within 64 bits (a float or a boolean is rejected).
Integer = Annotated[int, Field(strict=True), AfterValidator(_int64)]
#: ``true`` or ``false``.
Bool = Annotated[bool, Field(strict=True)]
#: A string.
Text = Annotated[str, Field(strict=True)]
#: ``[x, y]`` [m].
Point = tuple[Number, Number]
#: ``[[x, y], ...]``; at least 3 points (validity is a geometry check of the loader).
Polygon = Annotated[tuple[Point, ...], Field(json_schema_extra={"doc_type": "polygon"})]
#: An array of numbers.
Numbers = tuple[Number, ...]

#: Marks the branches of :func:`one_of` in error locations (they are left out of field paths).
TAG = "<{}>"


def spec(cls: type) -> type:
    """Declare a frozen, strict table of the schema (a pydantic dataclass)."""
    return dataclass(frozen=True, config=CONFIG)(cls)


def one_of(branches: dict[str, tuple[Any, Callable[[Any], bool]]], message: str, doc_type: str) -> Any:
    """A union whose branch is chosen by the kind of input, so that errors name one branch only.

    Args:
        branches: ``{name: (type, accepts(value) -> bool)}``, tried in order.
        message: the error when no branch accepts the value.
        doc_type: how the type is named in the docs' field tables.

    Returns:
        An annotated type for a field.
    """

    def choose(value: Any) -> str | None:
        for name, (_, accepts) in branches.items():
            if accepts(value):
                return TAG.format(name)
        return None

    members = tuple(Annotated[tp, Tag(TAG.format(name))] for name, (tp, _) in branches.items())
    return Annotated[Union[members], Discriminator(choose, custom_error_type="one_of",
                                                   custom_error_message=message),
                     Field(json_schema_extra={"doc_type": doc_type})]


def is_array(value: Any) -> bool:
    """A list or tuple (how TOML arrays arrive)."""
    return isinstance(value, (list, tuple))


def is_text(value: Any) -> bool:
    """A string."""
    return isinstance(value, str)


def choices(*names: str) -> Any:
    """``Literal[names]`` (an enumeration of strings)."""
    return Literal[names]  # type: ignore[valid-type]


def at_least(n: int, what: str):
    """A validator: a sequence of at least ``n`` items (``what``: the message)."""
    from pydantic import AfterValidator
    from pydantic_core import PydanticCustomError

    def check(items: tuple) -> tuple:
        if len(items) < n:
            raise PydanticCustomError("too_few", what + ", got {count}", {"count": len(items)})
        return items

    return AfterValidator(check)


def unit(name: str) -> dict[str, str]:
    """The ``json_schema_extra`` of a field measured in ``name`` (the docs' unit column)."""
    return {"unit": name}

