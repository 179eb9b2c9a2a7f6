"""What RLS, NLMS and OEM share: the estimate and the filterpy-style diagnostics.

Each is theta(N+1) = theta(N) + K(N) [y(N+1) - X(N)^T theta(N)] (eq. 3.1.1) with
its own gain K; the supervisor reads ``theta``, ``K``, the a-priori error ``y``,
its normaliser ``S`` and the guard ``events`` the same way for all three.
"""

import numpy as np

from .guards import EventLog

__all__ = ["RecursiveIdentifier"]


class RecursiveIdentifier:
    """Base of the gradient-type identifiers of Section 3.1."""

    def _start(self, theta0) -> None:
        self.theta = np.array(theta0, dtype=float)
        self.n = self.theta.size
        self.K = np.zeros(self.n)
        self.y = 0.0
        self.S = 1.0
        self.events = EventLog()
        self._last_good = self.theta.copy()

    def predict(self, regressor) -> float:
        """The output X^T theta predicted with the current estimate (eq. 3.1.5)."""
        return float(regressor @ self.theta)
