"""The EKF's guards: projection onto the bounds, rate limit, covariance ceiling and repair.

A mixin of :class:`.ekf.ExtendedKalmanFilter`, in the order and with the
messages the numpy oracle uses (tests/oracles/ekf_numpy.py): non-finite x or P
(a sum that is not finite) restores the last finite x and P0; projection onto
``bounds`` and the e_f range; the rate limit; an entry above the covariance
ceiling resets P to P0; a diagonal entry <= 0, or every ``psd_check_interval``
updates a failed Cholesky test, floors the eigenvalues; the windowed NIS mean
past its threshold resets P (covariance only, estimates kept).
"""

import math
from .ekf_model import FORWARD_ERROR, FORWARD_ERROR_BOUNDS, PARAMETER_COUNT, RATE, STATE_NAMES

__all__ = ["FilterGuards"]

_E_LOW, _E_HIGH = FORWARD_ERROR_BOUNDS


class FilterGuards:
    """The EKF's guards: ``_project`` after every change of x, ``_guard`` after an update."""

    def _project(self, sample: int, record: bool = True) -> None:
        if self.bounds is None:
            return
        x = self.x
        # the box test written out as chained comparisons of locals: all(map(le, ...))
        # over the bounds costs about three times as much
        (b1, a1, a2, b2, c), (low_b1, low_a1, low_a2, low_b2, low_c), (
            high_b1, high_a1, high_a2, high_b2, high_c) = x[:PARAMETER_COUNT], self._low, self._high
        if (not self._clipped and low_b1 <= b1 <= high_b1 and low_a1 <= a1 <= high_a1
                and low_a2 <= a2 <= high_a2 and low_b2 <= b2 <= high_b2 and low_c <= c <= high_c
                and (not self.identifies_map or _E_LOW <= x[FORWARD_ERROR] <= _E_HIGH)):
            return  # inside the box (a NaN fails every test and takes the loop): nothing to do
        clipped = set()
        for i, low, high in zip(range(PARAMETER_COUNT), self._low, self._high):
            value = x[i]
            if value < low or value > high:
                x[i] = min(max(value, low), high)
                clipped.add(i)
        if self.identifies_map:
            low, high = FORWARD_ERROR_BOUNDS
            if not low <= x[FORWARD_ERROR] <= high:
                x[FORWARD_ERROR] = min(max(x[FORWARD_ERROR], low), high)
                clipped.add(FORWARD_ERROR)
        if record:
            for i in clipped - self._clipped:
                self.events.record("projection", sample,
                                   f"EKF parameter {STATE_NAMES[i]} "
                                   f"clipped to its bound {x[i]:.6g}", key=i)
        self._clipped = clipped

    def _guard(self, sample: int) -> None:
        x, P = self.x, self.P_packed
        if not (math.isfinite(sum(x)) and math.isfinite(sum(P))):
            x[:] = self._last_good_x
            self.P_packed = self._P0[:]
            self.monitor.reset()
            self.events.record("nonfinite", sample,
                               "EKF estimate or covariance not finite: last finite estimate "
                               "restored, P reset to P0")
            return
        self._project(sample)
        if abs(x[RATE]) > self.rate_limit:
            x[RATE] = math.copysign(self.rate_limit, x[RATE])
            self.events.record("rate_limit", sample, f"EKF rate estimate clipped to "
                               f"+-{self.rate_limit:g}", key="rate")
        # No entry exceeds the ceiling while the entries' 2-norm (hypot, within an ulp
        # of it, so never below the largest |entry| by more) is under half of it: the
        # exact test runs only otherwise, at half hypot's cost. P is finite here, so its
        # sorted ends are its max and min (one C-speed pass of float comparisons costs
        # less than max and min; their builtin max is written out as an or).
        ceiling = self.covariance_ceiling
        if math.hypot(*P) > 0.5 * ceiling:
            ordered = sorted(P)
            if ordered[-1] > ceiling or -ordered[0] > ceiling:
                self.reset_covariance(sample, f"an entry exceeded {ceiling:.3g}")
                P = self.P_packed
        if self._tests.nonpositive_diagonal(P) or (
                self.updates % self.psd_check_interval == 0
                and not self._tests.positive_definite(P)):
            self._repair(sample)
        if self.monitor.push(self.nis):
            mean = self.monitor.mean
            self.reset_covariance(sample, f"divergence: NIS window mean {mean:.3g} > "
                                          f"{self.monitor.threshold:g}")
            self.events.record("divergence", sample,
                               f"EKF innovations inconsistent with S (NIS mean {mean:.3g})")
        self._last_good_x[:] = x

    def _repair(self, sample: int) -> None:
        """Floor the eigenvalues of P (rare: numpy's eigh)."""
        import numpy as np
        values, vectors = np.linalg.eigh(self.P)
        np.maximum(values, self.eigenvalue_floor, out=values)
        self.P_packed = self._packed((vectors * values) @ vectors.T)
        self.events.record("psd_repair", sample,
                           "EKF covariance lost positive definiteness: eigenvalues "
                           f"floored at {self.eigenvalue_floor:g}")
