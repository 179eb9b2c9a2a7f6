"""RobustController FMU: the fixed-gain safety-net law alone, always active."""

from .controller_slave import ControllerSlave

__all__ = ["RobustController"]


class RobustController(ControllerSlave):
    """The fixed-gain robust law of :mod:`.robust` at every sample (robust_active true).

    It ignores the parameter and state estimates; it uses ``measurement``,
    ``desired``, ``desired_rate`` (and ``speed`` on heading).
    """

    description = ("Sea Squirt fixed-gain robust controller on the measured output and its "
                   "first difference (Clauberg 1991, Sections 5.1, 6.2.2); pure Python, "
                   "needs no numpy or scipy")
    always_robust = True
