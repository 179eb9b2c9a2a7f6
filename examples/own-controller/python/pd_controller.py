"""A PD depth controller for the Sea Squirt, written as a user would write one with pythonfmu.

Build it with the stock pythonfmu builder::

    pythonfmu build -f pd_controller.py

It declares only the inputs its law reads (no ``channel`` parameter) and the
one output the plant needs, ``control`` (T_v [lbf], positive down). The law,
acting at every doStep (the host's step is the sample period T = 0.2 s)::

    thrust  = 8 lbf/ft (desired - state_estimate)
              + 12 lbf s/ft (desired_rate - rate_estimate) - c
    thrust  = clip(thrust, -5 lbf, +5 lbf)
    control = the command that makes the thruster deliver ``thrust``
              (the inverse of the identified thrust map, with the estimator's
              forward_setpoint_error and reverse_setpoint_error)

Depth is positive down, so a vehicle shallower than desired gets positive
(downward) thrust. ``c`` is the estimator's thrust bias (the buoyancy the
thruster must hold against); while ``safety_net_active`` the estimator's
parameters are the ones the net distrusts, and the law leaves c out.

A non-finite input is refused: the setter logs an error naming the variable
and the value, keeps the last finite one, and the next doStep returns
fmi2Discard (stock pythonfmu turns an exception in a setter into fmi2Fatal and
has no way to return fmi2Error from it; the built-in FMUs refuse the same way).
"""

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

POSITION_GAIN = 8.0  # [lbf/ft]
RATE_GAIN = 12.0  # [lbf s/ft]
THRUST_LIMIT = 5.0  # [lbf] the vertical thruster's saturation

READ_REALS = ("state_estimate", "rate_estimate", "desired", "desired_rate", "c",
              "forward_setpoint_error", "reverse_setpoint_error")


def thrust_command(thrust, forward_error, reverse_error):
    """The command [lbf] a thruster with these set-point errors turns into ``thrust`` [lbf]."""
    if thrust > 0.0:
        return max(thrust + forward_error, 0.0)
    if thrust < 0.0:
        return min(thrust - reverse_error, 0.0)
    return 0.0


class PDController(Fmi2Slave):
    author = "a Sea Squirt user"
    description = "PD depth controller: 8 lbf/ft, 12 lbf s/ft, bias cancelled, thrust map inverted"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.refused_input = False
        for name in READ_REALS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        setter=self._finite_setter(name)))
        self.safety_net_active = False
        self.register_variable(Boolean("safety_net_active", causality=Fmi2Causality.input,
                                       variability=Fmi2Variability.discrete))
        # discrete: the law samples, so the host records control after each doStep, as it
        # does the built-in controllers'. initial=exact with the start 0 lbf: pythonfmu 0.7
        # writes no InitialUnknowns, which a calculated output (the default) would need.
        self.control = 0.0
        self.register_variable(Real("control", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete,
                                    initial=Fmi2Initial.exact))

    def _finite_setter(self, name):
        def set_value(value):
            if math.isfinite(value):
                setattr(self, name, value)
            else:
                self.log(f"input {name} = {value} is not finite; refused",
                         status=Fmi2Status.error)
                self.refused_input = True
        return set_value

    def do_step(self, current_time, step_size):
        if self.refused_input:
            self.refused_input = False
            return False  # fmi2Discard: this step's inputs were not all usable
        bias = 0.0 if self.safety_net_active else self.c
        thrust = (POSITION_GAIN * (self.desired - self.state_estimate)
                  + RATE_GAIN * (self.desired_rate - self.rate_estimate) - bias)
        thrust = min(max(thrust, -THRUST_LIMIT), THRUST_LIMIT)
        self.control = thrust_command(thrust, self.forward_setpoint_error,
                                      self.reverse_setpoint_error)
        return True
