"""Compiled kernels of the per-step radio: disk pairs, link drops, components, spreading, latency.

These are the laws of :mod:`swarmsearch.team.comms` written once, for every caller (the public
functions of :mod:`~swarmsearch.team.comms` and :mod:`~swarmsearch.team.neighbors` check their
input and call these):

* :func:`pairs_kernel` — every unordered pair of robots within range, per environment, with a
  cell list of square cells of side at least the range (no N x N work): a dense grid of cells
  when the robots' cells span a box of at most ~4 N cells, else a hash table of the occupied
  cells (coordinates anywhere, empty space free); for small teams, the direct test of every
  pair. Pairs come out sorted by (env, i, j), the per-robot neighbour counts (before drops)
  with them;
* :func:`components_kernel` — connected components by union-find;
* :func:`radio_kernel` — one whole step: the pairs, link drops (uniforms drawn by the caller),
  the components, the OR of the knowledge over each component and the latency ring buffer;
* :func:`spread_kernel` — the OR over components of any (E, N, F) boolean rows;
* :func:`radio_step`, :func:`radio_resume` — :func:`radio_kernel` called with the radio's static
  arguments in one compiled struct (a :class:`RadioPack`) and its outputs in one int64 block, so a
  step from Python unboxes a handful of arguments instead of thirteen.

A pair (i, j) is within range when ``dx * dx + dy * dy <= r * r`` in float64 with
``(dx, dy) = p_i - p_j`` (:func:`swarmsearch.world.disk.within`), exactly the test of the plain
reference. Component labels are canonical: ``0 .. C - 1`` numbered in order of each component's
smallest flat robot index ``e * N + n``, so they are unique across environments.

Nothing is compiled at import; each kernel compiles on its first call and is cached on disk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core.extending import overload
from numba.experimental import structref

from ..world.cells import cell_coord
from ..world.disk import within

__all__ = ["BRUTE_FORCE_MAX_ROBOTS", "DONE", "GROW", "NEED_DRAWS", "NOT_FINITE", "RadioPack", "block_size",
           "components_kernel", "deliver_kernel", "pairs_kernel", "radio_kernel", "radio_pack", "radio_resume",
           "radio_step", "spread_kernel"]

#: Teams up to this size are paired by the direct test of every pair (cheaper than cells there).
BRUTE_FORCE_MAX_ROBOTS = 48

_EPS = float(np.finfo(np.float64).eps)


@njit(cache=True, error_model="numpy")
def _cell_side(pos, r):
    """A cell side >= ``r`` with a margin that covers the rounding of ``x / side``.

    Rounding can move ``x / side`` by a few ulps of its magnitude, so two points exactly ``r``
    apart could land two cells apart; a relative margin of ``32 max|x| / r`` ulps rules that
    out. The cell is never finer than ``max|x| 2**-50``, so cell indices stay far inside int64.
    A larger cell is always correct (only less selective). ``inf`` for an infinite range.
    """
    maxabs = 0.0
    for e in range(pos.shape[0]):
        for n in range(pos.shape[1]):
            maxabs = max(maxabs, abs(pos[e, n, 0]), abs(pos[e, n, 1]))
    if math.isinf(r):
        return math.inf
    side = r * (1.0 + 1e-9 + 32.0 * _EPS * (maxabs / r))
    return max(side, maxabs * 2.0**-50)


@njit(cache=True, error_model="numpy", inline="always")
def _slot(table, cx, cy, mask):
    """Open-addressing slot of cell (cx, cy) in ``table`` (rows cx, cy, cell id): its own, or the
    first free one (cell id -1) on its probe path."""
    h = cx * 0x9E3779B97F4A7C1 + cy * 0x2545F4914F6CDD1D  # wraps around in int64
    h ^= h >> 31
    h = (h * 0x5851F42D4C957F2D) >> 17
    h &= mask
    while table[h, 2] != -1 and not (table[h, 0] == cx and table[h, 1] == cy):
        h = (h + 1) & mask
    return h


@njit(cache=True, error_model="numpy", inline="always")
def _emit(pairs, n_out, cap, e, i, j, counts):
    if n_out < cap:
        pairs[0, n_out] = e
        pairs[1, n_out] = i
        pairs[2, n_out] = j
    counts[e, i] += 1
    counts[e, j] += 1
    return n_out + 1


@njit(cache=True, error_model="numpy", inline="always")
def _sift(a, root, end):
    """Sift ``a[root]`` down the max-heap ``a[:end]``."""
    v = a[root]
    while 2 * root + 1 < end:
        child = 2 * root + 1
        if child + 1 < end and a[child + 1] > a[child]:
            child += 1
        if a[child] <= v:
            break
        a[root] = a[child]
        root = child
    a[root] = v


@njit(cache=True, error_model="numpy")
def _sort_small(a, k):
    """Sort ``a[:k]`` in place: insertion sort for the short runs gathered from cells, heapsort past 64
    (numba's ``np.sort`` would compile a quicksort into the radio step: some 3 s of its first compile)."""
    if k > 64:
        for root in range(k // 2 - 1, -1, -1):
            _sift(a, root, k)
        for end in range(k - 1, 0, -1):
            a[0], a[end] = a[end], a[0]
            _sift(a, 0, end)
        return
    for p in range(1, k):
        v = a[p]
        q = p - 1
        while q >= 0 and a[q] > v:
            a[q + 1] = a[q]
            q -= 1
        a[q + 1] = v


@njit(cache=True, error_model="numpy")
def pairs_kernel(pos, r, pairs, counts):
    """All unordered pairs within range ``r`` in every environment, sorted by (env, i, j).

    Args:
        pos: (E, N, 2) float64 positions, C-contiguous.
        r: the disk radius (> 0; ``inf`` pairs everyone).
        pairs: (3, cap) int64 output rows env, i, j; only the first ``min(P, cap)`` are written.
        counts: (E, N) int64 output, the number of robots within range of each robot.

    Returns:
        P, the number of pairs (may exceed ``cap``: then call again with a larger buffer), or
        -1 when a coordinate is not finite (nothing is then meaningful).
    """
    n_envs, n_robots = pos.shape[0], pos.shape[1]
    counts[:, :] = 0
    for e in range(n_envs):
        for n in range(n_robots):
            if not (math.isfinite(pos[e, n, 0]) and math.isfinite(pos[e, n, 1])):
                return -1
    cap = pairs.shape[1]
    r2 = r * r
    n_out = np.int64(0)  # not the literal 0: a literal argument compiles a callee twice
    if n_robots < 2:
        return 0
    if n_robots <= BRUTE_FORCE_MAX_ROBOTS:
        for e in range(n_envs):
            for i in range(n_robots):
                xi, yi = pos[e, i, 0], pos[e, i, 1]
                for j in range(i + 1, n_robots):
                    if within(xi - pos[e, j, 0], yi - pos[e, j, 1], r2):
                        n_out = _emit(pairs, n_out, cap, e, i, j, counts)
        return n_out
    side = _cell_side(pos, r)
    size = 1
    while size < 4 * n_robots:  # load factor <= 1/4: short probes, also for absent cells
        size *= 2
    mask = size - 1
    table = np.empty((size, 3), dtype=np.int64)  # one row per slot: a probe reads one cache line
    cx = np.empty(n_robots, dtype=np.int64)
    cy = np.empty(n_robots, dtype=np.int64)
    cell_of = np.empty(n_robots, dtype=np.int64)
    start = np.empty(n_robots + 1, dtype=np.int64)
    fill = np.empty(n_robots, dtype=np.int64)
    members = np.empty(n_robots, dtype=np.int64)
    found = np.empty(n_robots, dtype=np.int64)
    for e in range(n_envs):
        for n in range(n_robots):
            if math.isinf(side):
                cx[n], cy[n] = 0, 0
            else:
                cx[n] = np.int64(cell_coord(pos[e, n, 0], 0.0, side))
                cy[n] = np.int64(cell_coord(pos[e, n, 1], 0.0, side))
        x0, x1, y0, y1 = cx.min(), cx.max(), cy.min(), cy.max()
        if float(x1 - x0 + 1) * float(y1 - y0 + 1) <= 4.0 * n_robots + 64.0:
            n_out = _dense_cells(pos, e, r2, cx, cy, x0, y0, x1 - x0 + 1, y1 - y0 + 1, members, found, pairs,
                                 n_out, cap, counts)
            continue
        table[:, 2] = -1
        n_cells = 0
        for n in range(n_robots):
            h = _slot(table, cx[n], cy[n], mask)
            if table[h, 2] == -1:
                table[h, 0], table[h, 1], table[h, 2] = cx[n], cy[n], n_cells
                start[n_cells] = 0
                n_cells += 1
            cell_of[n] = table[h, 2]
            start[table[h, 2]] += 1
        acc = 0
        for c in range(n_cells):  # counts -> first index of each cell in ``members``
            k = start[c]
            start[c] = acc
            fill[c] = acc
            acc += k
        start[n_cells] = acc
        for n in range(n_robots):  # members of a cell in increasing robot order
            members[fill[cell_of[n]]] = n
            fill[cell_of[n]] += 1
        for i in range(n_robots):
            xi, yi = pos[e, i, 0], pos[e, i, 1]
            k = np.int64(0)
            for ddx in range(-1, 2):
                for ddy in range(-1, 2):
                    h = _slot(table, cx[i] + ddx, cy[i] + ddy, mask)
                    c = table[h, 2]
                    if c == -1:
                        continue
                    k = _scan_cell(pos, e, i, xi, yi, r2, members, start[c], start[c + 1], found, k)
            _sort_small(found, k)
            for q in range(k):
                n_out = _emit(pairs, n_out, cap, e, i, found[q], counts)
    return n_out


@njit(cache=True, error_model="numpy", inline="always")
def _scan_cell(pos, e, i, xi, yi, r2, members, lo, hi, found, k):
    """Append to ``found`` (from slot ``k``) the robots ``j > i`` among ``members[lo:hi]`` within
    ``sqrt(r2)`` of robot ``i`` at ``(xi, yi)``; returns the new count."""
    for q in range(lo, hi):
        j = members[q]
        if j <= i:
            continue
        if within(xi - pos[e, j, 0], yi - pos[e, j, 1], r2):
            found[k] = j
            k += 1
    return k


@njit(cache=True, error_model="numpy")
def _dense_cells(pos, e, r2, cx, cy, x0, y0, nx, ny, members, found, pairs, n_out, cap, counts):
    """The pairs of environment ``e`` when its cells span a small box: a dense grid of nx * ny
    cells (row by row), so a neighbour cell is found by its index, not by a hash probe."""
    n_robots = cx.shape[0]
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for n in range(n_robots):
        start[(cy[n] - y0) * nx + (cx[n] - x0) + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    for n in range(n_robots):  # members of a cell in increasing robot order
        c = (cy[n] - y0) * nx + (cx[n] - x0)
        members[fill[c]] = n
        fill[c] += 1
    for i in range(n_robots):
        xi, yi = pos[e, i, 0], pos[e, i, 1]
        k = np.int64(0)
        for ddy in range(-1, 2):
            row = cy[i] - y0 + ddy
            if row < 0 or row >= ny:
                continue
            for ddx in range(-1, 2):
                col = cx[i] - x0 + ddx
                if col < 0 or col >= nx:
                    continue
                c = row * nx + col
                k = _scan_cell(pos, e, i, xi, yi, r2, members, start[c], start[c + 1], found, k)
        _sort_small(found, k)
        for q in range(k):
            n_out = _emit(pairs, n_out, cap, e, i, found[q], counts)
    return n_out


@njit(cache=True, error_model="numpy", inline="always")
def _find(parent, a):
    while parent[a] != a:  # path halving
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True, error_model="numpy")
def components_kernel(n_robots, pairs, n_pairs, parent, labels, n_components):
    """Connected components by union-find (the root of a set is its smallest flat index).

    Args:
        n_robots: N.
        pairs: (3, >= n_pairs) int64 rows env, i, j.
        n_pairs: number of pairs used.
        parent: (M,) int64 scratch, M = E * N.
        labels: (M,) int64 output, canonical labels 0 .. C-1 (see the module docstring).
        n_components: (E,) int64 output, components per environment.

    Returns:
        C, the number of components over all environments.
    """
    m = parent.shape[0]
    for a in range(m):
        parent[a] = a
    for p in range(n_pairs):
        base = pairs[0, p] * n_robots
        ra = _find(parent, base + pairs[1, p])
        rb = _find(parent, base + pairs[2, p])
        if ra < rb:
            parent[rb] = ra
        elif rb < ra:
            parent[ra] = rb
    n_components[:] = 0
    c = 0
    for a in range(m):
        ra = _find(parent, a)
        if ra == a:
            labels[a] = c
            c += 1
            n_components[a // n_robots] += 1
        else:
            labels[a] = labels[ra]  # ra < a: already labelled
    return c


@njit(cache=True, error_model="numpy")
def _or_over_labels(known, labels, n_labels, acc, out):
    """``out[m] = OR of known[m'] over m' with labels[m'] == labels[m]``; acc is (>= n_labels, F)."""
    m, f = known.shape
    acc[:n_labels, :] = False
    for a in range(m):
        la = labels[a]
        for k in range(f):
            acc[la, k] |= known[a, k]
    for a in range(m):
        la = labels[a]
        for k in range(f):
            out[a, k] = acc[la, k]


@njit(cache=True, error_model="numpy", nogil=True)
def spread_kernel(known, labels, out, base, top):
    """The OR of the rows of ``known`` over equal labels.

    Args:
        known: (E, N, F) bool, C-contiguous.
        labels: (E, N) int64 labels, C-contiguous.
        out: (E, N, F) bool output, C-contiguous.
        base, top: the labels lie in ``base .. top - 1``, ``top - base <= E * N`` (``0, E * N`` for a whole
            batch; the radio's canonical labels number the components in env order, so those of env
            rows ``lo:hi`` lie in ``labels[lo, 0] .. labels[hi, 0] - 1``).

    Returns:
        True when done; False (nothing written) when a label lies outside ``base .. top - 1`` or the span
        is wider than ``E * N``, so the caller must compress the labels first.
    """
    m, f = labels.size, known.shape[2]
    if top - base > m:
        return False
    lab = labels.reshape(m)
    for a in range(m):
        if lab[a] < base or lab[a] >= top:
            return False
    shifted = np.empty(m, dtype=np.int64)
    for a in range(m):
        shifted[a] = lab[a] - base
    acc = np.empty((top - base, f), dtype=np.bool_)
    _or_over_labels(known.reshape(m, f), shifted, top - base, acc, out.reshape(m, f))
    return True


#: Status codes of :func:`radio_kernel`.
DONE, NEED_DRAWS, GROW, NOT_FINITE = 0, 1, 2, -1
#: Slots of the integer workspace of :func:`radio_kernel`: disk pairs, kept pairs, ring head,
#: ring fill, latency; the union-find parents follow.
I_PAIRS, I_KEPT, I_HEAD, I_FILLED, I_LATENCY, I_PARENT = 0, 1, 2, 3, 4, 5


@njit(cache=True, error_model="numpy")
def radio_kernel(pos, r, draws, drop, stage, known, work, iwork, pairs, counts, labels, n_components, out):
    """One communication step: disk pairs, drops, components, spreading and delivery.

    Stage 0 searches the pairs; without drops it goes on to the rest at once. With drops the
    caller draws one uniform per disk pair (``iwork[I_PAIRS]`` of them) and calls stage 1, which
    reuses the pairs found by stage 0.

    Args:
        pos: (E, N, 2) float64 positions, C-contiguous.
        r: the range, > 0.
        draws: (P,) float64 uniforms in [0, 1), one per disk pair in order (stage 1 with drops).
        drop: link drop probability; a pair survives when its uniform is ``>= drop``.
        stage: 0 or 1, see above.
        known: (E, N, K) bool, what each robot knows now.
        work: (L + 2, E, N, K) bool workspace: spread scratch, this step's component knowledge,
            then the L slots of the latency ring (L >= 1 slots even for latency 0).
        iwork: (5 + E N,) int64 workspace, see ``I_*``; ``iwork[I_LATENCY]`` is L.
        pairs: (3, cap) int64 output env, i, j (the kept ones first after the drops).
        counts: (E, N) int64 output, robots within range of each robot (before drops).
        labels: (E, N) int64 output, canonical component labels.
        n_components: (E,) int64 output.
        out: (E, N, K) bool output, the knowledge after the step (``known | S_{t-L}``).

    Returns:
        ``DONE``, ``NEED_DRAWS`` (call stage 1), ``GROW`` (``pairs`` too small for
        ``iwork[I_PAIRS]`` pairs: call stage 0 again with a larger one) or ``NOT_FINITE``.
    """
    n_envs, n_robots, k = known.shape
    m = n_envs * n_robots
    if stage == 0:
        n_pairs = pairs_kernel(pos, r, pairs, counts)
        iwork[I_PAIRS] = n_pairs
        if n_pairs < 0:
            return NOT_FINITE
        if n_pairs > pairs.shape[1]:
            return GROW
        if drop > 0.0:
            return NEED_DRAWS
    n_pairs = iwork[I_PAIRS]
    kept = n_pairs
    if drop > 0.0:
        kept = 0
        for p in range(n_pairs):
            if draws[p] >= drop:
                pairs[0, kept] = pairs[0, p]
                pairs[1, kept] = pairs[1, p]
                pairs[2, kept] = pairs[2, p]
                kept += 1
    iwork[I_KEPT] = kept
    lab = labels.reshape(m)
    c = components_kernel(n_robots, pairs, kept, iwork[I_PARENT:I_PARENT + m], lab, n_components)
    kn = known.reshape(m, k)
    acc = work[0].reshape(m, k)
    o2 = out.reshape(m, k)
    if iwork[I_LATENCY] == 0:
        _or_over_labels(kn, lab, c, acc, o2)
        return DONE
    shared = work[1].reshape(m, k)
    _or_over_labels(kn, lab, c, acc, shared)
    _deliver(kn, shared, work, iwork, o2)
    return DONE


@njit(cache=True, error_model="numpy")
def _deliver(known, shared, work, iwork, out):
    """Post ``shared`` and return in ``out`` what arrives now: ``known | S_{t-L}`` once L are queued.

    The ring slots are ``work[2:]``; ``iwork`` holds the head, the fill and L.
    """
    head, filled, latency = iwork[I_HEAD], iwork[I_FILLED], iwork[I_LATENCY]
    m, f = known.shape
    if filled == latency:
        slot = work[2 + head].reshape(m, f)
        for a in range(m):
            for q in range(f):
                out[a, q] = known[a, q] or slot[a, q]
                slot[a, q] = shared[a, q]
        iwork[I_HEAD] = (head + 1) % latency
    else:
        slot = work[2 + (head + filled) % latency].reshape(m, f)
        for a in range(m):
            for q in range(f):
                slot[a, q] = shared[a, q]
                out[a, q] = known[a, q]
        iwork[I_FILLED] = filled + 1


@njit(cache=True, error_model="numpy")
def deliver_kernel(known, work, iwork, out):
    """Delivery without links (each robot alone: its component knowledge is its own).

    Args:
        known: (E, N, K) bool.
        work, iwork: the workspaces of :func:`radio_kernel`.
        out: (E, N, K) bool output.
    """
    m = known.shape[0] * known.shape[1]
    k = known.shape[2]
    kn = known.reshape(m, k)
    if iwork[I_LATENCY] == 0:
        out.reshape(m, k)[:, :] = kn
        return
    _deliver(kn, kn, work, iwork, out.reshape(m, k))


# ---------------------------------------------------------------------------- one call per step


@structref.register
class RadioPackType(types.StructRef):
    """The numba type of a :class:`RadioPack`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class RadioPack(structref.StructRefProxy):
    """The static arguments of :func:`radio_kernel` (``work``, ``iwork``, the range ``r`` and the drop
    probability ``drop``), for compiled code only (it does not pickle: a copied
    :class:`~swarmsearch.team.comms.CommsState` makes its own)."""

    def __reduce__(self):
        raise TypeError("a RadioPack is not copied; the radio of a copy makes its own")


structref.define_boxing(RadioPackType, RadioPack)


def _new_radio_pack(work, iwork, r, drop):  # typed and built by its overload
    raise NotImplementedError


@overload(_new_radio_pack)
def _new_radio_pack_typed(work, iwork, r, drop):
    pack_type = RadioPackType([("work", work), ("iwork", iwork), ("r", r), ("drop", drop)])

    def impl(work, iwork, r, drop):
        pack = structref.new(pack_type)
        pack.work, pack.iwork, pack.r, pack.drop = work, iwork, r, drop
        return pack

    return impl


@njit(cache=True)
def radio_pack(work, iwork, r, drop):
    """The :class:`RadioPack` of the workspaces ``work``, ``iwork`` (shared, not copied) and the floats
    ``r`` (range, > 0) and ``drop``."""
    return _new_radio_pack(work, iwork, r, drop)


def block_size(n_envs: int, n_robots: int, capacity: int) -> int:
    """Length of the int64 output block of :func:`radio_step`: ``pairs`` ``(3, capacity)``, ``labels``
    ``(E, N)``, ``n_components`` ``(E,)``, in this order."""
    return 3 * capacity + n_envs * n_robots + n_envs


@njit(cache=True, error_model="numpy", inline="always")
def _run(pack, pos, known, block, counts, out, draws, stage):
    n_envs, n_robots = counts.shape[0], counts.shape[1]
    m = n_envs * n_robots
    cap = (block.shape[0] - m - n_envs) // 3
    pairs = block[:3 * cap].reshape((3, cap))
    labels = block[3 * cap:3 * cap + m].reshape((n_envs, n_robots))
    n_components = block[3 * cap + m:]
    return radio_kernel(pos, pack.r, draws, pack.drop, stage, known, pack.work, pack.iwork, pairs, counts, labels,
                        n_components, out)


@njit(cache=True, error_model="numpy")
def radio_step(pack, pos, known, block, counts, out):
    """Stage 0 of :func:`radio_kernel` with the arguments of ``pack`` and the outputs ``pairs``,
    ``labels`` and ``n_components`` laid out in ``block`` (see :func:`block_size`); ``counts``
    ``(E, N)`` int64 and ``out`` ``(E, N, K)`` bool as there. Returns its status."""
    return _run(pack, pos, known, block, counts, out, np.empty(0, dtype=np.float64), np.int64(0))


@njit(cache=True, error_model="numpy")
def radio_resume(pack, pos, known, block, counts, out, draws):
    """Stage 1 of :func:`radio_kernel` (after ``NEED_DRAWS``): the same arguments as the
    :func:`radio_step` that asked, and the uniforms ``draws``."""
    return _run(pack, pos, known, block, counts, out, draws, np.int64(1))  # not literals: one radio_kernel for both
