"""The body metrics of summary.json and the bench rows: contacts, time at the turn bound, missed detections."""

from __future__ import annotations

import numpy as np

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim.summary import bench_events, run_summary

REAL = {
    "name": "real", "arena": {"boundary": [[0, 0], [3, 0], [3, 3], [0, 3]]},
    "sim": {"dt": 0.02, "collisions": "reflect", "cell_size": 0.25},
    "robots": [{"count": 12, "radius": 0.1, "speed": 1.0, "state_jitter": 1.0, "detection_probability": 0.3,
                "drive": {"max_turn_rate": 2.84, "max_speed": 0.9}}],
    "targets": [{"position": [1.5, 1.5], "radius": 0.4, "field": "none"}],
    "search": {"on_found": "release"},
}


def test_summary_and_bench_rows_count_what_the_run_did() -> None:
    sim = ss.Simulator(load_scenario_dict(REAL), n_envs=3, seed=2)
    sim.step(600)
    st = sim.state
    summary = run_summary(sim, seed=2)
    for e, rec in enumerate(summary["envs"]):
        b = rec["bodies"]
        assert b["contacts"] == st.contacts[e] > 0
        assert b["contact_time"] == st.contact_steps[e].sum() * sim.dt
        # a contact touches two robots: 2 dt of robot time at least; a robot is in contact for at most the run
        assert 2 * sim.dt - 1e-12 <= b["contact_time"] <= sim.n_robots * sim.time + 1e-9
        assert b["turn_limit_time"] == st.drive.limited_steps[e].sum() * sim.dt > 0
        assert b["turn_limit_time"] <= sim.n_robots * sim.time + 1e-9
        assert b["missed_detections"] == sim.discovery.missed[e].sum()
    assert sum(r["bodies"]["missed_detections"] for r in summary["envs"]) > 0
    row = bench_events(sim)
    assert {k: row[k] for k in ("contacts", "contact_time", "turn_limit_time", "missed_detections")} == \
        summary["envs"][0]["bodies"]


def test_ideal_robots_report_zeros() -> None:
    sim = ss.Simulator(ss.load_scenario("open-square"), n_envs=1, seed=0)
    sim.step(50)
    assert bench_events(sim)["contacts"] == 0
    assert run_summary(sim)["envs"][0]["bodies"] == {"contacts": 0, "contact_time": 0.0, "turn_limit_time": 0.0,
                                                     "missed_detections": 0}
