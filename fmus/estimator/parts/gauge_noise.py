"""R following the gauge's noise in the holds (readme "R from the gauge's noise").

A running second-difference estimate of the depth gauge's noise
(:mod:`..noise_estimate`) scales the EKF's measurement weight up when the
gauge is noisier than ``r_noise_reference``; never below the set R, which is a
design weight, not the gauge's variance (scaled down too, the quiet vehicles
lost: readme). Only in the holds (``r_noise_hold_band``): while the reference
model moves, the set R keeps the estimate as quick as a step needs; and only
once the noise estimate has had ``r_noise_time`` of readings.
"""

from dataclasses import dataclass

from ..declarations import SENTINEL, TIME_BOUNDS, parameter, switch
from ..noise_estimate import SecondDifferenceNoise
from .base import Part, gauge_quantization_variance, sub_config

__all__ = ["GaugeNoiseConfig", "GaugeNoiseR"]


@dataclass(frozen=True)
class GaugeNoiseConfig:
    """R from the gauge's noise; on while ``r_noise_reference`` > 0."""

    enabled: bool = switch()
    r_noise_reference: float = parameter(SENTINEL, "Depth EKF: the gauge noise std up to "
                                         "which R is its set value; > 0 scales R up by the "
                                         "estimated (noise variance + q^2/12) over (this^2 + "
                                         "q^2/12), q the gauge's A/D step (depth .01 ft with "
                                         "the EKF; 0 = off: R fixed, the heading's, the "
                                         "other methods' and with the accelerometer)", "ft",
                                         valid=">= 0", bounds=(-1.0, 100.0),
                                         channel_default="r_noise_reference")
    r_noise_hold_band: float = parameter(0.01, "Depth EKF: R follows the gauge's noise only "
                                         "while |reference - desired| <= this, in the holds; "
                                         "while the reference model moves R is its set value "
                                         "(0 = always)", "ft", valid=">= 0",
                                         bounds=(0.0, 100.0))
    r_noise_time: float = parameter(60.0, "Depth: time constant of the gauge-noise estimate "
                                    "the EKF's R (r_noise_reference > 0) and the "
                                    "accelerometer-aided filter follow", "s", valid="> 0",
                                    bounds=TIME_BOUNDS)

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.r_noise_reference > 0.0)

    @staticmethod
    def resolved_defaults(config) -> dict:
        """The default (SENTINEL) beyond the channel's: off without the EKF (no R), and
        with the accelerometer, whose aided state the laws take, so the EKF keeps its
        set R and learns as quickly as it did."""
        if config.r_noise_reference == SENTINEL and (config.method != "ekf"
                                                     or config.accelerometer_noise > 0.0):
            return {"r_noise_reference": 0.0}
        return {}

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when R cannot follow the gauge on ``config``."""
        if config.r_noise_reference > 0.0 and (config.channel != "depth"
                                               or config.method != "ekf"):
            raise ValueError(f"parameter r_noise_reference = {config.r_noise_reference!r} "
                             f"needs channel 'depth' and method 'ekf' (got {config.channel!r}, "
                             f"{config.method!r})")


class GaugeNoiseR(Part):
    """R = r max(1, (noise variance + q^2/12) / (r_noise_reference^2 + q^2/12)) in the holds,
    q the A/D step; R = r while |reference - desired| > ``r_noise_hold_band`` and for the
    first ``r_noise_time``."""

    name = "gauge_noise"
    config_class = GaugeNoiseConfig

    def __init__(self, settings, config):
        super().__init__(settings, config)
        quantization = gauge_quantization_variance(config)
        self.r = config.r  # the set R: the least the EKF uses
        self.gauge_noise = SecondDifferenceNoise(config.sample_time, settings.r_noise_time,
                                                 floor=max(quantization, 1e-12))
        self._r_per_variance = 1.0 / (settings.r_noise_reference ** 2 + quantization)

    def initialize(self, estimator, measurement, inputs) -> None:
        self.gauge_noise.observe(measurement)

    def before_update(self, estimator, measurement) -> None:
        scale = max(1.0, self._r_per_variance * self.gauge_noise.observe(measurement))
        band = self.settings.r_noise_hold_band
        # the last sample's reference and desired position: the estimate stays quick
        # through a step (set R) and averages the gauge's noise in the hold; and not
        # before the noise estimate has its time constant of samples, as the first
        # samples' second differences hold the learning vehicle's own motion
        if (band > 0.0 and abs(estimator.reference - estimator.desired) > band
                or not self.gauge_noise.settled):
            scale = 1.0
        estimator.identifier.R = self.r * scale
