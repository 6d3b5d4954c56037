"""The documentation stays true: the gallery script runs, quoted commands exist, the site builds."""

from __future__ import annotations

import importlib.util
import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.bench import list_suites
from swarmsearch.cli import build_parser
from swarmsearch.errors import SwarmsearchError
from swarmsearch.config.scenario import list_scenarios

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GALLERY = DOCS / "gallery"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _load_make():
    spec = importlib.util.spec_from_file_location("gallery_make", GALLERY / "make.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _png_size(path: pathlib.Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC, f"{path} is not a PNG"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


# ---------------------------------------------------------------------------------------------- gallery
def test_gallery_covers_the_papers_figures_with_packaged_scenarios():
    make = _load_make()
    labels = ["2", "3", "4", "6", "7", "8"] + [f"{n}{c}" for n in (10, 11, 12) for c in "abc"]
    assert list(make.FIGURES) == labels
    packaged = set(list_scenarios())
    for label, name in make.FIGURES.items():
        assert name in packaged
        assert name.startswith(f"fig{label}-")


def test_gallery_rejects_an_unknown_figure(tmp_path, capsys):
    make = _load_make()
    assert make.main(["--quick", "--out", str(tmp_path), "--only", "fig6-lorenz-wals"]) == 2
    assert "did you mean 'fig6-lorenz-walls'" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))
    with pytest.raises(SwarmsearchError, match="duration scale"):
        make.make_figure("fig2-lorenz", tmp_path, duration_scale=0.0)


def test_gallery_page_shows_every_committed_picture():
    make = _load_make()
    page = (GALLERY / "index.md").read_text(encoding="utf-8")
    for name in make.FIGURES.values():
        png = GALLERY / f"{name}.png"
        assert png.is_file(), f"{png} missing: run python docs/gallery/make.py"
        assert png.stat().st_size < 200_000
        assert f"]({name}.png)" in page
        assert f"--only {name}" in page


# ------------------------------------------------------------------------------------ quoted commands
_FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)
_INLINE = re.compile(r"`((?:python -m )?swarmsearch [^`]+)`")
_PLACEHOLDER = re.compile(r"\[|\||\.\.\.|\b[A-Z][A-Z_]{1,}\b")


def _commands(text: str) -> list[str]:
    """Every ``swarmsearch ...`` command of a page: shell lines of code blocks and inline code."""
    found = []
    for block in _FENCE.findall(text):
        block = block.replace("\\\n", " ")
        for line in block.splitlines():
            line = line.strip().removeprefix("$ ")
            for part in re.split(r"&&|;", line):
                part = " ".join(part.split(" #", 1)[0].split())
                if part.startswith(("swarmsearch ", "python -m swarmsearch ")) or part in ("swarmsearch",):
                    found.append(part)
    found += [" ".join(c.split()) for c in _INLINE.findall(_FENCE.sub("", text))]
    return found


def _all_commands() -> list[tuple[str, str]]:
    pages = sorted(DOCS.rglob("*.md"))
    return [(str(p.relative_to(ROOT)), c) for p in pages for c in _commands(p.read_text(encoding="utf-8"))]


def test_the_docs_quote_commands():
    cmds = [c for _, c in _all_commands()]
    assert "swarmsearch run fig6-lorenz-walls --plot runs/fig6.png" in cmds
    assert sum(c.startswith("swarmsearch run fig") for c in cmds) >= 15  # one per gallery figure


def test_command_parser_of_this_test_finds_blocks_and_inline_code():
    text = ("Run `swarmsearch chaos lorenz` now.\n\n```bash\n$ swarmsearch list  # all\n"
            "pip install x && swarmsearch run fig2-lorenz \\\n  --seed 1\nimport swarmsearch as ss\n```\n")
    assert _commands(text) == ["swarmsearch list", "swarmsearch run fig2-lorenz --seed 1", "swarmsearch chaos lorenz"]


