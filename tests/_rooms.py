"""The small square room the bench and cluster tests sweep: one random-walk robot, a few seconds."""

from __future__ import annotations


def room_toml(name: str = '"room"', side: float = 4, duration: float = 2.0, start: str = '"random"') -> str:
    """A scenario file's text: a ``side`` m square, one random-walk robot at 1 m/s with a 0.3 m sensor,
    ``dt`` 0.1 s for ``duration`` s on a 0.5 m grid.

    Args:
        name: the ``name`` value as TOML (quoted, or any hostile value a test wants to try).
        side: the square's side [m].
        duration: simulated time [s].
        start: the robot's ``start`` value as TOML (``'"random"'`` or ``"[[1.0, 1.0]]"``).
    """
    return f"""
name = {name}
[arena]
boundary = [[0, 0], [{side}, 0], [{side}, {side}], [0, {side}]]
[sim]
dt = 0.1
duration = {duration}
cell_size = 0.5
[[robots]]
count = 1
oscillator = "random_walk"
speed = 1.0
sensor_radius = 0.3
start = {start}
"""
