"""Drive limits (eq. 1 with bounded inputs): the bounds hold at every step, the robot moves as the law says."""

from __future__ import annotations

import numpy as np
import pytest

import swarmsearch as ss
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.errors import ScenarioError

#: The issue's small differential-drive robot, driven by a Lorenz heading that turns far faster.
ROBOT = {"max_turn_rate": 2.84, "max_speed": 0.22, "wheel_base": 0.16, "max_wheel_speed": 0.26}


def _scenario(drive=ROBOT, *, other=None, targets=()) -> ss.Scenario:
    robots = [{"count": 5, "speed": 1.0, "state_jitter": 0.5, "drive": drive}]
    robots += [other] if other else []
    return load_scenario_dict({"name": "drive", "arena": {"boundary": [[0, 0], [4, 0], [4, 3], [2, 3], [2, 4], [0, 4]]},
                               "sim": {"dt": 0.02, "cell_size": 0.25}, "robots": robots, "targets": list(targets)})


def _run(sim: ss.Simulator, steps: int):
    """Per step: the heading before, after, the turn rate, speed, bounces and positions before and after."""
    d = sim.state.drive
    for _ in range(steps):
        psi0, pos0, nb0 = d.psi.copy(), sim.positions.copy(), sim.state.bounces.copy()
        sim.step()
        yield psi0, d.psi.copy(), d.omega.copy(), d.v.copy(), sim.state.bounces - nb0, pos0, sim.positions.copy()


@pytest.mark.parametrize("targets", [(), ({"position": [1.0, 1.0], "radius": 0.3, "influence": 1.5},)])
def test_bounds_hold_at_every_step(targets) -> None:
    """Over 4 x 5 x 1,500 robot-steps (with a target's VDP field bending some of them): the turn rate never
    exceeds 2.84 rad/s, the heading moves by exactly omega dt where no wall was hit, the wheel speeds
    stay within 0.26 m/s, the speed within 0.22 m/s, and the robot moves v dt along its own heading."""
    sim = ss.Simulator(_scenario(targets=targets), n_envs=4, seed=2)
    dt, hb = sim.dt, 0.08
    slowed = limited = 0
    for psi0, psi1, om, v, nb, pos0, pos1 in _run(sim, 1500):
        assert np.abs(om).max() <= 2.84  # exactly: no rounding allowance
        free = nb == 0
        assert np.array_equal(psi1[free], psi0[free] + om[free] * dt)
        assert (v + np.abs(om) * hb).max() <= 0.26 + 1e-12 and (v - np.abs(om) * hb).min() >= -0.26 - 1e-12
        assert v.max() <= 0.22 and v.min() >= 0.0
        step = pos1 - pos0
        want = np.stack([np.cos(psi1), np.sin(psi1)], -1) * (v * dt)[..., None]
        np.testing.assert_allclose(step[free], want[free], rtol=0, atol=1e-12)
        slowed += int((v < 0.22 - 1e-9).sum())
        limited += int((np.abs(om) == 2.84).sum())
    # the chaotic heading turns faster than the robot may: it is at its bound most of the time, and
    # slows down to turn (2.84 rad/s needs 0.227 m/s of wheel speed difference: 0.033 m/s of speed left)
    assert limited > 0.5 * 4 * 5 * 1500 and slowed > 0.5 * 4 * 5 * 1500
    assert sim.state.drive.limited_steps.sum() == limited  # the steps at the bound, counted by the kernel
    assert sim.state.bounces.sum() > 0
    assert sim.arena.contains(sim.positions).all()


def test_turn_rate_alone_keeps_the_speed() -> None:
    """Only ``max_turn_rate``: the speed stays the group's, the turn rate is bounded."""
    sim = ss.Simulator(_scenario({"max_turn_rate": 1.0}), n_envs=2, seed=0)
    for _, _, om, v, _, _, _ in _run(sim, 300):
        assert np.abs(om).max() <= 1.0
        assert np.all(v == 1.0)


def test_robots_without_limits_run_as_before() -> None:
    """A second group without ``drive`` moves bit for bit as in the same scenario with no limits at all."""
    other = {"count": 3, "speed": 1.0}
    a = ss.Simulator(_scenario(other=other), n_envs=2, seed=4)
    b = ss.Simulator(_scenario(None, other=other), n_envs=2, seed=4)
    a.step(400)
    b.step(400)
    assert np.array_equal(a.positions[:, 5:], b.positions[:, 5:])
    assert np.array_equal(a.headings[:, 5:], b.headings[:, 5:])
    assert np.array_equal(a.body_headings[:, 5:], a.headings[:, 5:])
    assert not np.array_equal(a.positions[:, :5], b.positions[:, :5])


def test_parallel_env_actions_act_on_the_limited_robot() -> None:
    env = ss.parallel_env(_scenario(), seed=1, max_cycles=200)
    env.reset(seed=1)
    for _ in range(200):
        acts = {a: env.action_space(a).sample() for a in env.agents}
        env.step(acts)
        assert np.abs(env.sim.state.drive.omega).max() <= 2.84
        assert env.sim.state.drive.v.max() <= 0.22
        if not env.agents:
            break


def test_wheel_base_needs_the_wheel_speed() -> None:
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.drive: wheel_base and max_wheel_speed go together"):
        _scenario({"wheel_base": 0.16})
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.drive\.max_turn_rate"):
        _scenario({"max_turn_rate": 0.0})
