"""RLS, NLMS and OEM on the Sea Squirt form, eqs. 3.1.10-3.1.15.

Combining 2.2.2a and 2.2.2b gives the depth increment as a linear regression::

    d(N+1) - d(N) = X(N)^T theta,  theta = [b1 a1 a2 b2 L],  L = (b2 T + b1) c
    X(N) = [u(N), T w, T w |w|, T u(N-1), 1]

(3.1.10-3.1.13). The thesis's 3.1.10 multiplies a1 and a2 by w(N-1) while its
regressor 3.1.13 writes T w(N); the first-difference rate of 3.1.14,
w_fd(N) = (d(N) - d(N-1)) / T = w(N-1) + b1 (u(N-1) + c) / T, approximates
w(N-1), so both entries use w_fd(N) here: T w_fd = d(N) - d(N-1) =: s(N) and
T w_fd |w_fd| = s |s| / T. OEM replaces s by the model's own predicted
increment (eq. 3.1.18, "the depth rate replaced by the estimated depth rate"):
a parallel model on the increments, stable while a1 < 1 (projected).

With these methods the state outputs are the measurement and its first
difference; there is no state filter.
"""

import math

import numpy as np

from ..common.angles import wrap_period
from ..common.thrust_map import delivered_thrust
from .guards import EventLog
from .nlms import NormalizedLeastMeanSquares
from .oem import OutputErrorMinimization
from .rls import RecursiveLeastSquares

__all__ = ["RegressionIdentifier", "physical_to_theta", "theta_to_physical",
           "DEPTH_SCALING", "make_regression_identifier"]

# Regressor scaling D for NLMS and OEM (Sections 3.1.2, 4.1): 1 / the typical
# magnitude of each regressor entry on the depth channel under feedback:
# u ~ 1 lbf, s = T w ~ .05 ft, s|s|/T ~ .01 ft, T u ~ .2 lbf s, 1.
DEPTH_SCALING = (1.0, 20.0, 100.0, 5.0, 1.0)
# Heading: u ~ 1 lbf, s ~ 2 deg, s|s|/T ~ 20 deg, T u ~ .2, 1.
HEADING_SCALING = (1.0, 0.5, 0.05, 5.0, 1.0)


def physical_to_theta(params, sample_time):
    """(b1, a1, a2, b2, c) -> theta = [b1 a1 a2 b2 L] (eq. 3.1.11)."""
    b1, a1, a2, b2, c = params
    return np.array([b1, a1, a2, b2, (b2 * sample_time + b1) * c])


def theta_to_physical(theta, sample_time, c_fallback=0.0):
    """theta -> (b1, a1, a2, b2, c), c = L / (b2 T + b1); ``c_fallback`` if that is ~0."""
    b1, a1, a2, b2, L = theta
    gain = b2 * sample_time + b1
    c = L / gain if abs(gain) > 1e-12 else c_fallback
    return np.array([b1, a1, a2, b2, c])


