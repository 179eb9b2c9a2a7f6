"""PolePlacementController FMU: the adaptive pole-placement law of eq. 3.2.5 / 6.2.2."""

from ..common.parameters import Parameter
from .controller_slave import CONTROLLER_PARAMETERS, FEEDFORWARD, ControllerSlave
from .pole_placement import PolePlacementLaw

__all__ = ["PolePlacementController"]


class PolePlacementController(ControllerSlave):
    """Adaptive pole placement (Section 3.2.1), with the shared robust fallback."""

    description = ("Sea Squirt adaptive pole-placement controller (Clauberg 1991, eq. 3.2.5); "
                   "pure Python, needs no numpy or scipy")

    parameters = CONTROLLER_PARAMETERS + (
        Parameter("pole_1", 0.7, "First closed-loop pole (|pole| < 1)"),
        Parameter("pole_2", 0.8, "Second closed-loop pole (|pole| < 1)"),
        FEEDFORWARD,
    )

    def build_law(self, sample_time, limit, min_b2, wrap):
        return PolePlacementLaw((self.pole_1, self.pole_2), sample_time, limit, min_b2, wrap,
                                feedforward=bool(self.feedforward))

    def law_control(self):
        # feedforward_inputs() spelled out: no dict to build and unpack every sample
        return self.law.control(self.law_state, self.rate_estimate, self.b1, self.a1,
                                self.b2, self.c, self.reference, a2=self.a2,
                                desired=self.desired, desired_rate=self.desired_rate,
                                desired_rate_next=self.desired_rate_next,
                                thrust_time_constant=self.thrust_time_constant,
                                thrust_lagged=self.thrust_lagged)
