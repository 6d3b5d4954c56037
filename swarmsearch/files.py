"""Files written whole or not at all.

Every figure, table and record the package writes goes through a temporary file in the target's own
folder and :func:`os.replace`: a failed write (a full disk, an interrupted process) leaves neither a
truncated file nor the temporary one, and the message names the file that was being written.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["replacing", "write_text"]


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
