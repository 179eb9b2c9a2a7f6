"""The gyro-aided heading (readme "Gyro-aided heading"): the laws get the fused heading and rate.

:class:`..gyro_filter.GyroHeadingFilter` integrates the yaw-rate gyro less its
bias estimated on line and corrects it with the compass. A compass the filter
finds suspect is replaced by the fused heading for the EKF and the safety
net, and the sample adapts nothing.
"""

from dataclasses import dataclass

from ...common.angles import wrap_deg
from ..declarations import TIME_BOUNDS, parameter, switch
from ..gyro_filter import GyroHeadingFilter
from .base import Part, sub_config

__all__ = ["GyroConfig", "GyroAiding"]


@dataclass(frozen=True)
class GyroConfig:
    """The gyro-aided heading filter's parameters; on while ``gyro_noise`` > 0."""

    enabled: bool = switch()
    gyro_noise: float = parameter(0.0, "Heading: std of one yaw-rate gyro reading; > 0 feeds "
                                  "the laws the gyro-aided heading and rate, its bias "
                                  "estimated on line (0 = off: the EKF's states; needs the "
                                  "rate_measurement input)", "deg/s", valid=">= 0",
                                  bounds=(0.0, 100.0))
    # [deg/s/sqrt(s)]: no FMI unit (BaseUnit exponents are integers), so in the text
    gyro_bias_drift: float = parameter(0.01, "Heading: random-walk intensity of the gyro bias "
                                       "the gyro-aided filter expects [deg/s/sqrt(s)]", "",
                                       valid=">= 0", bounds=(0.0, 100.0))
    gyro_initial_bias_std: float = parameter(1.0, "Heading: std of the gyro's initial bias the "
                                             "gyro-aided filter expects", "deg/s",
                                             valid="> 0", bounds=(0.0, 100.0))
    compass_noise: float = parameter(0.5, "Heading: compass std in calm conditions, the "
                                     "gyro-aided filter's smallest measurement weight", "deg",
                                     valid="> 0", bounds=(0.0, 180.0))
    compass_fault_ratio: float = parameter(4.0, "Heading: the compass is suspect while the "
                                           "gyro-aided filter's compass-std estimate exceeds "
                                           "this multiple of compass_noise; the fused heading "
                                           "then stands in for it and nothing is adapted (0 = "
                                           "never)", valid=">= 0", bounds=(0.0, 1e6))
    compass_noise_time: float = parameter(5.0, "Heading: time constant of the gyro-aided "
                                          "filter's running compass-variance estimate", "s",
                                          valid="> 0", bounds=TIME_BOUNDS)

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.gyro_noise > 0.0)

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when the gyro cannot aid ``config``'s channel."""
        if config.gyro_noise > 0.0 and config.channel != "heading":
            raise ValueError(f"parameter gyro_noise = {config.gyro_noise!r} needs channel "
                             f"'heading' (got {config.channel!r})")


class GyroAiding(Part):
    """The gyro-aided filter beside the heading EKF; its heading and rate go to the laws."""

    name = "gyro"
    config_class = GyroConfig

    def __init__(self, settings, config):
        super().__init__(settings, config)
        self.T = config.sample_time
        self.filter = GyroHeadingFilter(
            settings.gyro_noise, settings.gyro_bias_drift, settings.compass_noise,
            compass_noise_time=settings.compass_noise_time, sample_time=self.T,
            initial_bias_std=settings.gyro_initial_bias_std,
            fault_ratio=settings.compass_fault_ratio)
        self.compass_suspect = False

    def initialize(self, estimator, measurement, inputs) -> None:
        self.filter.initialize(measurement, inputs.rate_measurement)

    def filter_measurement(self, estimator, measurement, inputs) -> float:
        """Advance the filter; the heading the rest of the sample uses [deg].

        The compass itself, unless the filter finds it suspect
        (``GyroHeadingFilter.compass_suspect``: its noise estimate past
        ``compass_fault_ratio`` x ``compass_noise``, or this reading too far from
        the gyro's prediction: a burst, a reading held while the gyro turns):
        then the fused heading stands in for it, so neither the EKF's states nor
        the safety net follow the bad reading, and the sample adapts nothing
        (measured: readme "Gyro-aided heading").
        """
        gyro_filter = self.filter
        gyro_filter.predict(inputs.rate_measurement)
        gyro_filter.update(measurement)
        suspect = gyro_filter.compass_suspect
        time = estimator.samples * self.T
        if suspect != self.compass_suspect:
            state = "suspect" if suspect else "trusted again"
            estimator.messages.append(("warning" if suspect else "info",
                                       f"t = {time:.1f} s: compass {state} (its estimated "
                                       f"noise {gyro_filter.compass_std:.3g} deg)"))
        if gyro_filter.reacquired:
            estimator.messages.append(("warning", f"t = {time:.1f} s: the compass disagreed by "
                                       f"more than 5 sigma for "
                                       f"{gyro_filter.reacquire_samples * self.T:g} s while "
                                       f"quiet: heading reset to it"))
        self.compass_suspect = suspect
        return wrap_deg(gyro_filter.heading) if suspect else measurement

    @property
    def vetoes_adaptation(self) -> bool:
        return self.compass_suspect  # a faulty compass teaches nothing

    def envelope_measurement(self, measurement) -> float:
        # the envelope is judged on the fused heading: a compass that sticks or
        # bursts is not the vehicle leaving its trajectory
        return self.filter.heading

    def publish(self, estimator) -> None:
        estimator.state_estimate = wrap_deg(self.filter.heading)
        estimator.rate_estimate = self.filter.rate
