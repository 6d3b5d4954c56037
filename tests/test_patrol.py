"""Patrol idleness: the compiled bookkeeping against a numpy recomputation from the trajectory, a
back-and-forth patrol whose answer is known, resets of single envs, determinism, and the reports."""

from __future__ import annotations

import json

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.cli import main
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import ScenarioError
from swarmsearch.sim.summary import bench_patrol, run_summary

#: A 12 m square with a pillar, two Arnold robots and five points of interest.
YARD = {
    "name": "yard-patrol",
    "arena": {"boundary": [[0, 0], [12, 0], [12, 12], [0, 12]], "obstacles": [[[3, 3], [5, 3], [5, 5], [3, 5]]]},
    "sim": {"dt": 0.05, "duration": 40.0, "cell_size": 0.5},
    "robots": [{"count": 2, "oscillator": "arnold", "speed": 1.0, "sensor_radius": 0.6}],
    "patrol": {"points": [[2, 2], [10, 2], [10, 10], [2, 10], [6, 6]], "radius": 1.5, "warmup": 2.025},
}

#: One billiard robot running along a 10 m corridor through one point at x = 5.
CORRIDOR = {
    "name": "corridor",
    "arena": {"boundary": [[0, 0], [10, 0], [10, 1], [0, 1]]},
    "sim": {"dt": 0.05, "duration": 40.0, "cell_size": 0.5},
    "robots": [{"count": 1, "oscillator": "billiard", "speed": 1.0, "sensor_radius": 0.3, "start": [[0.5, 0.5]]}],
    "patrol": {"points": [[5, 0.5]], "radius": 0.52},
}


def scenario(base: dict, **tables) -> ss.Scenario:
    return load_scenario_dict({**base, **tables})


def corridor_sim(sc: ss.Scenario | None = None) -> ss.Simulator:
    """The corridor robot heading along +x (its billiard heading set to 0)."""
    sim = ss.Simulator(sc or scenario(CORRIDOR), seed=0)
    sim.states[0][...] = 0.0
    sim.refresh_headings()
    return sim


def reference(pos: np.ndarray, t: np.ndarray, pts: np.ndarray, r2: np.ndarray, warmup: float) -> dict:
    """The idleness metrics recomputed from positions ``(T, E, N, 2)`` at times ``t`` ``(T,)`` (the start first)."""
    d2 = ((pos[:, :, :, None, :] - pts[None, None, None]) ** 2).sum(-1)
    inr = (d2 <= r2[None, None, :, None]).any(axis=2)  # (T, E, P)
    before = np.concatenate([np.zeros_like(inr[:1]), inr[:-1]])
    entry = inr & ~before
    last = np.maximum.accumulate(np.where(inr, t[:, None, None], 0.0), axis=0)
    idle = t[:, None, None] - last
    sample = (np.arange(len(t)) >= 1) & (t >= warmup)
    prev_last = np.concatenate([np.zeros_like(last[:1]), last[:-1]])
    had = np.cumsum(entry, axis=0) > 1  # a visit before this entry
    iv = entry & had & (t >= warmup)[:, None, None]
    gaps = np.where(iv, t[:, None, None] - prev_last, 0.0)
    runs = []
    T, E, P = inr.shape
    for e in range(E):
        for p in range(P):
            s = np.concatenate([[False], inr[:, e, p], [False]]).astype(int)
            starts, stops = np.flatnonzero(np.diff(s) == 1), np.flatnonzero(np.diff(s) == -1) - 1
            runs += [(e, p, t[a], t[b]) for a, b in zip(starts, stops)]
    return {"visits": entry.sum(axis=0), "idle_sum": idle[sample].sum(axis=0), "samples": int(sample.sum()),
            "worst": idle[sample].max(axis=(0, 2)), "iv_sum": gaps.sum(axis=0), "iv_sq": (gaps ** 2).sum(axis=0),
            "iv_n": iv.sum(axis=0), "last": last[-1], "inr": inr[-1], "runs": sorted(runs)}


def logged_runs(sim) -> list:
    e, p, a, b = sim.patrol.runs()
    return sorted(zip(e.tolist(), p.tolist(), a.tolist(), b.tolist()))


