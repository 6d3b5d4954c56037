"""Hyperchaos: n-double-scroll cells coupled diffusively over a graph (paper eqs. 5, 6)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import networkx as nx
import numpy as np

from ...errors import OscillatorError
from .base import as_float, as_int
from .scroll import NScroll

__all__ = ["COUPLING_LAWS", "MAX_REPULSION", "MIN_WIDTH", "Hyperchaos", "Network", "diffusive_coupling", "graph_edges", "laplacian",
           "repulsion_bound"]

_GRAPHS = ("path", "ring", "complete")
#: Coupling laws: ``diffusive`` pulls coupled cells together, ``repulsive`` keeps them apart.
COUPLING_LAWS = ("diffusive", "repulsive")
#: Largest bound ``D * width * exp(-1/2) * (largest degree)`` of the repulsive term that a scenario may
#: set. The n-double scroll's attractor has a bounded basin (outside its outer region the linear field
#: has an unstable focus, eigenvalues 0.226 +- 2.85i at alpha = 9, beta = 12.787), and a steady push can
#: throw a cell out of it: 8 y-coupled cells on a path from 32 starts each, 500 time units, escaped
#: nowhere for bounds up to 0.12 (widths 0.1-1) and in 3 % of the runs at 0.18 (width 0.5).
MAX_REPULSION = 0.12
#: Smallest width of the repulsive law (its ``1 / (2 width^2)`` must stay a finite number).
MIN_WIDTH = 1e-6


def diffusive_coupling(x_cells: np.ndarray, edges: np.ndarray, weights: Any = 1.0, strength: Any = 1.0,
                       law: str = "diffusive", width: float = 0.1) -> np.ndarray:
    """The coupling term on the x-components of coupled cells.

    ``law = "diffusive"``: ``D * sum_{l in N(j)} w_jl (x_l - x_j)``; every undirected edge ``(i, j)``
    contributes ``w (x_j - x_i)`` to cell ``i`` and ``w (x_i - x_j)`` to cell ``j``.
    ``law = "repulsive"``: ``D * sum_{l in N(j)} w_jl (x_j - x_l) exp(-(x_j - x_l)^2 / (2 width^2))``,
    minus the gradient of the soft-core potential ``D width^2 exp(-(x_j - x_l)^2 / (2 width^2))`` per edge.
    Either way the total over all cells is zero.

    Args:
        x_cells: cell states, shape ``(..., L, 3)`` (only ``[..., 0]`` is read).
        edges: undirected edges, int array of shape ``(M, 2)``, each edge listed once.
        weights: per-edge weights broadcastable to ``(..., M)`` (1 = edge live, 0 = not).
        strength: D, a float or an array broadcastable to the output ``(..., L)``.
        law: ``"diffusive"`` or ``"repulsive"``; width: l [oscillator units] of the repulsive law.

    Returns:
        The coupling term of each cell, shape ``(..., L)`` (broadcast over the leading
        axes of ``x_cells`` and ``weights``).
    """
    from ..network import LAW_CODES, coupling_rows

    x = np.asarray(x_cells, dtype=float)
    edges = np.ascontiguousarray(np.asarray(edges, dtype=np.int64).reshape(-1, 2))
    n_cells = x.shape[-2]
    w = np.asarray(weights, dtype=float)
    lead = np.broadcast_shapes(x.shape[:-2], w.shape[:-1] if w.ndim else ())
    n_rows = int(np.prod(lead, dtype=np.int64))
    xs = np.ascontiguousarray(np.broadcast_to(x[..., :1], lead + (n_cells, 1)).reshape(n_rows, n_cells, 1))
    ws = np.ascontiguousarray(np.broadcast_to(w, lead + (edges.shape[0],)).reshape(n_rows, edges.shape[0]))
    out = np.empty((n_rows, n_cells))
    coupling_rows(edges, ws, LAW_CODES[law], 0.5 / float(width) ** 2, xs, out)
    return out.reshape(lead + (n_cells,)) * strength


def graph_edges(graph: Any, cells: int) -> np.ndarray:
    """Edge array of a named graph, a networkx graph or an edge list over ``cells`` nodes.

    Args:
        graph: ``"path"`` | ``"ring"`` | ``"complete"`` | ``networkx.Graph`` with nodes in
            ``range(cells)`` | iterable of ``(i, j)`` pairs.
        cells: number of nodes L.

    Returns:
        Sorted unique undirected edges ``i < j``, int array ``(M, 2)``.

    Raises:
        OscillatorError: unknown graph name, a node out of range or a self-loop.
    """
    if isinstance(graph, str):
        if graph == "path":
            g = nx.path_graph(cells)
        elif graph == "ring":
            g = nx.cycle_graph(cells) if cells >= 3 else nx.path_graph(cells)
        elif graph == "complete":
            g = nx.complete_graph(cells)
        else:
            from ...errors import did_you_mean

            raise OscillatorError(
                f"hyperchaos: unknown graph {graph!r}{did_you_mean(graph, _GRAPHS)}; "
                f"use {', '.join(_GRAPHS)}, a networkx graph or an edge list"
            )
        pairs = list(g.edges())
    elif isinstance(graph, nx.Graph):
        pairs = list(graph.edges())
    else:
        try:
            pairs = [tuple(e) for e in graph]
        except TypeError:
            raise OscillatorError(f"hyperchaos: graph must be a name, a networkx graph or an edge list, got {graph!r}") from None
    clean = set()
    for pair in pairs:
        if len(pair) != 2:
            raise OscillatorError(f"hyperchaos: edge {pair!r} must be a pair (i, j)")
        a, b = (as_int("hyperchaos", "graph node", v, 0) for v in pair)
        if a >= cells or b >= cells:
            raise OscillatorError(f"hyperchaos: edge ({a}, {b}) names a cell outside 0..{cells - 1}")
        if a == b:
            raise OscillatorError(f"hyperchaos: self-loop ({a}, {a}) in the coupling graph")
        clean.add((min(a, b), max(a, b)))
    return np.array(sorted(clean), dtype=np.intp).reshape(-1, 2)


def laplacian(edges: np.ndarray, cells: int) -> np.ndarray:
    """Graph Laplacian ``deg - adjacency`` of an unweighted edge array, shape ``(L, L)``."""
    lap = np.zeros((cells, cells))
    i, j = edges[:, 0], edges[:, 1]
    np.add.at(lap, (i, j), -1.0)
    np.add.at(lap, (j, i), -1.0)
    lap[np.diag_indices(cells)] = -lap.sum(axis=1)
    return lap


def repulsion_bound(strength: float, width: float, degree: int) -> float:
    """The bound ``D * width * exp(-1/2) * degree`` of a cell's repulsive coupling term (its flux per
    edge peaks at ``|d| = width``)."""
    return float(strength) * float(width) * math.exp(-0.5) * int(degree)


class Network(NamedTuple):
    """The compiled form of a coupled network (arguments of :mod:`swarmsearch.dynamics.network`).

    Attributes:
        params: the n-double-scroll row of every cell (:func:`~swarmsearch.dynamics.oscillators.scroll.scroll_row`).
        strength: D.
        comp: 0 (coupling added to x') or 1 (to y').
        edges: ``(M, 2)`` int64 undirected edges ``i < j``.
        weights: ``(1, M)`` unit weights of the fixed graph (a live graph passes ``(E, M)``).
        law: 0 diffusive, 1 repulsive (:data:`~swarmsearch.dynamics.network.LAW_CODES`).
        scale: ``1 / (2 l^2)`` of the repulsive law's width l.
    """

    params: np.ndarray
    strength: float
    comp: int
    edges: np.ndarray
    weights: np.ndarray
    law: int = 0
    scale: float = 0.5


@dataclass(frozen=True)
class Hyperchaos(NScroll):
    """L n-double-scroll cells coupled on x, cell-major state ``(..., L, 3)``.

    .. math::
        x_j' = \\alpha (y_j - h(x_j)) + [\\text{x-coupling}]\\, D \\sum_{l \\in N(j)} (x_l - x_j)

    .. math::
        y_j' = x_j - y_j + z_j + [\\text{y-coupling}]\\, D \\sum_{l \\in N(j)} (x_l - x_j),
        \\quad z_j' = -\\beta y_j

    The paper's chain term ``x_{j-1} - 2 x_j + x_{j+1}`` is the path graph's Laplacian;
    any graph may be used. The term equals ``-D * laplacian @ x``. With ``law = "repulsive"``
    the term is ``D sum_{l in N(j)} (x_j - x_l) exp(-(x_j - x_l)^2 / (2 width^2))`` instead
    (desynchronising, bounded by ``D width exp(-1/2)`` per edge; :func:`diffusive_coupling`).

    Attributes:
        cells: number of cells L (>= 1); the state has ``3 L`` components.
        coupling: ``"x"`` (added to x') or ``"y"`` (added to y').
        strength: D.
        graph: ``"path"`` | ``"ring"`` | ``"complete"`` | ``networkx.Graph`` | edge list.
        law: ``"diffusive"`` (attractive, the paper's) or ``"repulsive"`` (desynchronising).
        width: l, the difference of x over which the repulsive law acts (> 0).
        alpha, beta, n, m, c: the n-double-scroll parameters of every cell.
    """

    name: ClassVar[str] = "hyperchaos"
    citation: ClassVar[str] = (
        "J. A. K. Suykens, N-double scroll hypercubes in 1-D CNNs, Int. J. Bifurcation and Chaos "
        "7(8) (1997) 1873-1885; M. Itoh et al., Chaos synchronization in coupled Chua circuits, "
        "IEICE NLP 92-51 (1992)"
    )
    heading_index: ClassVar[int] = 0
    heading_plane: ClassVar[tuple[int, int]] = (0, 1)

    cells: int = 2
    coupling: str = "y"
    strength: float = 0.01
    graph: Any = "path"
    law: str = "diffusive"
    width: float = 0.1
    alpha: float = 9.0
    beta: float = 12.787
    n: int = 1
    m: tuple[float, ...] | None = None
    c: tuple[float, ...] | None = None

    def _validate(self) -> None:
        super()._validate()
        cells = as_int(self.name, "cells", self.cells, 1)
        from ...limits import limit

        if cells > limit("network_cells"):  # before the L x L Laplacian is allocated
            raise OscillatorError(f"hyperchaos: cells = {cells}, over the limit of {limit('network_cells'):g} "
                                  "(SWARMSEARCH_MAX_NETWORK_CELLS; the Laplacian is an L x L table)")
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "strength", as_float(self.name, "strength", self.strength))
        if self.coupling not in ("x", "y"):
            raise OscillatorError(f"hyperchaos: coupling must be 'x' or 'y', got {self.coupling!r}")
        if self.law not in COUPLING_LAWS:
            raise OscillatorError(f"hyperchaos: law must be one of {', '.join(COUPLING_LAWS)}, got {self.law!r}")
        width = as_float(self.name, "width", self.width)
        if not MIN_WIDTH <= width or not np.isfinite(width):  # 1 / (2 width^2) must stay finite
            raise OscillatorError(f"hyperchaos: width must be a finite number >= {MIN_WIDTH:g}, got {self.width!r}")
        object.__setattr__(self, "width", width)
        if not isinstance(self.graph, (str, nx.Graph)):
            try:
                object.__setattr__(self, "graph", tuple(tuple(e) for e in self.graph))
            except TypeError:
                raise OscillatorError(f"hyperchaos: graph must be a name, a networkx graph or an edge list, got {self.graph!r}") from None
        edges = graph_edges(self.graph, cells)
        edges.setflags(write=False)
        lap = laplacian(edges, cells)
        lap.setflags(write=False)
        object.__setattr__(self, "_edges", edges)
        object.__setattr__(self, "_lap", lap)
        object.__setattr__(self, "_k", 0 if self.coupling == "x" else 1)
        object.__setattr__(self, "_network", None)

    @property
    def dim(self) -> int:
        """``3 * cells``."""
        return 3 * self.cells

    @property
    def edges(self) -> np.ndarray:
        """Undirected coupling edges ``i < j``, int array ``(M, 2)`` (read-only)."""
        return self._edges

    @property
    def laplacian(self) -> np.ndarray:
        """Graph Laplacian ``(L, L)`` of the coupling graph (read-only)."""
        return self._lap

    @property
    def initial(self) -> np.ndarray:
        """Cell j starts at ``(0.1, -0.1, 0.1) + 1e-3 * j`` so that cells are not synchronised."""
        j = np.arange(self.cells, dtype=float)[:, None]
        return (np.array([0.1, -0.1, 0.1]) + 1e-3 * j).reshape(-1)

    def cell(self) -> NScroll:
        """One uncoupled cell: the n-double scroll with this network's ``alpha, beta, n, m, c``."""
        return NScroll(alpha=self.alpha, beta=self.beta, n=self.n, m=self.m, c=self.c)

    def pack(self) -> tuple[int, np.ndarray]:
        """A coupled network has no single-robot compiled field: see :meth:`pack_network`.

        Raises:
            OscillatorError: always.
        """
        raise OscillatorError("hyperchaos: a coupled network has no per-robot compiled field; "
                              "use Hyperchaos.pack_network() (swarmsearch.dynamics.network)")

    def pack_network(self) -> "Network":
        """The compiled form of the network for :mod:`swarmsearch.dynamics.network` (a fresh copy).

        Returns:
            A :class:`Network` with unit weights ``(1, M)`` (the fixed graph).
        """
        cell = self.cell().pack()[1]
        edges = np.ascontiguousarray(self._edges, dtype=np.int64).reshape(-1, 2)
        return Network(cell, float(self.strength), int(self._k), edges.copy(), np.ones((1, edges.shape[0])),
                       COUPLING_LAWS.index(self.law), 0.5 / self.width ** 2)

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """Vector field, ``(..., 3 L) -> (..., 3 L)`` (the compiled :func:`swarmsearch.dynamics.network.network_field`)."""
        from ..network import network_field

        net = self._network
        if net is None:
            net = self.pack_network()
            object.__setattr__(self, "_network", net)
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.dim:
            raise OscillatorError(f"{self.name}: states of shape {x.shape}, expected (..., {self.dim})")
        xc = np.ascontiguousarray(x.reshape(-1, self.cells, 3))
        out = np.empty_like(xc)
        network_field(net.params, net.strength, net.comp, net.law, net.scale, net.edges, net.weights, xc, out)
        return out.reshape(x.shape)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian, ``(..., 3 L) -> (..., 3 L, 3 L)``: block-diagonal cells plus ``-D * laplacian``
        (repulsive law: ``+D`` times the Laplacian weighted by the flux slopes
        ``(1 - d^2 / l^2) exp(-d^2 / (2 l^2))``); the compiled :func:`swarmsearch.dynamics.network.network_tangent` applied to the identity."""
        from ..network import network_jacobian_rows, tangent_args

        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.dim:
            raise OscillatorError(f"{self.name}: states of shape {x.shape}, expected (..., {self.dim})")
        flat = np.ascontiguousarray(x.reshape(-1, self.dim))
        out = np.empty((flat.shape[0], self.dim, self.dim))
        network_jacobian_rows(tangent_args(self.pack_network(), self.cells), flat, out)
        return out.reshape(x.shape + (self.dim,))
