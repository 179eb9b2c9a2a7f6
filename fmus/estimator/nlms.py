"""Normalised least mean squares, eqs. 3.1.16-3.1.17."""

import math

import numpy as np

from .guards import all_finite
from .recursive import RecursiveIdentifier

__all__ = ["NormalizedLeastMeanSquares"]


class NormalizedLeastMeanSquares(RecursiveIdentifier):
    """NLMS: K = mu X / (epsilon + X^T X) (eq. 3.1.16), 0 < mu < 2 (3.1.17).

    Parameters
    ----------
    theta0 : sequence of float
        Initial parameters (unscaled, physical).
    mu : float
        Step size in (0, 2).
    epsilon : float
        Small positive constant keeping the denominator positive.
    scaling : sequence of float, optional
        D: the algorithm runs on the scaled regressor X_s = D X and scaled
        parameters theta_s = theta / D (so X_s^T theta_s = X^T theta), which
        "is necessary for all parameter estimates to converge at approximately
        the same rate" (Sections 3.1.2 and 4.1). Default: ones.

    References
    ----------
    Clauberg (1991), eqs. 3.1.16, 3.1.17.
    """

    name = "nlms"

    def __init__(self, theta0, mu=0.5, epsilon=1e-6, scaling=None):
        if not (0.0 < mu < 2.0):
            raise ValueError(f"NLMS mu = {mu!r} is not in (0, 2) (eq. 3.1.17)")
        if not (math.isfinite(epsilon) and epsilon > 0):
            raise ValueError(f"NLMS epsilon = {epsilon!r} must be > 0")
        self._start(theta0)
        self.scaling = np.ones(self.n) if scaling is None else np.asarray(scaling, dtype=float)
        if self.scaling.shape != (self.n,) or np.any(self.scaling <= 0):
            raise ValueError(f"NLMS scaling = {self.scaling.tolist()} must be {self.n} values > 0")
        self.mu = float(mu)
        self.epsilon = float(epsilon)

    def update(self, regressor, target: float, sample: int = 0) -> float:
        error = target - float(regressor @ self.theta)
        scaled = regressor * self.scaling
        S = self.epsilon + float(scaled @ scaled)
        # K acts on theta_s; theta = D theta_s, so the physical gain is D K_s.
        K = self.scaling * (self.mu * scaled / S)
        self.theta += K * error
        self.K, self.y, self.S = K, error, S
        if not all_finite(self.theta):
            self.theta[:] = self._last_good
            self.events.record("nonfinite", sample, "NLMS estimate not finite: restored")
        else:
            self._last_good[:] = self.theta
        return error
