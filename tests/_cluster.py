"""What the cluster tests share: a small sweep, a policy that lets a test kill the worker running it
at a known moment, and processes started in their own process groups, ended by those ids."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from _rooms import room_toml

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = room_toml(duration=2.0)

# ``act`` drives the robots at full speed, the controllers' own turns (the chaotic robot, bit for
# bit). The first call that finds ``armed`` in the marks folder renames it ``held-<pid>`` (atomic:
# one job takes it) and waits until that file is gone: the test sees which process runs that job,
# and kills it then. ``crash`` kills its own worker for teams of two robots, on every attempt.
POLICY = '''
import os
import signal
import time
from pathlib import Path

import numpy as np

MARKS = Path({marks!r})


def _full_speed(obs):
    a = np.zeros(obs.shape[:2] + (2,))
    a[..., 0] = 1.0
    return a


def act(obs):
    held = MARKS / f"held-{{os.getpid()}}"
    try:
        os.rename(MARKS / "armed", held)
    except FileNotFoundError:
        pass
    else:
        end = time.monotonic() + 60.0
        while held.exists() and time.monotonic() < end:
            time.sleep(0.01)
    return _full_speed(obs)


def crash(obs):
    if obs.shape[1] == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return _full_speed(obs)
'''


def write_sweep(folder: Path) -> tuple[Path, Path, Path]:
    """``(scenario, policy file, marks folder)`` in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    marks = folder / "marks"
    marks.mkdir(exist_ok=True)
    scenario = folder / "room.toml"
    scenario.write_text(SCENARIO)
    policy = folder / "policy.py"
    policy.write_text(POLICY.format(marks=str(marks)))
    return scenario, policy, marks


def sweep_args(scenario: Path, policy: Path, out: Path, callable_: str = "act", seeds: int = 3) -> list[str]:
    """A bench of 2 team sizes x ``seeds`` seeds driven by the policy."""
    return ["bench", str(scenario), "--planners", f"policy:{policy}:{callable_}", "--robots", "1,2",
            "--seeds", str(seeds), "--out", str(out), "--quiet", "--no-plots"]


def rows(out: Path) -> list[dict]:
    """``results.csv`` without the wall time (the only column that differs between runs)."""
    with open(out / "results.csv") as fh:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(fh)]


def runs(out: Path) -> list[dict]:
    """The runs of ``results.json``."""
    return json.loads((out / "results.json").read_text())["runs"]


def journal_lines(out: Path) -> int:
    return len((out / "journal.jsonl").read_text().splitlines())


def wait_held(marks: Path, timeout: float = 60.0) -> int:
    """The pid of the process holding the policy's token (waits for it)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        held = list(marks.glob("held-*"))
        if held:
            return int(held[0].name.split("-", 1)[1])
        time.sleep(0.01)
    raise AssertionError(f"no job took the token in {marks} within {timeout} s")


def release(marks: Path) -> None:
    """Let a held job go on (its process may be dead already)."""
    for p in marks.glob("held-*"):
        p.unlink(missing_ok=True)


class Killer(threading.Thread):
    """Arms the token, waits for the job that takes it, kills its process (SIGKILL), releases it."""

    def __init__(self, marks: Path):
        super().__init__(daemon=True)
        self.marks, self.pid, self.error = marks, None, None
        (marks / "armed").touch()

    def run(self) -> None:
        try:
            self.pid = wait_held(self.marks)
            os.kill(self.pid, signal.SIGKILL)
        except BaseException as exc:  # reported by the test
            self.error = exc
        finally:
            time.sleep(0.2)
            release(self.marks)


def env(**extra: str) -> dict:
    """This environment, the repository first on the path (workers import this checkout)."""
    path = os.pathsep.join([str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else []))
    out = {k: v for k, v in os.environ.items() if k != "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"}  # "0": one node only
    return {**out, "PYTHONPATH": path, **extra}


class Group:
    """Processes started in process groups of their own, ended by those groups' ids; also any
    process whose command line holds ``tag`` (a folder unique to this group, which e.g. the worker
    processes of a Ray node name), however it was reparented."""

    def __init__(self, tag: str):
        self.tag = tag
        self.procs: list[subprocess.Popen] = []

    def start(self, cmd: list[str], log: Path, **kw) -> subprocess.Popen:
        fh = open(log, "ab")
        p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=True, **kw)
        fh.close()
        self.procs.append(p)
        return p

    def _pids(self) -> set[int]:
        groups = {p.pid for p in self.procs}
        found = set()
        tag = self.tag.encode()
        for d in Path("/proc").iterdir():
            if not d.name.isdigit() or int(d.name) == os.getpid():
                continue
            try:
                stat = (d / "stat").read_text().rsplit(")", 1)[1].split()
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if stat[0] != "Z" and (int(stat[2]) in groups or tag in cmd):
                found.add(int(d.name))
        return found

    def stop(self, grace: float = 3.0) -> list[int]:
        """End everything; returns the pids still alive afterwards (none, normally)."""
        for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 5.0)):
            pids = self._pids()
            for pid in pids:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + wait
            while time.monotonic() < end and self._pids():
                time.sleep(0.05)
        for p in self.procs:
            try:
                p.wait(timeout=1)
            except subprocess.TimeoutExpired:
                pass
        return sorted(self._pids())


def python() -> str:
    return sys.executable


#: :meth:`Group.stop`'s grace for a Ray node: its processes (``gcs_server``, ``raylet``, the agents) are
#: still there 5 s after SIGTERM (measured), so a longer grace only waits for the SIGKILL that ends them.
RAY_GRACE = 0.5


#: What a Ray process reads to find its token or to turn tokens off: not inherited by the tests' clusters.
RAY_AUTH_VARS = ("RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH", "RAY_AUTH_MODE")


def ray_env(home: Path, **extra: str) -> dict:
    """:func:`env` for a Ray command run as a user on a machine whose home is ``home`` (its token, if
    any, in ``home/.ray/auth_token``), none of this process's Ray token settings."""
    base = {k: v for k, v in env().items() if k not in RAY_AUTH_VARS}
    return {**base, "HOME": str(home), "RAY_USAGE_STATS_ENABLED": "0", **extra}


def ray_token(home: Path) -> Path:
    """A cluster token made as ``docs/cluster.md`` says (``ray get-auth-token --generate``), in ``home``."""
    home.mkdir(parents=True, exist_ok=True)
    made = subprocess.run([python(), "-m", "ray.scripts.scripts", "get-auth-token", "--generate"],
                          env=ray_env(home), capture_output=True, text=True, timeout=60)
    token = home / ".ray" / "auth_token"
    assert made.returncode == 0 and token.is_file(), made.stderr[-2000:]
    assert made.stdout.strip() == token.read_text().strip()
    return token
