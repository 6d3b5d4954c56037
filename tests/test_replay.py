"""The replay page (swarmsearch.replay, ``run --html``, ``view``), checked in a real browser.

The browser is the distribution's Chromium (``apt-get install chromium``) driven by Playwright (the
``dev`` extra); ``.ci/run`` installs both. The browser tests skip, saying why, only where either is
missing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from _browser import chromium, open_offline

from swarmsearch.cli import main


TINY = """\
name = "tiny-replay"
description = "three robots, a found target and a moving one, six seconds"
[arena]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0]]
obstacles = [[[3.0, 3.0], [5.0, 3.0], [4.0, 5.0]]]
circles = [[6.5, 6.5, 0.5]]
[sim]
dt = 0.01
duration = 6.0
cell_size = 0.5
[[robots]]
count = 3
oscillator = "arnold"
params = { A = 0.5, B = 0.25, C = 0.25 }
state = [4.0, 3.5, 0.0]
heading = { mode = "state", index = 2 }
sensor_radius = 0.5
start = [[1.0, 1.0], [7.0, 1.0], [1.0, 7.0]]
[[targets]]
position = [1.8, 1.4]
radius = 0.5
influence = 1.5
[[targets]]
position = [6.0, 4.0]
radius = 0.5
influence = 1.5
motion = { kind = "random_walk", speed = 0.3 }
[comms]
range = 4.0
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny run with its page: ``(run_dir, page)``."""
    root = tmp_path_factory.mktemp("replay")
    (root / "tiny.toml").write_text(TINY)
    out, page = root / "run", root / "page.html"
    assert main(["run", str(root / "tiny.toml"), "--out", str(out), "--html", str(page), "--quiet"]) == 0
    return out, page


def test_page_is_one_file_with_the_run(run):
    out, page = run
    text = page.read_text(encoding="utf-8")
    assert "<script src" not in text and "<link rel=\"stylesheet\"" not in text
    for needle in ("http://", "https://"):
        assert needle not in text
    blob = text.split('<script type="application/json" id="run-data">')[1].split("</script>")[0]
    data = json.loads(blob.replace("<\\/", "</"))
    z = np.load(out / "trajectory.npz")
    assert data["meta"]["stride"] == 1 and len(data["t"]) == len(z["t"])
    assert data["world"]["labels"] == ["arnold"] * 3 and len(data["world"]["obstacles"]) == 1
    kinds = {ev["kind"] for ev in data["envs"][0]["events"]}
    assert {"found", "known", "all_known", "search_start"} <= kinds
    # the final covered ground is the run's own grid
    covered = z["covered"][0].ravel() & z["free"].ravel()
    assert sorted(c for c, _ in data["envs"][0]["cover"]) == np.nonzero(covered)[0].tolist()


def test_decimation_keeps_the_page_small(run, monkeypatch):
    import swarmsearch.replay as replay

    monkeypatch.setattr(replay, "MAX_VALUES", 1000)
    data = replay.page_data(run[0])
    t = np.load(run[0] / "trajectory.npz")["t"]
    assert data["meta"]["stride"] > 1 and len(data["t"]) * (3 * 3 * 1 + 2 + 1) <= 1000 + 3 * 3 + 3
    assert data["t"][-1] == pytest.approx(t[-1], abs=1e-3)  # the last sample is kept


def test_view_writes_the_page_and_prints_its_path(run, tmp_path, capsys):
    target = tmp_path / "again.html"
    assert main(["view", str(run[0]), "--out", str(target)]) == 0
    assert capsys.readouterr().out.strip() == str(target) and target.stat().st_size > 10_000


@pytest.mark.parametrize("argv", [["view", "/no/such/run"], ["view", "{tmp}"], ["view", "{run}", "--out", "x.png"],
                                  ["run", "open-square", "--html", "page.txt"]])
def test_bad_input_is_one_line_and_exit_2(argv, run, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path, run=run[0]) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarmsearch: error: ") and err.count("\n") == 1


# ---------------------------------------------------------------------- in the browser
@pytest.fixture(scope="module")
def browser():
    yield from chromium()


@pytest.fixture
def page(browser, run):
    """The run's page, opened with every request but the page's own file refused and recorded."""
    p = open_offline(browser, run[1], run[1].resolve().as_uri(),
                     "window.swarmsearch && window.swarmsearch.ready === true")
    yield p
    p.close()


def _pixel(page, x, y):
    return page.evaluate("([x, y]) => Array.from(document.getElementById('view').getContext('2d')"
                         ".getImageData(Math.round(x), Math.round(y), 1, 1).data.slice(0, 3))", [x, y])


def _close(a, b, tol=24):
    return max(abs(int(u) - int(v)) for u, v in zip(a, b)) <= tol


def test_no_request_and_no_console_error(page):
    page.evaluate("window.swarmsearch.seek(window.swarmsearch.duration / 2)")
    page.mouse.move(300, 300)
    assert page.requests == [] and page.errors == []
    assert page.evaluate("window.swarmsearch.duration") == pytest.approx(6.0, abs=0.05)


def test_robots_are_drawn_where_the_trajectory_has_them(page, run):
    z = np.load(run[0] / "trajectory.npz")
    probed = 0
    for s in (0, len(z["t"]) // 2, len(z["t"]) - 1):
        t = float(z["t"][s])
        page.evaluate(f"window.swarmsearch.seek({t!r})")
        assert page.evaluate("window.swarmsearch.time()") == pytest.approx(t)
        pos = z["positions"][s, 0]
        for n, (x, y) in enumerate(pos):
            if np.min(np.delete(np.linalg.norm(pos - pos[n], axis=1), n), initial=np.inf) < 0.4:
                continue  # touching another robot's disc: not a clean probe
            u, v = page.evaluate(f"window.swarmsearch.toPixel({float(x)!r}, {float(y)!r})")
            want = page.evaluate(f"window.swarmsearch.robotColour({n})")
            assert _close(_pixel(page, u, v), want), (s, n)
            # and not a robot colour a disc's width away, where the robot is not
            assert not _close(_pixel(page, u + 15, v + 15), want), (s, n)
            probed += 1
    assert probed >= 6


def test_play_advances_time(page):
    page.evaluate("window.swarmsearch.seek(0); window.swarmsearch.play()")
    page.wait_for_timeout(600)
    assert page.evaluate("window.swarmsearch.time()") > 0.05
    page.click("#play")  # the button pauses it
    t = page.evaluate("window.swarmsearch.time()")
    page.wait_for_timeout(300)
    assert page.evaluate("window.swarmsearch.time()") == t


@pytest.mark.parametrize("layer", ["coverage", "robots", "links", "targets"])
def test_toggling_a_layer_changes_the_picture(page, layer):
    page.evaluate("window.swarmsearch.seek(window.swarmsearch.duration)")
    before = page.evaluate("document.getElementById('view').toDataURL()")
    page.click(f"#layer-{layer}")
    after = page.evaluate("document.getElementById('view').toDataURL()")
    page.click(f"#layer-{layer}")
    assert after != before
    assert page.evaluate("document.getElementById('view').toDataURL()") == before
