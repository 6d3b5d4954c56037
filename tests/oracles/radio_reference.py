"""Plain, slow references of the radio: disk pairs, components by breadth-first search, spreading,
and a communication state with a deque for latency. For tests only; written for clarity, with
Python loops, independent of the compiled kernels."""

from __future__ import annotations

from collections import deque

import numpy as np


def brute_force_pairs(positions, comm_range):
    """Every pair (e, i, j), i < j, with ``dx*dx + dy*dy <= r*r``, in (env, i, j) order."""
    pos = np.asarray(positions, dtype=np.float64)
    r = float(comm_range)
    out_e, out_i, out_j = [], [], []
    if r > 0.0:
        n_envs, n_robots, _ = pos.shape
        for e in range(n_envs):
            for i in range(n_robots):
                for j in range(i + 1, n_robots):
                    dx = pos[e, i, 0] - pos[e, j, 0]
                    dy = pos[e, i, 1] - pos[e, j, 1]
                    if dx * dx + dy * dy <= r * r:
                        out_e.append(e)
                        out_i.append(i)
                        out_j.append(j)
    return tuple(np.array(v, dtype=np.int64) for v in (out_e, out_i, out_j))


def degrees(n_envs, n_robots, env, i, j):
    """(E, N) number of edges at each robot."""
    d = np.zeros((n_envs, n_robots), dtype=np.int64)
    for e, a, b in zip(env, i, j):
        d[e, a] += 1
        d[e, b] += 1
    return d


def bfs_components(n_envs, n_robots, env, i, j):
    """(E, N) labels 0 .. C-1, numbered in order of each component's smallest flat index."""
    m = n_envs * n_robots
    adj = [[] for _ in range(m)]
    for e, a, b in zip(env, i, j):
        adj[e * n_robots + a].append(e * n_robots + b)
        adj[e * n_robots + b].append(e * n_robots + a)
    labels = [-1] * m
    c = 0
    for s in range(m):
        if labels[s] >= 0:
            continue
        labels[s] = c
        todo = deque([s])
        while todo:
            u = todo.popleft()
            for v in adj[u]:
                if labels[v] < 0:
                    labels[v] = c
                    todo.append(v)
        c += 1
    return np.array(labels, dtype=np.int64).reshape(n_envs, n_robots)


def reference_spread(known, labels):
    """out[e, n] = OR of known over every (e', n') with the same label."""
    known = np.asarray(known, dtype=bool)
    labels = np.asarray(labels)
    out = np.zeros_like(known)
    flat_l = labels.reshape(-1)
    flat_k = known.reshape(flat_l.size, -1)
    flat_o = out.reshape(flat_l.size, -1)
    for a in range(flat_l.size):
        for b in range(flat_l.size):
            if flat_l[a] == flat_l[b]:
                flat_o[a] |= flat_k[b]
    return out


class ReferenceComms:
    """The latency rule of the communication state, step by step: known_t OR S_{t-L}."""

    def __init__(self, n_envs, n_robots, comm_range, latency=0, drop=0.0, rng=None):
        self.n_envs, self.n_robots = n_envs, n_robots
        self.comm_range, self.latency, self.drop, self.rng = comm_range, latency, drop, rng
        self.queue = deque()
        self.pairs = None
        self.labels = None

    def update(self, positions, known):
        known = np.asarray(known, dtype=bool)
        e, i, j = brute_force_pairs(positions, self.comm_range)
        self.degrees = degrees(self.n_envs, self.n_robots, e, i, j)
        if self.drop > 0 and len(e):
            keep = self.rng.random(len(e)) >= self.drop
            e, i, j = e[keep], i[keep], j[keep]
        self.pairs = (e, i, j)
        self.labels = bfs_components(self.n_envs, self.n_robots, e, i, j)
        shared = reference_spread(known, self.labels)
        if self.latency == 0:
            return shared
        self.queue.append(shared)
        if len(self.queue) > self.latency:
            return known | self.queue.popleft()
        return known.copy()
