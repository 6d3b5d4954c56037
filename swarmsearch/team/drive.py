"""Drive limits: the two-wheeled robot of eq. 1 with bounded inputs, compiled (one law).

The ideal robot turns instantly to the chaotic heading ``theta``. A robot with drive limits has a
heading ``psi`` of its own that follows ``theta`` as a reference, with the unicycle of eq. 1 and
bounded inputs, over one step ``dt``:

    omega = clip(wrap(theta - psi) / dt, -w_max, w_max),  w_max = min(max_turn_rate, 2 max_wheel_speed / wheel_base)
    v     = min(v_ref, max_speed, max_wheel_speed - |omega| wheel_base / 2)
    psi  <- psi + omega dt;   x <- x + v dt (cos psi, sin psi)

so the turn rate never exceeds its bound, and the wheel speeds ``v +- omega wheel_base / 2`` stay
within ``max_wheel_speed`` (the robot slows down to turn where it must, and turns on the spot at the
wheels' limit). The mirror mapping reflects ``psi`` with the heading map: ``psi -> parity psi + offset``.

:func:`follow` is the law; the step kernel (:mod:`swarmsearch.sim.kernels`) calls it for every
limited robot. :class:`DriveTable` holds the per-robot bounds, :class:`DriveState` what the law keeps.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
from numba import njit

from ..world.angles import wrap

__all__ = ["DriveState", "DriveTable", "build_drive", "follow", "new_drive_state"]


class DriveTable(NamedTuple):
    """Per-robot drive bounds (``inf`` where unbounded).

    Attributes:
        on: ``(1,)`` int, 1 where some robot has drive limits (the kernel keeps ``psi`` then).
        limited: ``(N,)`` uint8, 1 for a robot with drive limits.
        turn: ``(N,)`` the angular-velocity bound ``w_max`` [rad/s] (wheels included).
        speed: ``(N,)`` the forward-speed bound [m/s].
        half_base: ``(N,)`` half the wheel base [m] (0 without wheel bounds).
        wheel: ``(N,)`` the wheel-speed bound [m/s] (``inf`` without).
    """

    on: np.ndarray
    limited: np.ndarray
    turn: np.ndarray
    speed: np.ndarray
    half_base: np.ndarray
    wheel: np.ndarray


class DriveState(NamedTuple):
    """What the drive law keeps, each ``(E, N)`` (``(0, 0)`` when no robot is limited).

    Attributes:
        psi: the robot's own heading [rad]; omega: its angular velocity of the last step [rad/s];
        v: its forward speed of the last step [m/s]; limited_steps: int, steps spent at the turn-rate
        bound (the reference turned faster than the robot may).
    """

    psi: np.ndarray
    omega: np.ndarray
    v: np.ndarray
    limited_steps: np.ndarray


@njit(cache=True, error_model="numpy", inline="always")
def follow(ref, psi, v_ref, dt, turn, speed, half_base, wheel):
    """One step of the limited robot toward the reference heading ``ref`` at reference speed ``v_ref``.

    Returns:
        ``(psi_new, omega, v, at_limit)``: the new heading, the angular velocity (``|omega| <= turn``
        exactly), the forward speed (``v + |omega| half_base <= wheel`` up to rounding) and whether the
        turn rate was bounded this step.
    """
    err = wrap(ref - psi)
    want = err / dt
    omega = min(max(want, -turn), turn)
    v = min(v_ref, speed)
    if half_base > 0.0:
        v = max(min(v, wheel - abs(omega) * half_base), 0.0)
    return psi + omega * dt, omega, v, abs(want) > turn


def build_drive(specs: Sequence, counts: Sequence[int]) -> DriveTable:
    """The :class:`DriveTable` of the robot groups (``specs``: each group's ``drive`` or ``None``)."""
    n = int(sum(counts))
    limited = np.zeros(n, dtype=np.uint8)
    turn, speed = np.full(n, np.inf), np.full(n, np.inf)
    half_base, wheel = np.zeros(n), np.full(n, np.inf)
    at = 0
    for d, c in zip(specs, counts):
        sl = slice(at, at + c)
        at += c
        if d is None:
            continue
        limited[sl] = 1
        w = np.inf if d.max_turn_rate is None else float(d.max_turn_rate)
        if d.wheel_base is not None:
            half_base[sl] = 0.5 * float(d.wheel_base)
            wheel[sl] = float(d.max_wheel_speed)
            w = min(w, float(d.max_wheel_speed) / (0.5 * float(d.wheel_base)))
        turn[sl] = w
        speed[sl] = np.inf if d.max_speed is None else float(d.max_speed)
    return DriveTable(on=np.array([int(limited.any())], dtype=np.int64), limited=limited, turn=turn, speed=speed,
                      half_base=half_base, wheel=wheel)


def new_drive_state(table: DriveTable, theta: np.ndarray) -> DriveState:
    """The drive state at t = 0: every robot heading along its reference ``theta`` ``(E, N)``, at rest."""
    if not table.on[0]:
        z = np.zeros((0, 0))
        return DriveState(psi=z, omega=z, v=z, limited_steps=np.zeros((0, 0), dtype=np.int64))
    E, N = theta.shape
    return DriveState(psi=np.ascontiguousarray(theta, dtype=float).copy(), omega=np.zeros((E, N)),
                      v=np.zeros((E, N)), limited_steps=np.zeros((E, N), dtype=np.int64))
