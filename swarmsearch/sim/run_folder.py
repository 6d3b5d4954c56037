"""A run's folder: ``trajectory.npz`` and ``summary.json``, as ``swarmsearch run`` writes them.

The replay page (:mod:`swarmsearch.replay`), the Rerun recording (:mod:`swarmsearch.rerun_log`) and
``swarmsearch view`` read such a folder; ``run`` and ``bench --replays`` write one with
:func:`write_run_folder`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..files import replacing, write_text
from .recording import Trajectory
from .summary import run_summary

__all__ = ["write_run_folder"]


def write_run_folder(out, sim, traj: Trajectory, *, seed, record_every: int, wall_time: float | None = None,
                     version: str | None = None) -> dict:
    """Write ``out/trajectory.npz`` and ``out/summary.json`` of the run ``sim`` made, recorded as ``traj``.

    Every file goes through a temporary file and ``os.replace``: a full disk leaves no truncated file.

    Args:
        out: the folder (created); sim: the simulator after the run; traj: its recorded samples;
        seed, record_every, wall_time, version: the run's setting, for ``summary.json``.

    Returns:
        The summary (what ``summary.json`` holds).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    g, scenario = sim.grid, sim.scenario
    with replacing(out / "trajectory.npz") as tmp:
        np.savez_compressed(tmp, t=traj.t, positions=traj.positions, headings=traj.headings,
                            coverage=traj.coverage, found=traj.found, target_positions=traj.target_positions,
                            covered=sim.covered.reshape(sim.n_envs, g.ny, g.nx),
                            free=g.free_mask.reshape(g.ny, g.nx), origin=g.origin, cell_size=g.cell_size,
                            # for the replay page (swarmsearch.replay): who knew what, and the scenario it drew
                            **({} if traj.known is None else {"known": traj.known}),
                            scenario=np.array(json.dumps(scenario.to_dict())))
    summary = run_summary(sim, seed=seed, record_every=record_every, wall_time=wall_time, version=version)
    write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
