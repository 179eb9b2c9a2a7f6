"""The interface every beyond-the-thesis option of the estimator plugs in through.

A part is one option group (the pitch term, R from the gauge's noise, the
gyro, the accelerometer, the thruster lag, the speed schedule): its module
declares the part's FMU parameters as a frozen dataclass (its sub-config,
composed into :class:`..config.EstimatorConfig`), derives the part's on/off
switch from them in exactly one place (the sub-config's ``from_config``),
checks them against the rest of the configuration (``check``) and
implements the hooks below. :class:`..supervisor.EstimatorSupervisor` builds
the parts that are on, in the order of ``parts.PARTS``, and calls their hooks
at fixed points of every sample; it knows no option by name.

The points of a sample, in order (the defaults do nothing):

1. ``begin``: first of all (the speed schedule re-learns here);
2. ``advance`` (a part with ``moves_position``, at most one): the known move
   of the position over the interval the EKF's prediction adds (the pitch
   term), and its ``rate`` and ``previous_rate`` for fast buoyancy
   identification;
3. ``initialize`` (sample 0 only, after the EKF's states are set) or
   ``before_predict`` (later samples, before the EKF's prediction);
4. ``filter_measurement``: after the prediction, the measurement the rest of
   the sample uses (the gyro's fused heading for a suspect compass);
   ``vetoes_adaptation``: this sample must not adapt;
5. ``before_update`` / ``after_update``: around the EKF's update;
6. ``envelope_measurement``: what the safety net compares with the reference;
7. ``publish``: after the core's outputs, the part's (the estimates the laws
   get, the lag's outputs).

``filter_options`` says what the part adds to the EKF's model (keyword
arguments of its constructor); ``attach`` runs once, when the supervisor is
built.
"""

from dataclasses import dataclass

from ...common.instruments import ADC_CODES
from ..declarations import declared_fields

__all__ = ["Part", "PartHooks", "SampleInputs", "sub_config", "gauge_quantization_variance"]


@dataclass
class SampleInputs:
    """The inputs of one sample beyond the thesis's measurement, control and command."""

    pitch: float = 0.0  # [deg]
    rate_measurement: float = 0.0  # [deg/s] the yaw-rate gyro
    acceleration: float = 0.0  # [ft/s^2] the vertical accelerometer
    speed_command: float = 0.0  # [lbf] the mission's forward thrust offset
    told_speed: float = None  # [ft/s] set by the speed schedule for the parts after it


def sub_config(config_class, config, *, enabled: bool):
    """An instance of a part's ``config_class`` with the values ``config`` holds for its fields."""
    values = {spec.name: getattr(config, spec.name) for spec in declared_fields(config_class)}
    return config_class(enabled=bool(enabled), **values)


def gauge_quantization_variance(config) -> float:
    """[ft^2] the gauge's A/D step q^2 / 12: the least noise a gauge-noise estimate reads."""
    count = config.gauge_range / ADC_CODES if config.gauge_range > 0.0 else 0.0
    return count * count / 12.0


class Part:
    """One option of the estimator; subclasses set ``name`` and ``config_class``.

    Construct with :meth:`create`: None when the option is off.
    """

    name = ""
    config_class = None
    moves_position = False  # True: advance() returns a known move of the position

    def __init__(self, settings, config):
        self.settings = settings

    @classmethod
    def create(cls, config):
        """The part for the resolved ``config``, or None when its switch is off."""
        settings = cls.config_class.from_config(config)
        return cls(settings, config) if settings.enabled else None

    def filter_options(self) -> dict:
        """Keyword arguments the part adds to the EKF's constructor."""
        return {}

    def attach(self, estimator) -> None:
        """Once, at the end of the supervisor's construction."""

    def begin(self, estimator, inputs: SampleInputs, n: int) -> None:
        """First thing of sample ``n``."""

    def advance(self, inputs: SampleInputs, n: int) -> float:
        """The known move of the position over the last interval (``moves_position`` parts)."""
        return 0.0

    def initialize(self, estimator, measurement: float, inputs: SampleInputs) -> None:
        """Sample 0, after the EKF's states start at ``measurement``."""

    def before_predict(self, estimator, measurement: float, inputs: SampleInputs) -> None:
        """Samples after 0, before the EKF's prediction."""

    def filter_measurement(self, estimator, measurement: float, inputs: SampleInputs) -> float:
        """After the prediction: the measurement the rest of the sample uses."""
        return measurement

    @property
    def vetoes_adaptation(self) -> bool:
        """True while this sample must adapt nothing."""
        return False

    def before_update(self, estimator, measurement: float) -> None:
        """Just before the EKF's update with ``measurement``."""

    def after_update(self, estimator, *, thrust: float, position_input: float,
                     measurement: float) -> None:
        """Just after the EKF's update (and the b2 floor)."""

    def envelope_measurement(self, measurement: float) -> float:
        """What the safety net compares with the reference model."""
        return measurement

    def publish(self, estimator) -> None:
        """After the core's outputs of the sample: the part's."""


class PartHooks:
    """Per point of a sample, the parts whose class overrides its hook, in ``PARTS`` order.

    A hook a part does not override does nothing, so the supervisor calls each
    point's parts only: with no option on (the thesis's estimator) a sample makes
    no hook call at all, and with one on, only the calls that can do something.
    ``vetoing``: the parts with their own ``vetoes_adaptation``.
    """

    POINTS = ("begin", "initialize", "before_predict", "filter_measurement", "before_update",
              "after_update", "envelope_measurement", "publish")

    def __init__(self, parts):
        for point in self.POINTS + ("vetoes_adaptation",):
            default = getattr(Part, point)
            setattr(self, "vetoing" if point == "vetoes_adaptation" else point,
                    tuple(part for part in parts if getattr(type(part), point) is not default))
