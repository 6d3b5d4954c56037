"""A full disk, for real: ``run --plot/--animate`` and ``bench`` writing onto a tmpfs that has no
space left give one line (exit 2), leave no temporary file and no truncated PNG, GIF, NPZ, CSV, JSON
or journal line, and ``bench --resume`` after space is freed finishes with every row.

The filesystems are tmpfs mounts made in a mount namespace of the test's own (``unshare -rm``, a
user namespace, else ``unshare -m`` as root); the test is skipped, saying why, only where neither
can be made. The steps run in one Python process inside the namespace (this file run as a script),
which prints what it saw as JSON for the test to check.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from _rooms import room_toml

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = room_toml(duration=3.0, start="[[1.0, 1.0]]")


def _namespace() -> list[str] | None:
    """The command prefix that gives a private mount namespace where tmpfs can be mounted, or None."""
    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return None
    for prefix in (["unshare", "-rm"], ["unshare", "-m"]):
        try:
            res = subprocess.run(prefix + ["sh", "-c", "d=$(mktemp -d) && mount -t tmpfs -o size=64k tmpfs $d"],
                                 capture_output=True, timeout=20)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if res.returncode == 0:
            return prefix
    return None


PREFIX = _namespace()
pytestmark = pytest.mark.skipif(PREFIX is None, reason="no mount namespace here (unshare -rm and unshare -m both "
                                                       "failed): a full filesystem cannot be made")


# ------------------------------------------------------------------------------ inside the namespace


def _fill(folder: Path) -> Path:
    """Write ``folder/filler`` until the filesystem is full."""
    filler = folder / "filler"
    block = b"\0" * 4096
    with open(filler, "wb", buffering=0) as fh:
        try:
            while True:
                fh.write(block)
        except OSError:
            pass
    return filler


def _main(*args: str) -> dict:
    from swarmsearch.cli import main

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = main(list(args))
    return {"rc": rc, "err": err.getvalue().splitlines(), "out": out.getvalue().splitlines()}


def _looks_whole(path: Path) -> str:
    """``"ok"`` when ``path`` is a complete file of its kind, else what is wrong."""
    blob = path.read_bytes()
    kind = path.suffix
    if kind == ".png":
        return "ok" if blob.startswith(b"\x89PNG") and blob[-8:-4] == b"IEND" else "truncated png"
    if kind == ".gif":
        return "ok" if blob.startswith(b"GIF8") and blob.endswith(b";") else "truncated gif"
    if kind == ".json":
        json.loads(blob)
    elif kind == ".jsonl":
        for line in blob.splitlines():
            json.loads(line)
        if blob and not blob.endswith(b"\n"):
            return "torn journal line"
    elif kind == ".csv":
        rows = list(csv.reader(io.StringIO(blob.decode())))
        if not rows or any(len(r) != len(rows[0]) for r in rows):
            return "ragged csv"
    elif kind == ".npz":
        import numpy as np

        with np.load(path) as z:
            [z[k] for k in z.files]
    elif kind == ".html":
        if not blob.rstrip().endswith(b"</html>"):
            return "torn page"
    elif kind not in (".md", "") and path.name != ".lock":
        return f"unexpected file {path.name}"
    return "ok"


def _survey(*folders: Path) -> dict:
    files = sorted(p for f in folders if f.exists() for p in f.rglob("*") if p.is_file() and p.name != "filler")
    return {"temporary": [str(p) for p in files if ".tmp" in p.name],
            "broken": {str(p): w for p in files if (w := _looks_whole(p)) != "ok"},
            "files": [str(p) for p in files]}


def inside(work: Path) -> dict:
    """The steps, in the namespace: two tmpfs mounts, one filled to the last block."""
    full, roomy = work / "full", work / "roomy"
    for d, size in ((full, "2m"), (roomy, "64m")):
        d.mkdir()
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)], check=True)
    sc = work / "room.toml"
    seen: dict = {}
    # run: the trajectory itself on the full disk, then the figure, then the animation
    filler = _fill(full)
    seen["run_out"] = _main("run", str(sc), "--out", str(full / "run"), "--quiet")
    seen["run_plot"] = _main("run", str(sc), "--out", str(roomy / "run"), "--plot", str(full / "fig.png"), "--quiet")
    seen["run_gif"] = _main("run", str(sc), "--out", str(roomy / "run2"), "--animate", str(full / "a.gif"),
                            "--quiet")
    seen["after_run"] = _survey(full, roomy)
    # bench: two of four rows with figures while there is space, the disk filled, resumed (fails), freed, resumed
    filler.unlink()
    bench = ["bench", str(sc), "--executor", "serial", "--seeds", "4", "--out", str(full / "bench"), "--quiet"]
    seen["bench_first"] = _main(*bench, "--max-jobs", "2")
    seen["first_csv"] = (full / "bench" / "results.csv").read_text()
    filler = _fill(full)
    seen["bench_full"] = _main(*bench, "--resume")
    seen["after_full"] = _survey(full)
    seen["csv_when_full"] = (full / "bench" / "results.csv").read_text()
    filler.unlink()
    seen["bench_resumed"] = _main(*bench, "--resume")
    seen["after_resume"] = _survey(full)
    seen["rows"] = list(csv.DictReader(open(full / "bench" / "results.csv")))
    reference = ["bench", str(sc), "--executor", "serial", "--seeds", "4", "--out", str(roomy / "ref"), "--quiet",
                 "--no-plots"]
    seen["reference"] = _main(*reference)
    seen["reference_rows"] = list(csv.DictReader(open(roomy / "ref" / "results.csv")))
    return seen


# ------------------------------------------------------------------------------ the test


@pytest.fixture(scope="module")
def seen(tmp_path_factory) -> dict:
    work = tmp_path_factory.mktemp("disk")
    (work / "room.toml").write_text(SCENARIO)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    res = subprocess.run([*PREFIX, sys.executable, __file__, str(work)], cwd=work, env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.splitlines()[-1])


def _no_space(result: dict, where: str) -> None:
    """Exit 2 and one line naming the file being written, which ends in ``where``."""
    assert result["rc"] == 2, result
    assert len(result["err"]) == 1, result["err"]
    line = result["err"][0]
    assert line.startswith("swarmsearch: error: /") and line.endswith(": No space left on device"), line
    assert where in line, line


def test_run_on_a_full_disk_gives_one_line_and_no_partial_file(seen):
    _no_space(seen["run_out"], "/full/run/trajectory.npz:")
    _no_space(seen["run_plot"], "/full/fig.png:")
    _no_space(seen["run_gif"], "/full/a.gif:")
    after = seen["after_run"]
    assert after["temporary"] == [] and after["broken"] == {}
    names = sorted(Path(p).relative_to(Path(p).parents[1]).as_posix() for p in after["files"])
    # nothing on the full disk; the runs whose figure failed kept their whole trajectory and summary
    assert names == ["run/summary.json", "run/trajectory.npz", "run2/summary.json", "run2/trajectory.npz"]


def test_bench_on_a_full_disk_fails_in_one_line_and_resumes_with_every_row(seen):
    assert seen["bench_first"]["rc"] == 0 and "2/4 rows" in seen["bench_first"]["out"][-1]
    _no_space(seen["bench_full"], "/full/bench/")
    after = seen["after_full"]
    assert after["temporary"] == [] and after["broken"] == {}, after
    # the table is the last whole version: the first run's, or one with a row finished since
    first = seen["first_csv"].splitlines()
    assert seen["csv_when_full"].splitlines()[:len(first)] == first
    resumed = seen["bench_resumed"]
    assert resumed["rc"] == 0 and resumed["err"] == [] and "4/4 rows" in resumed["out"][-1], resumed
    final = seen["after_resume"]
    assert final["temporary"] == [] and final["broken"] == {}
    names = {Path(p).name for p in final["files"]}
    assert {"results.csv", "results.json", "report.md", "journal.jsonl", "room-coverage.png"} <= names, names
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]  # noqa: E731
    assert len(seen["rows"]) == 4 and strip(seen["rows"]) == strip(seen["reference_rows"])


if __name__ == "__main__":  # the steps inside the namespace
    print(json.dumps(inside(Path(sys.argv[1]))))
