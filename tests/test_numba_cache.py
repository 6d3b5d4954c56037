"""Where numba's cache goes: beside the modules of a writable install; in the user's cache
(``$XDG_CACHE_HOME/swarmsearch/numba``, else ``~/.cache/swarmsearch/numba``) for a read-only one, set by
``import swarmsearch`` before numba is imported; ``NUMBA_CACHE_DIR`` of the user's own always wins. A
copy of the package on a read-only folder (a read-only bind mount in a mount namespace of its own when
run as root, whom file modes do not stop; the modes otherwise) compiles a kernel into the user's cache
and writes nothing into the package, and ``step_cache_is_cold`` looks where numba puts the step."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import swarmsearch
from swarmsearch import _numba_cache_dir

PACKAGE = Path(swarmsearch.__file__).resolve().parent


def test_the_decision(tmp_path):
    home = os.path.join(os.path.expanduser("~"), ".cache", "swarmsearch", "numba")
    assert _numba_cache_dir(str(tmp_path), {}) is None                      # writable: numba's own place
    assert _numba_cache_dir("/nonexistent/site-packages/swarmsearch", {}) == home
    assert _numba_cache_dir("/nonexistent/x", {"XDG_CACHE_HOME": "/c"}) == "/c/swarmsearch/numba"
    assert _numba_cache_dir("/nonexistent/x", {"XDG_CACHE_HOME": "rel"}) == home  # XDG: absolute paths only
    assert _numba_cache_dir("/nonexistent/x", {"NUMBA_CACHE_DIR": "/mine"}) is None


SCRIPT = """
import os, sys
import swarmsearch
from swarmsearch.compiled import _step_cache_place, step_cache_is_cold
import numba.core.caching as caching
cold = step_cache_is_cold()
from swarmsearch.world import cells
assert cells.cell_centre(3, 0.0, 0.5) == 1.75
kernels = os.path.join(os.path.dirname(swarmsearch.__file__), "sim", "kernels.py")
numba_place = os.path.join(os.environ["NUMBA_CACHE_DIR"], caching.UserProvidedCacheLocator.get_suitable_cache_subpath(kernels))
print(os.environ["NUMBA_CACHE_DIR"], cold, str(_step_cache_place()) == numba_place, sep="\\n")
"""


def _read_only(folder: Path) -> list[str]:
    """The command prefix that runs a command with ``folder`` read-only (skips where none can)."""
    if os.geteuid() != 0:
        for p in [folder, *folder.rglob("*")]:
            if p.is_dir():
                p.chmod(0o555)
        return []
    if shutil.which("unshare") is None:
        pytest.skip("root, and no unshare to mount the copy read-only")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"root, and no mount namespace of its own ({probe.stderr.decode().strip()})")
    return ["unshare", "-m", "sh", "-c", f'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" "$0" && '
                                          f'exec "$@"', str(folder)]


def test_a_read_only_install_caches_in_the_users_cache(tmp_path):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "swarmsearch", ignore=shutil.ignore_patterns("__pycache__"))
    before = sorted(str(p.relative_to(site)) for p in site.rglob("*"))
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "PYTHONPATH")}
    env.update(HOME=str(home), PYTHONPATH=str(site))
    prefix = _read_only(site)
    try:
        run = subprocess.run(prefix + [sys.executable, "-c", SCRIPT], env=env, cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
    finally:
        for p in [site, *site.rglob("*")]:
            if p.is_dir():
                p.chmod(0o755)
    assert run.returncode == 0, run.stderr[-3000:]
    where, cold, same = run.stdout.split()
    cache = home / ".cache" / "swarmsearch" / "numba"
    assert where == str(cache)
    assert cold == "True" and same == "True"       # a fresh cache; the step's folder is numba's own
    written = [p.name for p in cache.rglob("*.nbi")]
    assert any(n.startswith("cells.cell_centre-") for n in written), written
    assert sorted(str(p.relative_to(site)) for p in site.rglob("*")) == before   # nothing in the package


def test_a_users_numba_cache_dir_wins(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    run = subprocess.run([sys.executable, "-c", "import os, swarmsearch; print(os.environ['NUMBA_CACHE_DIR'])"],
                         env=env, capture_output=True, text=True, timeout=60)
    assert run.stdout.strip() == str(tmp_path / "mine"), run.stderr
