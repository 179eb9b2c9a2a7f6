"""SlidingModeController FMU: the adaptive sliding-mode law of eq. 3.2.24."""

from .controller_slave import ControllerSlave
from .sliding_mode import SlidingModeLaw

__all__ = ["SlidingModeController"]


class SlidingModeController(ControllerSlave):
    """Adaptive discrete sliding mode (Section 3.2.3), with the shared robust fallback."""

    description = ("Sea Squirt adaptive sliding-mode controller (Clauberg 1991, eq. 3.2.24); "
                   "pure Python, needs no numpy or scipy")

    def add_law_parameters(self):
        self.add_parameter("lambda_slope", 1.0, "1/s",
                           "Sliding-surface slope lambda; surface pole 1 - lambda T")
        self.add_parameter("mu", 0.9, "", "Contraction of s per sample, 0 < mu < 1 (eq. 3.2.15)")
        self.add_parameter("eta", 0.1, "", "Reaching gain eta [ft/s or deg/s] (eq. 3.2.17)")
        self.add_parameter("phi", 0.5, "", "Boundary-layer thickness Phi [ft/s or deg/s]")
        self.add_parameter("include_b1", False, description=(
            "False: neglect b1 as eq. 3.2.24 does; True: divide by b2 + lambda b1 "
            "(exact s dynamics)"), type_="Boolean")

    def build_law(self, sample_time, limit, min_b2, wrap):
        return SlidingModeLaw(self.lambda_slope, self.mu, self.eta, self.phi,
                              self.include_b1, sample_time, limit, min_b2, wrap)

    def law_control(self):
        return self.law.control(self.law_state, self.rate_estimate, self.b1, self.a1,
                                 self.a2, self.b2, self.c, self.desired, self.desired_rate,
                                 self.desired_next, self.desired_rate_next)
