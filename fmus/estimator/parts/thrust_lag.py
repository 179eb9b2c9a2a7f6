"""The thruster lag in the EKF's model (readme "Thruster lag"; ekf_model.py, "Thruster lag").

With ``thrust_time_constant_initial`` = tau > 0 the EKF's state gains the
lagged thrust and the laws get tau and that thrust (outputs
``thrust_time_constant``, ``thrust_lagged``); ``identify_thrust_lag`` fits tau
on line by the output error after thrust changes (:mod:`..lag_identification`).
"""

from dataclasses import dataclass

from ...common.thrust_lag import LAG_TIME_CONSTANT_RANGE
from ..declarations import parameter, switch
from ..lag_identification import ThrustLagIdentifier
from .base import Part, sub_config

__all__ = ["ThrustLagConfig", "ThrustLag"]

_WRAP = {"depth": 0.0, "heading": 360.0}  # [ft | deg] the lag fit's wrap period


@dataclass(frozen=True)
class ThrustLagConfig:
    """The lag model's parameters; on while ``thrust_time_constant_initial`` > 0."""

    enabled: bool = switch()
    thrust_time_constant_initial: float = parameter(0.0, "EKF: the thrusters' first-order time "
                                            "constant tau the model starts from; > 0 adds the "
                                            "lagged thrust to the state and feeds the laws "
                                            "tau and that thrust (0 = off: no lag, the "
                                            "thesis's model)", "s", valid=">= 0",
                                            bounds=(0.0, 100.0))
    identify_thrust_lag: bool = parameter(False, "EKF: fit tau on line from "
                                          "thrust_time_constant_initial, by the output error "
                                          "after thrust changes (lag_identification.py); false "
                                          "= tau known")

    @classmethod
    def from_config(cls, config):
        return sub_config(cls, config, enabled=config.thrust_time_constant_initial > 0.0)

    @staticmethod
    def check(config) -> None:
        """ValueError naming the parameter when the lag model cannot apply to ``config``."""
        tau = config.thrust_time_constant_initial
        if tau > 0.0:
            low, high = LAG_TIME_CONSTANT_RANGE
            if config.method != "ekf":
                raise ValueError(f"parameter thrust_time_constant_initial = {tau!r} needs "
                                 f"method 'ekf' (got {config.method!r})")
            if not low <= tau <= high:
                raise ValueError(f"parameter thrust_time_constant_initial = {tau!r} is not 0 "
                                 f"or in [{low:g}, {high:g}] s")
        elif config.identify_thrust_lag:
            raise ValueError("parameter identify_thrust_lag = True needs "
                             "thrust_time_constant_initial > 0 as the lag it starts from")


class ThrustLag(Part):
    """The lagged thrust in the EKF; tau fitted on line when ``identify_thrust_lag``."""

    name = "thrust_lag"
    config_class = ThrustLagConfig

    def __init__(self, settings, config):
        super().__init__(settings, config)
        self.identifier = None  # the on-line fit of tau (identify_thrust_lag)
        if settings.identify_thrust_lag:
            self.identifier = ThrustLagIdentifier(settings.thrust_time_constant_initial,
                                                  config.sample_time,
                                                  wrap_period=_WRAP[config.channel])

    def filter_options(self) -> dict:
        return {"thrust_lag": self.settings.thrust_time_constant_initial}

    def attach(self, estimator) -> None:
        estimator.thrust_time_constant = self.settings.thrust_time_constant_initial

    def after_update(self, estimator, *, thrust, position_input, measurement) -> None:
        """Feed the lag fit this sample; hand the EKF a new tau when the fit moves."""
        if self.identifier is None:
            return
        ekf = estimator.identifier
        if self.identifier.push(thrust, position_input, measurement, ekf.theta,
                                (ekf.position, ekf.rate)):
            ekf.set_thrust_lag(self.identifier.time_constant)

    def publish(self, estimator) -> None:
        estimator.thrust_time_constant = estimator.identifier.thrust_time_constant
        estimator.thrust_lagged = estimator.identifier.thrust_state
