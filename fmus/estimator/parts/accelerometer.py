"""The accelerometer-aided depth (readme "Accelerometer-aided depth"): the laws get its estimates.

:class:`..accelerometer_filter.AccelerometerDepthFilter` runs beside the depth
EKF on the gauge and the vertical accelerometer (its bias estimated on line);
the identification stays the EKF's, the depth and rate the laws feed back
are the aided filter's. Its gauge-noise estimate has the time constant
``r_noise_time`` (declared with R from the gauge's noise).
"""

from dataclasses import dataclass

from ..accelerometer_filter import AccelerometerDepthFilter
from ..declarations import parameter, switch
from .base import Part, gauge_quantization_variance, sub_config

__all__ = ["AccelerometerConfig", "AccelerometerAiding"]


@dataclass(frozen=True)
class AccelerometerConfig:
    """The accelerometer-aided depth filter's parameters; on while ``accelerometer_noise`` > 0."""

    enabled: bool = switch()
    accelerometer_noise: float = parameter(0.0, "Depth: std of one vertical-accelerometer "
                                           "reading; > 0 feeds the laws the accelerometer-aided "
                                           "depth and rate, its bias estimated on line (0 = off: "
                                           "the EKF's states; needs the acceleration input)",
                                           "ft/s2", valid=">= 0", bounds=(0.0, 100.0))
    # [ft/s^2/sqrt(s)]: no FMI unit (BaseUnit exponents are integers), so in the text
    accelerometer_bias_drift: float = parameter(1e-4, "Depth: random-walk intensity of the "
                                                "accelerometer bias the aided filter expects "
                                                "[ft/s^2/sqrt(s)]", "", valid=">= 0",
                                                bounds=(0.0, 100.0))
    accelerometer_initial_bias_std: float = parameter(0.1, "Depth: std of the accelerometer's "
                                                      "initial bias the aided filter expects",
                                                      "ft/s2", valid="> 0",
                                                      bounds=(0.0, 100.0))
    accelerometer_position_noise: float = parameter(1e-3, "Depth: std of the aided filter's "
                                                    "own depth process noise per sample",
                                                    "ft", valid=">= 0", bounds=(0.0, 100.0))

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.accelerometer_noise > 0.0)

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when the accelerometer cannot aid ``config``."""
        if config.accelerometer_noise > 0.0 and config.channel != "depth":
            raise ValueError(f"parameter accelerometer_noise = {config.accelerometer_noise!r} "
                             f"needs channel 'depth' (got {config.channel!r})")


class AccelerometerAiding(Part):
    """The aided filter: predicted with the acceleration, updated with the gauge, each sample."""

    name = "accelerometer"
    config_class = AccelerometerConfig

    def __init__(self, settings, config):
        super().__init__(settings, config)
        self.filter = AccelerometerDepthFilter(
            settings.accelerometer_noise, settings.accelerometer_bias_drift,
            gauge_floor=gauge_quantization_variance(config),
            gauge_noise_time=config.r_noise_time, sample_time=config.sample_time,
            initial_bias_std=settings.accelerometer_initial_bias_std,
            position_noise=settings.accelerometer_position_noise)

    def initialize(self, estimator, measurement, inputs) -> None:
        self.filter.initialize(measurement)

    def before_predict(self, estimator, measurement, inputs) -> None:
        self.filter.predict(inputs.acceleration)
        self.filter.update(measurement)

    def publish(self, estimator) -> None:
        estimator.state_estimate = self.filter.depth
        estimator.rate_estimate = self.filter.rate