class RegressionIdentifier:
    """Sea Squirt regression identifier around an RLS, NLMS or OEM object.

    Same interface as :class:`.ekf.ExtendedKalmanFilter` for the supervisor:
    ``initialize_state``, ``step``, ``position``, ``rate``, ``theta`` (physical
    b1 a1 a2 b2 c), ``set_parameters``, ``set_buoyancy``, ``events``.
    While ``adapt`` is False the parameters (and RLS's P) are not touched.
    The regressor's u is the delivered thrust F(u) of the fixed ``thrust_map``
    (e_f, e_r) [lbf] (:mod:`..common.thrust_map`); these methods do not
    identify it (only the EKF does).
    """

    def __init__(self, algorithm, sample_time=0.2, bounds=None, wrap_period=0.0,
                 output_error=False, increment_limit=2.0, thrust_map=(0.0, 0.0)):
        self.algorithm = algorithm
        self.forward_error, self.reverse_error = (float(v) for v in thrust_map)
        self.T = float(sample_time)
        self.bounds = bounds
        self.wrap_period = float(wrap_period)
        self.output_error = bool(output_error)
        self.increment_limit = float(increment_limit)
        self.events = EventLog()
        self.regressor = np.zeros(5)
        self.position = 0.0  # unwrapped measurement y(N)
        self.rate = 0.0  # first difference (y(N) - y(N-1)) / T
        self.last_increment = 0.0  # s(N-1) (OEM: predicted s_hat(N-1))
        self.last_control = 0.0  # u(N-2) once step N has run
        self._raw_previous = 0.0
        self._predicted_increment = 0.0
        self.predicted_measurement = 0.0
        self.y = 0.0
        self._c = 0.0
        self._project(0)

    @property
    def theta(self):
        return theta_to_physical(self.algorithm.theta, self.T, self._c)

    def delivered_thrust(self, command: float) -> float:
        """The thrust [lbf] the (fixed) map says ``command`` delivers."""
        return delivered_thrust(command, self.forward_error, self.reverse_error)

    def initialize_state(self, position: float, rate: float = 0.0) -> None:
        self.position = float(position)
        self._raw_previous = float(position)
        self.rate = rate
        self.last_increment = rate * self.T
        self.predicted_measurement = self.position

    def set_parameters(self, params, sample: int = 0) -> None:
        self.algorithm.theta[:] = physical_to_theta(params, self.T)
        self._c = float(params[4])
        self._project(sample)

    def set_buoyancy(self, c: float, sample: int = 0, forward: bool = False) -> None:
        params = self.theta
        params[4] = c
        self.set_parameters(params, sample)

    def reset_covariance(self, sample: int = 0, reason: str = "requested") -> None:
        if hasattr(self.algorithm, "reset_covariance"):
            self.algorithm.reset_covariance(sample, reason)

    def _wrap(self, value: float) -> float:
        if not self.wrap_period:
            return value
        return wrap_period(value, self.wrap_period)

    def predict(self, control: float) -> None:
        """Build X(N-1) with u(N-1); y_hat(N) = y(N-1) + X(N-1)^T theta."""
        control = self.delivered_thrust(control)
        X = self.regressor
        s_previous = self.last_increment
        X[0] = control
        X[1] = s_previous
        X[2] = s_previous * abs(s_previous) / self.T
        X[3] = self.T * self.last_control
        X[4] = 1.0
        self._predicted_increment = self.algorithm.predict(X)
        self.predicted_measurement = self.position + self._predicted_increment
        self.last_control = control

    def update(self, measurement: float, adapt: bool = True, sample: int = 0) -> float:
        """Update with y(N) (theta only if ``adapt``); returns the residual y(N) - y_hat(N)."""
        increment = self._wrap(measurement - self._raw_previous)
        self._raw_previous = measurement
        predicted = self._predicted_increment
        if adapt:
            self.algorithm.update(self.regressor, increment, sample)
            self._project(sample)
        residual = increment - predicted
        self.y = residual
        self.position += increment
        self.rate = increment / self.T
        if self.output_error:
            if not math.isfinite(predicted) or abs(predicted) > self.increment_limit:
                self.events.record("oem_reset", sample,
                                   f"OEM predicted increment {predicted!r} beyond "
                                   f"{self.increment_limit:g}: parallel model restarted "
                                   "from the measured increment")
                predicted = increment
            self.last_increment = predicted
        else:
            self.last_increment = increment
        for event in self.algorithm.events.drain():
            self.events.record(event[1], event[0], event[2])
        return residual

    def step(self, measurement: float, control: float, adapt: bool = True,
             sample: int = 0) -> float:
        """y(N), u(N-1) -> residual y(N) - y_hat(N)."""
        self.predict(control)
        return self.update(measurement, adapt, sample)

    def _project(self, sample: int) -> None:
        params = self.theta
        self._c = float(params[4])
        if self.bounds is None:
            return
        clipped = self.bounds.project(params)
        if clipped:
            self.algorithm.theta[:] = physical_to_theta(params, self.T)
            self._c = float(params[4])


def make_regression_identifier(method, theta0, channel, sample_time, bounds, *,
                               forgetting=1.0, p0=1000.0, mu=None, epsilon=1e-6,
                               wrap_period=0.0, thrust_map=(0.0, 0.0)):
    """Build the identifier for ``method`` in {"rls", "nlms", "oem"}."""
    theta = physical_to_theta(theta0, sample_time)
    scaling = DEPTH_SCALING if channel == "depth" else HEADING_SCALING
    limit = 2.0 if channel == "depth" else 40.0  # [ft or deg per sample]
    if method == "rls":
        algorithm = RecursiveLeastSquares(theta, p0=p0, forgetting=forgetting)
    elif method == "nlms":
        algorithm = NormalizedLeastMeanSquares(theta, mu=0.5 if mu is None else mu,
                                               epsilon=epsilon, scaling=scaling)
    elif method == "oem":
        algorithm = OutputErrorMinimization(theta, mu=0.05 if mu is None else mu,
                                            scaling=scaling)
    else:
        raise ValueError(f"method = {method!r} is not one of ekf, rls, nlms, oem")
    identifier = RegressionIdentifier(algorithm, sample_time, bounds, wrap_period,
                                      output_error=(method == "oem"), increment_limit=limit,
                                      thrust_map=thrust_map)
    identifier.set_parameters(theta0)
    return identifier
