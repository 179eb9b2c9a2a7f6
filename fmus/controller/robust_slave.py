"""RobustController FMU: a fixed-gain law alone, always active.

By default the thesis's safety-net law, on the measured output and its first
difference (``feedback = measurement``). With ``feedback = estimate`` the same
fixed gains act on the estimator's state, rate and c (and the thrust map, as
every controller): a fixed PD on the adaptive loop's own estimates, the
reference an adaptive law must beat on the same estimator.
"""

import math

from ..common.parameters import Choice, Parameter
from .controller_slave import CONTROLLER_PARAMETERS, ControllerSlave
from .robust import RobustLaw

__all__ = ["RobustController", "FEEDBACK"]

FEEDBACK = Choice("RobustFeedback", ("measurement", "estimate"),
                  ("the measured output and its first difference (Sections 5.1, 6.2.2)",
                   "the estimator's state_estimate, rate_estimate and c"))
DESIGNED = -1.0  # a gain left at -1 comes from robust_pole_1/2 on the nominal model


class RobustController(ControllerSlave):
    """A fixed-gain law of :mod:`.robust` at every sample (robust_active true).

    With ``feedback = measurement`` it ignores the parameter and state
    estimates; it uses ``measurement``, ``desired``, ``desired_rate`` (and
    ``speed`` on heading).
    """

    description = ("Sea Squirt fixed-gain controller: the thesis's robust law on the measured "
                   "output and its first difference (Clauberg 1991, Sections 5.1, 6.2.2), or "
                   "the same gains on the estimator's state (feedback); pure Python, needs no "
                   "numpy or scipy")
    always_robust = True
    parameters = CONTROLLER_PARAMETERS + (
        Parameter("feedback", "measurement", "What the fixed gains act on: measurement (the "
                  "thesis's robust law) or estimate (the estimator's state, rate and c)",
                  choices=FEEDBACK),
        Parameter("position_gain", DESIGNED, "Fixed position gain kp [lbf/ft or lbf/deg]; -1: "
                  "from robust_pole_1/2 on the channel's nominal model", bounds=(-1.0, 1e4)),
        Parameter("rate_gain", DESIGNED, "Fixed rate gain kd [lbf s/ft or lbf s/deg]; -1: "
                  "from robust_pole_1/2 on the channel's nominal model", bounds=(-1.0, 1e4)),
    )

    def initialize(self):
        super().initialize()
        given = (self.position_gain != DESIGNED, self.rate_gain != DESIGNED)
        if any(given):
            if not all(given):
                raise ValueError(f"parameters position_gain = {self.position_gain!r} and "
                                 f"rate_gain = {self.rate_gain!r}: give both gains or neither "
                                 f"(-1: both from the poles)")
            if not (math.isfinite(self.position_gain) and self.position_gain > 0.0):
                raise ValueError(f"parameter position_gain = {self.position_gain!r} must be "
                                 f"> 0 (or -1)")
            if not (math.isfinite(self.rate_gain) and self.rate_gain >= 0.0):
                raise ValueError(f"parameter rate_gain = {self.rate_gain!r} must be >= 0 "
                                 f"(or -1)")
            self.robust = RobustLaw(self.position_gain, self.rate_gain, self.sample_time,
                                    self.thrust_limit, wrap=self.channel == "heading")

    def robust_control(self, bias):
        if self.feedback == "estimate":
            return self.robust.control_state(self.state_estimate, self.rate_estimate,
                                             self.desired, self.desired_rate, bias)
        return super().robust_control(bias)
