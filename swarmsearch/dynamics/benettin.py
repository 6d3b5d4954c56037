"""The compiled Benettin / QR loop: a state and its tangent vectors advanced together, re-orthonormalised.

One loop, :func:`_make_spectrum`, compiled once for each tangent map: :func:`~swarmsearch.dynamics.jacobians.family_tangent`
(the built-in families) and :func:`~swarmsearch.dynamics.network.network_tangent` (coupled networks).
A tangent map ``tangent(args, y, V, f, JV)`` writes the field ``f(y)`` and ``J(y) V``.

The state's stages follow :func:`swarmsearch.dynamics.integrate.step` (nonzero tableau entries only,
summed left to right), so its trajectory is the numpy loop's to the last bit; the tangent vectors
are re-orthonormalised by modified Gram-Schmidt, whose ``|R_ii|`` are those of a QR factorisation.
Imported on first use by :func:`swarmsearch.dynamics.lyapunov.lyapunov_spectrum`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fields import table_key
from .integrate import BOUND
from .jacobians import family_tangent
from .network import network_tangent
from .rk import combine

__all__ = ["family_spectrum", "network_spectrum"]


def _make_spectrum(family: bool, name: str):
    """The Benettin loop over :func:`family_tangent` (``family``) or :func:`network_tangent`, a compiled
    function named ``name``.

    The closure holds a constant flag, not the tangent map: numba keys its disk cache by the closure's
    contents, and a function object pickles differently in every process (the cache would never hit).
    The branch on the flag is pruned before typing. The family loop also holds the family table's
    fingerprint (:func:`~swarmsearch.dynamics.fields.table_key`), so that a changed table compiles anew.
    """
    key = table_key() if family else ""

    def spectrum(args, A, b, h, x, k, n_transient, n_blocks, renorm, sums):
        """Lyapunov sums of every row of ``x``.

        Args:
            args: the tangent map's arguments.
            A: ``(s, s)`` stage matrix; b: ``(s,)`` weights; h: step size.
            x: ``(R, n)`` starts (left as they are).
            k: number of tangent vectors (leading exponents).
            n_transient: state-only steps first.
            n_blocks: re-orthonormalisations; renorm: steps between them.
            sums: ``(R, k)``, written with the sums of ``log |R_ii|``.

        Returns:
            ``-1``, or the earliest step over the rows (counted from the start, transient included) at
            whose check the state, a tangent vector or a sum left ``|v| < BOUND``. The checks come where
            the numpy loop makes them: after the transient, after every 64th block and after the last.
        """
        key  # a closure variable: numba's cache entry is keyed by it
        R, n = x.shape[0], x.shape[1]
        s = b.shape[0]
        # the state and its tangent vectors in one flat array, [y (n), V (n, k) by rows], the stages alike
        u, ut = np.empty(n + n * k), np.empty(n + n * k)
        ks = np.empty((s, n + n * k))
        y, V = u[:n], u[n:].reshape(n, k)
        n_steps = n_transient + n_blocks * renorm
        first_bad = -1
        for r in range(R):
            for q in range(n):
                y[q] = x[r, q]
                for c in range(k):
                    V[q, c] = 1.0 if q == c else 0.0
            for c in range(k):
                sums[r, c] = 0.0
            # one call site of the step (the transient advances no tangent vector): half the compile
            for i in range(n_steps):
                m = n if i < n_transient else n + n * k
                if family:
                    _rk(family_tangent, args, A, b, h, n, u[:m], ut[:m], ks)
                else:
                    _rk(network_tangent, args, A, b, h, n, u[:m], ut[:m], ks)
                if i + 1 == n_transient and not _bounded(y, V[:, :0]):
                    first_bad = n_transient
                    break
                done = i + 1 - n_transient
                if done <= 0 or done % renorm != 0:
                    continue
                for c in range(k):
                    for j in range(c):
                        dot = 0.0
                        for q in range(n):
                            dot += V[q, j] * V[q, c]
                        for q in range(n):
                            V[q, c] -= dot * V[q, j]
                    norm = 0.0
                    for q in range(n):
                        norm += V[q, c] * V[q, c]
                    norm = math.sqrt(norm)
                    sums[r, c] += math.log(norm)
                    for q in range(n):
                        V[q, c] /= norm
                block = done // renorm - 1
                if block % 64 == 63 or block == n_blocks - 1:
                    ok = _bounded(y, V)
                    for c in range(k):
                        ok = ok and abs(sums[r, c]) < BOUND
                    if not ok:
                        if first_bad < 0 or i + 1 < first_bad:
                            first_bad = i + 1
                        break
        return first_bad

    spectrum.__name__ = spectrum.__qualname__ = name
    return njit(cache=True, error_model="numpy")(spectrum)


@njit(cache=True, error_model="numpy", inline="always")
def _rk(tangent, args, A, b, h, n, u, ut, ks):
    """One explicit Runge–Kutta step in place of ``u`` ``(m,)``, a state ``y = u[:n]`` and its tangent
    vectors ``V = u[n:]`` by rows (``(n, (m - n) / n)``; none in the transient), the stages in the
    rows of ``ks`` ``(s, >= m)`` (``ut`` ``(m,)`` scratch)."""
    m, s = u.shape[0], b.shape[0]
    kk = (m - n) // n
    for i in range(s):
        at = ut if combine(A[i], i, h, u, ks, ut, ut) else u
        tangent(args, at[:n], at[n:].reshape(n, kk), ks[i, :n], ks[i, n:m].reshape(n, kk))
    combine(b, s, h, u, ks, ut, u)


@njit(cache=True, error_model="numpy", inline="always")
def _bounded(y, V):
    """Every entry of ``y`` and ``V`` has ``|v| < BOUND`` (false for NaN)."""
    for q in range(y.shape[0]):
        if not abs(y[q]) < BOUND:
            return False
        for c in range(V.shape[1]):
            if not abs(V[q, c]) < BOUND:
                return False
    return True


#: ``family_spectrum((kind, p, J), A, b, h, x, k, n_transient, n_blocks, renorm, sums)``.
family_spectrum = _make_spectrum(True, "family_spectrum")
#: ``network_spectrum((p, strength, comp, law, scale, edges, weights, J, pos, neg), A, b, h, x, ...)``.
network_spectrum = _make_spectrum(False, "network_spectrum")
