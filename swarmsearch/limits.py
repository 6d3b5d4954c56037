"""The documented limits of the framework, overridable by environment variables (the bottom layer).

Every number that allocates or loops is bounded by one of :data:`LIMITS`
(``docs/scenario-format.md``, "Limits"): the scenario checks (:mod:`swarmsearch.config.budget`), the
API's arguments (:mod:`swarmsearch.sim.arguments`), ``oscillators.make`` and the ``chaos`` command
read them here. ``SWARMSEARCH_MAX_<NAME>`` overrides a limit, up to its ceiling.
"""

from __future__ import annotations

import math
import os

from .errors import SwarmsearchError

__all__ = ["CEILINGS", "LIMITS", "limit"]

#: Documented limits of one scenario (``docs/scenario-format.md``, "Limits"). Each is overridden by the
#: environment variable ``SWARMSEARCH_MAX_<NAME>`` (upper case), e.g. ``SWARMSEARCH_MAX_MEMORY=64e9``.
LIMITS: dict[str, float] = {
    "coordinate": 1e6,      # |x|, |y| of every point [m]
    "steps": 1e8,           # duration / dt
    "robots": 10_000,       # robots in the team
    "cells": 1e8,           # coverage grid cells of the arena's bounding box
    "footprint": 1e6,       # grid cells under one sensor disk
    "coupled_cells": 32,    # cells of one coupled hyperchaos network (its Jacobian is checked for stability)
    "lawnmower_rows": 1e5,  # rows of a lawnmower sweep (extent / spacing)
    "param": 1e4,           # |oscillator parameter|, |planner parameter|
    "state": 1e4,           # |oscillator state component|
    "memory": 8e9,          # estimated bytes of one env's arrays and a run's recording
    "file_bytes": 4e6,      # size of a scenario file
    "edges": 1e5,           # wall edges of the arena (polygon sides; a circle or VDP disk is 64 of them)
    "bounces": 1e3,         # sim.max_bounces (the step's trace holds one entry per reflection)
    "vdp_mu": 100.0,        # mu of a VDP target or obstacle (its limit cycle is integrated at setup)
    "patrol_points": 1e5,   # points of interest of [patrol] (a list, or the free cells of "cells")
    "waypoints": 1e4,       # waypoints of one transit target
    "latency": 1e5,         # comms.latency [steps] (the delay queue holds latency + 2 copies of what robots know)
    "network_cells": 1e4,   # cells of one hyperchaos system built by oscillators.make (an L x L Laplacian)
    "patch": 101,           # side of an env's observation patch (patch^2 entries per robot)
    "render_size": 4096,    # side of an env's rgb_array frame [px]
}

#: The most an override ``SWARMSEARCH_MAX_<NAME>`` may lift a limit to (beyond, no budget would hold:
#: a read of that many bytes, or arrays of that many entries, cannot be allocated); 1e18 for the others.
CEILINGS: dict[str, float] = {"file_bytes": 2.0**31, "memory": 2.0**50}

def limit(name: str) -> float:
    """The limit ``name`` of :data:`LIMITS`, or the value of ``SWARMSEARCH_MAX_<NAME>``.

    Raises:
        SwarmsearchError: the environment variable is not a positive number, or is over the limit's
            ceiling (:data:`CEILINGS`, 1e18 by default).
    """
    var = f"SWARMSEARCH_MAX_{name.upper()}"
    text = os.environ.get(var)
    if text is None:
        return LIMITS[name]
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and math.isfinite(value)):
        raise SwarmsearchError(f"{var}: expected a positive number, got {text[:40]!r}")
    ceiling = CEILINGS.get(name, 1e18)
    if value > ceiling:
        raise SwarmsearchError(f"{var}: {value:g} is over the most this limit may be lifted to ({ceiling:g})")
    return value
