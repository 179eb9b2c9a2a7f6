"""Sensors of Table 2.1: depth gauge with A/D, compass, pitch and roll, yaw-rate gyro.

Notes
-----
Every sensor reads ``quantize(true + sigma * n)`` with n ~ N(0, 1): the noise is
added BEFORE the A/D quantization, as on the vehicle (Section 4.2.2), and
``sigma`` is a STANDARD DEVIATION (the thesis's "variance of .1 ft" is
ambiguous; see docs/design.md). Quantization rounds to the nearest multiple of the
step (mid-tread A/D: code k reads k * step).

- Depth gauge: the noisy depth is clipped to the gauge range [0, range] and
  quantized; 10-bit A/D over 0-60 ft gives 60/1023 = 0.0587 ft = 0.70 in
  (the thesis's 0.7 in, Sections 2.1.2 and 4.2.1).
- Compass: quantized, then wrapped to (-180, 180] deg.
- Pitch and roll (capacitance inclinometers): quantized.
- Yaw-rate gyro: true rate plus a bias that drifts as a random walk
  (bias += drift * sqrt(T) * n at each sample), plus noise, quantized. The thesis
  did not use it because of this drift (Section 2.1.2).
- Vertical accelerometer (not in Table 2.1: an option beyond the thesis): the
  mean vertical acceleration over the last sample interval, (z_dot(k) -
  z_dot(k-1)) / T, as a leveled, gravity-compensated strapdown unit reports
  its delta-velocity, plus a bias that drifts as a random walk (bias += drift
  * sqrt(T) * n) and white noise; not quantized. A leveling error enters as a
  slow bias, which the drift models. Its noise comes from its own random
  generator (two draws per sample while its noise or drift is on), so
  switching it on changes no other sensor's reading.

All sensors are sampled at the sample instants k T; each sample draws exactly
``N_DRAWS`` standard normals whatever the noise levels, so the random sequence
(and hence a run with one noise switched on) does not depend on which other
noises are zero.

References
----------
Clauberg (1991), Table 2.1, Sections 2.1.2, 4.2.1, 4.2.2.
"""

from dataclasses import dataclass
import math

import numpy as np

from ..common.angles import wrap_period
from ..common.instruments import ADC_CODES, DEPTH_GAUGE_RANGE

__all__ = ["SensorParameters", "SensorSuite", "quantize", "readings", "READING_PARAMETERS",
           "N_DRAWS"]

N_DRAWS = 6  # standard normals per sample: depth, heading, pitch, roll, gyro, drift
BLOCK = 50  # [-] samples whose draws one call of the generator makes


def quantize(value: float, step: float) -> float:
    """Round to the nearest multiple of ``step`` (mid-tread A/D)."""
    return math.floor(value / step + 0.5) * step


