"""The field tables of ``docs/scenario-format.md``, generated from the schema.

Each table sits between marker comments naming a schema table::

    <!-- schema:SimSpec -->
    | key | type | default | unit | allowed | meaning |
    ...
    <!-- /schema:SimSpec -->

``python -m swarmsearch.config.doc_tables`` rewrites the text between the markers;
``python -m swarmsearch.config.doc_tables --check`` exits 1 when the committed file differs from
the schema (the test suite runs the same comparison).
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import re
import sys
import typing
from typing import Annotated, Any, Literal, Union

from typing_extensions import is_typeddict

__all__ = ["DOC", "TABLES", "render", "rewrite", "main"]

#: The document with the tables.
DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "scenario-format.md"
_MARK = re.compile(r"(<!-- schema:(\w+) -->\n)(.*?)(<!-- /schema:\2 -->)", re.S)


def _tables() -> dict[str, type]:
    from ..schema import patrol, preset, spec, suite

    return {"Scenario": spec.Scenario, "ArenaSpec": spec.ArenaSpec, "SimSpec": spec.SimSpec,
            "RobotGroupSpec": spec.RobotGroupSpec, "HeadingSpec": spec.HeadingSpec, "DriveSpec": spec.DriveSpec,
            "StrategySpec": spec.StrategySpec,
            "TargetSpec": spec.TargetSpec, "MotionSpec": patrol.MotionSpec, "VdpObstacleSpec": spec.VdpObstacleSpec,
            "PatrolSpec": patrol.PatrolSpec, "IntruderSpec": patrol.IntruderSpec,
            "SearchSpec": spec.SearchSpec, "CommsSpec": spec.CommsSpec, "CouplingSpec": spec.CouplingSpec,
            "Preset": preset.Preset, "PlannerSpec": preset.PlannerSpec, "PresetComms": preset.PresetComms,
            "Suite": suite.Suite, "BodyVariant": suite.BodyVariant}


#: Names of the schema tables a marker may name.
TABLES = ("Scenario", "ArenaSpec", "SimSpec", "RobotGroupSpec", "HeadingSpec", "DriveSpec", "StrategySpec", "TargetSpec",
          "MotionSpec", "VdpObstacleSpec", "SearchSpec", "CommsSpec", "CouplingSpec", "PatrolSpec", "IntruderSpec",
          "Preset", "PlannerSpec", "PresetComms", "Suite", "BodyVariant")


def _meta(tp: Any) -> list[Any]:
    """Metadata of ``Annotated`` layers (also under ``Optional``)."""
    out: list[Any] = []
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            args = typing.get_args(tp)
            out += list(args[1:])
            tp = args[0]
        elif origin is Union and type(None) in typing.get_args(tp) and len(typing.get_args(tp)) == 2:
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        else:
            return out


def _strip(tp: Any) -> Any:
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin is Union and type(None) in typing.get_args(tp) and len(typing.get_args(tp)) == 2:
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        else:
            return tp


def _extra(items: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for m in items:
        extra = getattr(m, "json_schema_extra", None)
        if isinstance(extra, dict):
            out.update(extra)
    return out


def type_name(tp: Any) -> str:
    """How a field type reads in the tables (``float``, ``point``, ``array of polygons``, ...)."""
    doc = _extra(_meta(tp)).get("doc_type")
    if doc:
        return doc
    t = _strip(tp)
    if t is float:
        return "float"
    if t is int:
        return "integer"
    if t is bool:
        return "bool"
    if t is str or typing.get_origin(t) is Literal:
        return "string"
    if dataclasses.is_dataclass(t) or is_typeddict(t):
        return "table"
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            inner = type_name(args[0])
            return {"table": "array of tables", "float": "array of numbers", "integer": "array of integers",
                    "string": "array of strings"}.get(inner, f"array of {inner}" if inner.startswith("`")
                                                      else f"array of {inner}s")
        names = [type_name(a) for a in args]
        if names == ["float", "float"]:
            return "point"
        if names == ["point", "point"]:
            return "`[[xmin, ymin], [xmax, ymax]]`"
        if names == ["float", "float", "float"]:
            return "`[cx, cy, r]`"
        if names == ["integer", "integer"]:
            return "`[i, j]` integers"
        return "[" + ", ".join(names) + "]"
    if origin is dict:
        return "table of " + type_name(args[1]).replace("number or array of numbers", "numbers or arrays")
    return str(t)


def _allowed(tp: Any, field_meta: list[Any]) -> str:
    parts = []
    flat = []
    for m in [*field_meta, *_meta(tp)]:
        flat += [m, *getattr(m, "metadata", [])]
    for m in flat:
        for attr, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None and type(m).__name__ in ("Gt", "Ge", "Lt", "Le") and f"{op} {v:g}" not in parts:
                parts.append(f"{op} {v:g}")
    t = _strip(tp)
    if typing.get_origin(t) is Literal:
        parts.append(", ".join(f"`{v}`" for v in typing.get_args(t)))
    elif typing.get_origin(t) is Union:
        for member in typing.get_args(t):
            m = _strip(member)
            if typing.get_origin(m) is Literal:
                parts.append(", ".join(f"`{v}`" for v in typing.get_args(m)))
    return "; ".join(parts) or "—"


def _default(info: Any) -> str:
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if "doc_default" in extra:
        return extra["doc_default"]
    if info.default_factory is not None:
        value = info.default_factory()
        if dataclasses.is_dataclass(value):
            return "defaults below"
    elif info.is_required():
        return "required"
    else:
        value = info.default
    return _literal(value)


def _literal(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, (tuple, list)):
        return "`[]`" if not value else "`" + repr(list(value)) + "`"
    if isinstance(value, dict):
        return "`{}`" if not value else f"`{value}`"
    return f"`{value!r}`"


def _rows(cls: type) -> list[tuple[str, Any, Any]]:
    """``(key, annotation, FieldInfo-like)`` of a table."""
    if is_typeddict(cls):
        from pydantic.fields import FieldInfo

        rows = []
        for key, tp in typing.get_type_hints(cls, include_extras=True).items():
            rows.append((key, tp, FieldInfo.from_annotation(tp)))
        return rows
    return [(k, f.annotation, f) for k, f in cls.__pydantic_fields__.items() if k != "source"]


def render(cls: type) -> str:
    """The markdown table of one schema table."""
    lines = ["| key | type | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
    for key, tp, info in _rows(cls):
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        unit = extra.get("unit") or _extra(_meta(tp)).get("unit") or "—"
        tname = extra.get("doc_type") or type_name(tp)
        desc = (info.description or "").replace("|", "\\|")
        if is_typeddict(cls):
            default = "not set"
        else:
            default = _default(info)
        lines.append(f"| `{key}` | {tname} | {default} | {unit} | {_allowed(tp, info.metadata)} | {desc} |")
    return "\n".join(lines) + "\n"


def rewrite(text: str) -> str:
    """``text`` with every marked table regenerated."""
    tables = _tables()

    def one(m: re.Match) -> str:
        name = m.group(2)
        if name not in tables:
            raise KeyError(f"unknown schema table in marker: {name}")
        return m.group(1) + render(tables[name]) + m.group(4)

    return _MARK.sub(one, text)


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or with ``--check`` compare) the tables of :data:`DOC`."""
    ap = argparse.ArgumentParser(prog="python -m swarmsearch.config.doc_tables", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the file differs from the schema")
    ap.add_argument("path", nargs="?", default=str(DOC))
    args = ap.parse_args(argv)
    path = pathlib.Path(args.path)
    text = path.read_text(encoding="utf-8")
    new = rewrite(text)
    if args.check:
        if new != text:
            print(f"{path}: field tables differ from the schema; run python -m swarmsearch.config.doc_tables",
                  file=sys.stderr)
            return 1
        return 0
    if new != text:
        path.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
