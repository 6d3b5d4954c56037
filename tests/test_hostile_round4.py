"""Hostile input found by trying every door as a user would: a keyword of the env factories named like
an internal parameter, env and step counts no machine could hold or finish, ``view /``, and scheduler
addresses that are refused or not addresses at all. Each is one ``SwarmsearchError`` naming the
argument (the API) or one line and exit status 2 (the command line), at once."""

from __future__ import annotations

import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import swarmsearch as ss
from swarmsearch.cli import main
from swarmsearch.errors import SwarmsearchError

SCENARIO = "fig6-lorenz-walls"


@pytest.fixture(scope="module")
def scenario():
    return ss.load_scenario(SCENARIO)


@pytest.mark.parametrize("factory", ["parallel_env", "env", "vector_env"])
@pytest.mark.parametrize("keyword", ["n_envs", "roots", "sim_seed"])
def test_a_keyword_named_like_an_internal_parameter_is_an_unknown_override(factory, keyword):
    if factory == "vector_env" and keyword == "n_envs":
        pytest.skip("vector_env's own parameter")
    args = (SCENARIO, 2) if factory == "vector_env" else (SCENARIO,)
    with pytest.raises(SwarmsearchError, match=f"{keyword}: unknown key"):
        getattr(ss, factory)(*args, **{keyword: 1})


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=10**9, max_value=2**80))
def test_env_counts_beyond_memory_are_refused_before_any_work(scenario, n):
    for make in (lambda: ss.Simulator(scenario, n_envs=n), lambda: ss.vector_env(scenario, n)):
        t0 = time.perf_counter()
        with pytest.raises(SwarmsearchError, match=r"^n_envs=\d+: the arrays would need"):
            make()
        assert time.perf_counter() - t0 < 2.0


@pytest.fixture(scope="module")
def unstepped(scenario):
    """One simulator for every example below (building one takes longer than the example): a refused
    count must leave it unstepped, which each example checks before and after its refusals."""
    return ss.Simulator(scenario, n_envs=1, seed=0)


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=10**8 + 1, max_value=2**80))
def test_step_counts_are_bounded_like_a_scenarios(unstepped, n):
    sim = unstepped
    assert sim.time == 0.0
    with pytest.raises(SwarmsearchError, match=r"^n = \d+, over the limit .*SWARMSEARCH_MAX_STEPS"):
        sim.step(n)
    with pytest.raises(SwarmsearchError, match=r"^n_steps = \d+, over the limit .*SWARMSEARCH_MAX_STEPS"):
        sim.run(n)
    assert sim.time == 0.0


def test_view_of_a_folder_with_no_name(capsys):
    assert main(["view", "/"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("swarmsearch: error: view: RUN_DIR: / has no name") and "--out" in err[0]


@pytest.mark.parametrize("executor,address,needle", [
    ("dask", "tcp://127.0.0.1:1", "cannot reach scheduler 'tcp://127.0.0.1:1' (Connection refused)"),
    ("dask", "nonsense", "cannot reach scheduler 'nonsense' (missing port number"),
    ("ray", "not-an-address", "cannot reach cluster 'not-an-address'"),
])
def test_a_scheduler_refused_or_not_an_address_is_one_line_at_once(tmp_path, capsys, executor, address, needle):
    pytest.importorskip("distributed" if executor == "dask" else "ray")
    from _rooms import room_toml

    (tmp_path / "room.toml").write_text(room_toml(duration=1.0))
    t0 = time.monotonic()
    rc = main(["bench", str(tmp_path / "room.toml"), "--executor", executor, "--scheduler", address, "--seeds", "1",
               "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("swarmsearch")]
    assert rc == 2 and len(err) == 1 and needle in err[0], err
    assert time.monotonic() - t0 < 15


def test_a_polygon_of_too_many_points_is_refused_at_once():
    """300,000 boundary points (three times the edge limit) are refused by the edge budget, naming it,
    without first copying and validating the points one by one for tens of seconds."""
    import math

    n = 300_000
    pts = [[10 + 5 * math.cos(2 * math.pi * i / n), 10 + 5 * math.sin(2 * math.pi * i / n)] for i in range(n)]
    data = {"name": "big", "arena": {"boundary": pts}, "robots": [{"count": 1, "oscillator": "lorenz"}],
            "sim": {"duration": 1.0}}
    t0 = time.monotonic()
    with pytest.raises(ss.ScenarioError, match="arena: 300000 wall edges.*SWARMSEARCH_MAX_EDGES"):
        ss.load_scenario_dict(data)
    assert time.monotonic() - t0 < 20
