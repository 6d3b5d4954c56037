"""Files read within bounds, and files written whole or not at all.

Every file the package reads (scenarios, suites, presets, bench journals, policy files) goes through
:func:`read_bytes` (:func:`read_text` for text, :func:`read_toml` for TOML): it must be a regular file
(a FIFO, socket or device is refused before it is opened for reading) no larger than the limit its
caller passes (``swarmsearch.config.budget.limit("file_bytes")``, ``SWARMSEARCH_MAX_FILE_BYTES``, for
all but journals); text is UTF-8 without NUL bytes; TOML is nested at most :data:`MAX_DEPTH` levels and
holds no integer beyond 64 bits. Every problem is one line ``<file>: <field>: <problem>``.

Every figure, table and record the package writes goes through a temporary file in the target's own
folder and :func:`os.replace`: a failed write (a full disk, an interrupted process) leaves neither a
truncated file nor the temporary one, and the message names the file that was being written.
"""

from __future__ import annotations

import os
import stat
import sys
import tomllib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["MAX_DEPTH", "MAX_INT", "check_regular", "read_bytes", "read_text", "read_toml", "replacing", "write_text"]

#: ``fail(field, message)``: the exception to raise for one problem of a file.
Fail = Callable[[str, str], BaseException]

#: Deepest nesting of tables and arrays in a TOML file the package reads.
MAX_DEPTH = 16
#: Largest integer magnitude in a TOML file the package reads (a 64-bit integer).
MAX_INT = 2**63 - 1


#: The variable that sets the size limit of the files read (``swarmsearch.config.budget.limit("file_bytes")``).
FILE_BYTES_ENV = "SWARMSEARCH_MAX_FILE_BYTES"


def _env_name(env: str | None) -> str:
    return f" ({env})" if env else ""


def check_regular(path: str | os.PathLike, file: str, fail: Fail, *, what: str = "a .toml file",
                  max_bytes: float | None, env: str | None = FILE_BYTES_ENV) -> os.stat_result:
    """The ``stat`` of ``path`` when it is a regular file of at most ``max_bytes`` bytes (``None``:
    no size limit; ``env`` names the variable that sets it in messages), else raise
    ``fail("file", ...)``. Nothing is opened."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise fail("file", "no such file") from None
    except ValueError:  # an embedded NUL byte
        raise fail("file", "not a valid path (it holds a NUL byte)") from None
    except OSError as e:
        raise fail("file", f"cannot be read ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise fail("file", f"is a directory, expected {what}")
    if not stat.S_ISREG(st.st_mode):
        raise fail("file", f"not a regular file (a FIFO, socket or device), expected {what}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise fail("file", f"{st.st_size} bytes, over the limit of {max_bytes:g}{_env_name(env)}")
    return st


def read_bytes(path: str | os.PathLike, file: str, fail: Fail, *, what: str = "a .toml file",
               max_bytes: float, env: str | None = FILE_BYTES_ENV) -> bytes:
    """The content of the regular file ``path``, read within ``max_bytes`` bytes (see
    :func:`check_regular`); ``file`` names it in messages.

    Raises:
        what ``fail("file", message)`` returns: not a regular file, too large or unreadable.
    """
    check_regular(path, file, fail, what=what, max_bytes=max_bytes, env=env)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)  # non-blocking: a FIFO put in its place since the check does not hang
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise fail("file", f"not a regular file (a FIFO, socket or device), expected {what}")
            with os.fdopen(fd, "rb", closefd=False) as fh:
                blob = fh.read(int(min(max_bytes, sys.maxsize - 1)) + 1)
        finally:
            os.close(fd)
    except FileNotFoundError:
        raise fail("file", "no such file") from None
    except OSError as e:
        raise fail("file", f"cannot be read ({e.strerror or e})") from None
    if len(blob) > max_bytes:
        raise fail("file", f"over the limit of {max_bytes:g} bytes{_env_name(env)}")
    return blob


def read_text(path: str | os.PathLike, file: str, fail: Fail, *, what: str = "a .toml file",
              max_bytes: float, env: str | None = FILE_BYTES_ENV) -> str:
    """The UTF-8 text of the regular file ``path`` (a leading byte-order mark removed), read by
    :func:`read_bytes`.

    Raises:
        what ``fail("file", message)`` returns: not a regular file, too large, unreadable, binary
        (a NUL byte) or not UTF-8.
    """
    blob = read_bytes(path, file, fail, what=what, max_bytes=max_bytes, env=env)
    if b"\x00" in blob:
        raise fail("file", "not a text file (binary content)")
    try:
        text = blob.decode("utf-8")
    except UnicodeDecodeError as e:
        raise fail("file", f"not UTF-8 text (byte 0x{blob[e.start]:02x} at offset {e.start})") from None
    return text.removeprefix("\ufeff")  # a byte-order mark, as some editors write: not part of the text


def read_toml(path: str | os.PathLike, file: str, fail: Fail, *, what: str = "a .toml file",
              max_bytes: float, env: str | None = FILE_BYTES_ENV) -> dict:
    """The tables of the TOML file ``path``, read by :func:`read_text`; nested at most
    :data:`MAX_DEPTH` levels, integers within :data:`MAX_INT`.

    Raises:
        what ``fail(field, message)`` returns (field ``file``, ``syntax``, or the value's path).
    """
    text = read_text(path, file, fail, what=what, max_bytes=max_bytes, env=env)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise fail("syntax", f"TOML syntax error: {e}") from None
    except RecursionError:
        raise fail("syntax", f"nested deeper than Python can parse (at most {MAX_DEPTH} levels are allowed)") from None
    problem = too_big(data)
    if problem is not None:
        raise fail(*problem)
    return data


def too_big(value: Any, field: str = "", depth: int = 0) -> tuple[str, str] | None:
    """``(field, message)`` of the first value nested deeper than :data:`MAX_DEPTH` or an integer
    beyond :data:`MAX_INT`, else ``None``."""
    if depth > MAX_DEPTH:
        return (field or "file", f"nested deeper than {MAX_DEPTH} levels")
    if isinstance(value, bool):
        return None
    if isinstance(value, int) and abs(value) > MAX_INT:
        return (field or "file", f"integer of {len(str(abs(value)))} digits, beyond 64 bits")
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for k, v in items:
        sub = f"{field}[{k}]" if isinstance(k, int) else (f"{field}.{k}" if field else str(k))
        found = too_big(v, sub, depth + 1)
        if found is not None:
            return found
    return None


@contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer the format from it still
    do); on leaving the block it is flushed to disk and moved onto ``path``, or removed on failure.

    Raises:
        OSError: the write failed; ``filename`` is ``path`` (not the temporary file).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.errno is not None and exc.filename in (None, str(tmp), tmp):
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    """``text`` to ``path`` (UTF-8, ``\\n`` line ends untranslated) through :func:`replacing`."""
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
