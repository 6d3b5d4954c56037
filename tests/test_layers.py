"""The package's layers read top-down: each folder imports only from the folders below it.

The contract is ``[tool.importlinter]`` in ``pyproject.toml`` (import-linter); this test runs the
linter, so a lazy import that runs back up a layer fails the suite, not only CI.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_import_contracts_kept():
    linter = pathlib.Path(sys.executable).with_name("lint-imports")
    cmd = [str(linter)] if linter.exists() else ["lint-imports"]
    run = subprocess.run(cmd + ["--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "0 broken" in run.stdout


def test_import_swarmsearch_compiles_nothing():
    """``import swarmsearch`` loads neither numba nor any layer below the facade."""
    code = ("import sys, swarmsearch; "
            "heavy = sorted(m for m in sys.modules if m == 'numba' or m.startswith('swarmsearch.')); "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "swarmsearch.errors", out
