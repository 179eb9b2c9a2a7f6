"""Output error minimisation, eqs. 3.1.18-3.1.20."""

import math

import numpy as np

from .guards import all_finite
from .recursive import RecursiveIdentifier

__all__ = ["OutputErrorMinimization"]


class OutputErrorMinimization(RecursiveIdentifier):
    """OEM with gain K = mu Psi (eq. 3.1.19).

    The regressor passed to :meth:`update` must be built from the model's own
    predicted outputs (eq. 3.1.18), not the measured ones: that is what makes
    OEM unbiased. :class:`.linear_form.LinearRegressor` and
    :class:`.regression.RegressionIdentifier` build it.

    Parameters
    ----------
    theta0 : sequence of float
        Initial parameters; for the linear form 3.1.2 the first ``n_poles``
        entries are a_1 ... a_n.
    mu : float
        Step size (small: OEM is not stable for all mu when poles are near the
        unit circle, Section 3.1.3).
    n_poles : int
        n of eq. 3.1.20: Psi(N) = X(N) + sum_i a_i(N) Psi(N-i). 0 for the
        nonlinear Sea Squirt form, where "the gain will be calculated as
        K(N) = mu X(N)".
    scaling : sequence of float, optional
        Regressor/parameter scaling D as for NLMS.
    normalized : bool
        Divide the gain by epsilon + Psi_s^T Psi_s (as NLMS does), which makes
        mu dimensionless and the recursion stable for 0 < mu < 2 whatever the
        signal level; the thesis's 3.1.19 is the unnormalised gain (default).
    theta_limit : float
        Divergence guard: an estimate with an entry beyond this (or not
        finite) is replaced by the last good one (event ``divergence``).

    References
    ----------
    Clauberg (1991), eqs. 3.1.18-3.1.20; Landau's output-error method.
    """

    name = "oem"

    def __init__(self, theta0, mu=0.01, n_poles=0, scaling=None, theta_limit=1e6,
                 normalized=False, epsilon=1e-6):
        if not (math.isfinite(mu) and mu > 0):
            raise ValueError(f"OEM mu = {mu!r} must be finite and > 0")
        self._start(theta0)
        if not (0 <= n_poles < self.n):
            raise ValueError(f"OEM n_poles = {n_poles} is not in [0, {self.n})")
        self.scaling = np.ones(self.n) if scaling is None else np.asarray(scaling, dtype=float)
        if self.scaling.shape != (self.n,) or np.any(self.scaling <= 0):
            raise ValueError(f"OEM scaling = {self.scaling.tolist()} must be {self.n} values > 0")
        self.mu = float(mu)
        self.theta_limit = float(theta_limit)
        self.normalized = bool(normalized)
        self.epsilon = float(epsilon)
        self.n_poles = int(n_poles)
        self.psi_history = np.zeros((max(self.n_poles, 1), self.n))

    def update(self, regressor, target: float, sample: int = 0) -> float:
        error = target - float(regressor @ self.theta)
        psi = regressor.copy()
        for i in range(self.n_poles):
            psi += self.theta[i] * self.psi_history[i]
        if self.n_poles:
            self.psi_history[1:] = self.psi_history[:-1].copy()
            self.psi_history[0] = psi
        K = self.mu * self.scaling * self.scaling * psi
        if self.normalized:
            scaled = self.scaling * psi
            self.S = self.epsilon + float(scaled @ scaled)
            K /= self.S
        self.theta += K * error
        self.K, self.y = K, error
        if not all_finite(self.theta) or np.max(np.abs(self.theta)) > self.theta_limit:
            # mu too large for poles near the unit circle (Section 3.1.3)
            self.theta[:] = self._last_good
            self.psi_history[:] = 0.0
            self.events.record("divergence", sample,
                               f"OEM estimate diverged (|theta| > {self.theta_limit:g} or not "
                               "finite): last estimate restored, Psi reset")
        else:
            self._last_good[:] = self.theta
        return error