@dataclass(frozen=True)
class SensorParameters:
    """Noise standard deviations, quantization steps, ranges and gyro drift."""

    depth_range: float = DEPTH_GAUGE_RANGE  # [ft] gauge full scale
    depth_quantization: float = DEPTH_GAUGE_RANGE / ADC_CODES  # [ft] A/D step
    depth_noise_std: float = 0.0  # [ft] standard deviation, before quantization
    heading_quantization: float = 360.0 / 1024.0  # [deg] 10-bit over the circle
    heading_noise_std: float = 0.0  # [deg]
    attitude_quantization: float = 90.0 / ADC_CODES  # [deg] 10 bits over +-45 deg
    pitch_noise_std: float = 0.0  # [deg]
    roll_noise_std: float = 0.0  # [deg]
    yaw_rate_quantization: float = 200.0 / ADC_CODES  # [deg/s] 10 bits over +-100 deg/s
    yaw_rate_noise_std: float = 0.0  # [deg/s]
    yaw_rate_bias: float = 0.0  # [deg/s] initial gyro bias
    yaw_rate_drift: float = 0.0  # [deg/s/sqrt(s)] random-walk intensity of the bias
    accelerometer_noise_std: float = 0.0  # [ft/s^2] of one interval's mean acceleration
    accelerometer_bias: float = 0.0  # [ft/s^2] initial bias
    accelerometer_bias_drift: float = 0.0  # [ft/s^2/sqrt(s)] random-walk intensity of the bias

    def validate(self) -> None:
        """Raise ValueError naming the first bad field and its value."""
        for name, value in self.__dict__.items():
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value!r} is not finite")
        for name in ("depth_range", "depth_quantization", "heading_quantization",
                     "attitude_quantization", "yaw_rate_quantization"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")
        for name in ("depth_noise_std", "heading_noise_std", "pitch_noise_std",
                     "roll_noise_std", "yaw_rate_noise_std", "yaw_rate_drift",
                     "accelerometer_noise_std", "accelerometer_bias_drift"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be >= 0")


class SensorSuite:
    """The measured outputs; ``sample`` is called once per sample instant.

    Parameters
    ----------
    parameters : SensorParameters
    rng : numpy.random.Generator
        Held by the owner (its state is part of the FMU state).
    sample_time : float
        [s] T, for the gyro's random walk and the accelerometer's interval.
    accelerometer_rng : numpy.random.Generator, optional
        The accelerometer's own generator (its noise is zero without one).
    """

    def __init__(self, parameters: SensorParameters, rng: np.random.Generator,
                 sample_time: float, accelerometer_rng: np.random.Generator | None = None):
        self.parameters = parameters
        self.rng = rng
        self.drift_step = parameters.yaw_rate_drift * math.sqrt(sample_time)  # [deg/s]
        # readings' trailing arguments
        self.reading_constants = tuple(getattr(parameters, name) for name in READING_PARAMETERS)
        self.gyro_bias = parameters.yaw_rate_bias  # [deg/s]
        # the draws of BLOCK samples at once, as floats: one generator call instead of
        # one per sample, the same stream (a Generator fills an array in draw order)
        self._block = []
        self._next_draw = 0  # [-] index in _block of the next sample's first draw
        self.depth = 0.0  # [ft]
        self.heading = 0.0  # [deg]
        self.pitch = 0.0  # [deg]
        self.roll = 0.0  # [deg]
        self.yaw_rate = 0.0  # [deg/s]
        self.accelerometer_rng = accelerometer_rng
        self.sample_time = float(sample_time)  # [s]
        self.accelerometer_drift_step = (parameters.accelerometer_bias_drift
                                         * math.sqrt(sample_time))  # [ft/s^2]
        self.accelerometer_bias = parameters.accelerometer_bias  # [ft/s^2]
        # a noiseless accelerometer draws nothing: its stream is its own, so no
        # other reading depends on it, and the default plant pays no draw
        self._accelerometer_draws = accelerometer_rng is not None and (
            parameters.accelerometer_noise_std > 0.0 or parameters.accelerometer_bias_drift > 0.0)
        self.previous_depth_rate = None  # [ft/s] at the last sample
        self.vertical_acceleration = 0.0  # [ft/s^2]

    def sample(self, depth: float, heading_deg: float, pitch_deg: float,
               roll_deg: float, yaw_rate_deg: float, depth_rate: float = 0.0) -> None:
        """Read every sensor from the true values (ft, deg, deg/s, ft/s).

        The draws (:meth:`next_draws`), the deterministic readings of them
        (:func:`readings`, which the compiled core translates to C), then the
        random walks and the accelerometer (:meth:`record`).
        """
        draws = self.next_draws()
        self.record(readings(depth, heading_deg, pitch_deg, roll_deg, yaw_rate_deg,
                             self.gyro_bias, *draws[:5], *self.reading_constants),
                    draws[5], depth_rate)

    def next_draws(self) -> list:
        """The next sample's ``N_DRAWS`` standard normals, in the generator's order.

        (depth, heading, pitch, roll, gyro, drift): the first five are the
        noises of :func:`readings`, the last one the gyro bias's walk.
        """
        first = self._next_draw
        if first == len(self._block):
            self._block = self.rng.standard_normal(N_DRAWS * BLOCK).tolist()
            first = 0
        self._next_draw = first + N_DRAWS
        return self._block[first:first + N_DRAWS]

    def unread_draws(self) -> None:
        """Give the last :meth:`next_draws` back: the next call returns them again."""
        self._next_draw -= N_DRAWS

    def record(self, values, n_drift: float, depth_rate: float) -> None:
        """Hold one sample's :func:`readings` and advance the random walks.

        ``n_drift`` is the sample's last draw (:meth:`next_draws`); ``depth_rate``
        [ft/s] the true dD/dt at the sample, for the accelerometer.
        """
        self.depth, self.heading, self.pitch, self.roll, self.yaw_rate = values
        self.gyro_bias += self.drift_step * n_drift
        previous = depth_rate if self.previous_depth_rate is None else self.previous_depth_rate
        self.previous_depth_rate = depth_rate
        n_noise, n_bias = (self.accelerometer_rng.standard_normal(2).tolist()
                           if self._accelerometer_draws else (0.0, 0.0))
        self.vertical_acceleration = ((depth_rate - previous) / self.sample_time
                                      + self.accelerometer_bias
                                      + self.parameters.accelerometer_noise_std * n_noise)
        self.accelerometer_bias += self.accelerometer_drift_step * n_bias


# The SensorParameters fields of readings' trailing parameters, in its order.
READING_PARAMETERS = ("depth_range", "depth_quantization", "depth_noise_std",
                      "heading_quantization", "heading_noise_std", "attitude_quantization",
                      "pitch_noise_std", "roll_noise_std", "yaw_rate_quantization",
                      "yaw_rate_noise_std")


def readings(depth, heading, pitch, roll, yaw_rate, gyro_bias, n_depth, n_heading, n_pitch,
             n_roll, n_gyro, depth_range, depth_quantization, depth_noise_std,
             heading_quantization, heading_noise_std, attitude_quantization, pitch_noise_std,
             roll_noise_std, yaw_rate_quantization, yaw_rate_noise_std):
    """(depth, heading, pitch, roll, yaw rate) read from the true values and the noises.

    The true values are the plant's outputs of those names (ft, deg, deg/s),
    ``gyro_bias`` [deg/s] the gyro's bias before this sample, ``n_*`` the
    sample's standard normals, the rest :data:`READING_PARAMETERS`.
    :func:`quantize` is written out (the same operations in the same order):
    the compiled core translates this function to C (:mod:`.sixdof_c`), so
    it stays within what that translation reads (floats, min, max, floor).
    """
    noisy_depth = min(max(depth + depth_noise_std * n_depth, 0.0), depth_range)
    step = depth_quantization
    depth_reading = min(math.floor(noisy_depth / step + 0.5) * step, depth_range)
    step = heading_quantization
    heading_reading = wrap_period(  # wrap_deg's, one call fewer
        math.floor((heading + heading_noise_std * n_heading) / step + 0.5) * step, 360.0)
    step = attitude_quantization
    pitch_reading = math.floor((pitch + pitch_noise_std * n_pitch) / step + 0.5) * step
    roll_reading = math.floor((roll + roll_noise_std * n_roll) / step + 0.5) * step
    step = yaw_rate_quantization
    yaw_rate_reading = math.floor((yaw_rate + gyro_bias + yaw_rate_noise_std * n_gyro)
                                  / step + 0.5) * step
    return depth_reading, heading_reading, pitch_reading, roll_reading, yaw_rate_reading
