"""Recursive least squares with forgetting factor, eqs. 3.1.7-3.1.9.

Works on any linear-in-the-parameters form y = X^T theta: the generic linear
plant of eq. 3.1.2 (regressor 3.1.4, see :mod:`.linear_form`) or the Sea
Squirt form 3.1.10-3.1.15 (see :mod:`.regression`).
"""

import math

import numpy as np

from .guards import all_finite
from .recursive import RecursiveIdentifier

__all__ = ["RecursiveLeastSquares"]


class RecursiveLeastSquares(RecursiveIdentifier):
    """RLS of eqs. 3.1.1, 3.1.7, 3.1.8.

    Parameters
    ----------
    theta0 : sequence of float
        Initial parameter vector.
    p0 : float
        Initial covariance P(0) = p0 I ("a large scalar constant times the
        identity", Section 3.1.1).
    forgetting : float
        lambda in (0, 1] (eq. 3.1.9); 1 = no forgetting.
    trace_limit : float
        Covariance wind-up guard: with lambda < 1 and a regressor that does not
        excite every direction, P grows as lambda^-N. When trace(P) exceeds this,
        P is scaled back to it (event ``windup``).

    Notes
    -----
    K = P X / (X^T P X + lambda); theta += K (y - X^T theta);
    P = (P - K X^T P) / lambda, symmetrised every update. Attributes follow
    filterpy: ``theta``, ``P``, ``K``, innovation ``y`` (a-priori error), its
    scale ``S`` = X^T P X + lambda.

    References
    ----------
    Clauberg (1991), eqs. 3.1.1-3.1.9; Astrom and Wittenmark, Adaptive Control.
    """

    name = "rls"

    def __init__(self, theta0, p0=1000.0, forgetting=1.0, trace_limit=1e8):
        if not (0.0 < forgetting <= 1.0):
            raise ValueError(f"RLS forgetting factor = {forgetting!r} is not in (0, 1]")
        if not (math.isfinite(p0) and p0 > 0):
            raise ValueError(f"RLS p0 = {p0!r} must be finite and > 0")
        self._start(theta0)
        self.p0 = float(p0)
        self.P = np.eye(self.n) * self.p0
        self.forgetting = float(forgetting)
        self.trace_limit = float(trace_limit)

    def update(self, regressor, target: float, sample: int = 0) -> float:
        """One update with X = ``regressor``, y = ``target``; returns the a-priori error."""
        error = target - float(regressor @ self.theta)
        PX = self.P @ regressor
        S = float(regressor @ PX) + self.forgetting
        K = PX / S
        self.theta += K * error
        P = (self.P - np.outer(K, PX)) / self.forgetting
        self.P = 0.5 * (P + P.T)
        self.K, self.y, self.S = K, error, S
        self._guard(sample)
        return error

    def reset_covariance(self, sample: int = 0, reason: str = "requested") -> None:
        self.P = np.eye(self.n) * self.p0
        self.events.record("covariance_reset", sample, f"RLS covariance reset ({reason})")

    def _guard(self, sample: int) -> None:
        if not (all_finite(self.theta) and all_finite(self.P)):
            self.theta[:] = self._last_good
            self.P = np.eye(self.n) * self.p0
            self.events.record("nonfinite", sample, "RLS estimate not finite: restored, P reset")
            return
        trace = float(np.trace(self.P))
        if trace > self.trace_limit:
            self.P *= self.trace_limit / trace
            self.events.record("windup", sample,
                               f"RLS covariance trace {trace:.3g} > {self.trace_limit:g}: "
                               "scaled back")
        self._last_good[:] = self.theta
