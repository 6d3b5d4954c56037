"""The paper gallery's claims, one test per figure, asserted from the run summaries (seed 0, as drawn).

Each packaged figure scenario runs once per setting (the packaged one and the comparison the gallery
draws beside it: the target's field off, the VDP obstacle fixed, the literal time scale), shared by
the tests through a module-level cache.
"""

import functools
import math

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.sim.summary import env_summary

LITERAL = (("robots__0__heading__time_scale", 1.0),)
FIELD_OFF = (("targets__0__field", "none"),)
FIXED = (("vdp_obstacles__0__hidden", False),)


@functools.lru_cache(maxsize=None)
def run(name: str, overrides: tuple = (), duration: float | None = None):
    """``(scenario, t (T,), positions (T, 2) of robot 0, summary)`` of a run, seed 0 (the scenario's
    full duration unless ``duration`` cuts it short: a comparison run needs only the part it is
    compared on)."""
    # a whole number of recording strides (10 steps of 0.01 s), so that samples align with the full run's
    extra = {} if duration is None else {"sim__duration": math.ceil(duration * 10.0) / 10.0}
    sc = ss.load_scenario(name, **dict(overrides), **extra)
    sim = ss.Simulator(sc, n_envs=1, seed=0)
    traj = sim.run(sc.sim.steps, record_every=10)
    return sc, traj.t, traj.positions[:, 0, 0].copy(), env_summary(sim, 0)


def path_length_until(t, p, t_end):
    seg = np.hypot(*np.diff(p[t <= t_end], axis=0).T)
    return float(seg.sum())


# ---------------------------------------------------------------- free plane (figs. 2-4)
def test_fig2_the_bridged_lorenz_robot_travels_where_the_literal_one_tangles():
    sc, t, p, _ = run("fig2-lorenz")
    _, _, q, _ = run("fig2-lorenz", LITERAL)
    start = np.array([0.0, 0.5])
    far, far_literal = np.hypot(*(p - start).T).max(), np.hypot(*(q - start).T).max()
    assert far > 10.0 and far_literal < 2.5, (far, far_literal)
    (x0, y0), (x1, y1) = sc.arena.extent
    assert (p[:, 0] >= x0).all() and (p[:, 0] <= x1).all() and (p[:, 1] >= y0).all() and (p[:, 1] <= y1).all()
    # it still turns chaotically: the heading's winding reverses many times (loops both ways)
    heading = np.unwrap(np.arctan2(*np.diff(p, axis=0).T[::-1]))
    turns = np.sign(np.diff(heading))
    assert np.count_nonzero(np.diff(turns[turns != 0])) > 20


def test_fig3_the_hamilton_path_stays_in_the_drawn_extent():
    sc, t, p, _ = run("fig3-hamilton")
    (x0, y0), (x1, y1) = sc.arena.extent
    assert p[:, 0].min() >= x0 and p[:, 0].max() <= x1 and p[:, 1].min() >= y0 and p[:, 1].max() <= y1
    assert np.hypot(*(p - p[0]).T).max() > 1.5  # it wanders, not a fixed loop


def test_fig4_is_one_robot_with_a_two_cell_network_inside_the_drawn_extent():
    sc, t, p, _ = run("fig4-hyperchaos")
    (g,) = sc.robots
    assert (g.count, g.cells, sc.coupling.component, sc.coupling.strength) == (1, 2, "y", 0.01)
    (x0, y0), (x1, y1) = sc.arena.extent
    assert p[:, 0].min() >= x0 and p[:, 0].max() <= x1 and p[:, 1].min() >= y0 and p[:, 1].max() <= y1
    assert np.hypot(*(p - p[0]).T).max() > 10.0


# ---------------------------------------------------------------- walls and obstacles (figs. 6-8)
@pytest.mark.parametrize("name", ["fig6-lorenz-walls", "fig7-hamilton-walls", "fig8-hyperchaos-walls"])
def test_figs_6_to_8_the_robot_meets_the_outer_wall_and_each_obstacle(name):
    sc, _, _, s = run(name)
    by = s["bounces"]["by_wall"]
    assert set(by) == {"boundary", "obstacles[0]", "obstacles[1]"}
    assert by["boundary"] >= 10 and by["obstacles[0]"] >= 3 and by["obstacles[1]"] >= 3, by
    assert s["coverage"] > 0.4


@pytest.mark.parametrize("name", ["fig6-lorenz-walls", "fig7-hamilton-walls"])
def test_figs_6_and_7_literal_time_scale_meets_no_wall(name):
    """Why the two bridge: with heading.time_scale = 1 the robot meets nothing in 300 s."""
    _, _, _, s = run(name, LITERAL)
    assert s["bounces"]["total"] == 0


