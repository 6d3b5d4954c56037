"""The entropy rate's estimator on Markov chains of known entropy rate, at the bench's sample sizes.

The chain is a persistent walk on a 20 x 20 grid of coarse cells (the open square's coarse grid): from
the cell it is in, given the move that brought it there, it goes straight on, left, right or back with
fixed probabilities, those leading out of the grid removed and the rest renormalised. It is a
second-order chain on the cells, so its entropy rate ``Σ π(c, d) H(next | c, d)`` over the stationary
distribution of (cell, entry direction) is the quantity both estimators aim at. A bench run has
2,000-6,000 transitions (one robot over 2000 s: about 2,500; 32 robots over 150 s: about 190 each).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from swarmsearch.bench import metrics as mx

L = 20
MOVES = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]])  # +x, +y, -x, -y: left of k is k + 1


def _chain(p_straight: float, p_left: float, p_right: float, p_back: float) -> tuple[np.ndarray, np.ndarray]:
    """Successor cells ``(S, 4)`` and probabilities ``(S, 4)`` of the states ``s = cell * 4 + entry``."""
    cell, d = np.divmod(np.arange(L * L * 4), 4)
    y, x = np.divmod(cell, L)
    turn = {0: p_straight, 1: p_left, 3: p_right, 2: p_back}
    prob = np.zeros((cell.size, 4))
    succ = np.zeros((cell.size, 4), dtype=np.int64)
    for k in range(4):                       # the new direction k = d + turn
        rel = (k - d) % 4
        nx_, ny_ = x + MOVES[k, 0], y + MOVES[k, 1]
        inside = (nx_ >= 0) & (nx_ < L) & (ny_ >= 0) & (ny_ < L)
        prob[:, k] = np.where(inside, np.vectorize(turn.get)(rel), 0.0)
        succ[:, k] = np.where(inside, (ny_ * L + nx_) * 4 + k, 0)
    prob /= prob.sum(axis=1, keepdims=True)
    return succ, prob


def _exact_rate(succ: np.ndarray, prob: np.ndarray) -> float:
    S = succ.shape[0]
    P = sp.csr_matrix((prob.ravel(), (np.repeat(np.arange(S), 4), succ.ravel())), shape=(S, S))
    pi = np.full(S, 1.0 / S)
    for _ in range(3000):                    # power iteration (the walk is aperiodic with p_back or turns)
        pi = P.T @ pi
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.sum(np.where(prob > 0, prob * np.log2(prob), 0.0), axis=1)
    return float(pi @ h)


def _sample(succ: np.ndarray, prob: np.ndarray, n_seq: int, length: int, rng: np.random.Generator) -> np.ndarray:
    """``(length + 1, n_seq)`` cell sequences, each from a random state."""
    cum = np.cumsum(prob, axis=1)
    state = rng.integers(succ.shape[0], size=n_seq)
    out = np.empty((length + 1, n_seq), dtype=np.int64)
    out[0] = state // 4
    for t in range(1, length + 1):
        k = np.minimum((rng.random(n_seq)[:, None] > cum[state]).sum(axis=1), 3)
        state = succ[state, k]
        out[t] = state // 4
    return out


CHAINS = [(0.9, 0.05, 0.05, 0.0), (0.7, 0.15, 0.15, 0.0), (0.25, 0.25, 0.25, 0.25)]


@pytest.mark.parametrize("turns", CHAINS)
def test_the_positional_plug_in_is_biased_low_and_the_pooled_estimate_is_not(turns):
    """Measured (seed 0): true rates 0.433, 1.044, 1.936 bits. One sequence of 2,500 transitions: the
    positional plug-in gives 0.19, 0.47, 0.92 (44-48 % of the truth), the pooled estimate 0.45, 1.06, 1.92;
    32 sequences of 190: plug-in 0.24, 0.68, 1.35 (54-70 %), pooled 0.42, 1.02, 1.92 (within 0.03 bits)."""
    succ, prob = _chain(*turns)
    h = _exact_rate(succ, prob)
    rng = np.random.default_rng(0)
    for n_seq, length, worst in [(1, 2500, 0.6), (32, 190, 0.75)]:
        cells = _sample(succ, prob, n_seq, length, rng)
        plug = mx.positional_entropy_rate(cells)
        pooled = mx.entropy_rate(cells, (L, L))
        assert plug < worst * h, (n_seq, plug, h)
        assert pooled == pytest.approx(h, abs=0.05), (n_seq, pooled, h)


def test_known_sequences():
    """A loop around a 2 x 2 grid is one move after another, each forced by the walls: 0 bits. A
    4-neighbour walk far from any wall (one robot's 20,000 moves on a 1000 x 1000 grid): 2 bits."""
    loop = np.tile([0, 1, 3, 2], 50)[:, None]
    assert mx.entropy_rate(loop, (2, 2)) == 0.0
    rng = np.random.default_rng(0)
    steps = rng.choice([-1, 1, -1000, 1000], size=20000)
    walk = (500 * 1000 + 500 + np.cumsum(steps))[:, None]
    assert mx.entropy_rate(walk, (1000, 1000)) == pytest.approx(2.0, abs=0.01)
    assert np.isnan(mx.entropy_rate(np.zeros((10, 3), dtype=np.int64), (2, 2)))


def test_closed_cells_come_from_the_free_ground():
    """A coarse cell is closed when none of the fine cells' centres in it is free."""
    centres = np.array([[0.25, 0.25], [0.75, 0.25], [1.25, 0.25], [1.75, 0.25]])   # fine 0.5 m, one row
    free = np.array([True, False, False, False])
    closed = mx.coarse_closed(centres, free, (0.0, 0.0, 2.0, 0.5), 1.0)
    assert closed.tolist() == [False, True]
    # a robot bouncing between a cell and a closed one's wall is as predictable as at the window's edge
    cells = np.tile([0, 1], 20)[:, None]
    assert mx.entropy_rate(cells, (1, 2), closed) == 0.0
