"""The family table and what is generated from it: one compiled function of each kind per family,
named after the family, resolvable by its import path, keyed by the family's laws."""

from __future__ import annotations

import importlib
import subprocess
import sys

import numpy as np
import pytest

from swarmsearch.dynamics import fields, jacobians, kinds, rk
from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.oscillators.families import FAMILIES, by_code, family_of
from swarmsearch.sim import kernels

NAMES = [f.name for f in FAMILIES]


def test_the_table_is_the_codes_rows_and_builtin_systems():
    assert kinds.KINDS == {cls.name: f.code for f in FAMILIES for cls in f.systems}
    assert kinds.ROWS == {f.code: f.row for f in FAMILIES}
    assert set(kinds.KINDS) | {"hyperchaos"} == set(osc.names())
    for f in FAMILIES:
        assert by_code(f.code) is f
        for cls in f.systems:
            system = cls()
            assert family_of(cls) is f and system.dim == f.dim and system.pack()[0] == f.code


@pytest.mark.parametrize("table,prefix", [(fields.ROWS_BY_KIND, "_rows_"), (jacobians.JACOBIAN_ROWS, "_jacobian_rows_"),
                                          (rk.RK_ROWS, "_rk_rows_"), (kernels.KERNELS, "_step_")])
def test_every_family_has_its_own_generated_function(table, prefix):
    expected = {f.code: prefix + f.name for f in FAMILIES}
    if table is kernels.KERNELS:
        expected[-1] = "_step_mixed"
    assert {k: d.py_func.__qualname__ for k, d in table.items()} == expected
    # a name of its own: its own file in numba's disk cache
    assert len({d.py_func.__qualname__ for d in table.values()}) == len(table)


def test_the_kernels_resolve_by_their_import_path():
    for kind, kernel in kernels.KERNELS.items():
        name = kernel.py_func.__qualname__
        module = importlib.import_module(kernel.py_func.__module__)
        assert getattr(module, name) is kernel
        body = getattr(module, name.replace("_step_", "_core_"))
        assert body.py_func.__qualname__ == name.replace("_step_", "_core_")
        assert body.py_func.__name__ in kernel.py_func.__code__.co_names


def test_the_cache_keys_follow_the_laws():
    keys = {f.name: fields.law_key(f) for f in FAMILIES}
    assert len(set(keys.values())) == len(keys)
    for f in FAMILIES:
        cells = [c.cell_contents for c in kernels.KERNELS[f.code].py_func.__closure__]
        assert keys[f.name] in cells
    assert fields.table_key() in [c.cell_contents for c in kernels.KERNELS[-1].py_func.__closure__]


@pytest.mark.parametrize("name", NAMES)
def test_the_generated_rows_are_the_laws_called_one_state_at_a_time(name):
    f = next(f for f in FAMILIES if f.name == name)
    system = f.systems[0]()
    kind, p = system.pack()
    x = np.random.default_rng(3).uniform(-2.0, 2.0, size=(9, f.dim))
    y = np.zeros((9, 4))
    y[:, :f.dim] = x
    J = np.zeros((4, 4))
    want_f, want_j = [], []
    for r in range(9):
        want_f.append(np.array(f.field(p, *y[r]))[:f.dim])  # the plain law, run by Python
        f.jacobian(p, *y[r], J)
        want_j.append(J[:f.dim, :f.dim].copy())
    np.testing.assert_array_equal(system.deriv(x), want_f)
    np.testing.assert_array_equal(system.jacobian(x), want_j)


def test_importing_the_table_compiles_and_imports_nothing_compiled():
    code = ("import sys\nfrom swarmsearch.dynamics.oscillators import families\nfrom swarmsearch.dynamics import kinds\n"
            "print('numba' in sys.modules, len(families.FAMILIES))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", str(len(FAMILIES))]
