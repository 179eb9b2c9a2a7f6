"""R following the gauge's noise (readme "R from the gauge's noise").

A running second-difference estimate of the depth gauge's noise
(:mod:`..noise_estimate`) scales the EKF's measurement weight up when the
gauge is noisier than ``r_noise_reference``; never below the set R, which is a
design weight, not the gauge's variance (scaled down too, the quiet vehicles
lost: readme).
"""

from dataclasses import dataclass

from ..declarations import TIME_BOUNDS, parameter, switch
from ..noise_estimate import SecondDifferenceNoise
from .base import Part, gauge_quantization_variance, sub_config

__all__ = ["GaugeNoiseConfig", "GaugeNoiseR"]


@dataclass(frozen=True)
class GaugeNoiseConfig:
    """R from the gauge's noise; on while ``r_noise_reference`` > 0."""

    enabled: bool = switch()
    r_noise_reference: float = parameter(0.0, "Depth EKF: the gauge noise std up to which R "
                                         "is its set value; > 0 scales R up by the estimated "
                                         "(noise variance + q^2/12) over (this^2 + q^2/12), q "
                                         "the gauge's A/D step (0 = off: R fixed)", "ft",
                                         valid=">= 0", bounds=(0.0, 100.0))
    r_noise_time: float = parameter(60.0, "Depth: time constant of the gauge-noise estimate "
                                    "the EKF's R (r_noise_reference > 0) and the "
                                    "accelerometer-aided filter follow", "s", valid="> 0",
                                    bounds=TIME_BOUNDS)

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.r_noise_reference > 0.0)

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when R cannot follow the gauge on ``config``."""
        if config.r_noise_reference > 0.0 and (config.channel != "depth"
                                               or config.method != "ekf"):
            raise ValueError(f"parameter r_noise_reference = {config.r_noise_reference!r} "
                             f"needs channel 'depth' and method 'ekf' (got {config.channel!r}, "
                             f"{config.method!r})")


class GaugeNoiseR(Part):
    """R = r max(1, (noise variance + q^2/12) / (r_noise_reference^2 + q^2/12)), q the A/D step."""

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
        estimator.identifier.R = self.r * max(
            1.0, self._r_per_variance * self.gauge_noise.observe(measurement))
