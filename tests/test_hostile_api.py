"""Hostile input at the Python API and the numeric bounds behind it: every keyword of the env
constructors, ``reset``/``observe``/``advance``, ``load_scenario_dict``, ``oscillators.make`` and
``chaos_report`` raise a :class:`SwarmsearchError` (a ``ValueError``) naming the argument, before any
big allocation; a chaos verdict needs a trustworthy integration; the memory budget of loading does not
count a recording. No process is spawned."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmsearch as ss
from swarmsearch.cli import main
from swarmsearch.config.budget import CEILINGS, LIMITS, check_run, limit
from swarmsearch.config.scenario import load_scenario_dict
from swarmsearch.dynamics import chaos as chaos_mod
from swarmsearch.dynamics.chaos import UntrustedIntegration, chaos_report
from swarmsearch.errors import OscillatorError, ScenarioError, SwarmsearchError

ROOT = Path(__file__).resolve().parents[1]

BASE = {"name": "h", "arena": {"boundary": [[0, 0], [10, 0], [10, 10], [0, 10]]},
        "sim": {"dt": 0.05, "duration": 10.0, "cell_size": 0.25},
        "robots": [{"count": 1, "oscillator": "lorenz", "speed": 1.0, "sensor_radius": 0.3}]}


def scenario(**tables) -> dict:
    d = copy.deepcopy(BASE)
    for key, value in tables.items():
        if key == "robot":
            d["robots"][0].update(value)
        else:
            d[key] = value
    return d


@pytest.fixture(scope="module")
def penv():
    e = ss.parallel_env("fig6-lorenz-walls", seed=0)
    e.reset(seed=0)
    return e


# ------------------------------------------------------------------ kind 3: numeric bounds

@pytest.mark.parametrize("data,field", [
    (scenario(robot={"count": 3, "oscillator": "hyperchaos"},
              coupling={"law": "repulsive", "width": 5e-324, "strength": 0.01}), "coupling.width"),
    (scenario(comms={"range": 5.0, "latency": 2**63 - 1}), "comms.latency"),
    (scenario(robot={"sensor_radius": 1e300}), "robots[0].sensor_radius"),
    (scenario(robot={"count": 10**400}), "robots[0].count"),
    (scenario(robot={"count": -2**70}), "robots[0].count"),
])
def test_scenario_numbers_bounded(data, field):
    with pytest.raises(ScenarioError) as info:
        load_scenario_dict(data)
    assert field in str(info.value) and len(str(info.value)) < 400


@pytest.mark.parametrize("text", ["1e30", "1e300", "inf", "-1", "0", "x" * 1000])
def test_limit_override_bounded(monkeypatch, text):
    monkeypatch.setenv("SWARMSEARCH_MAX_FILE_BYTES", text)
    with pytest.raises(SwarmsearchError, match="SWARMSEARCH_MAX_FILE_BYTES") as info:
        limit("file_bytes")
    assert len(str(info.value)) < 200
    monkeypatch.setenv("SWARMSEARCH_MAX_FILE_BYTES", str(CEILINGS["file_bytes"]))
    assert limit("file_bytes") == CEILINGS["file_bytes"]


def test_file_bytes_override_is_one_line(monkeypatch, capsys):
    monkeypatch.setenv("SWARMSEARCH_MAX_FILE_BYTES", "1e30")
    path = next((ROOT / "scenarios").glob("*.toml"), None) or next(ROOT.rglob("scenarios/*.toml"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "SWARMSEARCH_MAX_FILE_BYTES" in err and "Overflow" not in err


def test_make_bounds_cells_before_allocating():
    with pytest.raises(OscillatorError, match="SWARMSEARCH_MAX_NETWORK_CELLS"):
        ss.oscillators.make("hyperchaos", cells=10**6)
    with pytest.raises(OscillatorError, match="width"):
        ss.oscillators.make("hyperchaos", law="repulsive", width=5e-324)


def test_every_limit_is_documented():
    text = (ROOT / "docs" / "scenario-format.md").read_text(encoding="utf-8")
    table = text[text.index("### Limits"):]
    missing = [k for k in LIMITS if f"`{k.upper()}`" not in table]
    assert not missing, f"limits missing from docs/scenario-format.md: {missing}"


# ------------------------------------------------------------------ kind 3: a chaos verdict to trust

@pytest.mark.parametrize("argv,flag", [
    (["chaos", "lorenz", "--total", "1e-300"], "--total"),
    (["chaos", "lorenz", "--dt", "10", "--transient", "1", "--total", "2"], "--total"),
    (["chaos", "lorenz", "--dt", "10", "--transient", "1", "--total", "20000"], "--dt"),
    (["chaos", "lorenz", "--dt", "0.5"], "--dt"),
    (["chaos", "hyperchaos", "--param", "cells=100000"], "--param cells"),
])
def test_chaos_refuses_untrusted_integration(capsys, argv, flag):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and "verdict" not in out
    assert err.count("\n") == 1 and f"error: {flag}:" in err


def test_chaos_spectrum_must_match_divergence(monkeypatch):
    monkeypatch.setattr(chaos_mod, "lyapunov_spectrum", lambda *a, **k: np.array([2.0, 1.0, -0.5]))
    with pytest.raises(UntrustedIntegration, match="mean divergence of lorenz along the orbit is -13.67"):
        chaos_report("lorenz", t_transient=1.0, t_total=10.0)
    with pytest.raises(UntrustedIntegration, match="^t_total:"):
        chaos_report("lorenz", t_total=1e-300)
    assert issubclass(UntrustedIntegration, (SwarmsearchError, ValueError))


def test_chaos_trusted_report_passes():
    r = chaos_report("lorenz", t_transient=10.0, t_total=50.0)
    assert r["sum"] == pytest.approx(-13.667, abs=0.05) and r["verdict"] == "chaotic"


# ------------------------------------------------------------------ kind 4: the API's arguments

#: junk for any keyword: strings, containers, non-finite and huge numbers, objects
JUNK = st.one_of(st.text(max_size=5), st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=2),
                 st.integers(), max_size=1), st.sampled_from([float("nan"), float("inf"), -1, -1.5, 10**30, 1e300,
                                                                  object(), b"x", 2.5 + 1j]))

#: keyword -> values it takes (junk that happens to be one of them is skipped)
KEYWORDS = ["render_size", "patch", "state_scale", "substeps", "max_turn_rate", "tail", "max_cycles", "seed",
            "infos", "reward_credit", "area_reward", "find_reward", "time_cost"]


def _valid(keyword, value) -> bool:
    try:
        if keyword in ("infos", "reward_credit"):
            return isinstance(value, str) and value in ("full", "final", "none", "team", "own")
        if keyword in ("max_cycles", "seed"):  # any whole number (no truncation; a 128-bit seed)
            if keyword == "max_cycles" and isinstance(value, float) and value.is_integer() and value >= 1:
                return True  # an integral float is a whole number
            return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**128 \
                and (value >= 1 or keyword == "seed")
        if keyword in ("state_scale", "max_turn_rate", "area_reward", "find_reward", "time_cost"):
            return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(float(value)) \
                and (value > 0 if keyword == "state_scale" else value >= 0 if keyword == "max_turn_rate" else True)
        return False
    except Exception:
        return False


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(keyword=st.sampled_from(KEYWORDS), value=JUNK)
def test_parallel_env_keywords_named(keyword, value):
    if _valid(keyword, value):
        return
    with pytest.raises(SwarmsearchError) as info:
        ss.parallel_env("fig6-lorenz-walls", **{keyword: value})
    assert isinstance(info.value, ValueError)
    name = {"reward_credit": "credit"}.get(keyword, keyword)
    assert re.search(name, str(info.value)), str(info.value)


@pytest.mark.parametrize("kwargs,name", [
    ({"render_size": "abc"}, "render_size"), ({"render_size": 10**6}, "render_size"),
    ({"patch": "abc"}, "patch"), ({"patch": 100001}, "patch"), ({"patch": 4}, "patch"),
    ({"state_scale": "x"}, "state_scale"), ({"state_scale": 0}, "state_scale"),
    ({"seed": np.random.default_rng(0)}, "seed"),
])
def test_parallel_env_named_cases(kwargs, name):
    with pytest.raises(SwarmsearchError, match=name):
        ss.parallel_env("fig6-lorenz-walls", **kwargs)


def test_generator_seed_is_refused_untouched():
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    with pytest.raises(SwarmsearchError, match="numpy Generator is not a seed"):
        ss.parallel_env("fig6-lorenz-walls", seed=rng)
    with pytest.raises(SwarmsearchError, match="numpy Generator is not a seed"):
        ss.vector_env("fig6-lorenz-walls", 2, seed=rng)
    with pytest.raises(SwarmsearchError, match="numpy Generator is not a seed"):
        ss.Simulator(ss.load_scenario("fig6-lorenz-walls"), seed=rng)
    assert rng.bit_generator.state == before  # never drawn from


def test_vector_env_patch_named():
    for value in ("abc", 100001, 2.5):
        with pytest.raises(SwarmsearchError, match="patch"):
            ss.vector_env("fig6-lorenz-walls", 2, patch=value)


@pytest.mark.parametrize("options", [[1], "replay", 5, {"replay": "yes"}, {"replay": 2}])
def test_reset_options_named(penv, options):
    with pytest.raises(SwarmsearchError, match="options"):
        penv.reset(options=options)
    venv = ss.vector_env("fig6-lorenz-walls", 1, seed=0)
    with pytest.raises(SwarmsearchError, match="options"):
        venv.reset(options=options)


def test_reset_options_unknown_keys_ignored_by_parallel(penv):
    penv.reset(options={"options": 1})  # PettingZoo's api_test passes this


@pytest.mark.parametrize("agent", [["robot_0"], {"robot_0": 1}, 0, None, b"robot_0"])
def test_observe_and_spaces_name_agent(penv, agent):
    for method in (penv.observe, penv.observation_space, penv.action_space):
        with pytest.raises(SwarmsearchError, match="agent"):
            method(agent)


@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan, 2.0, "x", [[1.0, 2.0, 3.0]]])
def test_advance_and_step_name_speed_scale(value):
    sim = ss.Simulator(ss.load_scenario("fig6-lorenz-walls"), seed=0)
    for call in (lambda: sim.advance(1, speed_scale=value), lambda: sim.step(1, speed_scale=value)):
        with pytest.raises(SwarmsearchError, match="speed_scale"):
            call()
    with pytest.raises(SwarmsearchError, match="turn"):
        sim.advance(1, turn=np.full((1, sim.n_robots), np.nan))
    sim.advance(1, speed_scale=np.ones((1, sim.n_robots)))  # the fast path still runs


@pytest.mark.parametrize("source", [5, None, b"x", "", "a\x00b"])
def test_load_scenario_dict_source_named(source):
    with pytest.raises(SwarmsearchError, match="source"):
        load_scenario_dict(BASE, source=source)


# ------------------------------------------------------------------ kind 5: the budget of what allocates

def test_loading_does_not_count_a_recording():
    big = scenario(arena={"boundary": [[0, 0], [50, 0], [50, 50], [0, 50]]},
                   sim={"dt": 0.05, "duration": 100000.0, "cell_size": 0.5},
                   robot={"count": 256, "start": "random"})
    sc = load_scenario_dict(big)  # one env's arrays are small: loading and stepping are fine
    sim = ss.Simulator(sc, seed=0)
    sim.step(1)
    with pytest.raises(SwarmsearchError, match=r"duration: .* would need about .*SWARMSEARCH_MAX_MEMORY"):
        check_run(sc, 1, sc.sim.steps + 1, flag="duration")  # what a bench job checks: it records every step
