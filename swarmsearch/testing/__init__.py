"""Checks shipped for users' own scenarios and environments, and a pytest plugin.

>>> from swarmsearch.testing import check_scenario
>>> check_scenario("scenarios/office.toml", n_steps=50)  # doctest: +SKIP

Run ``pytest --swarmsearch-scenarios=DIR`` to get one test per ``*.toml`` in DIR
(:mod:`swarmsearch.testing.plugin`).
"""

from __future__ import annotations

__all__ = ["check_determinism", "check_env", "check_scenario", "check_simulator_invariants"]


def __getattr__(name: str):
    if name in __all__:
        from . import checks

        return getattr(checks, name)
    raise AttributeError(f"module 'swarmsearch.testing' has no attribute {name!r}")
