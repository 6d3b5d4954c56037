"""Compiling a run's kernels on two cores before it runs (``swarmsearch.sim.warm``): the two shares are a
true split, the helper does its share, and nothing depends on it."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np

import swarmsearch as ss
from swarmsearch.sim import Simulator
from swarmsearch.sim.warm import Warmed, warm

SCENARIO = "yard-team"  # a radio, coupled hyperchaos networks and compiled Arnold robots

# what a process compiled or loaded: the signatures of the move kernel, the radio and the networks' step
COUNTS = ("from swarmsearch.sim.kernels import KERNELS\nfrom swarmsearch.team.radio import radio_step\n"
          "from swarmsearch.dynamics.network import network_rk_step\n"
          "print(len(KERNELS[KIND].signatures), len(radio_step.signatures), len(network_rk_step.signatures))")


def _signatures(body: str, stdin: bytes | None = None) -> tuple[int, ...]:
    """``(move, radio, network)`` signature counts after ``body`` ran in a fresh process."""
    kind = Simulator(ss.load_scenario(SCENARIO)).model.kind
    res = subprocess.run([sys.executable, "-c", f"KIND = {kind}\n{body}\n{COUNTS}"], input=stdin,
                         capture_output=True, timeout=600)
    assert res.returncode == 0, res.stderr.decode()[-2000:]
    return tuple(int(v) for v in res.stdout.split())


def test_the_move_share_compiles_the_move_and_not_the_radio():
    """This process's share (build without the first observation, steer, bend, move) calls the move kernel
    and neither the radio nor the coupled networks: those are the helper's."""
    body = ("import swarmsearch as ss\n"
            "from swarmsearch.sim.setup import build_setup\nfrom swarmsearch.sim.init import init\n"
            "from swarmsearch.sim.seeds import make_seeds\nfrom swarmsearch.sim.move import move\n"
            "from swarmsearch.sim.step import _pack, before_move, new_work\n"
            f"setup = build_setup(ss.load_scenario({SCENARIO!r}))\n"
            "state = init(setup, make_seeds(0, 1), 1, observe=False)\nwork = new_work(setup, state)\n"
            "actions = before_move(setup, state, work, None, None)\n"
            "move(setup.model, state, actions, work.scratch, setup.arena.contains_fast, setup.kernel, _pack(setup, work))")
    assert _signatures(body) == (1, 0, 0)


def test_the_helper_share_compiles_the_radio_and_the_networks_and_not_the_move():
    """The helper (its body, fed the pickled job as :func:`warm` feeds it) builds the simulator and runs
    the phases after the move: the radio and the networks' step, not the move kernel."""
    job = pickle.dumps((ss.load_scenario(SCENARIO), 1, 0))
    assert _signatures("from swarmsearch.sim.warm import _helper\n_helper()", stdin=job) == (0, 1, 1)


def test_warm_runs_its_helper_and_leaves_the_run_as_a_warm_cache_gives_it():
    """With the helper (exit status 0), and with one stopped at once (timeout 0: this process compiles what
    is left itself), a simulator built after :func:`warm` runs the same bits as one built without it."""
    sc = ss.load_scenario(SCENARIO, sim__duration=2.0)
    plain = Simulator(sc, 2, seed=4)
    plain.step(120)
    for kwargs, status in (({"helper": True}, 0), ({"helper": True, "timeout": 0.0}, -9)):
        done = warm(sc, 2, 4, **kwargs)
        assert isinstance(done, Warmed) and done.helper == status and done.seconds > 0
        sim = Simulator(sc, 2, seed=4)
        sim.step(120)
        np.testing.assert_array_equal(sim.positions, plain.positions)
        np.testing.assert_array_equal(sim.visits, plain.visits)
        np.testing.assert_array_equal(sim.known, plain.known)
