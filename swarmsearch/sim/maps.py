"""The step's maps phase: each robot's coverage map spread over its radio component, the envs in chunks.

The radio's labels (:mod:`swarmsearch.team.radio`) number the components in env order and never span
envs, so the labels of env rows ``lo:hi`` lie in ``labels[lo, 0] .. labels[hi, 0] - 1`` and index those
rows alone (labels that do not are spread in one call over every env, as before): each
chunk is one call of the compiled spread on views of its rows, on the threads of
:mod:`swarmsearch.sim.threads`, and the maps are the bits of one call over every env
(:func:`swarmsearch.team.comms.spread`), for any count of threads.
"""

from __future__ import annotations

import numpy as np

from ..team.comms import spread
from ..team.radio import spread_kernel
from . import threads

__all__ = ["spread_maps"]


def spread_maps(maps: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``out[e, n]`` = the OR of the maps of robot ``n``'s component in env ``e``.

    Args:
        maps: ``(E, N, C)`` bool, C-contiguous, the robots' coverage maps.
        labels: ``(E, N)`` int64, C-contiguous, the radio's canonical component labels.

    Returns:
        ``(E, N, C)`` bool, a fresh array.
    """
    maps, labels = np.ascontiguousarray(maps, dtype=bool), np.ascontiguousarray(labels, dtype=np.int64)
    E, N = labels.shape
    bounds = threads.bounds(E, N) if E * N >= 2 * threads.MIN_ROBOTS else ((0, E),)
    if len(bounds) < 2 or maps.shape[2] == 0:
        return np.ascontiguousarray(spread(maps, labels), dtype=bool)
    bases = [int(labels[lo, 0]) for lo, _ in bounds]
    tops = bases[1:] + [bases[-1] + (bounds[-1][1] - bounds[-1][0]) * N]
    if any(b >= t for b, t in zip(bases, tops)):  # not numbered in env order: the whole batch in one call
        return np.ascontiguousarray(spread(maps, labels), dtype=bool)
    out = np.empty(maps.shape, dtype=bool)
    done = threads.run(spread_kernel, [(maps[lo:hi], labels[lo:hi], out[lo:hi], b, t)
                                       for (lo, hi), b, t in zip(bounds, bases, tops)])
    if not all(done):  # a label outside its chunk's range: a component across chunks, or another numbering
        return np.ascontiguousarray(spread(maps, labels), dtype=bool)
    return out
