"""The numba backend of the simulator step against the numpy backend."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.errors import SwarmsearchError
from swarmsearch.environment.observation import ObservationBuilder
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim.simulator import Simulator, resolve_backend

pytest.importorskip("numba")

# arnold + hyperchaos (a numpy group) with comms and targets; hyperchaos coupled over comms; lorenz and
# hamilton (phase heading) with a target field, concentric search and a VDP obstacle; the free plane
SCENARIOS = ["cluttered", "office", "fig10a-lorenz-target-obstacle", "fig11a-hamilton-target-obstacle",
             "fig2-lorenz"]


def _pair(name, n_envs=2, seed=5, **overrides):
    scenario = ss.load_scenario(name, **overrides)
    return Simulator(scenario, n_envs, seed=seed), Simulator(scenario, n_envs, seed=seed, backend="numba")


@pytest.mark.parametrize("name", SCENARIOS)
def test_numba_agrees_with_numpy(name):
    a, b = _pair(name)
    assert b.backend == "numba" and a.backend == "numpy"
    worst = 0.0
    for k in range(1, 2001):
        a.step()
        b.step()
        worst = max(worst, float(np.abs(a.positions - b.positions).max()))
        assert worst < 1e-9, f"step {k}: positions differ by {worst:g} m"
        if k % 100 == 0:
            np.testing.assert_array_equal(a.covered, b.covered)
            np.testing.assert_array_equal(a.visits, b.visits)
            np.testing.assert_array_equal(a.bounces, b.bounces)
            np.testing.assert_array_equal(a.found, b.found)
            np.testing.assert_allclose(a.path_length, b.path_length, rtol=0, atol=1e-9)
            np.testing.assert_allclose(a.phi, b.phi, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(a.sigma, b.sigma)
            for xa, xb in zip(a.states, b.states):
                np.testing.assert_allclose(xa, xb, rtol=0, atol=1e-9)
    assert a.events == b.events
    assert abs(a.time - b.time) == 0 and a.steps_done == b.steps_done


def test_numba_agrees_with_numpy_under_actions_and_other_tableaux():
    """Speed scale, turn and a non-RK4 tableau (rk38 takes the general Runge-Kutta loop)."""
    for integrator in ("rk4", "rk38", "heun"):
        a, b = _pair("open-square", n_envs=3, sim__integrator=integrator)
        rng = np.random.default_rng(0)
        for _ in range(600):
            speed = rng.uniform(0, 1, (3, a.n_robots))
            turn = rng.uniform(-1, 1, (3, a.n_robots))
            a.step(speed_scale=speed, turn=turn)
            b.step(speed_scale=speed, turn=turn)
        np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(a.visits, b.visits)
        np.testing.assert_array_equal(a.covered, b.covered)


def test_many_bounces_and_the_stop_rule():
    """A 1 m box with a 0.5 m step: several reflections per step, and the max_bounces stop."""
    data = {"name": "box", "arena": {"boundary": [[0, 0], [1, 0], [1, 1], [0, 1]],
                                     "obstacles": [[[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]]},
            "sim": {"dt": 0.1, "duration": 10.0, "cell_size": 0.1, "max_bounces": 2},
            "robots": [{"count": 16, "oscillator": "lorenz", "speed": 5.0, "sensor_radius": 0.05,
                        "state_jitter": 0.5, "start": "random"}]}
    scenario = load_scenario_dict(data)
    a, b = Simulator(scenario, 4, seed=1), Simulator(scenario, 4, seed=1, backend="numba")
    for _ in range(40):
        a.step()
        b.step()
        np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)
        assert b.arena.contains(b.positions).all()
    np.testing.assert_array_equal(a.bounces, b.bounces)
    np.testing.assert_array_equal(a.visits, b.visits)
    assert (b.bounces / 40).mean() > 0.5  # a reflection every other step on average


@pytest.mark.parametrize("name", ["office", "warehouse"])
def test_robots_stay_in_free_space(name):
    sim = Simulator(ss.load_scenario(name), 4, seed=2, backend="numba")
    for _ in range(5):
        sim.step(200)
        assert sim.arena.contains(sim.positions).all()
    assert sim.bounces.sum() > 0


def test_deterministic_within_the_backend():
    runs = []
    for _ in range(2):
        sim = Simulator(ss.load_scenario("cluttered"), 2, seed=11, backend="numba")
        sim.step(1000)
        runs.append((sim.positions.copy(), sim.visits.copy(), [x.copy() for x in sim.states]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    for xa, xb in zip(runs[0][2], runs[1][2]):
        np.testing.assert_array_equal(xa, xb)
    sim = Simulator(ss.load_scenario("cluttered"), 2, seed=11, backend="numba")
    sim.step(1000)
    sim.reset()
    sim.step(1000)
    np.testing.assert_array_equal(sim.positions, runs[0][0])


def test_states_set_from_outside_are_taken_over():
    a, b = _pair("fig6-lorenz-walls")
    for s in (a, b):
        s.step(10)
        s.states[0][:] = 0.0  # in place
        s.step(10)
        s.states[0] = s.states[0] + 0.25  # a new array
        s.step(10)
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.states[0], b.states[0], rtol=0, atol=1e-12)


def test_observations_agree():
    a, b = _pair("warehouse")
    oa, ob = ObservationBuilder(a), ObservationBuilder(b)
    for _ in range(50):
        a.step(4)
        b.step(4)
        np.testing.assert_allclose(oa.build(a), ob.build(b), rtol=0, atol=1e-6)


def test_blow_up_is_reported_on_both_backends():
    for backend in ("numpy", "numba"):
        sim = Simulator(ss.load_scenario("fig6-lorenz-walls"), 1, seed=0, backend=backend)
        sim.step(3)
        sim.states[0][:] = 1e200  # overflows within one RK4 step
        with pytest.raises(ss.IntegrationError, match="lorenz: state became non-finite at t=0.04 s"):
            sim.step()


def test_backend_selection(monkeypatch):
    assert resolve_backend("numpy") == "numpy"
    assert resolve_backend("numba") == "numba"
    assert resolve_backend("auto") == "numba"
    monkeypatch.setenv("SWARMSEARCH_BACKEND", "numba")
    assert resolve_backend() == "numba"
    monkeypatch.delenv("SWARMSEARCH_BACKEND")
    assert resolve_backend() == "numpy"
    with pytest.raises(SwarmsearchError, match="did you mean 'numba'"):
        resolve_backend("numbaa")
    monkeypatch.setenv("SWARMSEARCH_BACKEND", "cuda")
    with pytest.raises(SwarmsearchError, match="SWARMSEARCH_BACKEND: unknown backend 'cuda'"):
        Simulator(ss.load_scenario("fig6-lorenz-walls"))


def test_importing_swarmsearch_does_not_import_numba():
    code = "import sys, swarmsearch as ss; ss.Simulator(ss.load_scenario('fig6-lorenz-walls')).step(3); " \
           "print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_numba_backend_without_numba_is_a_clear_error():
    code = ("import sys; sys.modules['numba'] = None\n"
            "import importlib.util as u; u.find_spec = lambda name, *a: None if name == 'numba' else None\n"
            "from swarmsearch.sim.simulator import resolve_backend\n"
            "from swarmsearch.errors import SwarmsearchError\n"
            "assert resolve_backend('auto') == 'numpy'\n"
            "try:\n    resolve_backend('numba')\nexcept SwarmsearchError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "needs numba" in out.stdout and "swarmsearch[fast]" in out.stdout