def test_idleness_equals_a_numpy_recomputation_from_the_trajectory():
    sim = ss.Simulator(scenario(YARD), n_envs=2, seed=5)
    traj = sim.run(sim.scenario.sim.steps, record_every=1)
    table, st = sim.patrol.table, sim.patrol.state
    ref = reference(traj.positions, traj.t, table.points, table.r2, 2.025)
    assert ref["visits"].sum() >= 10 and ref["iv_n"].sum() >= 4  # the robots did patrol
    np.testing.assert_array_equal(st.visits, ref["visits"])
    np.testing.assert_array_equal(st.iv_n, ref["iv_n"])
    np.testing.assert_array_equal(st.inr, ref["inr"])
    np.testing.assert_allclose(st.last, ref["last"], rtol=0, atol=1e-12)
    assert st.samples.tolist() == [ref["samples"]] * 2 == [sim.steps_done - 40] * 2  # steps 41.. are after 2.025 s
    np.testing.assert_allclose(st.idle_sum, ref["idle_sum"], rtol=1e-12)
    np.testing.assert_allclose(st.worst, ref["worst"], rtol=1e-12)
    np.testing.assert_allclose(st.iv_sum, ref["iv_sum"], rtol=1e-12)
    np.testing.assert_allclose(st.iv_sq, ref["iv_sq"], rtol=1e-12)
    assert logged_runs(sim) == pytest.approx(ref["runs"])
    m = sim.patrol.metrics(0)
    assert m["idleness_mean"] == pytest.approx(ref["idle_sum"][0].sum() / (ref["samples"] * 5), rel=1e-12)
    assert m["idleness_worst"] == pytest.approx(ref["worst"][0])
    idle_now = np.where(ref["inr"], 0.0, traj.t[-1] - ref["last"])
    np.testing.assert_allclose(sim.idleness, idle_now, atol=1e-12)


def test_free_cells_as_points_visited_within_the_sensor_radius():
    sc = scenario(YARD, sim={"dt": 0.05, "duration": 10.0, "cell_size": 1.0}, patrol={"points": "cells"})
    sim = ss.Simulator(sc, seed=2)
    traj = sim.run(sc.sim.steps, record_every=1)
    table = sim.patrol.table
    assert table.cells and table.n_points == sim.grid.n_free
    np.testing.assert_array_equal(table.radius, [0.6, 0.6])
    ref = reference(traj.positions, traj.t, table.points, table.r2, 0.0)
    np.testing.assert_array_equal(sim.patrol.state.visits, ref["visits"])
    np.testing.assert_allclose(sim.patrol.state.idle_sum, ref["idle_sum"], rtol=1e-12)


def test_back_and_forth_past_one_point_gives_the_known_idleness():
    """x(t) = 0.5 + t, reflected at 10 and 0: in range (|x - 5| <= 0.52) at t in [4, 5], [14, 15], [24, 25],
    [34, 35]; each gap 9 s. Idleness sums (steps of 0.05 s): 0.05 (1 + ... + 79) before the first visit,
    0.05 (1 + ... + 179) in each of the three whole gaps, 0.05 (1 + ... + 100) after the last visit;
    over 800 samples: 2827 / 800 s."""
    sim = corridor_sim()
    sim.run(sim.scenario.sim.steps)
    assert logged_runs(sim) == pytest.approx([(0, 0, 4.0 + 10 * k, 5.0 + 10 * k) for k in range(4)], abs=1e-9)
    m = sim.patrol.metrics()
    assert m["idleness_mean"] == pytest.approx(2827 / 800, rel=1e-9)
    assert m["idleness_worst"] == pytest.approx(8.95, rel=1e-9)
    assert m["visits"] == [4]
    assert m["intervals"] == 3 and m["interval_mean"] == pytest.approx(9.0)
    assert m["interval_std"] == pytest.approx(0.0, abs=1e-6) and m["interval_cv"] == pytest.approx(0.0, abs=1e-6)


def test_the_patrol_leaves_the_run_as_it_was():
    plain = {k: v for k, v in YARD.items() if k != "patrol"}
    a = ss.Simulator(scenario(plain), n_envs=2, seed=9)
    b = ss.Simulator(scenario(YARD), n_envs=2, seed=9)
    assert a.patrol is None and a.idleness is None and b.patrol is not None
    a.step(300)
    b.step(300)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.state.x, b.state.x)
    assert np.array_equal(a.covered, b.covered)


def test_same_seed_same_idleness_bits():
    runs = []
    for _ in range(2):
        sim = ss.Simulator(scenario(YARD), n_envs=2, seed=11)
        sim.step(400)
        st = sim.patrol.state
        runs.append((st.idle_sum.copy(), st.worst.copy(), st.iv_sq.copy(), logged_runs(sim)))
    for x, y in zip(*runs):
        assert np.array_equal(np.asarray(x), np.asarray(y))


