"""Headings under the mirror mapping (eqs. 11–12, DESIGN §2), compiled: the one place of the law.

A reflection across a line of direction ``a`` maps a heading ``theta -> 2a - theta``
(:func:`mirror_angle`). A robot's heading is ``theta = sigma g raw + phi``, so one reflection maps its
heading map ``(sigma, phi) -> (-sigma, 2a - phi)``; over a step of several reflections the headings map
as ``theta_out = parity theta_in + offset``, and each reflection maps ``(parity, offset) ->
(-parity, 2a - offset)`` (:func:`flip`). Offsets are kept in ``[-pi, pi)`` (:func:`wrap`).

The walls (:mod:`swarmsearch.world.mirror`), robot–robot contact (:mod:`swarmsearch.world.contact`) and
the concentric-search mirror (:mod:`swarmsearch.targets.search_kernels`) call these scalar functions;
they inline into their callers.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["flip", "mirror_angle", "wrap"]


@njit(cache=True, error_model="numpy", inline="always")
def mirror_angle(theta: float, a2: float) -> float:
    """The mirror image ``2a - theta`` [rad] of heading ``theta`` across a line of direction ``a``
    (``a2 = 2a``)."""
    return a2 - theta


@njit(cache=True, error_model="numpy", inline="always")
def flip(parity, offset: float, a2: float):
    """A heading map ``(parity, offset)`` after one more reflection, across a line of direction ``a``
    (``a2 = 2a``): ``(-parity, 2a - offset)``. ``parity`` is ``±1`` (float or int; also a robot's
    ``sigma``), ``offset`` [rad] (also its ``phi``)."""
    return -parity, mirror_angle(offset, a2)


@njit(cache=True, error_model="numpy", inline="always")
def wrap(angle: float) -> float:
    """``angle`` [rad] wrapped to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
