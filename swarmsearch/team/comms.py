"""Range-limited communication graph and multi-hop knowledge spreading.

Per step the simulator calls :class:`CommsState.update` (or the functions below directly):

1. :func:`neighbor_pairs` builds the unit-disk graph of every environment by a cell list
   (no N x N work);
2. each edge is dropped independently with probability ``drop`` (a seeded stream);
3. :func:`connected_components` labels the components of all environments at once (union-find);
4. :func:`spread` ORs the knowledge (found targets, or coverage cells) over each component, so
   a message floods a whole component in one step (multi-hop).

With a latency of L steps, what a component knows at step t is delivered to its members at step
t + L (see :class:`CommsState`). The per-step work is compiled (:mod:`swarmsearch.team.radio`);
networkx is used only at analysis time (:func:`comm_graph`, :func:`topology_metrics`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ..compiled import BoundKernel
from ..errors import SwarmsearchError
from .streams import EnvStreams
from .neighbors import neighbor_counts, neighbor_pairs, pair_capacity
from .radio import (DONE, GROW, I_FILLED, I_HEAD, I_KEPT, I_LATENCY, I_PAIRS, I_PARENT, NEED_DRAWS, NOT_FINITE, block_size,
                    components_kernel, deliver_kernel, radio_pack, radio_resume, radio_step, spread_kernel)

__all__ = [
    "neighbor_pairs",
    "connected_components",
    "spread",
    "drop_edges",
    "CommsState",
    "comm_graph",
    "topology_metrics",
]


def connected_components(n_envs: int, n_robots: int, env: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Connected components of the graphs of all environments at once.

    The E graphs are treated as one graph over E * N nodes, so component ids are unique across
    environments. A robot with no edge is its own component. Labels are canonical: components
    are numbered in order of their smallest flat index ``e * N + n``.

    Args:
        n_envs: E.
        n_robots: N.
        env, i, j: (P,) int edge list (from :func:`neighbor_pairs`); 0 <= i, j < N.

    Returns:
        (E, N) int64 labels in 0 .. C-1 (C components over all envs).
    """
    n_envs, n_robots = int(n_envs), int(n_robots)
    m = n_envs * n_robots
    env = np.asarray(env, dtype=np.int64)
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    if not (env.shape == i.shape == j.shape and env.ndim == 1):
        raise SwarmsearchError("env, i, j must be 1-D arrays of the same length")
    if env.size and (env.min() < 0 or env.max() >= n_envs or min(i.min(), j.min()) < 0
                     or max(i.max(), j.max()) >= n_robots):
        raise SwarmsearchError(f"edge indices out of range for {n_envs} envs of {n_robots} robots")
    labels = np.empty(m, dtype=np.int64)
    if m == 0:
        return labels.reshape(n_envs, n_robots)
    pairs = np.stack([env, i, j]) if env.size else np.zeros((3, 1), dtype=np.int64)
    components_kernel(n_robots, pairs, env.size, np.empty(m, dtype=np.int64), labels,
                      np.empty(n_envs, dtype=np.int64))
    return labels.reshape(n_envs, n_robots)


