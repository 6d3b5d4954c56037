"""The compiled clip of an env step's actions."""

from __future__ import annotations

import math

from numba import njit

__all__ = ["clip_actions", "take_actions"]


@njit(cache=True, error_model="numpy", inline="always")
def _finite(actions):
    """Whether every entry of ``actions`` ``(N, 2)`` is finite."""
    for i in range(actions.shape[0]):
        if not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True, error_model="numpy")
def clip_actions(actions, low, high, turn_rate, speed, turn):
    """Clip ``actions`` ``(N, 2)`` in place to the box ``[low, high]`` (each ``(2,)``) and split it into
    the speed factors ``speed`` ``(1, N)`` and the turn rates ``turn`` ``(1, N)`` (``turn_rate`` times
    the turn action).

    Returns:
        False, changing nothing, where an action is not finite.
    """
    if not _finite(actions):
        return False
    for i in range(actions.shape[0]):
        s = min(max(actions[i, 0], low[0]), high[0])
        t = min(max(actions[i, 1], low[1]), high[1])
        actions[i, 0], actions[i, 1] = s, t
        speed[0, i] = s
        turn[0, i] = t * turn_rate
    return True


@njit(cache=True, error_model="numpy")
def take_actions(source, actions, low, high, turn_rate, speed, turn):
    """:func:`clip_actions` of the actions ``source`` ``(N, 2)`` (any real dtype; float32 as the action
    Boxes sample them): copied into ``actions`` ``(N, 2)`` float64 and clipped there.

    Returns:
        False, changing nothing, where an action is not finite.
    """
    if not _finite(source):
        return False
    for i in range(source.shape[0]):
        actions[i, 0], actions[i, 1] = source[i, 0], source[i, 1]
    return clip_actions(actions, low, high, turn_rate, speed, turn)
