"""Packaged presets: they load, they stay chaotic, and bad preset files are clear errors."""

import pytest

from swarmsearch.errors import ScenarioError
from swarmsearch.config.presets import apply_preset, list_presets, load_preset, preset_toml
from swarmsearch.config.scenario import load_scenario
from swarmsearch.tune import MIN_LAMBDA, MIN_LYAPUNOV_TIMES, chaos_rate


@pytest.mark.parametrize("name", list_presets())
def test_packaged_preset_loads_and_is_chaotic_over_a_600_s_mission(name):
    p = load_preset(name)
    lam = chaos_rate(p.oscillator, dict(p.params))
    assert lam > MIN_LAMBDA
    assert lam * p.heading.time_scale * 600.0 >= MIN_LYAPUNOV_TIMES
    sc = apply_preset(load_scenario("open-square"), p)
    assert all(g.oscillator == p.oscillator for g in sc.robots)
    if p.comms:
        assert sc.comms.share_coverage == p.comms.get("share_coverage", sc.comms.share_coverage)


def test_preset_text_round_trips(tmp_path):
    p = load_preset("lorenz-search-team")
    path = tmp_path / "x.toml"
    path.write_text(preset_toml(p))
    assert load_preset(path) == p


@pytest.mark.parametrize("text,field", [
    ('[planner]\noscillator = "lorentz"\n', "planner.oscillator"),
    ('[planner]\noscillator = "lorenz"\nspeed = 3\n', "planner.speed"),
    ('[planner]\noscillator = "lorenz"\ncoverage_bias = -1\n', "planner.coverage_bias"),
    ('[planner]\noscillator = "lorenz"\nheading = { time_scale = 0.0 }\n', "planner.heading.time_scale"),
    ('[planner]\noscillator = "lorenz"\nparams = { sigma = "x" }\n', "planner.params"),
    ('name = "x"\n', "planner"),
    ('[planner]\noscillator = "lorenz"\nheading = { mode = "spin" }\n', "planner.heading.mode"),
    ('[planner]\noscillator = "lorenz"\nheading = { gain = "big" }\n', "planner.heading.gain"),
    ('wat = 1\n[planner]\noscillator = "lorenz"\n', "wat"),
])
def test_bad_preset_files(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")) as info:
        load_preset(path)
    assert "bad.toml" in str(info.value)
