"""The pitch term of the depth model (readme "Pitch in the depth model").

At speed u the depth rate is w cos(theta) - u sin(theta): a change of pitch
(a turn, the moment of a thrust step) moves the depth at once, ahead of the
heave dynamics eq. 2.2.2 models, and the thesis's model lumps it into w. With
``pitch_speed`` = u the pitch sensor supplies it (:meth:`PitchTerm.advance`).
"""

from dataclasses import dataclass
import math

from ...common.running_mean import RunningMean
from ..declarations import TIME_BOUNDS, parameter, switch
from .base import Part, sub_config

__all__ = ["PitchConfig", "PitchTerm"]


@dataclass(frozen=True)
class PitchConfig:
    """The pitch term's parameters; on while ``pitch_speed`` > 0."""

    enabled: bool = switch()
    pitch_speed: float = parameter(0.0, "Depth EKF: forward speed u of the pitch term -u (sin "
                                   "theta - trim) the depth moves by (0 = off, the thesis's "
                                   "model; needs the pitch input)", "ft/s", valid=">= 0",
                                   bounds=(0.0, 20.0))
    pitch_rate_feedback: float = parameter(0.0, "Depth EKF with the pitch term: the share of "
                                           "its rate -u (sin theta - trim) added to "
                                           "rate_estimate, the rate the laws feed back (0: "
                                           "the heave part w alone)", valid="[0, 1]",
                                           bounds=(0.0, 1.0))
    pitch_feedback_speed: float = parameter(0.0, "Depth EKF: pitch_rate_feedback acts only "
                                            "while the pitch term's u (pitch_speed, or the "
                                            "told speed) is at least this (0: at any speed)",
                                            "ft/s", valid=">= 0", bounds=(0.0, 20.0))
    pitch_trim_time: float = parameter(60.0, "Depth EKF: time constant of the low-pass of sin "
                                       "theta the pitch term is measured from", "s",
                                       valid="> 0", bounds=TIME_BOUNDS)

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.pitch_speed > 0.0)

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when the pitch term cannot apply to ``config``."""
        if config.pitch_speed > 0.0 and (config.channel != "depth" or config.method != "ekf"):
            raise ValueError(f"parameter pitch_speed = {config.pitch_speed!r} needs channel "
                             f"'depth' and method 'ekf' (got {config.channel!r}, "
                             f"{config.method!r})")
        if config.pitch_rate_feedback > 0.0 and config.pitch_speed <= 0.0:
            raise ValueError(f"parameter pitch_rate_feedback = {config.pitch_rate_feedback!r} "
                             "needs the pitch term (pitch_speed > 0)")


class PitchTerm(Part):
    r"""The depth the pitch moves the vehicle by, added to the EKF's prediction.

    .. math::

        \delta(N) = -u \left(\sin\theta(N) - s(N)\right), \qquad
        s(N) = s(N-1) + \max\left(\frac{1}{N + 1}, \frac{T}{\tau}\right)
               \left(\sin\theta(N) - s(N-1)\right)

    (the mean of the readings so far until tau has passed, then a low-pass
    of time constant tau = ``pitch_trim_time``) and d gains
    :math:`T (\delta(N-1) + \delta(N)) / 2` in the prediction (trapezoid over
    the interval; both pitch readings are known at sample N). The trim s
    keeps the steady attitude in c and a1 as in the thesis's model, so FBI
    and the parameters keep their meaning; only departures from it are
    measured. The filter's w is then the heave part: the rate output stays
    w, because feeding delta to the laws closes a thrust -> pitch -> thrust
    loop that rings the lightly damped pitch mode (measured: readme), unless
    ``pitch_rate_feedback`` asks for a share of it. u is ``pitch_speed``, or
    the speed schedule's told speed when that is on.
    """

    name = "pitch"
    config_class = PitchConfig
    moves_position = True

    def __init__(self, settings, config):
        super().__init__(settings, config)
        self.T = config.sample_time
        self.speed = settings.pitch_speed  # [ft/s] the pitch term's u
        self.rate = self.previous_rate = 0.0  # [ft/s] -u (sin theta - trim) at N and N-1
        self._trim = RunningMean(self.T, settings.pitch_trim_time)

    def advance(self, inputs, n: int) -> float:
        """The depth [ft] the pitch moved the vehicle by over the last interval."""
        if inputs.told_speed is not None:
            self.speed = inputs.told_speed
        speed = self.speed
        if speed <= 0.0:
            return 0.0
        sine = math.sin(math.radians(inputs.pitch))
        # the mean so far until tau has passed, then the low-pass: a vehicle starting
        # level and settling to its trim is not read as a sustained pitch swing
        trim = self._trim.update(sine)
        self.previous_rate = self.rate
        self.rate = -speed * (sine - trim)
        return 0.5 * self.T * (self.previous_rate + self.rate)

    def publish(self, estimator) -> None:
        share = self.settings.pitch_rate_feedback  # the pitch term's rate the laws see too
        if share and self.speed >= self.settings.pitch_feedback_speed:
            estimator.rate_estimate += share * self.rate
