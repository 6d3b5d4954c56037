"""The batched simulator: E environments × N robots, one compiled step for all of them.

One step of robot time ``dt``, for all robots of all envs at once:

1. every group's controller gives a raw heading; ``theta = sigma * gain * raw + phi`` (eqs. 7–10);
2. the velocity ``v (cos theta, sin theta)`` is blended with the VDP fields of the targets and
   obstacles in range (eqs. 13–17, :mod:`swarmsearch.targets.search`);
3. robots in concentric search are mirror-mapped inside their search disk; then every step is
   mirror-mapped off the arena's edges (eqs. 11–12, :mod:`swarmsearch.world.mirror`), flipping ``(sigma, phi)``;
4. the oscillators advance by ``time_scale * dt`` (coupled across robots where the scenario says);
5. coverage is marked, targets are detected, knowledge spreads over the communication graph.

The simulator is a shell over a frozen :class:`~swarmsearch.sim.setup.Setup` (built once from the
scenario) and a :class:`~swarmsearch.sim.state.State` (every per-run array):
:func:`~swarmsearch.sim.init.init` starts a run, :func:`~swarmsearch.sim.step.step` makes one step
(its phases in their order), and the compiled move (:mod:`swarmsearch.sim.move`) runs steps 1–4 and
the coverage marks in one call. A heading source the kernel does not know (a baseline planner, a
coupled network, a user's own oscillator) steps through its controller's ``advance``/``raw_heading``
(:class:`swarmsearch.team.planners.Controller`, the one plug-in interface).

The position update is first order in the heading (the step is the chord ``v dt`` along the heading
at the start of the step); its length is exactly ``v dt`` and is preserved by the mirror mapping.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import SwarmsearchError
from ..schema.spec import Scenario
from .arguments import bounded_whole, checked_already, fits_in_memory, real_array, whole
from .backend import BACKENDS, resolve_backend
from .contacts import CONTACT_PASSES, START_PASSES
from .init import init
from .recording import Trajectory, record
from .seeds import check_seed, make_seeds
from .setup import build_setup
from .step import headings, new_work
from .step import step as step_once
from .views import SimulatorViews

__all__ = ["BACKENDS", "CONTACT_PASSES", "START_PASSES", "Simulator", "Trajectory", "resolve_backend"]


class Simulator(SimulatorViews):
    """Batched simulator of a scenario.

    Args:
        scenario: a validated :class:`~swarmsearch.schema.spec.Scenario` (see :func:`swarmsearch.load_scenario`).
        n_envs: number of independent environments E stepped together.
        seed: seed of the one generator of this simulator (``None``: fresh entropy). Independent streams
            are spawned from it for initial conditions, controller noise and communication, so adding
            draws to one does not shift the others. A sequence of E ints seeds each env on its own:
            env ``e`` then runs exactly like ``Simulator(scenario, n_envs=1, seed=seed[e])``, and
            :meth:`reset_envs` can restart some envs while the others go on.
        backend: kept for old callers; the step is compiled whatever it says (see :func:`resolve_backend`).

    Attributes:
        setup: the frozen :class:`~swarmsearch.sim.setup.Setup`; state: the :class:`~swarmsearch.sim.state.State`;
        model: the compiled step's arrays (``setup.model``). The state's arrays and the setup's parts are
        also read (and, for the state's arrays, set) by name: see :class:`~swarmsearch.sim.views.SimulatorViews`.
    """

    def __init__(self, scenario: Scenario, n_envs: int = 1, seed: int | None = None,
                 backend: str | None = None):
        if not isinstance(scenario, Scenario):
            raise SwarmsearchError(f"scenario must be a Scenario (swarmsearch.load_scenario(...)), "
                                   f"got {type(scenario).__name__} {scenario!r:.60}")
        self.backend = resolve_backend(backend)
        self.n_envs = whole("n_envs", n_envs, 1)
        fits_in_memory("n_envs", self.n_envs, 512.0 * self.n_envs * max(1, sum(g.count for g in scenario.robots)))
        check_seed(seed, self.n_envs)
        self.setup = build_setup(scenario)
        self.state = None
        self.reset(seed)

    def __getstate__(self) -> dict:
        """Copies and pickles leave the compiled :class:`~swarmsearch.sim.pack.StepPack` behind (the copy
        makes its own on its first step)."""
        values = self.__dict__.copy()
        if values.get("_work") is not None:
            values["_work"] = self._work.__class__(**{**vars(self._work), "pack": None})
        return values

    def reset(self, seed: int | Sequence[int] | None = None) -> None:
        """Restart every env from t = 0. A new ``seed`` reseeds; ``None`` keeps the current seed
        sequence(s), so ``reset()`` replays the same run.

        ``seed`` may be a sequence of E ints: env ``e`` then draws its initial conditions, controller
        noise and radio drops from streams of its own, and runs exactly like
        ``Simulator(scenario, n_envs=1, seed=seed[e])``.
        """
        check_seed(seed, self.n_envs)
        seeds = make_seeds(seed, self.n_envs) if seed is not None or self.state is None else self.state.seeds
        self.seed = seeds.seed
        self.state = init(self.setup, seeds, self.n_envs)
        self._work = new_work(self.setup, self.state)

    def reset_envs(self, envs: Sequence[int] | np.ndarray, seeds: Sequence[int] | None = None) -> None:
        """Restart some envs from their own t = 0 while the others go on.

        Env ``envs[j]`` becomes exactly what env 0 of ``Simulator(scenario, n_envs=1, seed=seeds[j])`` is
        after construction — positions, oscillator states, headings, parity, coverage, visits,
        footprints, robot maps, targets found and known, searches, messages in transit on the radio,
        its random streams and its clock (:attr:`env_steps`, :attr:`env_time`); the other envs are not
        touched, so they go on exactly as in a batch that was never reset. The graph of the last radio
        update (``comms.last_pairs``, ``last_labels``) takes the fresh envs' links too.

        Args:
            envs: ``(k,)`` distinct env indices.
            seeds: ``k`` ints, the new seeds of those envs (``None``: each env's current seed again).

        Raises:
            SwarmsearchError: the simulator was not seeded per env (``seed`` a sequence of E ints), or
                bad indices or seeds.
        """
        if not self.state.seeds.per_env:
            raise SwarmsearchError("reset_envs needs a simulator seeded per env (seed = a list of n_envs ints)")
        idx = np.asarray(envs, dtype=np.int64).reshape(-1)
        if len(idx) == 0:
            return
        if len(np.unique(idx)) != len(idx) or idx.min() < 0 or idx.max() >= self.n_envs:
            raise SwarmsearchError(f"reset_envs: envs must be distinct indices in 0..{self.n_envs - 1}, "
                                   f"got {idx.tolist()}")
        new_seeds = [self.seed[e] for e in idx] if seeds is None else [int(s) for s in seeds]
        if len(new_seeds) != len(idx):
            raise SwarmsearchError(f"reset_envs: {len(new_seeds)} seeds given for {len(idx)} envs")
        check_seed(new_seeds, len(idx))
        self.state.take_rows(idx, init(self.setup, make_seeds(new_seeds, len(idx)), len(idx)))
        self._work.last = None

    def refresh_headings(self) -> None:
        """Recompute the headings from the controllers' states, after changing ``states`` from outside
        (a step does this itself for the next step's move)."""
        self.state.pack_oscillators()
        self.state.theta = headings(self.setup, self.state)

    def oscillator_state(self, group: int = 0) -> np.ndarray:
        """``(E, Ng, d)`` internal state of a robot group's controller."""
        return self.state.oscillators[group]

    def comm_graph(self, env: int = 0):
        """The communication graph of one env at the current step, as a ``networkx.Graph``."""
        from ..team.comms import comm_graph

        return comm_graph(self.positions[env], self.scenario.comms.range)

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1, speed_scale: np.ndarray | None = None, turn: np.ndarray | None = None) -> None:
        """Advance ``n`` steps of ``dt``.

        Args:
            n: number of steps.
            speed_scale: optional ``(E, N)`` factor in [0, 1] on each robot's speed (RL actions).
            turn: optional ``(E, N)`` heading-offset rate [rad/s] added to phi (RL actions).

        Raises:
            SwarmsearchError: ``n`` not a whole number >= 0; ``speed_scale`` or ``turn`` not a real,
                finite array of shape ``(E, N)`` (or broadcast to it), ``speed_scale`` outside [0, 1].
        """
        n = bounded_whole("n", n, 0, "steps")
        shape = (self.n_envs, self.n_robots)
        if speed_scale is not None:
            speed_scale = real_array("speed_scale", speed_scale, shape, 0.0, 1.0)
        if turn is not None:
            turn = real_array("turn", turn, shape)
        self.advance(n, speed_scale, turn)

    def advance(self, n: int, speed_scale: np.ndarray | None = None, turn: np.ndarray | None = None) -> None:
        """:meth:`step` without its argument checks, for adapters whose arrays are already checked:
        ``n`` an int >= 0, ``speed_scale`` and ``turn`` C-contiguous float64 ``(E, N)`` arrays (or
        ``None``), finite, ``speed_scale`` in [0, 1] (the envs clip their actions to the action box).
        Arguments of another form go through :meth:`step`'s checks; a step that the values make
        non-finite (an infinite factor, a NaN turn) is refused with the error of those checks, which names
        the argument (the hot path reads no value)."""
        shape = (self.n_envs, self.n_robots)
        if speed_scale is not None and not checked_already(speed_scale, *shape):
            speed_scale = real_array("speed_scale", speed_scale, shape, 0.0, 1.0)
        if turn is not None and not checked_already(turn, *shape):
            turn = real_array("turn", turn, shape)
        setup, state, work = self.setup, self.state, self._work
        try:
            for _ in range(n):
                step_once(setup, state, work, speed_scale, turn)
        except SwarmsearchError:
            if speed_scale is not None:
                real_array("speed_scale", speed_scale, shape, 0.0, 1.0)  # raises naming it where it is the cause
            if turn is not None:
                real_array("turn", turn, shape)
            raise

    def run(self, n_steps: int, record_every: int = 1, progress: bool = False) -> Trajectory:
        """Step exactly ``n_steps`` times, sampling the start, every ``record_every`` steps, and the
        last step (also when ``n_steps`` is not a multiple of ``record_every``).

        Returns:
            The :class:`~swarmsearch.sim.recording.Trajectory` of the samples.
        """
        return record(self, bounded_whole("n_steps", n_steps, 0, "steps"), whole("record_every", record_every, 1), progress)
