"""The simulator's names for the parts of its setup and state (what users and adapters read).

:class:`SimulatorViews` gives a class with ``setup`` (:class:`~swarmsearch.sim.setup.Setup`), ``state``
(:class:`~swarmsearch.sim.state.State`) and ``_work`` (:class:`~swarmsearch.sim.step.Work`) the
attributes of the simulator's public surface: read-only views of the setup, views of the state
whose setters keep each array's dtype and C layout (the compiled step relies on them), and the
derived quantities (coverage, what is found and known, idleness).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SimulatorViews"]


def _setup(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.setup, name), doc=doc)


def _robot(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.setup.robots, name), doc=f"``(N,)`` {doc}")


def _array(name: str, dtype, doc: str) -> property:
    """A state array, set as a C-contiguous array of ``dtype``."""
    return property(lambda self: getattr(self.state, name),
                    lambda self, v: setattr(self.state, name, np.ascontiguousarray(v, dtype=dtype)), doc=doc)


def _owner(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.state, name), lambda self, v: setattr(self.state, name, v), doc=doc)


class SimulatorViews:
    """Named views of a simulator's ``setup`` and ``state`` (see the module docstring)."""

    scenario = _setup("scenario", "The validated scenario.")
    dt = _setup("dt", "Robot time step [s].")
    tableau = _setup("tableau", "The integrator's Butcher tableau.")
    arena = _setup("arena", "The :class:`~swarmsearch.world.arena.Arena`.")
    body_radius = _setup("body_radius", "The robots' body radius [m] (one for the team).")
    grid = _setup("grid", "The :class:`~swarmsearch.world.coverage.CoverageGrid`.")
    group_slices = _setup("group_slices", "Each robot group's robots.")
    n_robots = _setup("n_robots", "N, robots per env.")
    controllers = _setup("controllers", "Each group's :class:`~swarmsearch.team.planners.Controller`.")
    model = _setup("model", "The compiled step's :class:`~swarmsearch.sim.model.Model`.")
    strategies = _setup("strategies", "The team strategies (dispersion, territory, frontier).")
    motion = _setup("motion", "The targets' motion (:class:`~swarmsearch.targets.motion.TargetMotion`), or None.")
    speed = _robot("speed", "speeds [m/s].")
    gain = _robot("gain", "heading gains.")
    sensor_radius = _robot("sensor_radius", "sensor radii [m].")
    report_noise = _robot("report_noise", "standard deviations of the position reports [m].")
    detection_probability = _robot("detection_probability", "detection probabilities per second in reach.")
    bias_gain = _robot("bias_gain", "coverage-bias gains.")
    bias_lookahead = _robot("bias_lookahead", "coverage-bias lookaheads [m].")
    bias_angle = _robot("bias_angle", "coverage-bias probe angles [rad].")

    positions = _array("positions", float, "``(E, N, 2)`` robot positions [m].")
    sigma = _array("sigma", float, "``(E, N)`` mirror parity of the heading maps.")
    phi = _array("phi", float, "``(E, N)`` heading offsets of the heading maps [rad].")
    visits = _array("visits", np.int64, "``(E, n_cells)`` visit counts.")
    path_length = _array("path_length", float, "``(E, N)`` distance travelled [m].")
    bounces = _array("bounces", np.int64, "``(E, N)`` wall reflections so far.")
    _headings = _array("theta", float, "``(E, N)`` headings [rad].")
    discovery = _owner("discovery", "What is found, known and searched (:class:`~swarmsearch.targets.discovery.Discovery`).")
    comms = _owner("comms", "The radio (:class:`~swarmsearch.team.comms.CommsState`).")
    patrol = _owner("patrol", "Visits and idleness of the points of interest (:class:`~swarmsearch.world.idleness.Patrol`), or None.")
    odometry = _owner("odometry", "The position estimates of the position-using planners (:mod:`swarmsearch.team.odometry`).")
    reports = _owner("reports", "The position reports (:class:`~swarmsearch.team.reports.PositionReports`).")
    noise_rng = _owner("noise_rng", "The controllers' noise stream(s).")
    sense_rng = _owner("sense_rng", "The sensing stream(s).")
    states = _owner("oscillators", "Per group, ``(E, Ng, d)`` its controller's states.")

    @property
    def covered(self) -> np.ndarray:
        """``(E, n_cells)`` bool, the team's coverage grid."""
        return self.state.covered

    @covered.setter
    def covered(self, value: np.ndarray) -> None:
        self.state.covered = np.ascontiguousarray(value, dtype=bool)
        self.state.n_covered = np.count_nonzero(value, axis=1).astype(np.int64)

    @property
    def robot_map(self) -> np.ndarray | None:
        """``(E, N, n_cells)`` bool, the coverage map each robot knows of — its own footprints, merged over
        its communication component every step when ``[comms] share_coverage`` is on — kept when maps
        are shared or a group uses ``coverage_bias`` or the frontier strategy, else ``None``."""
        return self.state.robot_maps if self.state.robot_maps.shape[2] else None

    @robot_map.setter
    def robot_map(self, value: np.ndarray) -> None:
        self.state.robot_maps = np.ascontiguousarray(value, dtype=bool)

    wall_bounces = property(lambda self: self.state.wall_bounces,
                            doc="``(E, R)`` int, reflections per env and reflecting object, in the order of "
                                "``arena.wall_names`` (the outer wall ``\"boundary\"``, then ``\"obstacles[i]\"``, ...).")
    n_covered = property(lambda self: self.state.n_covered, doc="``(E,)`` number of covered cells.")
    headings = property(lambda self: self.state.theta, doc="``(E, N)`` current headings theta [rad].")
    time = property(lambda self: self.state.clock.time, doc="Current time [s] since the last reset.")
    steps_done = property(lambda self: self.state.clock.steps_done, doc="Steps taken since the last reset.")
    env_steps = property(lambda self: self.state.clock.env_steps,
                         doc="``(E,)`` int: steps each env has taken since it was last reset.")
    env_time = property(lambda self: self.state.clock.env_time, doc="``(E,)`` each env's own time [s], ``env_steps * dt``.")
    events = property(lambda self: self.state.discovery.events,
                      doc="Records ``{\"time\", \"env\", \"robot\", \"target\", \"kind\"}`` in order of occurrence.")
    _scratch = property(lambda self: self._work.scratch)
    _pack = property(lambda self: self._work.pack)
    _kernel = property(lambda self: self.setup.kernel)
    _strategy_state = property(lambda self: self.state.strategy)
    _reported = property(lambda self: self.state.reported)

    @property
    def reported_positions(self) -> np.ndarray:
        """``(E, N, 2)`` the positions the robots reported to the team after the last step (or at reset):
        each robot's position plus its ``report_noise`` (:mod:`swarmsearch.team.reports`); the positions
        themselves (the same array) when no robot's reports are noisy."""
        return self.state.reported if self.state.reports.on else self.state.positions

    @property
    def body_headings(self) -> np.ndarray:
        """``(E, N)`` the robots' own headings [rad]: those of robots with drive limits follow the chaotic
        headings :attr:`headings` at a bounded rate (:mod:`swarmsearch.team.drive`); the others are them."""
        drive = self.setup.model.drive
        if not drive.on[0]:
            return self.state.theta
        return np.where(drive.limited.astype(bool), self.state.drive.psi, self.state.theta)

    @property
    def coverage(self) -> np.ndarray:
        """``(E,)`` fraction of free grid cells covered so far."""
        return self.state.n_covered / max(self.setup.grid.n_free, 1)

    @property
    def target_positions(self) -> np.ndarray:
        """``(E, K, 2)`` where each env's targets are now [m] (the scenario's positions for static targets)."""
        d = self.state.discovery
        return d.positions[:, : d.n_targets].copy()

    @property
    def idleness(self) -> np.ndarray | None:
        """``(E, P)`` each point of interest's idleness now [s] (:mod:`swarmsearch.world.idleness`), or None."""
        return None if self.state.patrol is None else self.state.patrol.idleness(self.env_time)

    @property
    def found(self) -> np.ndarray:
        """``(E, K)`` bool: some robot has come within the target's radius."""
        return self.state.discovery.found.copy()

    @property
    def known(self) -> np.ndarray:
        """``(E, N, K)`` bool: robot n knows that target k has been found."""
        return self.state.discovery.known.copy()

    @property
    def searching(self) -> np.ndarray:
        """``(E, N)`` bool: the robot is in concentric search around a found target."""
        return self.state.discovery.searching.copy()
