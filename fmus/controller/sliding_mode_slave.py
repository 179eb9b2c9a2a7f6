"""SlidingModeController FMU: the adaptive sliding-mode law of eq. 3.2.24."""

from ..common.parameters import Parameter
from .controller_slave import CONTROLLER_PARAMETERS, ControllerSlave
from .sliding_mode import SlidingModeLaw

__all__ = ["SlidingModeController"]


class SlidingModeController(ControllerSlave):
    """Adaptive discrete sliding mode (Section 3.2.3), with the shared robust fallback."""

    description = ("Sea Squirt adaptive sliding-mode controller (Clauberg 1991, eq. 3.2.24); "
                   "pure Python, needs no numpy or scipy")

    parameters = CONTROLLER_PARAMETERS + (
        Parameter("lambda_slope", 1.0,
                  "Sliding-surface slope lambda; surface pole 1 - lambda T", unit="1/s"),
        Parameter("mu", 0.9, "Contraction of s per sample, 0 < mu < 1 (eq. 3.2.15)"),
        Parameter("eta", 0.1, "Reaching gain eta [ft/s or deg/s] (eq. 3.2.17)"),
        Parameter("phi", 0.5, "Boundary-layer thickness Phi [ft/s or deg/s]"),
        Parameter("include_b1", False, "False: neglect b1 as eq. 3.2.24 does; True: divide by "
                  "b2 + lambda b1 (exact s dynamics)"),
    )

    def build_law(self, sample_time, limit, min_b2, wrap):
        return SlidingModeLaw(self.lambda_slope, self.mu, self.eta, self.phi,
                              self.include_b1, sample_time, limit, min_b2, wrap)

    def law_control(self):
        return self.law.control(self.law_state, self.rate_estimate, self.b1, self.a1,
                                 self.a2, self.b2, self.c, self.desired, self.desired_rate,
                                 self.desired_next, self.desired_rate_next)
