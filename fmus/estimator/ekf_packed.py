"""The EKF's covariance as the packed upper triangle of a symmetric matrix.

:class:`.ekf.ExtendedKalmanFilter` keeps P as its row-major upper triangle
(entry (i, j), i <= j, at ``index[i][j]``): n (n + 1) / 2 floats, symmetric
by construction. Here: the index, the Joseph update, the Cholesky test the
guards run, and the full-matrix views readers and tests use (copies; not on the
hot path).
"""

import math
from operator import itemgetter, mul

__all__ = ["packed_index", "cholesky_succeeds", "JosephUpdate", "PackedCovarianceViews"]


def packed_index(n):
    """index[i][j] of entry (i, j) of a symmetric n x n matrix in its row-major upper triangle."""
    index = [[0] * n for _ in range(n)]
    m = 0
    for i in range(n):
        for j in range(i, n):
            index[i][j] = index[j][i] = m
            m += 1
    return index


def cholesky_succeeds(packed, index, n) -> bool:
    """True when the packed symmetric matrix has a Cholesky factor (is positive definite)."""
    # sum(map(mul, ...)) adds the same products in the same order as a generator
    # would, at C speed
    L = [[0.0] * n for _ in range(n)]
    for j in range(n):
        Lj = L[j]
        done = Lj[:j]
        pivot = packed[index[j][j]] - sum(map(mul, done, done))
        if not pivot > 0.0:  # also catches NaN
            return False
        root = math.sqrt(pivot)
        Lj[j] = root
        for i in range(j + 1, n):
            Li = L[i]
            Li[j] = (packed[index[i][j]] - sum(map(mul, Li[:j], done))) / root
    return True


class JosephUpdate:
    """The filter's covariance update on the packed P, entry by entry (ekf.py, "Update").

    Entry m = (i, j) becomes v + ((S K_i K_j - K_i p_j) - K_j p_i). While the
    parameters are frozen their gains are +0.0, and an entry whose two gains are
    +0.0 becomes v + ((S 0 - 0 p_j) - 0 p_i) = v + 0.0 when S is positive and
    finite and p is finite: v itself unless v is a zero (-0.0 + 0.0 is +0.0).
    :meth:`frozen` therefore computes only the other entries when those
    conditions hold and no held entry is zero, and the full update otherwise:
    the same floats either way, at well under half the work on the 7- and
    8-state filters (15 of 28 and 21 of 36 entries are held).

    Parameters
    ----------
    n : int
        The number of states.
    held_states : collection of int
        The states whose gain :meth:`frozen` is called with set to +0.0.
    """

    def __init__(self, n, held_states):
        entries = [(i, j) for i in range(n) for j in range(i, n)]
        self.rows = tuple(i for i, _ in entries)
        self.cols = tuple(j for _, j in entries)
        held = [m for m, (i, j) in enumerate(entries) if i in held_states and j in held_states]
        moved = [m for m in range(len(entries)) if m not in held]
        # itemgetter of one index returns the value, not a tuple: then no shortcut
        self._held = itemgetter(*held) if len(held) > 1 and len(moved) > 1 else None
        self._moved = itemgetter(*moved) if self._held is not None else None
        self._moved_entries = tuple((m, self.rows[m], self.cols[m]) for m in moved)

    def full(self, P, K, p, S):
        """The updated P as a new list (indexing K and p in place costs less than gathering)."""
        return [v + ((S * (K[i] * K[j]) - K[i] * p[j]) - K[j] * p[i])
                for v, i, j in zip(P, self.rows, self.cols)]

    def frozen(self, P, K, p, S):
        """:meth:`full` for gains that are +0.0 on ``held_states``; a new list."""
        held = self._held
        if held is None or not (0.0 < S < math.inf and math.isfinite(sum(p))) or 0.0 in held(P):
            return self.full(P, K, p, S)
        updated = P[:]
        for v, (m, i, j) in zip(self._moved(P), self._moved_entries):
            updated[m] = v + ((S * (K[i] * K[j]) - K[i] * p[j]) - K[j] * p[i])
        return updated


class PackedCovarianceViews:
    """Full n x n numpy views of the packed ``P_packed``, ``_P0``, ``_P_prior`` and ``_P_post``."""

    def _full(self, packed):
        import numpy as np
        index = self.packed_index
        return np.array([[packed[index[i][j]] for j in range(self.n)] for i in range(self.n)])

    def _packed(self, matrix):
        """Upper triangle of ``matrix`` (n x n), packed."""
        n = self.n
        return [float(matrix[i][j]) for i in range(n) for j in range(i, n)]

    @property
    def P(self):
        """The covariance as a new full n x n array; assigning a matrix sets its upper triangle."""
        return self._full(self.P_packed)

    @P.setter
    def P(self, matrix):
        self.P_packed = self._packed(matrix)

    @property
    def P0(self):
        return self._full(self._P0)

    @property
    def P_prior(self):
        return self._full(self._P_prior)

    @property
    def P_post(self):
        return self._full(self._P_post)
