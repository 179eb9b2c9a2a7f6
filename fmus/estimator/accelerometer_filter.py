"""The accelerometer-aided depth filter: depth, depth rate and accelerometer bias.

A filterpy-style class: ``x`` = [d, v, beta] (depth [ft], depth rate [ft/s],
accelerometer bias [ft/s^2]), ``P`` (3 x 3), the prior ``x_prior``, the
innovation ``y``, its covariance ``S``, the gain ``K`` and the gauge variance
``r`` in use.
"""

import math

from .noise_estimate import SecondDifferenceNoise

__all__ = ["AccelerometerDepthFilter"]


class AccelerometerDepthFilter:
    r"""Kalman filter of the depth on the accelerometer's kinematics, its bias estimated on line.

    The depth EKF infers the depth rate from the gauge through the identified
    model (eq. 2.2.2), so the gauge's noise reaches the laws as a slow error
    of both states, which the loop follows (docs/learning.md, the state
    oracle). A vertical accelerometer measures what the model predicts, the
    change of the rate, whatever moved it (thrust, pitch, waves); this filter
    integrates it, less its estimated bias, and corrects depth, rate and bias
    with the gauge. It needs no model of the vehicle, so the identification is
    left as it is. It is the depth channel's counterpart of the gyro-aided
    heading filter (gyro_filter.py).

    Parameters
    ----------
    accelerometer_noise : float
        Standard deviation of one reading [ft/s^2]: the mean acceleration over
        one sample interval.
    bias_drift : float
        Random-walk intensity of the accelerometer bias [ft/s^2/sqrt(s)].
    gauge_floor : float
        Smallest gauge variance used [ft^2] (the A/D step's q^2 / 12).
    gauge_noise_time : float
        Time constant [s] of the running estimate of the gauge's variance.
    sample_time : float
        T [s].
    initial_bias_std : float
        Standard deviation of the initial bias [ft/s^2].
    position_noise : float
        Standard deviation [ft] of the depth's own process noise per sample:
        what the mean acceleration leaves unknown of the depth's path within
        the interval.

    Notes
    -----
    With a(N) the accelerometer's reading at sample N, the mean of
    :math:`\ddot z` over the interval ((N-1) T, N T] plus the bias beta and
    white noise of variance :math:`\sigma_a^2`, the prediction is the
    kinematics of a constant acceleration over the interval::

        d- = d + T v + T^2 / 2 (a - beta),   v- = v + T (a - beta),   beta- = beta
        P- = A P A^T + Q,   A = [[1, T, -T^2/2], [0, 1, -T], [0, 0, 1]],
        Q = sigma_a^2 g g^T + diag(sigma_d^2, 0, q_b^2 T),   g = [T^2/2, T, 0]

    and the gauge reading y updates it with H = [1, 0, 0]: innovation
    e = y - d-, S = P-_dd + r, K = P-[:, d] / S, the Joseph form for P. The
    gauge weight r is the gauge's white-noise variance, estimated from the
    readings' second difference less what the accelerometer says the
    vehicle did (noise_estimate.py), never below ``gauge_floor``: with the
    acceleration constant over each interval the depth's own second
    difference is T^2 (a(N) + a(N-1)) / 2, so

    .. math::

        E\left[\left(\Delta^2 y(N) - T^2 \left(\frac{a(N) + a(N-1)}{2}
        - \beta\right)\right)^2\right] \approx 6 \sigma_y^2

    The outputs are d and v: the depth rate as the gauge sees it, pitch part
    included (eq. 2.2.2's w is the heave alone when the pitch term is on).
    """

    def __init__(self, accelerometer_noise, bias_drift, gauge_floor, gauge_noise_time=60.0,
                 sample_time=0.2, initial_bias_std=0.1, position_noise=1e-3):
        self.T = T = float(sample_time)
        sigma = float(accelerometer_noise)
        g = (T * T / 2.0, T, 0.0)
        self.Q = [[sigma * sigma * g[i] * g[j] for j in range(3)] for i in range(3)]
        self.Q[0][0] += float(position_noise) ** 2
        self.Q[2][2] += float(bias_drift) ** 2 * T
        self.A = [[1.0, T, -T * T / 2.0], [0.0, 1.0, -T], [0.0, 0.0, 1.0]]
        self.initial_bias_variance = float(initial_bias_std) ** 2
        self.gauge_floor = float(gauge_floor)
        self.gauge_noise = SecondDifferenceNoise(T, gauge_noise_time, floor=self.gauge_floor)
        self.r = self.gauge_floor
        self.x = [0.0, 0.0, 0.0]
        self.x_prior = [0.0, 0.0, 0.0]
        self.P = [[0.0] * 3 for _ in range(3)]
        self.y = 0.0
        self.S = 0.0
        self.K = [0.0, 0.0, 0.0]
        self._previous_acceleration = 0.0
        self._expected_second_difference = 0.0

    @property
    def depth(self) -> float:
        return self.x[0]

    @property
    def rate(self) -> float:
        return self.x[1]

    @property
    def bias(self) -> float:
        return self.x[2]

    def initialize(self, measurement: float) -> None:
        """Start at the first gauge reading, at rest, with the bias unknown."""
        self.x = [float(measurement), 0.0, 0.0]
        self.P = [[self.gauge_floor, 0.0, 0.0], [0.0, 0.01, 0.0],
                  [0.0, 0.0, self.initial_bias_variance]]
        self.gauge_noise.observe(measurement)
        self._previous_acceleration = 0.0

    def predict(self, acceleration: float) -> None:
        """Carry the state over the interval with its mean ``acceleration`` [ft/s^2]."""
        T = self.T
        d, v, beta = self.x
        a = acceleration - beta
        self.x_prior = [d + T * v + 0.5 * T * T * a, v + T * a, beta]
        self.x = list(self.x_prior)
        A, P = self.A, self.P
        AP = [[sum(A[i][k] * P[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        self.P = [[sum(AP[i][k] * A[j][k] for k in range(3)) + self.Q[i][j] for j in range(3)]
                  for i in range(3)]
        # the vehicle's own second difference of depth around the last sample,
        # T^2 times the mean of the two intervals' accelerations, is the
        # accelerometer's: the gauge-noise estimate takes it out
        self._expected_second_difference = (0.5 * T * T * (acceleration
                                                            + self._previous_acceleration)
                                             - T * T * beta)
        self._previous_acceleration = acceleration

    def update(self, measurement: float) -> None:
        """Correct depth, rate and bias with one gauge reading [ft]."""
        self.r = self.gauge_noise.observe(measurement, self._expected_second_difference)
        P = self.P
        self.S = P[0][0] + self.r
        self.K = [P[i][0] / self.S for i in range(3)]
        self.y = measurement - self.x_prior[0]
        self.x = [self.x_prior[i] + self.K[i] * self.y for i in range(3)]
        # Joseph form (I - K H) P (I - K H)^T + K r K^T, H = [1, 0, 0]
        IKH = [[(1.0 if i == j else 0.0) - (self.K[i] if j == 0 else 0.0) for j in range(3)]
               for i in range(3)]
        M = [[sum(IKH[i][k] * P[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        self.P = [[sum(M[i][k] * IKH[j][k] for k in range(3)) + self.K[i] * self.r * self.K[j]
                   for j in range(3)] for i in range(3)]
        if not all(math.isfinite(value) for value in self.x):
            raise FloatingPointError(f"accelerometer-aided depth filter state {self.x!r} is "
                                     f"not finite (reading {measurement!r})")
