"""The scenario an env is built on: a Scenario object, a packaged name or a path, with overrides."""

from __future__ import annotations

import os
from typing import Any

from ..errors import SwarmsearchError
from ..schema.spec import Scenario

__all__ = ["resolve_scenario"]


def resolve_scenario(scenario: Scenario | str | os.PathLike, **overrides: Any) -> Scenario:
    """A :class:`~swarmsearch.schema.spec.Scenario` from an object, a packaged name or a path.

    Args:
        scenario: the scenario, or what :func:`swarmsearch.load_scenario` accepts.
        **overrides: double-underscore overrides (``sim__dt=0.05``); with a Scenario object they are
            applied to the file it came from.

    Raises:
        ScenarioError: the file or an override is invalid.
        SwarmsearchError: overrides given with a Scenario built in code.
    """
    from ..config.scenario import load_scenario

    if isinstance(scenario, Scenario):
        if not overrides:
            return scenario
        if scenario.source is None:
            raise SwarmsearchError("overrides need a scenario name or file; this Scenario was built in code")
        return load_scenario(scenario.source, **overrides)
    if not isinstance(scenario, (str, os.PathLike)):
        raise SwarmsearchError(f"scenario must be a Scenario, a packaged name or a path, got {type(scenario).__name__}")
    return load_scenario(scenario, **overrides)