def test_an_env_reset_on_its_own_restarts_its_record():
    """Env 1 reset at step 200 ends where a one-env simulator of its seed ends after 300 steps; env 0 goes on."""
    sim = ss.Simulator(scenario(YARD), n_envs=2, seed=[3, 4])
    sim.step(200)
    sim.reset_envs([1])
    sim.step(300)
    alone = [ss.Simulator(scenario(YARD), seed=s) for s in (3, 4)]
    alone[0].step(500)
    alone[1].step(300)
    for e, one in enumerate(alone):
        for name in ("visits", "last", "inr", "idle_sum", "samples", "worst", "iv_sum", "iv_n"):
            assert np.array_equal(getattr(sim.patrol.state, name)[e], getattr(one.patrol.state, name)[0]), name
        mine = [(p, a, b) for ee, p, a, b in logged_runs(sim) if ee == e]
        assert mine == [(p, a, b) for _, p, a, b in logged_runs(one)]
        open_rows = sim.patrol.state.open_run[e]
        for p in np.flatnonzero(open_rows >= 0):  # the open visits point at this env's rows
            assert tuple(sim.patrol.state.log_ids[open_rows[p]]) == (e, p)


def test_summary_bench_row_and_cli_report(tmp_path, capsys):
    sim = ss.Simulator(scenario(YARD), seed=1)
    sim.step(sim.scenario.sim.steps)
    s = run_summary(sim)
    p = s["patrol"]
    assert set(p) == {"points", "radius", "warmup", "idleness_mean", "idleness_worst", "visits", "interval_mean",
                      "interval_std", "interval_cv"}
    assert p["radius"] == 1.5 and p["warmup"] == 2.025 and len(p["visits"]) == 5
    assert s["envs"][0]["patrol"] == p and "intruders" not in s
    row = bench_patrol(sim)
    assert row == {"idleness_mean": p["idleness_mean"], "idleness_worst": p["idleness_worst"],
                   "interval_cv": p["interval_cv"]}
    toml = tmp_path / "yard.toml"
    toml.write_text('name = "yard-patrol"\n[arena]\nboundary = [[0, 0], [12, 0], [12, 12], [0, 12]]\n'
                    '[sim]\ndt = 0.05\nduration = 20.0\ncell_size = 0.5\n'
                    '[[robots]]\ncount = 2\noscillator = "arnold"\nspeed = 1.0\nsensor_radius = 0.6\n'
                    '[patrol]\npoints = [[2, 2], [10, 10]]\nradius = 1.5\n'
                    '[[intruders]]\nstrategy = "random"\ndwell = 3.0\nattempts = 20\n')
    out = tmp_path / "out"
    assert main(["run", str(toml), "--seed", "2", "--out", str(out), "--plot", str(out / "p.png"), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "patrol of 2 points: idleness mean" in text and "intruders detected: random (dwell 3 s)" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["patrol"]["points"] == [[2.0, 2.0], [10.0, 10.0]]
    assert summary["intruders"][0]["attempts"] == 20
    assert (out / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_bench_report_has_the_patrol_table(tmp_path):
    toml = tmp_path / "corridor.toml"
    toml.write_text('name = "corridor"\n[arena]\nboundary = [[0, 0], [10, 0], [10, 1], [0, 1]]\n'
                    '[sim]\ndt = 0.05\nduration = 20.0\ncell_size = 0.5\n'
                    '[[robots]]\ncount = 1\noscillator = "billiard"\nspeed = 1.0\nsensor_radius = 0.3\n'
                    '[patrol]\npoints = [[5, 0.5]]\nradius = 0.52\n'
                    '[[intruders]]\nstrategy = "watching"\ndwell = 3.0\nwatch = 10.0\nattempts = 20\n')
    assert main(["bench", str(toml), "--seeds", "2", "--executor", "serial", "--out", str(tmp_path / "b"),
                 "--quiet", "--no-plots"]) == 0
    report = (tmp_path / "b" / "report.md").read_text()
    assert "### corridor: patrol" in report
    assert "| mean idleness [s] | worst idleness [s] | interval CV | P(detect) watching |" in report


@pytest.mark.parametrize("change,field,fragment", [
    ({"patrol": {"points": [[2, 2]], "radus": 1.0}}, "patrol.radus", "did you mean 'radius'"),
    ({"patrol": {"points": [[4, 4]]}}, "patrol.points[0]", ""),
    ({"patrol": {"points": "cell"}}, "patrol.points", ""),
    ({"patrol": {"points": [[2, 2]], "warmup": 40.0}}, "patrol.warmup", "leaves nothing"),
    ({"patrol": {"points": [[2, 2]], "radius": -1.0}}, "patrol.radius", ""),
])
def test_bad_patrol_tables_give_one_line_errors(change, field, fragment):
    with pytest.raises(ScenarioError) as info:
        scenario(YARD, **change)
    message = str(info.value)
    assert "\n" not in message and f"{field}: " in message and fragment in message, message
