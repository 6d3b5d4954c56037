"""The compiled step against the numpy step it replaced, and its own invariants.

``tests/oracles/step_reference.npz`` holds runs of the numpy step of release 0.1.0 (see
``tests/oracles/make_step_reference.py``): five packaged scenarios over 2,000 steps (arnold +
hyperchaos with comms and targets, hyperchaos coupled over comms, lorenz and hamilton with target
fields, concentric search and a VDP obstacle, the free plane), three tableaux under random actions, and
a 1 m box with several reflections per step and the max_bounces stop.
"""

from __future__ import annotations

import functools
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.errors import SwarmsearchError
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.sim import Simulator, resolve_backend

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from oracles import make_step_reference as ref  # noqa: E402

REFERENCE = np.load(pathlib.Path(ref.__file__).with_name("step_reference.npz"))
EXACT = ("visits", "covered", "bounces", "found", "sigma", "n_events")


def _check(key: str, sim) -> None:
    ours: dict = {}
    ref._record(ours, key, sim)
    for field, value in ours.items():
        want = REFERENCE[field]
        if field.split("/")[1] in EXACT:
            np.testing.assert_array_equal(value, want, err_msg=field)
        else:
            np.testing.assert_allclose(value, want, rtol=0, atol=1e-9, err_msg=field)


@pytest.mark.parametrize("name", ref.SCENARIOS)
def test_step_reproduces_the_numpy_step(name):
    sim = Simulator(ref.scenario(name), 2, seed=5)
    sim.step(2000)
    _check(name, sim)


@pytest.mark.parametrize("integrator", ["rk4", "rk38", "heun"])
def test_step_reproduces_the_numpy_step_under_actions(integrator):
    """Speed scale, turn and non-RK4 tableaux (rk38 takes the general Runge-Kutta loop)."""
    sim = Simulator(ss.load_scenario("open-square", sim__integrator=integrator), 3, seed=5)
    rng = np.random.default_rng(0)
    for _ in range(600):
        sim.step(speed_scale=rng.uniform(0, 1, (3, sim.n_robots)), turn=rng.uniform(-1, 1, (3, sim.n_robots)))
    _check(f"actions-{integrator}", sim)


def test_many_bounces_and_the_stop_rule():
    """A 1 m box with a 0.5 m step: several reflections per step, and the max_bounces stop."""
    sim = Simulator(load_scenario_dict(ref.BOX), 4, seed=1)
    for _ in range(40):
        sim.step()
        assert sim.arena.contains(sim.positions).all()
    _check("box", sim)
    assert (sim.bounces / 40).mean() > 0.5  # a reflection every other step on average


@pytest.mark.parametrize("name", ["office", "warehouse"])
def test_robots_stay_in_free_space(name):
    sim = Simulator(ss.load_scenario(name), 4, seed=2)
    for _ in range(5):
        sim.step(200)
        assert sim.arena.contains(sim.positions).all()
    assert sim.bounces.sum() > 0


