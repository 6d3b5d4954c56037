"""Coupling of hyperchaos cells, as the simulator builds and steps it (eqs. 5–6, 9–10).

A hyperchaos group is one network of cells: one cell per robot, coupled *across* robots (by the
diffusive or the repulsive law of ``[coupling] law``) over a fixed
graph or over the live communication graph (an edge couples in the envs where its two robots are in
range this step), or ``cells`` cells inside every robot (the paper's robot). This module builds a
group's system from the scenario, finds its compiled form, and steps the networks the step kernel does
not advance itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics import oscillators as osc
from ..dynamics.network import network_rk_step
from ..dynamics.oscillators.coupled import diffusive_coupling
from ..errors import OscillatorError
from ..schema.spec import CouplingSpec, RobotGroupSpec
from ..team.planners import Controller, OscillatorController

__all__ = ["LiveCoupling", "advance_network", "compiled_network", "coupled_system", "coupling_term", "live_weights"]


@dataclass(frozen=True)
class LiveCoupling:
    """A group coupled over the communication graph.

    Attributes:
        edges: ``(M, 2)`` int, the network's edges in the group's own robot indices.
        strength: the coupling strength D.
        component: the coupled component of each cell (0: x, 1: y).
        law: ``"diffusive"`` or ``"repulsive"``; width: the repulsive law's width.
    """

    edges: np.ndarray
    strength: float
    component: int
    law: str = "diffusive"
    width: float = 0.1


def coupled_system(coupling: CouplingSpec, group: RobotGroupSpec) -> tuple[object | None, LiveCoupling | None]:
    """The coupled network of a hyperchaos ``group`` under the scenario's ``[coupling]``, and its live
    coupling when coupled over the communication graph; ``(None, None)`` for the other oscillators."""
    if group.oscillator != "hyperchaos":
        return None, None
    c = coupling
    params = dict(group.params)
    graph = [tuple(e) for e in c.graph] if isinstance(c.graph, tuple) else c.graph
    if group.cells > 1:  # the paper's robot: a network of group.cells cells inside every robot
        return osc.make("hyperchaos", cells=group.cells, coupling=c.component, strength=c.strength,
                        graph=graph, law=c.law, width=c.width, **params), None
    if c.graph == "comms":
        system = osc.make("hyperchaos", cells=group.count, coupling=c.component, strength=0.0,
                          graph="complete", law=c.law, width=c.width, **params)
        return system, LiveCoupling(np.asarray(system.edges), float(c.strength), 0 if c.component == "x" else 1,
                                    c.law, float(c.width))
    return osc.make("hyperchaos", cells=group.count, coupling=c.component, strength=c.strength,
                    graph=graph, law=c.law, width=c.width, **params), None


def compiled_network(ctrl: Controller):
    """The compiled form of a controller's coupled network (:mod:`swarmsearch.dynamics.network`), or
    ``None`` when it has none (not a network, or one the compiled step cannot pack)."""
    system = getattr(ctrl, "system", None)
    if type(ctrl) is not OscillatorController or getattr(ctrl, "cells", 1) < 2 or \
            not hasattr(system, "pack_network"):
        return None
    try:
        return system.pack_network()
    except OscillatorError:
        return None


def live_weights(live: LiveCoupling, group: slice, n_envs: int, pairs) -> np.ndarray:
    """``(E, M)``: 1.0 where edge ``m`` of the group's network links robots in range in env ``e``.

    Args:
        live: the group's live coupling.
        group: the group's robots in the team (a slice of the N robots).
        n_envs: E.
        pairs: the radio's last graph ``(env, i, j)``, each ``(P,)``, or ``None`` before its first update.
    """
    edges = live.edges
    weights = np.zeros((n_envs, len(edges)))
    if pairs is None:
        return weights
    env, i, j = pairs
    inside = (i >= group.start) & (i < group.stop) & (j >= group.start) & (j < group.stop)
    env, a, b = env[inside], i[inside] - group.start, j[inside] - group.start
    n = group.stop - group.start
    lookup = np.full((n, n), -1, dtype=np.int64)
    lookup[edges[:, 0], edges[:, 1]] = np.arange(len(edges))
    lookup[edges[:, 1], edges[:, 0]] = np.arange(len(edges))
    weights[env, lookup[a, b]] = 1.0
    return weights


def advance_network(net, live: LiveCoupling | None, x: np.ndarray, dt: float, A: np.ndarray, b: np.ndarray,
                    group: slice, pairs) -> np.ndarray:
    """One compiled Runge–Kutta step of a coupled network group.

    Args:
        net: the group's compiled network (:func:`compiled_network`).
        live: its live coupling, or ``None`` for a fixed graph.
        x: ``(E, Ng, d)`` the group's states.
        dt: the oscillator time step (robot ``dt`` times the heading's ``time_scale``).
        A, b: the Runge–Kutta tableau.
        group, pairs: as for :func:`live_weights`.

    Returns:
        ``(E, Ng, d)`` the states after the step (non-finite where it blew up; the caller reports it).
    """
    strength, weights = net.strength, net.weights
    if live is not None:
        strength, weights = live.strength, live_weights(live, group, x.shape[0], pairs)
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty_like(x)
    with np.errstate(over="ignore", invalid="ignore"):
        network_rk_step(net.params, strength, net.comp, net.law, net.scale, net.edges, weights, dt, A, b, x, out)
    return out


def coupling_term(live: LiveCoupling | None, group: slice, n_envs: int, pairs):
    """The live coupling term ``x -> (E, Ng, d)`` of a group that is not a compiled network, for its
    controller's ``advance`` (``None`` when not coupled live, or before the radio's first update)."""
    if live is None or pairs is None:
        return None
    weights = live_weights(live, group, n_envs, pairs)

    def term(x: np.ndarray) -> np.ndarray:
        out = np.zeros_like(x)
        out[..., live.component] = diffusive_coupling(x, live.edges, weights, live.strength, live.law, live.width)
        return out

    return term
