"""The bench's progress display: jobs done, failed and started again, and the time left.

On a terminal it is a :mod:`tqdm` bar (``37/1000 [00:12<05:10, 3.1job/s, failed=1, retried=2]``);
elsewhere (a batch job's log, a pipe) one line every ``period`` seconds, the first after ``period``
(``bench: 37/1000 jobs done, 1 failed, 2 retried, 5m10s left``), so short runs print nothing.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_left"]


def format_left(seconds: float) -> str:
    """``1h02m``, ``5m10s``, ``42s``: the time left, rounded to what a person reads."""
    s = int(round(max(seconds, 0.0)))
    if s >= 3600:
        return f"{s // 3600}h{(s % 3600) // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class Progress:
    """Counts finished rows and shows them.

    Args:
        total: jobs to run now.
        stream: where to write (default ``sys.stderr``).
        bar: a tqdm bar (a terminal) or plain lines.
        period: seconds between plain lines.
    """

    def __init__(self, total: int, stream: TextIO | None = None, bar: bool = True, period: float = 30.0):
        self.total, self.done, self.failed, self.retried = int(total), 0, 0, 0
        self.stream = stream if stream is not None else sys.stderr
        self.period = float(period)
        self._t0 = time.monotonic()
        self._last = self._t0
        self._bar = None
        if bar:
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - tqdm is in the dev extra
                pass
            else:
                self._bar = tqdm(total=self.total, unit="job", leave=False, mininterval=0.5, file=self.stream)

    def update(self, row: dict) -> None:
        """Count one finished row (its ``status`` and ``attempts``)."""
        self.done += 1
        self.failed += row.get("status") != "ok"
        self.retried += int(row.get("attempts") or 1) > 1
        if self._bar is not None:
            if self.failed or self.retried:
                self._bar.set_postfix(failed=self.failed, retried=self.retried, refresh=False)
            self._bar.update(1)
            return
        now = time.monotonic()
        if now - self._last >= self.period:
            self._last = now
            print(self.line(now), file=self.stream, flush=True)

    def left(self, now: float | None = None) -> float:
        """Seconds left at the rate so far (``inf`` before the first row)."""
        now = time.monotonic() if now is None else now
        if self.done == 0:
            return float("inf")
        return (now - self._t0) / self.done * (self.total - self.done)

    def line(self, now: float | None = None) -> str:
        """The plain progress line."""
        left = self.left(now)
        return (f"bench: {self.done}/{self.total} jobs done, {self.failed} failed, {self.retried} retried, "
                + (f"{format_left(left)} left" if left != float("inf") else "time left unknown"))

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