# ---------------------------------------------------------------- target and obstacle (figs. 10a-12a)
@pytest.mark.parametrize("name", ["fig10a-lorenz-target-obstacle", "fig11a-hamilton-target-obstacle",
                                  "fig12a-hyperchaos-target-obstacle"])
def test_figs_a_the_field_draws_the_robot_in_then_it_searches_for_its_dwell(name):
    sc, t, p, on = run(name)
    (tg,), (ob,) = on["targets"], on["vdp_obstacles"]
    _, tq, q, off = run(name, FIELD_OFF, tg["found"] + 25.0)  # enough to show what the field changed
    t, p = t[: len(tq)], p[: len(tq)]
    # the obstacle's field acted on the robot before the end
    assert ob["absorbed"] is not None
    # the robot entered the target's field, and was drawn in: found within 10 s of entering
    assert tg["absorbed"] is not None and tg["found"] - tg["absorbed"] < 10.0
    # without the field the same robot (same seed) passes by: found much later or not at all
    t_off = off["targets"][0]["found"]
    assert t_off is None or t_off > tg["found"] + 20.0, (tg["found"], t_off)
    # the two paths agree until the field first acts and differ after it
    before, after = t < tg["absorbed"] - 0.05, t > tg["found"]
    np.testing.assert_array_equal(p[before], q[before])
    assert np.abs(p[after] - q[after]).max() > 0.5
    # the concentric search lasts its dwell before the run ends
    t, p = run(name)[1:3]
    (search,) = [s for s in on["searches"] if s["target"] == 0][:1]
    assert search["end"] is not None and abs(search["end"] - search["start"] - sc.search.dwell) < 0.02
    assert search["end"] <= sc.sim.duration
    # and it stays within the search radius of the target while it lasts
    c = np.asarray(tg["position"])
    during = (t >= search["start"] + 1.0) & (t <= search["end"])
    assert np.hypot(*(p[during] - c).T).max() <= sc.search.radius + 1e-9


# ---------------------------------------------------------------- fixed and hidden (figs. 10b-12b)
@pytest.mark.parametrize("name", ["fig10b-lorenz-hidden", "fig11b-hamilton-hidden", "fig12b-hyperchaos-hidden"])
def test_figs_b_the_hidden_obstacle_acts_once_sensed_and_hidden_targets_are_found(name):
    sc, t, p, hid = run(name)
    (ob,) = hid["vdp_obstacles"]
    _, tq, q, fix = run(name, FIXED, ob["sensed"] + 20.0)  # enough to show what sensing changed
    t, p = t[: len(tq)], p[: len(tq)]
    (obf,) = fix["vdp_obstacles"]
    assert ob["hidden"] and not obf["hidden"]
    assert ob["sensed"] is not None and ob["absorbed"] == ob["sensed"]  # it acts from the moment it is sensed
    # on the map, its field acts from its influence radius, earlier on the same path
    assert obf["absorbed"] < ob["sensed"]
    before = t < obf["absorbed"] - 0.05
    np.testing.assert_array_equal(p[before], q[before])
    after = t > ob["sensed"]
    assert np.abs(p[after] - q[after]).max() > 0.5
    # every target is found, the hidden one by a visit, each followed by its search
    assert all(tg["found"] is not None for tg in hid["targets"])
    assert [tg["hidden"] for tg in hid["targets"]] == [False, True]
    assert {s["target"] for s in hid["searches"]} == {0, 1}


# ---------------------------------------------------------------- a target alone (figs. 10c-12c)
@pytest.mark.parametrize("name", ["fig10c-lorenz-target", "fig11c-hamilton-target", "fig12c-hyperchaos-target"])
def test_figs_c_the_target_is_found_after_a_real_search(name):
    sc, t, p, s = run(name)
    (tg,) = s["targets"]
    start = np.asarray(sc.robots[0].start[0])
    straight = float(np.hypot(*(np.asarray(tg["position"]) - start)))
    assert tg["found"] is not None and tg["found"] >= 15.0
    # not on the first loop: the robot wandered five times the straight distance before finding it
    assert path_length_until(t, p, tg["found"]) > 5.0 * straight
    assert s["bounces"]["by_wall"]["boundary"] > 0 or tg["found"] > 60.0
    (search,) = s["searches"][:1]
    assert search["end"] is not None and search["end"] <= sc.sim.duration
