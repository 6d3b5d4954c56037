"""The results journal and the files rewritten from it.

Every finished job appends one JSON line to ``DIR/journal.jsonl`` (flushed and fsynced), so an
interrupted run loses no finished row. ``results.csv`` and ``results.json`` are rewritten from the
rows through a temporary file and :func:`os.replace`, so they are never half written. A torn last
line (a process killed while writing) is ignored on reading; so is a line that is not UTF-8 JSON,
with a warning naming its line number (its job runs again on ``--resume``).

While a bench writes ``DIR`` it holds an exclusive lock on ``DIR/.lock`` (``fcntl.flock``, released
by the kernel when the process ends, however it ends): a second bench on the same ``DIR`` fails at
once with an error naming the folder, so two benches never mix their rows in the tables. A bench that
finishes removes ``.lock`` (one killed leaves it, unlocked, for the next to take).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from pathlib import Path

from ..errors import SwarmsearchError
from ..files import check_regular, read_bytes, write_text
from .jobs import COLUMNS, KEY

#: Largest journal read on ``--resume`` (a row is a few kB; a bench has at most 100,000 jobs).
JOURNAL_BYTES = 2e9

__all__ = ["Journal", "row_key", "atomic_write", "write_csv", "format_value"]


def row_key(row: dict) -> tuple:
    """``(scenario, planner, robots, seed)`` of a row."""
    return tuple(row[k] for k in KEY)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same directory and ``os.replace``
    (:func:`swarmsearch.files.write_text`): a failed write leaves the old file and no temporary one."""
    write_text(path, text)


def format_value(v) -> str:
    """CSV text of a value: empty for None / NaN, ``repr``-exact floats."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def write_csv(path: Path, rows: list[dict]) -> None:
    """Rewrite ``results.csv`` (the :data:`~swarmsearch.bench.jobs.COLUMNS`) atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([format_value(r.get(c)) for c in COLUMNS])
    atomic_write(path, buf.getvalue())


class Journal:
    """Append-only JSON-lines record of finished jobs in ``out``.

    Args:
        out: the results directory (created).
        resume: read the rows already there; without it an existing non-empty journal is an error.

    Raises:
        SwarmsearchError: results exist and ``resume`` is false.
    """

    NAME = "journal.jsonl"

    def __init__(self, out: Path, resume: bool):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.path = self.out / self.NAME
        self.rows: dict[tuple, dict] = {}
        self._lock = _lock(self.out)
        if os.path.lexists(self.path):  # a FIFO or device in its place: refused, not opened (appends would hang)
            try:
                check_regular(self.path, str(self.path), _fail(self.path), what="a journal file",
                              max_bytes=JOURNAL_BYTES, env=None)
            except BaseException:
                self.close()
                raise
        if self.path.exists() and self.path.stat().st_size > 0:
            if not resume:
                self.close()
                raise SwarmsearchError(f"{self.out}: holds results already; pass --resume to complete them "
                                       f"or choose another --out")
            self.rows = self.read(self.path)
            self._heal()

    @staticmethod
    def read(path: Path) -> dict[tuple, dict]:
        """Rows by key (the last line of a key wins); a torn line is skipped."""
        rows: dict[tuple, dict] = {}
        blob = read_bytes(path, str(path), _fail(path), what="a journal file", max_bytes=JOURNAL_BYTES, env=None)
        lines = blob.split(b"\n")
        bad: list[int] = []
        for n, raw in enumerate(lines, 1):
            if not raw.strip():
                continue
            try:
                row = json.loads(raw.decode("utf-8"))
            except (ValueError, RecursionError):  # not UTF-8, not JSON, nested too deep
                if n < len(lines) - 1 or raw.endswith(b"}"):  # not merely a torn last line
                    bad.append(n)
                continue
            key = row_key(row) if isinstance(row, dict) and all(k in row for k in KEY) else None
            if key is None or not all(_key_part(v) for v in key) or \
                    any(isinstance(row.get(c), (list, dict)) for c in COLUMNS):
                bad.append(n)
                continue
            rows[key] = row
        if bad:
            where = ",".join(map(str, bad[:5])) + (",..." if len(bad) > 5 else "")
            many = len(bad) > 1
            print(f"swarmsearch: warning: {path}:{where}: {len(bad)} line{'s' if many else ''} not "
                  f"{'rows' if many else 'a row'} (not UTF-8 JSON, or no valid key); skipped (their jobs run "
                  f"again), {len(rows)} rows kept", file=sys.stderr)
        return rows

    def _heal(self) -> None:
        """End a torn last line so the next append starts on a line of its own."""
        with open(self.path, "rb+") as fh:
            fh.seek(0, os.SEEK_END)
            if fh.tell():
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":
                    fh.write(b"\n")

    def close(self) -> None:
        """Release the folder's lock."""
        if self._lock is not None:
            try:  # removed while still held: a bench that opened it since finds it gone and takes a new one
                os.unlink(self.out / ".lock")
            except OSError:
                pass
            self._lock.close()
            self._lock = None

    def append(self, row: dict) -> None:
        """Record a finished row durably."""
        line = json.dumps(row, allow_nan=False, default=_plain)
        data = memoryview((line + "\n").encode("utf-8"))
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:  # unbuffered: a write cut short by a full disk is seen here, and cut off again
            end = os.lseek(fd, 0, os.SEEK_END)
            while data:
                data = data[os.write(fd, data):]
            os.fsync(fd)
        except OSError as exc:
            os.ftruncate(fd, end)  # no torn line: the journal stays whole, the row runs again on --resume
            raise OSError(exc.errno, exc.strerror, str(self.path)) from exc
        finally:
            os.close(fd)
        self.rows[row_key(row)] = row


def _key_part(v) -> bool:
    """Whether ``v`` may be part of a row's key: a string, a whole number or ``None``."""
    return v is None or isinstance(v, str) or (isinstance(v, int) and not isinstance(v, bool))


def _fail(path: Path):
    """``fail(field, message)`` of :mod:`swarmsearch.files` for ``path``."""
    return lambda field, message: SwarmsearchError(f"{path}: {field}: {message}")


def _lock(out: Path):
    """An exclusive lock on ``out/.lock``, held by the returned open file.

    Raises:
        SwarmsearchError: another process holds it.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return None
    path = out / ".lock"
    if os.path.lexists(path):
        check_regular(path, str(path), _fail(path), what="a lock file", max_bytes=None)
    while True:
        fh = open(path, "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise SwarmsearchError(f"{out}: another bench is writing this folder; wait for it to finish "
                                   "or choose another --out") from None
        try:  # the file locked is still the one named .lock (a finished bench removes it before releasing it)
            same = os.path.samestat(os.fstat(fh.fileno()), os.stat(path))
        except OSError:
            same = False
        if same:
            break
        fh.close()
    try:  # unbuffered: nothing is left to flush (and fail again) on close
        os.ftruncate(fh.fileno(), 0)
        os.write(fh.fileno(), f"{os.getpid()}\n".encode())
    except OSError as exc:  # a full disk: no lock, no bench
        try:
            os.unlink(path)
        except OSError:
            pass
        fh.close()
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    return fh


def _plain(v):
    if hasattr(v, "tolist"):
        return v.tolist()
    raise TypeError(f"not JSON-able: {type(v).__name__}")
