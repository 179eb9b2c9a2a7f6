"""LQGController FMU: the adaptive LQG law of Section 3.2.2 with Appendix 4's Riccati solution."""

from ..common.parameters import Parameter
from .controller_slave import CONTROLLER_PARAMETERS, FEEDFORWARD, ControllerSlave
from .lqg import LQGLaw

__all__ = ["LQGController"]


class LQGController(ControllerSlave):
    """Adaptive LQG (Section 3.2.2), with the shared robust fallback."""

    description = ("Sea Squirt adaptive LQG controller (Clauberg 1991, Section 3.2.2, "
                   "Appendix 4); pure Python, needs no numpy or scipy")

    parameters = CONTROLLER_PARAMETERS + (
        Parameter("q1", 4.0, "State weight on the position error (eq. 3.2.7)"),
        Parameter("q2", 1.0, "State weight on the rate (eq. 3.2.7)"),
        Parameter("r", 0.15, "Control weight R (eq. 3.2.7), > 0"),
        FEEDFORWARD,
    )

    def build_law(self, sample_time, limit, min_b2, wrap):
        return LQGLaw(self.q1, self.q2, self.r, sample_time, limit, min_b2, wrap,
                      feedforward=bool(self.feedforward))

    def law_control(self):
        return self.law.control(self.law_state, self.rate_estimate, self.b1, self.a1,
                                self.b2, self.c, self.reference, **self.feedforward_inputs())