def test_deterministic():
    runs = []
    for _ in range(2):
        sim = Simulator(ss.load_scenario("cluttered"), 2, seed=11)
        sim.step(1000)
        runs.append((sim.positions.copy(), sim.visits.copy(), [x.copy() for x in sim.states]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    for xa, xb in zip(runs[0][2], runs[1][2]):
        np.testing.assert_array_equal(xa, xb)
    sim = Simulator(ss.load_scenario("cluttered"), 2, seed=11)
    sim.step(1000)
    sim.reset()
    sim.step(1000)
    np.testing.assert_array_equal(sim.positions, runs[0][0])


def test_states_set_from_outside_are_taken_over():
    """A state changed in place or replaced between steps is what the next step integrates."""
    a = Simulator(ss.load_scenario("fig6-lorenz-walls"), 2, seed=5)
    b = Simulator(ss.load_scenario("fig6-lorenz-walls"), 2, seed=5)
    a.step(10)
    b.step(10)
    a.states[0][:] = 0.0  # in place
    b.states[0] = np.zeros_like(b.states[0])  # a new array
    a.step(1)
    b.step(1)
    np.testing.assert_array_equal(a.states[0], b.states[0])
    np.testing.assert_array_equal(a.states[0], 0.0)  # the origin is a fixed point of Lorenz
    a.states[0] = a.states[0] + 0.25
    a.step(10)
    assert np.abs(a.states[0] - 0.25).max() > 1e-3  # integrated from the new state


def test_blow_up_is_reported():
    sim = Simulator(ss.load_scenario("fig6-lorenz-walls"), 1, seed=0)
    sim.step(3)
    sim.states[0][:] = 1e200  # overflows within one RK4 step
    with pytest.raises(ss.IntegrationError, match="lorenz: state became non-finite at t=0.04 s"):
        sim.step()


def test_backend_argument_is_kept_for_old_callers(monkeypatch):
    assert resolve_backend("numba") == "numba"
    assert resolve_backend("auto") == "numba"
    assert resolve_backend() == "numba"
    with pytest.warns(DeprecationWarning, match="numpy step was removed"):
        assert resolve_backend("numpy") == "numba"
    with pytest.raises(SwarmsearchError, match="did you mean 'numba'"):
        resolve_backend("numbaa")
    monkeypatch.setenv("SWARMSEARCH_BACKEND", "cuda")
    with pytest.raises(SwarmsearchError, match="SWARMSEARCH_BACKEND: unknown backend 'cuda'"):
        Simulator(ss.load_scenario("fig6-lorenz-walls"))


@pytest.fixture(scope="module")
def fresh_process(tmp_path_factory):
    """One fresh Python process for the two tests below, in their order (one start-up, not two): it
    loads a scenario and counts the compiled signatures (line 1), then unpickles a simulator made and
    stepped here and steps it (line 2). ``(the finished process, that simulator)``."""
    import pickle

    sim = Simulator(ss.load_scenario("office"), 1, seed=2)
    sim.step(3)  # compiled (or loaded) and filed in the cache here
    blob = tmp_path_factory.mktemp("fresh") / "sim.pkl"
    blob.write_bytes(pickle.dumps(sim))
    code = (
        # nothing compiled yet: loading a scenario and importing the kernels compiles nothing
        "import sys, swarmsearch as ss; ss.load_scenario('fig6-lorenz-walls')\n"
        "from swarmsearch.sim import kernels; from swarmsearch.world import mirror, cover\n"
        "fns = [kernels.KERNELS[0], kernels.cover_bounced, mirror.bounce, mirror.move_batch, cover.footprints]\n"
        "print(sum(len(f.signatures) for f in fns), flush=True)\n"
        # then the unpickled simulator steps with the kernels from the disk cache
        "import pickle\n"
        "from swarmsearch.sim.kernels import KERNELS\n"
        f"sim = pickle.loads(open({str(blob)!r}, 'rb').read())\n"
        "sim.step(3)\n"
        "k = sim._kernel.dispatcher\n"
        "assert k is KERNELS[sim.model.kind], k\n"
        "radio = sim.comms._radio.dispatcher\n"
        "misses = sum(sum(d.stats.cache_misses.values()) for d in (k, radio))\n"
        "hits = sum(sum(d.stats.cache_hits.values()) for d in (k, radio))\n"
        "print(misses, hits, sim.positions.tobytes().hex())\n"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600), sim


def test_loading_a_scenario_compiles_nothing(fresh_process):
    """Kernels compile on a simulator's first step (then come from numba's disk cache), not on import."""
    res, _ = fresh_process
    assert res.stdout.splitlines()[:1] == ["0"], res.stderr


def test_arrays_set_from_outside_keep_the_compiled_types():
    """The step calls its kernel's compiled entry point directly after the first call, so what a user
    assigns is converted to the owned C-contiguous float64 arrays: a float32 or strided assignment
    steps exactly as the float64 copy does."""
    a = Simulator(ss.load_scenario("fig6-lorenz-walls"), 2, seed=5)
    b = Simulator(ss.load_scenario("fig6-lorenz-walls"), 2, seed=5)
    for s in (a, b):
        s.step(20)
    wide = np.zeros((2, 1, 4))
    wide[..., ::2] = a.positions.astype(np.float32)  # a strided float32 view's values
    a.positions = wide[..., ::2]
    b.positions = np.ascontiguousarray(wide[..., ::2], dtype=float)
    a.phi = a.phi.astype(np.float32)
    b.phi = b.phi.astype(np.float32).astype(float)
    for s in (a, b):
        s.step(50)
    assert a.positions.dtype == np.float64 and a.positions.flags.c_contiguous
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.visits, b.visits)


def test_an_unpickled_simulator_steps_with_the_cached_kernels_in_a_fresh_process(fresh_process):
    """The kernels travel by name: another process imports them and loads them from the disk cache,
    it does not rebuild and compile them again (as numba's own pickling of a dispatcher would)."""
    res, sim = fresh_process
    assert res.returncode == 0, res.stderr
    misses, hits, positions = res.stdout.splitlines()[1].split()
    assert (int(misses), int(hits)) == (0, 2)
    sim.step(3)
    assert positions == sim.positions.tobytes().hex()


@pytest.mark.parametrize("name", ["office", "fig8-hyperchaos-walls", "yard-team"])
def test_an_unpickled_simulator_hands_its_kernel_arguments_of_the_same_types(name):
    """A copy's arrays keep the types the kernel was compiled for (a read-only array is another type
    to numba: an unpickled one is writable, so the copy would compile the step again)."""
    import pickle

    from numba import typeof

    sim = Simulator(ss.load_scenario(name), 1, seed=2)
    sim.step(2)
    twin = pickle.loads(pickle.dumps(sim))
    twin.step(1)
    assert str(typeof(twin._pack)) == str(typeof(sim._pack))
    assert str(typeof(twin.state.kernel_view())) == str(typeof(sim.state.kernel_view()))


def test_a_simulator_pickles_and_copies_with_its_bound_kernels():
    import copy
    import pickle

    sim = Simulator(ss.load_scenario("office"), 2, seed=3)
    sim.step(5)
    twins = [pickle.loads(pickle.dumps(sim)), copy.deepcopy(sim)]
    sim.step(20)
    for twin in twins:
        twin.step(20)
        np.testing.assert_array_equal(twin.positions, sim.positions)
        np.testing.assert_array_equal(twin.known, sim.known)


@functools.lru_cache(maxsize=None)
def _rk4_alone():
    """The scalar classical-RK4 step of one robot, compiled once for every family (``kind`` is an
    argument; a fresh wrapper per test would compile the inlined step again each time)."""
    from numba import njit

    from swarmsearch.dynamics.rk import rk4_step4

    @njit
    def alone(kind, p, h, A, b, x):
        return rk4_step4(kind, p, h, A, b, x[0], x[1], x[2], x[3])

    return alone


@pytest.mark.parametrize("family", ["lorenz", "arnold", "rossler", "chua", "nscroll", "hamilton"])
def test_a_group_stepped_several_robots_at_once_has_the_bits_of_one_robot_stepped_alone(family):
    """A group of at least ``LANES_MIN`` robots takes the SIMD Runge-Kutta step; each robot's new state
    is that of the scalar classical-RK4 step of it alone, bit for bit."""
    from swarmsearch.sim.kernels import LANES_MIN

    alone = _rk4_alone()
    count = LANES_MIN + 3  # and a remainder past a multiple of the vector width
    scenario = ss.load_scenario("open-square", robots__0__count=count, robots__0__oscillator=family,
                                robots__0__params=None, robots__0__state=None, robots__0__state_jitter=0.3)
    sim = Simulator(scenario, 2, seed=3)
    groups = sim.model.groups
    assert groups.rk4 and groups.table.shape[0] == 1 and groups.table[0, 7] - groups.table[0, 6] == count
    kind, p, h = int(groups.table[0, 0]), groups.params[0], float(groups.h[0])
    for _ in range(3):
        before = sim.state.x.copy()
        sim.step()
        want = np.array([[alone(kind, p, h, groups.A, groups.b, before[e, n]) for n in range(count)]
                         for e in range(2)])
        assert np.unique(before[..., 0]).size == 2 * count  # every robot its own state
        np.testing.assert_array_equal(sim.state.x, want)
