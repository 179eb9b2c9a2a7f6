"""The EKF's covariance as the packed upper triangle of a symmetric matrix.

:class:`.ekf.ExtendedKalmanFilter` keeps P as its row-major upper triangle
(entry (i, j), i <= j, at ``index[i][j]``): n (n + 1) / 2 floats, symmetric
by construction. Here: the index, the Cholesky test the guards run, and the
full-matrix views readers and tests use (copies; not on the hot path). The
per-sample arithmetic on it (prediction rows, Joseph update) is :mod:`.ekf_unrolled`.
"""

import math
from operator import mul

__all__ = ["packed_index", "cholesky_succeeds", "PackedCovarianceViews"]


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
