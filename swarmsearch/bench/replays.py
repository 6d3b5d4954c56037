"""``bench --replays``: a replay page per scenario, planner and team size, of the first seed.

A bench row keeps metrics and a coverage curve, not the robots' paths. With ``--replays`` the bench
runs, after its jobs, the first seed (``seed`` 0) of each configuration whose row is ok once more, in
this process, with the same scenario variant, duration and seed value as the row, records it as
``swarmsearch run`` does, and writes

* ``replays/<name>/`` — the run folder (``trajectory.npz``, ``summary.json``; ``swarmsearch view``
  reads it), and
* ``replays/<name>.html`` — its replay page (:func:`swarmsearch.replay.write_page`),

``<name>`` being ``<scenario>-<planner>-<robots>`` made file-safe. The simulator is deterministic for a
seed, so the replay is the row's own run; :func:`find_replays` links a page only where its run folder's
scenario hash, seed and duration are the row's. A ``policy:`` planner gets no replay (its run needs
the policy's worker); neither does a failed row.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import slug
from .jobs import Job
from .policy import is_policy

__all__ = ["REPLAYS", "find_replays", "replay_name", "write_replays"]

#: The replays' folder under the bench's output folder.
REPLAYS = "replays"
#: Samples a replay records at most (as ``swarmsearch run`` by default).
SAMPLES = 4000


def replay_name(scenario: str, planner: str, robots: int) -> str:
    """The file-safe name of a configuration's replay (its folder, and its page with ``.html``)."""
    return slug(f"{scenario}-{planner}-{robots}")


def _first_seeds(jobs: list[Job], rows: list[dict]) -> list[Job]:
    ok = {(r["scenario"], r["planner"], r["robots"], r["seed"]) for r in rows if r.get("status") == "ok"}
    return [j for j in jobs if j.seed_index == 0 and j.key in ok and not is_policy(j.planner)]


def write_replays(out, jobs: list[Job], rows: list[dict]) -> list[Path]:
    """Run and write the replay of each configuration's first seed (see the module); return the pages."""
    from .. import __version__
    from ..replay import write_page
    from ..sim.run_folder import write_run_folder
    from ..sim.simulator import Simulator

    pages = []
    for job in _first_seeds(jobs, rows):
        variant = job.variant()
        steps = int(round(job.duration / variant.sim.dt))
        every = max(1, steps // SAMPLES)
        sim = Simulator(variant, n_envs=1, seed=job.seed)
        traj = sim.run(steps, record_every=every)
        name = replay_name(*job.key[:3])
        folder = Path(out) / REPLAYS / name
        write_run_folder(folder, sim, traj, seed=job.seed, record_every=every, version=__version__)
        pages.append(write_page(folder, folder.with_name(f"{name}.html")))
    return pages


def find_replays(out, rows: list[dict]) -> dict[tuple[str, str, int], str]:
    """``{(scenario, planner, robots): page path relative to out}`` of the replay pages in ``out``
    that are the runs of these rows (each first seed's scenario hash, seed value and duration)."""
    found = {}
    for r in rows:
        if r.get("status") != "ok" or r.get("seed") != 0:
            continue
        name = replay_name(r["scenario"], r["planner"], r["robots"])
        folder = Path(out) / REPLAYS / name
        page = folder.with_name(f"{name}.html")
        if not page.is_file():
            continue
        try:
            s = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(s, dict) and s.get("scenario_hash") == r.get("scenario_hash") and \
                s.get("seed") == r.get("seed_value") and isinstance(s.get("duration"), (int, float)) and \
                math.isclose(s["duration"], float(r.get("duration") or 0.0), rel_tol=1e-9):
            found[(r["scenario"], r["planner"], r["robots"])] = f"{REPLAYS}/{page.name}"
    return found
