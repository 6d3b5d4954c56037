"""The bench's progress display: jobs done, failed and started again, and the time left."""

from __future__ import annotations

import io

from swarmsearch.bench.progress import Progress, format_left


def test_plain_lines_count_done_failed_retried_and_the_time_left():
    out = io.StringIO()
    p = Progress(4, stream=out, bar=False, period=0.0)
    p._t0 -= 10.0                                         # 10 s ago
    p.update({"status": "ok", "attempts": 1})
    p.update({"status": "failed", "attempts": 3})
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and lines[0].startswith("bench: 1/4 jobs done, 0 failed, 0 retried, ")
    # 2 jobs in ~10 s: ~10 s for the 2 left
    assert lines[1].startswith("bench: 2/4 jobs done, 1 failed, 1 retried, ") and lines[1].endswith("s left")
    assert 9.5 <= p.left() <= 12.0


def test_plain_lines_wait_for_their_period():
    out = io.StringIO()
    p = Progress(3, stream=out, bar=False, period=3600.0)
    for _ in range(3):
        p.update({"status": "ok"})
    assert out.getvalue() == "" and p.done == 3          # a short run prints nothing


def test_the_bar_shows_failed_and_retried():
    out = io.StringIO()
    p = Progress(5, stream=out, bar=True)
    p.update({"status": "ok", "attempts": 2})
    p.update({"status": "failed", "attempts": 1})
    p._bar.refresh()
    text = out.getvalue()
    p.close()
    assert "2/5" in text and "failed=1" in text and "retried=1" in text


def test_time_left_reads_as_a_person_reads_it():
    assert [format_left(s) for s in (0, 42.4, 310, 3720, -5)] == ["0s", "42s", "5m10s", "1h02m", "0s"]
    assert Progress(3, stream=io.StringIO(), bar=False).line().endswith("time left unknown")
