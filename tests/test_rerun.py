"""``swarmsearch run ... --rerun FILE.rrd`` (swarmsearch.rerun_log), read back with the Rerun SDK.

The recording is read with ``rerun.chunk.RrdReader`` (the SDK's own reader of ``.rrd`` files); the
tests that need the SDK skip, saying why, where the ``rerun`` extra is not installed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _sdk():
    try:
        import rerun
    except ImportError:
        pytest.skip('rerun-sdk is not installed (pip install "swarmsearch[rerun]")')
    if not hasattr(rerun, "chunk") or not hasattr(rerun.chunk, "RrdReader"):
        pytest.skip(f"rerun-sdk {rerun.__version__} has no rerun.chunk.RrdReader to read a recording back")
    return rerun


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """yard-team for 20 s (a target found at 15.8 s): ``(run_dir, rrd, {entity: [(time_ns, row), ...]})``."""
    rr = _sdk()
    root = tmp_path_factory.mktemp("rerun")
    out, rrd = root / "run", root / "runs" / "yard.rrd"
    assert main(["run", "yard-team", "--duration", "20", "--out", str(out), "--rerun", str(rrd), "--quiet"]) == 0
    rows: dict = defaultdict(list)
    for chunk in rr.chunk.RrdReader(str(rrd)).store().stream().to_chunks():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column("time").cast("int64").to_pylist() if "time" in names else [None] * batch.num_rows
        data = {n: batch.column(n).to_pylist() for n in names if n != "time" and not n.startswith("rerun.")}
        for i, when in enumerate(times):
            rows[chunk.entity_path].append((when, {n: v[i] for n, v in data.items()}))
    for v in rows.values():
        v.sort(key=lambda r: -1 if r[0] is None else r[0])
    return out, rrd, rows


def _at(rows, entity: str, ns: int) -> dict:
    """The row of ``entity`` logged at exactly ``ns``."""
    hit = [r for when, r in rows[entity] if when == ns]
    assert len(hit) == 1, (entity, ns, len(hit))
    return hit[0]


def test_the_recording_has_the_arena_robots_paths_targets_and_events(recording):
    _, rrd, rows = recording
    for entity in ("/world", "/world/arena/boundary", "/world/arena/obstacles", "/world/robots", "/world/headings",
                   "/world/paths/now", "/world/targets", "/coverage", "/events"):
        assert entity in rows, (entity, sorted(rows)[:20])
    boundary = rows["/world/arena/boundary"][0][1]["LineStrips2D:strips"][0]
    assert boundary[0] == boundary[-1] and len(boundary) >= 5  # a closed polygon
    assert len(rows["/world/arena/obstacles"][0][1]["LineStrips2D:strips"]) >= 3
    assert 100_000 < rrd.stat().st_size < 5_000_000


def test_a_robot_is_logged_where_the_trajectory_has_it(recording):
    out, _, rows = recording
    z = np.load(out / "trajectory.npz")
    t, pos = z["t"], z["positions"][:, 0]
    temporal = [(when, r) for when, r in rows["/world/robots"] if when is not None]
    assert len(temporal) == len(t)  # every recorded sample (no decimation for this run)
    for i in (0, len(t) // 3, len(t) - 1):
        ns = int(round(t[i] * 1e9))
        logged = np.asarray(_at(rows, "/world/robots", ns)["Points2D:positions"])
        assert logged.shape == pos[i].shape
        assert np.array_equal(logged, pos[i].astype(np.float32)), (t[i], logged[3], pos[i, 3])


def _path_at(rows, ns: int) -> list[np.ndarray]:
    """Each robot's path as the viewer shows it at ``ns``: the latest rows of done, recent and now, joined."""
    parts = []
    for level in ("done", "recent", "now"):
        before = [r for when, r in rows[f"/world/paths/{level}"] if when is not None and when <= ns]
        parts.append(before[-1]["LineStrips2D:strips"])
    joined = []
    for n in range(len(parts[0])):
        path = list(parts[0][n])
        for part in parts[1:]:
            assert part[n][0] == path[-1]  # each part starts where the one before ends
            path += part[n][1:]
        joined.append(np.asarray(path))
    return joined


def test_paths_grow_with_time_and_are_the_path_so_far(recording):
    out, _, rows = recording
    z = np.load(out / "trajectory.npz")
    t, pos = z["t"], z["positions"][:, 0].astype(np.float32)
    for entity in ("/world/paths/done", "/world/paths/recent", "/world/paths/now"):
        assert entity in rows
    assert len([w for w, _ in rows["/world/paths/now"] if w is not None]) == len(t)
    for i in (1, 7, len(t) // 2, len(t) // 2 + 13, len(t) - 1):
        path = _path_at(rows, int(round(t[i] * 1e9)))
        for n in range(pos.shape[1]):
            assert np.array_equal(path[n], pos[:i + 1, n]), (i, n)
    # the three parts hold far fewer points than a whole path per sample would
    points = sum(len(s) for e in ("done", "recent", "now") for _, r in rows[f"/world/paths/{e}"]
                 for s in r.get("LineStrips2D:strips") or [])
    assert points < pos.shape[1] * len(t) ** 2 / 20


def test_targets_turn_found_and_the_events_are_timed(recording):
    out, _, rows = recording
    summary = json.loads((out / "summary.json").read_text())
    target = next(tg for tg in summary["envs"][0]["targets"] if tg["found"] is not None)
    k, found = target["index"], target["found"]
    texts = {(when, r["TextLog:text"][0]) for when, r in rows["/events"]}
    assert (int(round(found * 1e9)), f"target {k} found by robot {target['found_by']}") in texts
    assert any("starts searching" in text for _, text in texts)
    z = np.load(out / "trajectory.npz")
    t = z["t"]
    before, after = t[t < found][-1], t[t >= found][0]
    colour = lambda when: _at(rows, "/world/targets", int(round(when * 1e9)))["Points2D:colors"][k]  # noqa: E731
    assert colour(before) != colour(after)
    assert _at(rows, "/world/targets", int(round(after * 1e9)))["Points2D:positions"][k] == \
        pytest.approx(summary["envs"][0]["targets"][k]["position"], abs=1e-5)
    coverage = [r["Scalars:scalars"][0] for when, r in rows["/coverage"]]
    assert coverage[-1] == pytest.approx(summary["coverage"][0], abs=1e-9) and coverage == sorted(coverage)


def test_a_bad_recording_name_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["run", "open-square", "--rerun", str(tmp_path / "run.txt"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarmsearch: error: ") and "--rerun" in err and ".rrd" in err and err.count("\n") == 1
    assert not (tmp_path / "r").exists()


def test_without_the_sdk_run_fails_naming_the_extra_before_it_simulates(tmp_path):
    code = ("import sys\nsys.modules['rerun'] = None\nfrom swarmsearch.cli import main\n"
            "sys.exit(main(sys.argv[1:]))")
    run = subprocess.run([sys.executable, "-c", code, "run", "yard-team", "--duration", "5000", "--rerun", "x.rrd",
                          "--out", "run", "--quiet"], cwd=tmp_path, capture_output=True, text=True, timeout=60,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    err = run.stderr.strip().splitlines()
    assert run.returncode == 2 and len(err) == 1 and "Traceback" not in run.stderr, run.stderr
    assert err[0].startswith("swarmsearch: error: --rerun: needs rerun-sdk") and 'swarmsearch[rerun]' in err[0]
    assert not (tmp_path / "run").exists() and not (tmp_path / "x.rrd").exists()