def _check_command(cmd: str) -> None:
    words = shlex.split(cmd)
    words = words[3:] if words[0] == "python" else words[1:]
    if not words or words[0] in ("-h", "--help", "--version"):
        return
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # the sub-command parsers
    assert words[0] in commands, f"not a sub-command: {words[0]!r}"
    if len(words) == 1 or _PLACEHOLDER.search(" ".join(words[1:])):
        return  # a synopsis or a bare mention: the sub-command is all there is to check
    args = parser.parse_args(words)
    scenarios = set(list_scenarios())
    if args.command == "run":
        assert args.scenario in scenarios, f"not a packaged scenario: {args.scenario!r}"
    elif args.command == "bench":
        for target in args.targets:
            assert target in scenarios or target in list_suites() or (ROOT / target).is_file(), (
                f"not a suite, packaged scenario or file: {target!r}")
    elif args.command == "chaos":
        assert args.oscillator in osc.names(), f"not an oscillator: {args.oscillator!r}"
    elif args.command == "validate":
        for f in args.files:
            if f.startswith("scenarios/"):
                assert (ROOT / f).is_file(), f"no such scenario file: {f}"


@pytest.mark.parametrize("page,cmd", _all_commands())
def test_every_quoted_command_is_real(page, cmd):
    _check_command(cmd)


@pytest.mark.parametrize("cmd,message", [
    ("swarmsearch runn fig2-lorenz", "not a sub-command"),
    ("swarmsearch run fig2-lorentz --plot x.png", "not a packaged scenario"),
    ("swarmsearch chaos lornez", "not an oscillator"),
    ("swarmsearch bench no-such-suite", "not a suite"),
])
def test_a_wrong_command_is_caught(cmd, message):
    with pytest.raises(AssertionError, match=message):
        _check_command(cmd)


def test_a_wrong_option_is_caught():
    with pytest.raises(SwarmsearchError, match="unrecognized arguments"):
        _check_command("swarmsearch run fig2-lorenz --no-such-option")


def test_quick_start_commands_match_the_readme():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    home = (DOCS / "index.md").read_text(encoding="utf-8")
    for cmd in ('python -m pip install -e ".[dev]" && swarmsearch run yard-team --plot runs/yard-team.png '
                '--animate runs/yard-team.gif',
                "python -m pytest"):
        assert cmd in readme and cmd in home


def test_the_batch_example_shows_environments_that_differ(capsys):
    """The README's and the home page's ``Simulator(..., n_envs=8, seed=1)`` example, run as written,
    prints eight different coverages (in the range its comment gives) and the shape it says."""
    blocks = []
    for page in (ROOT / "README.md", DOCS / "index.md"):
        found = [b for b in re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S) if "n_envs=8" in b]
        assert len(found) == 1, page
        blocks.append(found[0])
    assert blocks[0] == blocks[1]
    exec(compile(blocks[0], "README.md", "exec"), {})
    coverage, shape = capsys.readouterr().out.strip().split("\n")
    values = [float(v) for v in coverage.strip("[]").split()]
    assert len(values) == 8 and len(set(values)) > 4 and 0.184 <= min(values) and max(values) <= 0.2144
    assert shape == "(8, 4, 2)"


