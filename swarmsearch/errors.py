"""Exception types. Every user-facing error is a :class:`SwarmsearchError`; the CLI prints
its message on one line and exits with status 2."""

from __future__ import annotations

__all__ = ["SwarmsearchError", "ScenarioError", "OscillatorError", "IntegrationError", "did_you_mean", "slug",
           "printable", "error_line", "MAX_LINE"]


class SwarmsearchError(ValueError):
    """Base class of the errors a user can cause by bad input."""


class ScenarioError(SwarmsearchError):
    """A scenario is invalid. The message names the file and the field:
    ``scenarios/x.toml: arena.obstacles[1].polygon: self-intersecting``.

    Attributes:
        problems: every problem found, one line each (the message joins them).
    """

    def __init__(self, message: str, problems: list[str] | None = None):
        super().__init__(message)
        self.problems = list(problems) if problems else [message]


class OscillatorError(SwarmsearchError):
    """Unknown oscillator, unknown or non-finite parameter, wrong state length."""


class IntegrationError(SwarmsearchError):
    """The integration produced a non-finite or overflowing state."""


def did_you_mean(name: str, choices) -> str:
    """``" (did you mean 'lorenz'?)"`` or ``""`` when nothing is close."""
    import difflib

    close = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def slug(name: str, default: str = "scenario") -> str:
    """A file-name part made from ``name``: runs of characters other than ``A-Z a-z 0-9 _ . -``
    become ``_``, leading dots, dashes and underscores are dropped, at most 80 characters
    (``"../../etc"`` -> ``"etc"``, ``"/abs/dir"`` -> ``"abs_dir"``); ``default`` when nothing is left.
    Output paths are built from it, never from a raw name."""
    import re

    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).lstrip("._-")[:80].rstrip(".")
    return s or default


def printable(text: str) -> str:
    """``text`` safe for a terminal: control characters (ANSI escapes, carriage returns, NUL) written
    as ``\\x1b``-style escapes."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


#: Most characters of one error or warning line the command line prints (the rest is counted, not shown).
MAX_LINE = 400


def error_line(text: str, limit: int = MAX_LINE) -> str:
    """``text`` on one line, :func:`printable`, cut to ``limit`` characters with a suffix saying how
    many were cut (an error quoting a 200,000-character value stays readable)."""
    line = printable(" ".join(str(text).splitlines()))
    if len(line) <= limit:
        return line
    keep = max(limit - 40, 1)
    return f"{line[:keep]} ... ({len(line) - keep} more characters cut)"
