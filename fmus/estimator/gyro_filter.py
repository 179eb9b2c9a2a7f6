"""The gyro-aided heading filter: heading and gyro bias from the compass and the yaw-rate gyro.

A filterpy-style class: ``x`` = [psi, beta] (heading [deg], gyro bias
[deg/s]), ``P`` (2 x 2), the prior ``x_prior``, the innovation ``y``, its
covariance ``S``, the gain ``K`` and the compass variance ``r`` in use.
"""

import math

from ..common.angles import wrap_deg

__all__ = ["GyroHeadingFilter"]


class GyroHeadingFilter:
    r"""Kalman filter of the heading on the gyro's kinematics, its bias estimated on line.

    The thesis's heading EKF infers the yaw rate from the compass through the
    identified model (eq. 2.2.2), so compass noise reaches the laws through
    both estimates. A rate gyro measures the rate directly but drifts; this
    filter integrates the gyro, less its estimated bias, and corrects the
    heading and the bias with the compass (Chapter 7.2: "the yaw-rate
    gyro ... in the heading estimator"). It needs no model of the vehicle,
    so the identification is left as it is.

    Parameters
    ----------
    gyro_noise : float
        Standard deviation of one gyro reading [deg/s] (noise and
        quantization together).
    bias_drift : float
        Random-walk intensity of the gyro bias [deg/s/sqrt(s)].
    compass_noise : float
        Standard deviation of the compass in calm conditions [deg]: the
        smallest measurement weight used.
    compass_noise_time : float
        Time constant [s] of the running estimate of the compass's variance
        from the innovations, which raises the weight during a noise burst.
    sample_time : float
        T [s].
    initial_bias_std : float
        Standard deviation of the initial bias [deg/s].
    fault_ratio : float
        The compass is suspect while its estimated standard deviation exceeds
        this multiple of ``compass_noise`` (0: never).
    reacquire_time : float
        A compass that stays quiet but more than 5 sigma away this long [s] is
        taken as right: the heading is reset to it (``reacquired``).

    Notes
    -----
    With g(N) the gyro reading at sample N, the prediction over the interval
    is the trapezoid of the bias-corrected readings::

        psi- = psi + T ((g(N-1) + g(N)) / 2 - beta),   beta- = beta
        P- = A P A^T + Q,  A = [[1, -T], [0, 1]],
        Q = diag(T^2 sigma_g^2 / 2, q_b^2 T)

    and the compass reading y updates it with H = [1, 0]: the innovation
    e = wrap(y - psi-), S = P-_psi,psi + r, K = P-[:, psi] / S, the Joseph
    form for P. The compass weight r follows the compass's noise, estimated
    from the change of the innovation from one sample to the next:

        v(N) = v(N-1) + (T / tau) (min((e(N) - e(N-1))^2 / 2, 4 r_s) - v(N-1)),
        r = max(sigma_c^2, v)

    White compass noise of variance sigma^2 gives E[(e(N) - e(N-1))^2] ~
    2 sigma^2, while a slow disagreement (the estimate drifting on a biased
    gyro) hardly changes e from sample to sample and is not read as noise, so
    the compass keeps correcting it. While r exceeds r_s = (``fault_ratio``
    sigma_c)^2 the compass is suspect (a noise burst; a reading held while the
    gyro turns, whose e changes by T times the turn rate every sample) and
    corrects nothing: the gyro alone carries the heading; so does a single
    reading whose change (e(N) - e(N-1))^2 / 2 exceeds 16 r (4 sigma), which
    catches a held reading within a sample or two of a turn, and a reading
    more than 5 sigma from the prediction, e^2 > 25 S (a reading held through
    a turn once the vehicle holds its new heading). A quiet compass that stays
    that far for ``reacquire_time`` is taken as right (the estimate drifted
    past what P allowed) and the heading is reset to it. The cap 4 r_s lets the
    compass be trusted again tau ln 4 (7 s at tau = 5 s) after the fault ends.
    The rate output is g(N) - beta: the gyro, not a model.
    """

    def __init__(self, gyro_noise, bias_drift, compass_noise, compass_noise_time=5.0,
                 sample_time=0.2, initial_bias_std=1.0, fault_ratio=4.0, reacquire_time=30.0):
        self.T = float(sample_time)
        self.q_heading = self.T * self.T * float(gyro_noise) ** 2 / 2.0
        self.q_bias = float(bias_drift) ** 2 * self.T
        self.r_floor = float(compass_noise) ** 2
        self.noise_weight = min(1.0, self.T / float(compass_noise_time))
        self.initial_bias_variance = float(initial_bias_std) ** 2
        ratio = float(fault_ratio)
        self.suspect_variance = (ratio * compass_noise) ** 2 if ratio > 0.0 else math.inf
        self.noise_cap = 4.0 * self.suspect_variance
        self.reacquire_samples = max(1, int(round(float(reacquire_time) / self.T)))
        self.compass_suspect = False
        self.x = [0.0, 0.0]
        self.x_prior = [0.0, 0.0]
        self.P = [[0.0, 0.0], [0.0, 0.0]]
        self.y = 0.0
        self.S = 0.0
        self.K = [0.0, 0.0]
        self.r = self.r_floor
        self.variance_estimate = self.r_floor
        self._previous_gyro = 0.0
        self.gyro = 0.0
        self._has_innovation = False  # e(N-1) exists: the first update has none
        self._rejected = 0
        self.reacquired = False

    def initialize(self, compass, gyro):
        """Start at the first compass reading, bias 0 with its initial uncertainty."""
        self.x = [float(compass), 0.0]
        self.P = [[self.r_floor, 0.0], [0.0, self.initial_bias_variance]]
        self._previous_gyro = self.gyro = float(gyro)

    def predict(self, gyro):
        """Integrate the gyro over the last interval (reading ``gyro`` at sample N)."""
        T = self.T
        psi, beta = self.x
        self.gyro = float(gyro)
        self.x = self.x_prior = [psi + T * (0.5 * (self._previous_gyro + self.gyro) - beta), beta]
        self._previous_gyro = self.gyro
        (p00, p01), (_, p11) = self.P
        n01 = p01 - T * p11
        self.P = [[p00 - 2.0 * T * p01 + T * T * p11 + self.q_heading, n01],
                  [n01, p11 + self.q_bias]]

    def update(self, compass):
        """Correct with the compass reading [deg] (wrapped innovation)."""
        (p00, p01), (_, p11) = self.P
        previous = self.y
        self.y = e = wrap_deg(compass - self.x[0])
        change = 0.5 * (e - previous) ** 2 if self._has_innovation else 0.0
        if self._has_innovation:
            self.variance_estimate += self.noise_weight * (
                min(change, self.noise_cap) - self.variance_estimate)
        self._has_innovation = True
        self.r = r = max(self.r_floor, self.variance_estimate)
        self.S = s = p00 + r
        # sustained, or this reading's change beyond 4 sigma
        noisy = r > self.suspect_variance or change > 16.0 * r
        far = e * e > 25.0 * s  # beyond 5 sigma of where the gyro has carried the heading
        self.compass_suspect = noisy or far
        self.reacquired = False
        if not self.compass_suspect:
            self._rejected = 0
        else:
            self._rejected += 1
            if noisy or self._rejected < self.reacquire_samples:
                self.K = [0.0, 0.0]
                return
            # a quiet compass that has disagreed this long is right and the
            # estimate has drifted past what P allowed: take the compass's heading
            self.x = [self.x[0] + e, self.x[1]]  # a new list: x_prior stays the prior
            self.P = [[r, 0.0], [0.0, p11]]
            self.K = [1.0, 0.0]
            self.compass_suspect = False
            self.reacquired = True
            self._rejected = 0
            return
        k0, k1 = p00 / s, p01 / s
        self.K = [k0, k1]
        self.x = [self.x[0] + k0 * e, self.x[1] + k1 * e]
        # Joseph form for H = [1, 0]: P - K p^T - p K^T + S K K^T, p = P[:, 0]
        n01 = p01 - k0 * p01 - k1 * p00 + s * k0 * k1
        self.P = [[p00 - 2.0 * k0 * p00 + s * k0 * k0, n01],
                  [n01, p11 - 2.0 * k1 * p01 + s * k1 * k1]]

    @property
    def heading(self):
        """Heading estimate [deg], unwrapped (continuous across +-180)."""
        return self.x[0]

    @property
    def bias(self):
        """Gyro bias estimate [deg/s]."""
        return self.x[1]

    @property
    def rate(self):
        """Yaw rate [deg/s]: the last gyro reading less the estimated bias."""
        return self.gyro - self.x[1]

    @property
    def compass_std(self):
        """The compass standard deviation in use [deg]."""
        return math.sqrt(self.r)