# ------------------------------------------------------------------------------------------ the site
def test_every_page_is_in_the_nav():
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = set(re.findall(r":\s*([\w./-]+\.md)\s*$", config, re.M))
    for page in nav:
        assert (DOCS / page).is_file(), f"mkdocs.yml names a missing page {page}"
    for required in ("index.md", "model.md", "contributing.md", "gallery/index.md", "oscillators.md",
                     "mirror-mapping.md", "targets.md", "communication.md", "scenario-format.md", "simulator.md"):
        assert required in nav


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> pathlib.Path:
    """The site, built once with ``mkdocs build --strict`` (as CI does)."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    out = tmp_path_factory.mktemp("site") / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def test_mkdocs_build_is_strict(site):
    assert (site / "model" / "index.html").is_file()
    assert (site / "gallery" / "fig6-lorenz-walls.png").is_file()


#: a tag that makes a browser fetch a script, a stylesheet or a font: ``<script src>``, ``<link href>``
#: (stylesheets, preloads, fonts), ``<iframe src>``; and, in CSS, ``url(...)`` and ``@import``
_FETCHING_TAG = re.compile(r"<(script|link|iframe)\b[^>]*?\b(src|href)\s*=\s*[\"']([^\"']+)[\"']", re.I)
_CSS_URL = re.compile(r"(?:url\(\s*[\"']?|@import\s+[\"'])([^\"')]+)", re.I)
_EXTERNAL = re.compile(r"^(https?:)?//", re.I)


def test_the_site_reads_offline_no_page_fetches_from_the_network(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 10
    external = []
    for page in pages:
        for tag, _, url in _FETCHING_TAG.findall(page.read_text(encoding="utf-8")):
            if _EXTERNAL.match(url) and not (tag.lower() == "link" and "canonical" in url):
                external.append(f"{page.relative_to(site)}: <{tag}> {url}")
    for css in site.rglob("*.css"):
        for url in _CSS_URL.findall(css.read_text(encoding="utf-8", errors="replace")):
            if _EXTERNAL.match(url.strip()):
                external.append(f"{css.relative_to(site)}: {url}")
    assert not external, "\n".join(external[:20])
    # the renderer every page loads is the site's own copy, with the fonts it asks for beside it
    model = (site / "model" / "index.html").read_text(encoding="utf-8")
    assert 'src="../assets/mathjax/tex-mml-chtml.js"' in model
    assert (site / "assets" / "mathjax" / "tex-mml-chtml.js").stat().st_size > 500_000
    assert (site / "assets" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2" / "MathJax_Main-Regular.woff").is_file()
    assert (site / "assets" / "mathjax" / "input" / "tex" / "extensions" / "boldsymbol.js").is_file()


def _equations(site: pathlib.Path) -> dict[str, list[tuple[str, bool]]]:
    """Every arithmatex equation of the site, ``{page: [(tex, display), ...]}``."""
    import html

    span = re.compile(r'<(?:span|div) class="arithmatex">(.*?)</(?:span|div)>', re.S)
    out = {}
    for page in sorted(site.rglob("*.html")):
        found = []
        for body in span.findall(page.read_text(encoding="utf-8")):
            tex = html.unescape(body).strip()
            if tex.startswith("\\(") and tex.endswith("\\)"):
                found.append((tex[2:-2], False))
            elif tex.startswith("\\[") and tex.endswith("\\]"):
                found.append((tex[2:-2], True))
            else:
                raise AssertionError(f"{page.relative_to(site)}: an equation MathJax would not see: {tex[:60]}")
        if found:
            out[str(page.relative_to(site))] = found
    return out


_TYPESET = r"""
const root = process.argv[1];
require(root + '/es5/node-main.js').init({loader: {load: ['input/tex', 'output/svg']}}).then(async (MathJax) => {
  const out = [];
  for (const [tex, display] of JSON.parse(require('fs').readFileSync(0, 'utf8'))) {
    const node = await MathJax.tex2svgPromise(tex, {display});
    const svg = MathJax.startup.adaptor.outerHTML(node);
    out.push(/data-mjx-error|<merror/.test(svg) ? 'error' : (svg.includes('<path') ? 'ok' : 'empty'));
  }
  console.log(JSON.stringify(out));
}).catch(e => { console.error(e.message); process.exit(1); });
"""


def test_every_equation_of_the_site_typesets_with_the_bundled_mathjax(site):
    """The site's equations, typeset by the MathJax the site ships (run under node, which reads the
    same package offline): each gives glyphs and no TeX error; eq. 1 of the model page is among them."""
    import json
    import shutil

    sys.path.insert(0, str(ROOT))
    try:
        from mkdocs_hooks import mathjax_source
    finally:
        sys.path.remove(str(ROOT))
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    eqs = _equations(site)
    # eq. 1, the robot, as docs/model.md writes it: a display equation of the model page
    assert (r"\dot x = v \cos\theta, \qquad \dot y = v \sin\theta, \qquad \dot\theta = \omega .", True) in \
        [(tex.strip(), display) for tex, display in eqs["model/index.html"]]
    flat = [(page, tex, display) for page, items in eqs.items() for tex, display in items]
    assert len(flat) > 50
    proc = subprocess.run([node, "-e", _TYPESET, str(mathjax_source())], input=json.dumps([[t, d] for _, t, d in flat]),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads(proc.stdout)
    bad = [f"{page}: {tex}" for (page, tex, _), r in zip(flat, results) if r != "ok"]
    assert not bad, "\n".join(bad[:20])
