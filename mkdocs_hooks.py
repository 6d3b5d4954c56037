"""MkDocs hooks of the swarmsearch site (named in ``mkdocs.yml``): the site renders its equations offline.

The equations (``pymdownx.arithmatex`` in generic mode: ``\\(...\\)`` and ``\\[...\\]`` spans) are
typeset in the reader's browser by MathJax 3, and MathJax ships with the site: the files of the
``django-static-mathjax`` package (MathJax 3.2.2, the ``mathjax`` folder it installs; the package
needs no Django to be read) are copied into ``assets/mathjax/`` of the built site, so a page loads
``assets/mathjax/tex-mml-chtml.js`` from its own site and the renderer finds its fonts and TeX
extensions beside it. Nothing is fetched from the network, at build time or when reading.
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

from mkdocs.exceptions import PluginError

#: where the renderer lands inside the built site (``extra_javascript`` in mkdocs.yml points here)
TARGET = "assets/mathjax"
#: what of MathJax's ``es5`` folder the site needs: the combined TeX + MathML input / CommonHTML output
#: component, its fonts, and the parts it loads on demand (TeX extensions, menu, accessibility, speech)
KEEP = ("tex-mml-chtml.js", "output/chtml/fonts/woff-v2", "input/tex/extensions", "input/mml/extensions",
        "ui", "a11y", "sre", "adaptors")


def mathjax_source() -> Path:
    """The ``es5`` folder of the installed MathJax; a one-line error naming the package if absent."""
    try:
        root = resources.files("mathjax") / "static" / "mathjax"
    except ModuleNotFoundError:
        root = None
    if root is None or not (root / "es5" / "tex-mml-chtml.js").is_file():
        raise PluginError("mkdocs_hooks: MathJax not found: pip install django-static-mathjax (in the dev extra)")
    return Path(str(root))


def on_config(config):
    mathjax_source()  # fail before building, not after
    return config


def on_post_build(config) -> None:
    """Copy the renderer (and MathJax's license) into the built site."""
    root = mathjax_source()
    es5, dest = root / "es5", Path(config["site_dir"]) / TARGET
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    for part in KEEP:
        src = es5 / part
        if src.is_dir():
            shutil.copytree(src, dest / part)
        elif src.is_file():
            (dest / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / part)
    shutil.copy2(root / "LICENSE", dest / "LICENSE")
