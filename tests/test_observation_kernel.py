"""The observation's oscillator field is numpy's ``tanh`` bit for bit, however the kernel computes it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

import swarmsearch as ss
from swarmsearch.environment.observation import KERNEL_TANH_MAX
from swarmsearch.environment.observation_kernel import rounds_alike


@njit(cache=True)
def _libm_tanh(a, out):
    for i in range(a.size):
        out[i] = math.tanh(a[i])


def test_numpy_and_libm_tanh_differ_by_far_less_than_the_guard():
    # the kernel's check allows numpy's tanh to be up to 64 float64 ulps away from libm's
    rng = np.random.default_rng(7)
    y = np.concatenate([rng.uniform(-6, 6, 2_000_000), rng.normal(0, 1, 2_000_000),
                        rng.uniform(-1e-3, 1e-3, 1_000_000), rng.uniform(-25, 25, 1_000_000)]) / 10.0
    libm = np.empty_like(y)
    _libm_tanh(y, libm)
    ulps = np.abs(np.tanh(y).view(np.int64) - libm.view(np.int64))  # same signs: the distance in ulps
    assert ulps.max() <= 8
    assert (ulps > 0).mean() > 0.05  # they do differ, so the float32 check is needed


def test_rounds_alike_flags_values_next_to_a_float32_midpoint():
    f = np.float32(0.3)
    mid = (float(f) + float(np.nextafter(f, np.float32(1.0)))) / 2.0  # halfway between two float32
    assert not rounds_alike(mid) and not rounds_alike(np.nextafter(mid, 1.0))
    assert not rounds_alike(math.inf) and not rounds_alike(math.nan)
    assert rounds_alike(float(f)) and rounds_alike(0.0) and rounds_alike(-0.75)


def _oscillator_fields(env, steps: int) -> np.ndarray:
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    rows = []
    for _ in range(steps):
        acts = {a: rng.uniform([0, -1], [1, 1]).astype(np.float32) for a in env.agents}
        obs, *_ = env.step(acts)
        rows.append(np.stack([obs[a] for a in env.possible_agents]))
    return np.array(rows)


@pytest.mark.parametrize("name", ["open-square", "fig7-hamilton-walls", "warehouse"])
def test_the_kernel_tanh_gives_numpy_tanh_observations(name):
    env = ss.parallel_env(name, seed=3, max_cycles=10_000)
    builder = env._obs
    assert builder._own_tanh  # a small team: the kernel computes the field
    own = _oscillator_fields(env, 400)
    builder._own_tanh, builder._ints[8] = False, 0  # numpy's vectorised tanh, copied by the kernel
    ref = _oscillator_fields(env, 400)
    assert np.array_equal(own.view(np.uint32), ref.view(np.uint32))
    osc = builder.slices["oscillator"]
    assert np.abs(own[..., osc]).max() > 0.01 and len(np.unique(own[..., osc])) > 100  # the field is there


def test_a_value_the_check_rejects_is_taken_from_numpy():
    env = ss.parallel_env("open-square", seed=1)
    env.reset(seed=1)
    sim, builder = env.sim, env._obs
    w, o0 = builder._tanh_packed, builder._osc0
    assert builder._own_tanh and sim.n_envs * sim.n_robots * w <= KERNEL_TANH_MAX
    # a state whose tanh(x / 10) lies halfway between two float32: numpy's and libm's may round apart
    f = np.float32(0.3)
    mid = (float(f) + float(np.nextafter(f, np.float32(1.0)))) / 2.0
    x = math.atanh(mid) * builder.state_scale
    assert not rounds_alike(math.tanh(x / builder.state_scale))  # the kernel cannot take libm's value
    sim.state.x[0, 0, 0] = x
    out = builder.build(sim)
    expected = np.tanh(sim.state.x[..., :w] / builder.state_scale).astype(np.float32)
    assert np.array_equal(out[:, :, o0:o0 + w].view(np.uint32), expected.view(np.uint32))
