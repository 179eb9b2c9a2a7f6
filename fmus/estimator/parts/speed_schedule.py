"""Speed as a scheduled variable (readme "Speed as a scheduled variable").

The told speed is u = sqrt(F / k) of the mission's forward thrust offset F per
thruster (eq. 6.2.3, k = ``cruise_drag``); a pitch term that is on takes it at
every sample. When u leaves the speed the model was learned at by more than
``speed_change``, 'pitch' does nothing more; 'recall' files the current (b1,
a1, a2, b2, c) under the old speed and, if the new speed has estimates filed,
starts from them; 'relearn' and 'recall' then reset the covariance to P0 and
force adaptation for ``hold_time``, so the filter re-learns the vehicle the
new speed made instead of holding the old model frozen (Table 5.1 adapts
only after command changes).
"""

from dataclasses import dataclass
import math

from ...common.parameters import Choice
from ..declarations import parameter, switch
from .base import Part, sub_config

__all__ = ["SPEED_SCHEDULES", "SpeedScheduleConfig", "SpeedSchedule"]

SPEED_SCHEDULES = ("off", "pitch", "relearn", "recall")


@dataclass(frozen=True)
class SpeedScheduleConfig:
    """The speed schedule's parameters; on unless ``speed_schedule`` is 'off'."""

    enabled: bool = switch()
    speed_schedule: str = parameter("off", "What the estimator does when the commanded speed "
                                    "(speed_command input) moves by more than speed_change: "
                                    "'off' nothing (the thesis's loop); 'pitch' only the "
                                    "pitch term takes the told speed; 'relearn' reset the "
                                    "parameters' covariance and adapt for hold_time; 'recall' "
                                    "the same, starting from the estimates last learned at "
                                    "that speed (both with the pitch term told)",
                                    choices=Choice("SpeedSchedule", SPEED_SCHEDULES))
    # [lbf/(ft/s)^2]: no FMI unit for it in UNIT_DEFINITIONS, so in the text
    cruise_drag: float = parameter(0.42, "Forward thrust per thruster over u^2 at a steady "
                                   "cruise [lbf/(ft/s)^2] (eq. 6.2.3: 1.68 lbf at 2 ft/s): the "
                                   "told speed is sqrt(speed_command / cruise_drag)", "",
                                   valid="> 0", bounds=(0.0, 100.0))
    speed_change: float = parameter(0.25, "A told speed this far from the one the model was "
                                    "learned at starts the speed schedule", "ft/s",
                                    valid="> 0", bounds=(0.0, 100.0))

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.speed_schedule != "off")

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when the schedule cannot apply to ``config``."""
        if config.speed_schedule != "off" and config.method != "ekf":
            raise ValueError(f"parameter speed_schedule = {config.speed_schedule!r} needs "
                             f"method 'ekf' (got {config.method!r})")


class SpeedSchedule(Part):
    """Re-learn (or recall) when the told speed moves; tells the pitch term the speed."""

    name = "speed_schedule"
    config_class = SpeedScheduleConfig

    def __init__(self, settings, config):
        super().__init__(settings, config)
        self.T = config.sample_time
        self.told_speed = math.nan  # [ft/s] the speed the model was last learned at
        self.learned_at = {}  # speed bin -> (b1, a1, a2, b2, c) ('recall')

    def begin(self, estimator, inputs, n: int) -> None:
        settings = self.settings
        speed_command = inputs.speed_command
        speed = math.sqrt(max(speed_command, 0.0) / settings.cruise_drag)
        inputs.told_speed = speed
        previous = self.told_speed
        if math.isfinite(previous) and abs(speed - previous) <= settings.speed_change:
            return
        self.told_speed = speed
        if not math.isfinite(previous):
            if speed == 0.0:
                estimator.messages.append(("warning", f"speed_schedule = "
                                           f"{settings.speed_schedule!r} but speed_command = "
                                           f"{speed_command!r} lbf: is mission.speed_command "
                                           "connected?"))
            return
        if settings.speed_schedule == "pitch":
            return
        ekf = estimator.identifier
        if settings.speed_schedule == "recall":
            step = settings.speed_change
            self.learned_at[round(previous / step)] = estimator.parameters
            stored = self.learned_at.get(round(speed / step))
            if stored is not None:
                ekf.set_parameters(stored, n)
                estimator.publish_parameters()
        ekf.reset_covariance(n, f"told speed {previous:.3g} -> {speed:.3g} ft/s")
        estimator.gate.force_adaptation(n)
        estimator.messages.append(("info", f"t = {n * self.T:.1f} s: told speed "
                                           f"{previous:.3g} -> {speed:.3g} ft/s: re-learning "
                                           f"({settings.speed_schedule})"))
