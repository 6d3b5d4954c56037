"""The first run from an empty numba cache: the README's main job, and its compile with and without the helper.

Each round, in fresh processes, each from an empty ``NUMBA_CACHE_DIR`` of its own:

- ``run_s``: the README's main job, ``swarmsearch run yard-team --plot ... --animate ...``, wall time, and
  ``compile_s``, the seconds it printed after ``compiling the step for ...``;
- ``warm_helper_s``, ``warm_alone_s``: the wall time of loading the scenario and of
  :func:`swarmsearch.sim.warm.warm` with its helper process and without it (the same code, one process);
  ``load_s`` the load's part (its checks compile their kernels).

The configurations alternate within a round, so that a shared machine's spells of load meet them all.

Usage: ``python benchmarks/first_run.py [--rounds 2] [--scenario yard-team]``
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

WARM = ("import time, sys\nt0 = time.perf_counter()\nimport swarmsearch as ss\nfrom swarmsearch.sim.warm import warm\n"
        "sc = ss.load_scenario(sys.argv[1])\nt1 = time.perf_counter()\nw = warm(sc, helper=sys.argv[2] == '1')\n"
        "print(t1 - t0, time.perf_counter() - t0, w.helper)\n")


def _cold_env(folder: str) -> dict:
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = folder
    return env


def readme_job(scenario: str) -> dict:
    """Wall time of the README's main job from an empty cache, and the compile seconds it printed."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [shutil.which("swarmsearch") or "swarmsearch", "run", scenario, "--out", f"{tmp}/run",
               "--plot", f"{tmp}/run.png", "--animate", f"{tmp}/run.gif"]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, env=_cold_env(f"{tmp}/cache"), capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
    said = re.search(r"\.\.\. (\d+) s", res.stderr)
    return {"run_s": round(wall, 1), "compile_s": int(said.group(1)) if said else None}


def warm_job(scenario: str, helper: bool) -> dict:
    """Load and :func:`~swarmsearch.sim.warm.warm` ``scenario`` from an empty cache in a fresh process."""
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run([sys.executable, "-c", WARM, scenario, "1" if helper else "0"],
                             env=_cold_env(f"{tmp}/cache"), capture_output=True, text=True, check=True)
    load, total, status = res.stdout.split()
    return {"load_s": round(float(load), 1), "total_s": round(float(total), 1), "helper_status": status}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--scenario", default="yard-team")
    a = ap.parse_args()
    rounds = []
    for _ in range(a.rounds):
        row = readme_job(a.scenario)
        helped, alone = warm_job(a.scenario, True), warm_job(a.scenario, False)
        row.update(warm_helper_s=helped["total_s"], warm_alone_s=alone["total_s"], load_s=helped["load_s"],
                   helper_status=helped["helper_status"], load_average=round(os.getloadavg()[0], 2))
        rounds.append(row)
    print(json.dumps({"scenario": a.scenario, "cores": os.cpu_count(), "rounds": rounds}, indent=1))


if __name__ == "__main__":
    main()