def spread(known: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """OR of the knowledge over each connected component (everyone hears everyone, multi-hop).

    Args:
        known: (E, N, ...) bool, e.g. (E, N, K) found targets or (E, N, G) coverage cells.
        labels: (E, N) int component ids, unique across envs (any integers).

    Returns:
        (E, N, ...) bool: ``out[e, n] = OR of known[e', n'] over all (e', n') with the same label``.
    """
    known = np.asarray(known, dtype=bool)
    labels = np.asarray(labels)
    if known.ndim < 2 or known.shape[:2] != labels.shape:
        raise SwarmsearchError(
            f"known has shape {known.shape}, labels {labels.shape}: the first two axes must match")
    n_envs, n_robots = labels.shape
    if known.ndim != 3 or not known.flags.c_contiguous:
        flat = np.ascontiguousarray(known).reshape(n_envs, n_robots, -1)
    else:
        flat = known
    if labels.size == 0 or flat.shape[2] == 0:
        return known.copy()
    lab = labels if labels.dtype == np.int64 and labels.flags.c_contiguous else \
        np.ascontiguousarray(labels, dtype=np.int64)
    out = np.empty(flat.shape, dtype=bool)
    if not spread_kernel(flat, lab, out, 0, labels.size):  # labels outside 0 .. E*N-1: compress them first
        _, lab = np.unique(lab, return_inverse=True)
        spread_kernel(flat, np.ascontiguousarray(lab, dtype=np.int64).reshape(n_envs, n_robots), out, 0, labels.size)
    return out if out.shape == known.shape else out.reshape(known.shape)


def drop_edges(env: np.ndarray, i: np.ndarray, j: np.ndarray, drop: float,
               rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Remove each edge independently with probability ``drop``.

    One uniform draw per edge, in the edge order given (sorted by (env, i, j) from
    :func:`neighbor_pairs`), so the result is fixed by the rng state; an edge survives when its
    draw is ``>= drop``. ``drop == 0`` draws nothing.

    Args:
        env, i, j: (P,) int edge list.
        drop: probability in [0, 1].
        rng: the generator to draw from; required when ``drop > 0``.

    Returns:
        (env, i, j) of the surviving edges, each (P',).
    """
    drop = _check_drop(drop)
    if drop == 0.0 or len(env) == 0:
        return env, i, j
    if rng is None:
        raise SwarmsearchError("link drops need an rng (np.random.Generator)")
    keep = _uniforms(rng, env) >= drop
    return env[keep], i[keep], j[keep]


def _uniforms(rng, env: np.ndarray) -> np.ndarray:
    """One uniform per edge: from the one generator, or each env's edges from its own
    (:class:`~swarmsearch.team.streams.EnvStreams`)."""
    if isinstance(rng, EnvStreams):
        return rng.random_by_env(env)
    return rng.random(len(env))


def _check_drop(drop: float) -> float:
    drop = float(drop)
    if not 0.0 <= drop <= 1.0:
        raise SwarmsearchError(f"drop must be a probability in [0, 1], got {drop}")
    return drop


_NO_DRAWS = np.zeros(0, dtype=np.float64)
_F64, _BOOL = np.dtype(np.float64), np.dtype(np.bool_)  # arrays of these dtypes go to the kernels as they are
#: A field of :class:`CommsState` whose view of the last update's block is not made yet.
_LAZY = object()


class CommsState:
    """Communication state of a batch of environments: latency queue, link drops, last graph.

    Rule for latency ``L`` (steps). At update t the graph G_t is built from the positions (and
    thinned by drops), and each robot's component knowledge ``S_t = spread(known_t, G_t)`` is
    posted. The update returns ``known_t OR S_{t-L}``: a robot always keeps what it knew, and
    what its component of step t knew reaches it at step t + L, wherever it is by then. A find
    made at step t (present in ``known_t``) is therefore known by every robot of the finder's
    component of step t at step t + L, multi-hop included; it spreads further from there (one
    component flood per step, each delivered L steps later). For ``L = 0`` the update is simply
    ``spread(known_t, G_t)``. Before L updates have happened, nothing has been delivered.

    The messages in transit are a ring buffer of L (E, N, K) arrays; one update is one compiled
    pair search and one compiled call for drops, components, spreading and delivery.

    Args:
        n_envs: E.
        n_robots: N.
        n_targets: K, the size of the last axis of ``known``.
        comm_range: disk radius (m); ``<= 0`` means no links, ``inf`` links everyone.
        latency: L >= 0 steps.
        drop: probability that a given link is absent at a given step.
        rng: generator for the drops (the simulator passes a dedicated stream), or an
            :class:`~swarmsearch.team.streams.EnvStreams` (each env's pairs drawn from its own); needed when
            ``drop > 0``. Each update with ``drop > 0`` and at least one disk pair draws one
            uniform per disk pair, in (env, i, j) order.

    Attributes:
        last_pairs: (env, i, j), each (P,), the graph of the last update after drops.
        last_labels: (E, N) component labels of the last update (or None before any update),
            numbered 0 .. C-1 in order of each component's smallest flat index ``e * N + n``.
            With ``comm_range <= 0`` the graph is empty (``last_pairs`` holds no edge) and the
            labels are the read-only singletons ``arange(E * N)``; no graph work is done.
        n_components: (E,) number of components per env at the last update.
        neighbor_counts: (E, N) int64, how many robots were within range of each robot at the
            last update, before drops (zeros with ``comm_range <= 0``; None before any update).

    Each update stores new arrays in these attributes (earlier ones are never written again); the
    pairs, labels and component counts are views of one fresh block, made when first read.
    """

    def __init__(self, n_envs: int, n_robots: int, n_targets: int, comm_range: float,
                 latency: int = 0, drop: float = 0.0, rng: np.random.Generator | None = None):
        self.n_envs = int(n_envs)
        self.n_robots = int(n_robots)
        self.n_targets = int(n_targets)
        if min(self.n_envs, self.n_robots, self.n_targets) < 0:
            raise SwarmsearchError("n_envs, n_robots and n_targets must be >= 0")
        self.comm_range = float(comm_range)
        if np.isnan(self.comm_range):
            raise SwarmsearchError("comm_range is NaN")
        if int(latency) != latency or latency < 0:
            raise SwarmsearchError(f"latency must be a whole number of steps >= 0, got {latency}")
        self.latency = int(latency)
        self.drop = _check_drop(drop)
        if self.drop > 0.0 and rng is None:
            raise SwarmsearchError("link drops (drop > 0) need an rng (np.random.Generator)")
        self.rng = rng
        m, k = self.n_envs * self.n_robots, self.n_targets
        self._en = (self.n_envs, self.n_robots)
        self._known_shape = self._en + (k,)
        self._pos_shape = self._en + (2,)
        self._nothing = np.empty(self._known_shape, dtype=bool)  # (E, N, 0) when K = 0
        # spread scratch, this step's component knowledge, then the latency ring
        self._work = np.zeros((max(self.latency, 1) + 2,) + self._known_shape, dtype=bool)
        self._iwork = np.zeros(I_PARENT + m, dtype=np.int64)
        self._iwork[I_LATENCY] = self.latency
        self._capacity = pair_capacity(self.n_envs, self.n_robots)
        self._block_len = block_size(self.n_envs, self.n_robots, self._capacity)
        self._radio = BoundKernel(radio_step)  # the same argument types every step
        self._resume = BoundKernel(radio_resume)
        self._pack = None  # the kernel's RadioPack, made on the first update (copies make their own)
        self._singletons: np.ndarray | None = None
        self._counted: np.ndarray | None = None
        self.reset()

    def __getstate__(self) -> dict:
        """Copies and pickles leave the compiled :class:`~swarmsearch.team.radio.RadioPack` behind."""
        state = self.__dict__.copy()
        state["_pack"] = None
        return state

    @property
    def last_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(env, i, j)``, each ``(P,)``: the graph of the last update after drops (empty before one)."""
        if self._last_pairs is None:
            pairs = self._pairs
            self._last_pairs = (pairs[0], pairs[1], pairs[2])
        return self._last_pairs

    # the last update's graph: views of its block, made when first read
    @property
    def _pairs(self) -> np.ndarray:
        """``(3, P)`` int64 rows env, i, j of the last graph (kept pairs)."""
        if self._graph is _LAZY:
            self._graph = self._block[:3 * self._block_cap].reshape(3, self._block_cap)[:, :self._kept]
        return self._graph

    @_pairs.setter
    def _pairs(self, value: np.ndarray) -> None:
        self._graph = value

    @property
    def last_labels(self) -> np.ndarray | None:
        if self._labels is _LAZY:
            c, m = 3 * self._block_cap, self.n_envs * self.n_robots
            self._labels = self._block[c:c + m].reshape(self._en)
        return self._labels

    @last_labels.setter
    def last_labels(self, value: np.ndarray | None) -> None:
        self._labels = value

    @property
    def n_components(self) -> np.ndarray:
        if self._n_comp is _LAZY:
            self._n_comp = self._block[3 * self._block_cap + self.n_envs * self.n_robots:]
        return self._n_comp

    @n_components.setter
    def n_components(self, value: np.ndarray) -> None:
        self._n_comp = value

    def reset(self) -> None:
        """Forget every message in transit and the last graph (the rng is left as it is)."""
        self._iwork[:I_LATENCY] = 0
        self._pairs = np.zeros((3, 0), dtype=np.int64)  # the last graph: (env, i, j) rows, kept columns
        self._last_pairs: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.last_labels: np.ndarray | None = None
        self.n_components = np.full(self.n_envs, self.n_robots, dtype=np.int64)
        self.neighbor_counts: np.ndarray | None = None
        self._counted = None

    def take_rows(self, idx: np.ndarray, other: "CommsState") -> None:
        """Make envs ``idx`` ``(k,)`` the k envs of ``other`` (same radio, same order, just reset or
        stepped): nothing of the old episodes is delivered any more, the message ``other`` posted is
        delivered on its schedule, each env's drop stream becomes ``other``'s (streams per env), and the
        last graph's links of those envs are ``other``'s (the labels numbered anew, canonically)."""
        L = self.latency
        if L > 0 and self.n_targets > 0:
            ring, other_ring = self._work[2:], other._work[2:]
            last = (self._iwork[I_HEAD] + self._iwork[I_FILLED] - 1) % L
            other_last = (other._iwork[I_HEAD] + other._iwork[I_FILLED] - 1) % L
            ring[:, idx] = False
            if other._iwork[I_FILLED] > 0:  # the message posted at the other env's t = 0, read L updates on
                ring[last, idx] = other_ring[other_last]
        self.n_components = self.n_components.copy()
        self.n_components[idx] = other.n_components
        if self.neighbor_counts is not None and other.neighbor_counts is not None:
            self.neighbor_counts = self.neighbor_counts.copy()
            self.neighbor_counts[idx] = other.neighbor_counts
        else:
            self._counted = None
        if isinstance(self.rng, EnvStreams):
            for j, e in enumerate(idx):
                self.rng.items[e] = other.rng.items[j]
        if self.comm_range > 0.0 and self.last_labels is not None and other.last_labels is not None:
            # the last graph too: what reads it before the next update (the team strategies) sees each env's own
            idx = np.asarray(idx, dtype=np.int64)
            mine = self._pairs[:, ~np.isin(self._pairs[0], idx)]
            theirs = np.stack([idx[other._pairs[0]], other._pairs[1], other._pairs[2]])
            merged = np.concatenate([mine, theirs], axis=1)
            self._pairs = np.ascontiguousarray(merged[:, np.lexsort((merged[2], merged[1], merged[0]))])
            self._last_pairs = None
            self.last_labels = connected_components(self.n_envs, self.n_robots, *self._pairs)

    def graph(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The step's graph: disk pairs thinned by drops (draws from the rng when drop > 0).

        Args:
            positions: (E, N, 2).

        Returns:
            (env, i, j), each (P,).
        """
        env, i, j = neighbor_pairs(positions, self.comm_range)
        return drop_edges(env, i, j, self.drop, self.rng)

    def update(self, positions: np.ndarray, known: np.ndarray) -> np.ndarray:
        """One communication step.

        Args:
            positions: (E, N, 2) robot positions.
            known: (E, N, K) bool, what each robot knows now (its own finds included).

        Returns:
            (E, N, K) bool, a new array: the knowledge after this step (see the class docstring
            for latency); for K = 0, the same empty array at every update.
        """
        pos = positions if type(positions) is np.ndarray and positions.dtype is _F64 \
            and positions.flags.c_contiguous else np.ascontiguousarray(positions, dtype=np.float64)
        if pos.shape != self._pos_shape:
            raise SwarmsearchError(f"positions must have shape {self._pos_shape}, got {pos.shape}")
        kn = known if type(known) is np.ndarray and known.dtype is _BOOL and known.flags.c_contiguous \
            else np.ascontiguousarray(known, dtype=bool)
        if kn.shape != self._known_shape:
            raise SwarmsearchError(f"known must have shape {self._known_shape}, got {kn.shape}")
        # nothing to share (K = 0): the one empty array serves every update (it holds nothing to change)
        out = np.empty(self._known_shape, dtype=bool) if self.n_targets else self._nothing
        self._counted = positions
        if self.comm_range <= 0.0:
            # no links: every robot is its own component and spreading is the identity
            if self._singletons is None:
                self._singletons = np.arange(self.n_envs * self.n_robots, dtype=np.int64).reshape(self._en)
                self._singletons.flags.writeable = False
            self.last_labels = self._singletons
            self.n_components = np.full(self.n_envs, self.n_robots, dtype=np.int64)
            self.neighbor_counts = np.zeros(self._en, dtype=np.int64)
            deliver_kernel(kn, self._work, self._iwork, out)
            return out
        pack = self._pack or self._make_pack()
        block = np.empty(self._block_len, dtype=np.int64)  # pairs, labels, components
        counts = np.empty(self._en, dtype=np.int64)
        status = self._radio.call(pack, pos, kn, block, counts, out)
        if status != DONE:
            block = self._finish(status, pack, pos, kn, block, counts, out)
        self._block, self._block_cap, self._kept = block, self._capacity, self._iwork[I_KEPT]
        self._graph = self._labels = self._n_comp = _LAZY
        self._last_pairs = None
        self.neighbor_counts = counts
        return out

    def _make_pack(self):
        self._pack = radio_pack(self._work, self._iwork, self.comm_range, self.drop)
        return self._pack

    def _finish(self, status: int, pack, pos: np.ndarray, kn: np.ndarray, block: np.ndarray, counts: np.ndarray,
                out: np.ndarray) -> np.ndarray:
        """The rest of an update whose first call did not finish: a larger pair buffer (``GROW``), the
        link drops (``NEED_DRAWS``), or the error of a non-finite position. Returns the block used."""
        iw = self._iwork
        if status == GROW:
            self._capacity = int(iw[I_PAIRS]) + int(iw[I_PAIRS]) // 4
            self._block_len = block_size(self.n_envs, self.n_robots, self._capacity)
            block = np.empty(self._block_len, dtype=np.int64)
            status = self._radio.call(pack, pos, kn, block, counts, out)
        if status == NOT_FINITE:
            raise SwarmsearchError("positions contain NaN or infinite coordinates")
        if status == NEED_DRAWS:
            n = int(iw[I_PAIRS])
            draws = _uniforms(self.rng, block[:n]) if n > 0 else _NO_DRAWS  # block[:n]: the pairs' env row
            self._resume.call(pack, pos, kn, block, counts, out, draws)
        return block

    def counts_for(self, positions: np.ndarray) -> np.ndarray:
        """Robots within range of each robot at ``positions``, before drops.

        The counts of the last update when ``positions`` is the very array that update was
        given (the simulator's current positions), else counted afresh.

        Args:
            positions: (E, N, 2).

        Returns:
            (E, N) int64 counts.
        """
        if positions is self._counted and self.neighbor_counts is not None:
            return self.neighbor_counts
        return neighbor_counts(positions, self.comm_range)


def comm_graph(positions_env: np.ndarray, comm_range: float):
    """The disk graph of one environment as a networkx graph (for analysis and plots).

    Args:
        positions_env: (N, 2) positions of one env.
        comm_range: disk radius.

    Returns:
        networkx.Graph with nodes 0..N-1 (attribute ``pos``, an (x, y) tuple) and an edge
        between every pair within range.
    """
    import networkx as nx

    pos = np.asarray(positions_env, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[-1] != 2:
        raise SwarmsearchError(f"positions_env must have shape (N, 2), got {pos.shape}")
    g = nx.Graph()
    g.add_nodes_from((n, {"pos": (float(x), float(y))}) for n, (x, y) in enumerate(pos))
    _, i, j = neighbor_pairs(pos[None], comm_range)
    g.add_edges_from(zip(i.tolist(), j.tolist()))
    return g


# Below this size the Laplacian spectrum is computed densely (exact and fast enough).
_DENSE_LIMIT = 1500


def topology_metrics(n_robots: int, i: np.ndarray, j: np.ndarray) -> dict:
    """Connectivity figures of one env's communication graph.

    Args:
        n_robots: N, the number of nodes.
        i, j: (P,) int edge list (duplicates and self-loops are ignored).

    Returns:
        ``{"components": int, "largest_component": int, "algebraic_connectivity": float}``;
        the algebraic connectivity (second-smallest Laplacian eigenvalue, Fiedler value) is 0
        when the graph is disconnected or has fewer than two nodes.
    """
    n = int(n_robots)
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    if i.shape != j.shape or i.ndim != 1:
        raise SwarmsearchError("i and j must be 1-D arrays of the same length")
    if n <= 0:
        return {"components": 0, "largest_component": 0, "algebraic_connectivity": 0.0}
    if i.size and (min(i.min(), j.min()) < 0 or max(i.max(), j.max()) >= n):
        raise SwarmsearchError(f"edge indices out of range for {n} robots")
    off = i != j
    i, j = i[off], j[off]
    a = sp.coo_matrix((np.ones(i.size), (i, j)), shape=(n, n)).tocsr()
    a = a + a.T
    a.data[:] = 1.0
    n_comp, labels = csgraph.connected_components(a, directed=False)
    largest = int(np.bincount(labels).max())
    fiedler = 0.0
    if n_comp == 1 and n >= 2:
        lap = csgraph.laplacian(a)
        if n <= _DENSE_LIMIT:
            fiedler = float(np.linalg.eigvalsh(lap.toarray())[1])
        else:
            from scipy.sparse.linalg import eigsh

            vals = eigsh(lap.tocsc(), k=2, sigma=-1e-3, which="LM", return_eigenvectors=False)
            fiedler = float(np.sort(vals)[1])
        fiedler = max(fiedler, 0.0)
    return {"components": int(n_comp), "largest_component": largest,
            "algebraic_connectivity": fiedler}
