"""The FMI face shared by the four controller FMUs: ports, timing, fallback, mixing.

Every controller FMU has the ports CONTROLLER_INPUTS / CONTROLLER_OUTPUTS of
``common/ports.py`` and these common parameters; a subclass adds its law's
parameters and builds its law (:meth:`ControllerSlave.build_law`,
:meth:`ControllerSlave.law_control`). Per sample N (a multiple of
``sample_time`` inside [t, t+h) of a doStep):

1. the robust law takes the plant's ``measurement`` (its first difference is
   kept current whichever law acts);
2. while ``safety_net_active`` the robust law acts (Section 5.1); otherwise the
   subclass's law acts, and if it reports a degenerate design (None) the
   robust law acts for this sample; either way ``robust_active`` says so;
   the law's output is the thrust it wants delivered;
3. that thrust becomes the command the identified thrust map needs
   (:func:`..common.thrust_map.thrust_command` with the estimator's
   ``forward_setpoint_error`` and ``reverse_setpoint_error``), so a thruster
   whose set point is off still delivers what the law asked for;
4. depth: ``control`` = T_v, ``thrust_port`` = ``thrust_starboard`` = 0 (the
   depth controller does not drive the horizontal thrusters);
   heading: the law's Delta T goes through :func:`.mixing.mix_heading` with
   the ``speed`` input (eq. 6.2.3; heading priority, or speed priority with
   ``mixing_priority``); ``control`` is the Delta T the thrusters get.

Outputs hold until the next sample instant (no direct feedthrough).
"""

import math

from pythonfmu.enums import Fmi2Status

from ..common.fmi import SlaveBase, DEFAULT_STEP_SIZE, sample_indices
from ..common.parameters import Choice, Parameter
from ..common.ports import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS
from ..common.thrust_map import SETPOINT_ERROR_LIMIT, thrust_command
from .hold_integral import HoldIntegral
from .law_common import validate_limit, validate_pole
from .mixing import PRIORITIES, mix_heading
from .robust import NOMINAL_MODELS, RobustLaw

__all__ = ["ControllerSlave", "CHANNELS", "CONTROLLER_PARAMETERS", "FEEDFORWARD"]

CHANNELS = ("depth", "heading")

# Fraction of a sample period within which a time counts as the sample instant
# (communication points are floats from the host).


CHANNEL = Choice("Channel", CHANNELS)
MIXING_PRIORITY = Choice("MixingPriority", PRIORITIES)

# The parameters every controller FMU has; each law's follow them (``parameters``).
CONTROLLER_PARAMETERS = (
    Parameter("channel", "depth", "Channel: depth or heading", choices=CHANNEL),
    Parameter("sample_time", DEFAULT_STEP_SIZE,
              "Sampling period T; the law acts at multiples of it", unit="s",
              bounds=(1e-3, 10.0), valid="> 0"),
    Parameter("thrust_limit", 5.0, "Limit on the control T_v or Delta T (Section 3.2.1)",
              unit="lbf"),
    Parameter("thruster_limit", 5.0,
              "Heading: per-thruster limit on T_p and T_s (Section 6.2.1)", unit="lbf"),
    Parameter("mixing_priority", "heading",
              "Heading: which yields at the thruster limit, the speed offset ('heading', the "
              "thesis's rule, Section 6.2.1) or Delta T ('speed'; mixing.py)",
              choices=MIXING_PRIORITY),
    Parameter("turn_reserve", 1.0, "Heading, speed priority: half Delta T always left beside "
              "the speed offset (0 < R <= thruster_limit)", unit="lbf"),
    Parameter("robust_pole_1", 0.85,
              "Robust fallback: first pole of its design on the nominal model"),
    Parameter("robust_pole_2", 0.9,
              "Robust fallback: second pole of its design on the nominal model"),
    Parameter("robust_bias", True, "The robust fallback cancels the estimator's c (false: "
              "the thesis's law, no bias term; robust.py)"),
    Parameter("min_b2_fraction", 0.1, "Adaptive design used only when b2 >= this fraction of "
              "the channel's nominal b2; else the robust law acts", valid="> 0"),
    Parameter("hold_integral_time", 10.0, "Integral action in holds: time constant tau_I of "
              "the position trim (hold_integral.py); 0: off, the thesis's laws", unit="s"),
    Parameter("hold_integral_band", 0.01, "Trim integrates only while |reference - desired| "
              "<= this (channel units: ft or deg)"),
    Parameter("hold_integral_limit", 0.2,
              "Bound on the trim's magnitude (channel units: ft or deg)"),
)
FEEDFORWARD = Parameter(
    "feedforward", True, "Follow the reference model (feedforward + tracking-error feedback, "
    "law_common.state_feedback); false: eq. 3.2.5's regulator as the thesis prints it")


class ControllerSlave(SlaveBase):
    """Base of PolePlacementController, LQGController, SlidingModeController, RobustController."""

    description = "Sea Squirt controller"
    parameters = CONTROLLER_PARAMETERS
    always_robust = False  # RobustController: the robust law at every sample

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        limits = (-SETPOINT_ERROR_LIMIT, SETPOINT_ERROR_LIMIT)
        self.add_ports(CONTROLLER_INPUTS, "input",
                       bounds={"forward_setpoint_error": limits,
                               "reverse_setpoint_error": limits,
                               "thrust_time_constant": (0.0, 100.0),  # [s]
                               "thrust_lagged": (-100.0, 100.0)})  # [lbf] 20 x the limit
        self.add_ports(CONTROLLER_OUTPUTS, "output")
        self.law = None
        self.robust = None
        self.hold_integral = None
        self.law_state = 0.0  # the state estimate the law sees: x_hat - trim
        self.law_free = False  # the previous sample's law acted unsaturated
        self.last_sample_index = -1
        self.degenerate = False

    def _thrust_map(self):
        """(e_f, e_r) from the inputs; through FMI an out-of-range value is refused at
        the set, so the fallback to no map only guards in-process callers."""
        forward, reverse = self.forward_setpoint_error, self.reverse_setpoint_error
        # spelled out, not all() over a generator: this runs every sample (0.5 us less);
        # a NaN or an infinity fails the comparison, so no isfinite is needed
        if not (abs(forward) <= SETPOINT_ERROR_LIMIT and abs(reverse) <= SETPOINT_ERROR_LIMIT):
            return 0.0, 0.0
        return forward, reverse

    # -- for the state-feedback laws (pole placement, LQG) -------------------------
    def feedforward_inputs(self) -> dict:
        """The keyword inputs of a state-feedback law's ``control`` for model following."""
        return dict(a2=self.a2, desired=self.desired, desired_rate=self.desired_rate,
                    desired_rate_next=self.desired_rate_next)

    # -- subclass hooks --------------------------------------------------------
    def build_law(self, sample_time, limit, min_b2, wrap):
        """Return the law object, validating its parameters (ValueError)."""
        return None

    def law_control(self):
        """u(N) from the law and the current inputs, or None when degenerate."""
        return None

    def robust_control(self, bias):
        """u(N) of the robust law: fixed gains on the measurement and its first difference."""
        return self.robust.control(self.measurement, self.desired, self.desired_rate, bias)

    # -- FMI -------------------------------------------------------------------
    def initialize(self):
        validate_limit("thrust_limit", self.thrust_limit)
        validate_limit("thruster_limit", self.thruster_limit)
        if not (math.isfinite(self.turn_reserve)
                and 0.0 < self.turn_reserve <= self.thruster_limit):
            raise ValueError(f"turn_reserve = {self.turn_reserve!r} must be in "
                             f"(0, thruster_limit = {self.thruster_limit!r}] lbf")
        poles = (validate_pole("robust_pole_1", self.robust_pole_1),
                 validate_pole("robust_pole_2", self.robust_pole_2))
        wrap = self.channel == "heading"
        self.robust = RobustLaw.for_channel(self.channel, poles, self.sample_time,
                                            self.thrust_limit)
        min_b2 = self.min_b2_fraction * NOMINAL_MODELS[self.channel].b2
        self.law = self.build_law(self.sample_time, self.thrust_limit, min_b2, wrap)
        self.hold_integral = HoldIntegral(self.hold_integral_time, self.sample_time,
                                          self.hold_integral_band, self.hold_integral_limit, wrap)
        self.law_state = self.state_estimate
        self.law_free = False
        self.last_sample_index = -1
        self.degenerate = False

    def step(self, current_time, step_size):
        period = self.sample_time
        indices = sample_indices(current_time, step_size, period)
        if not indices:
            return  # no sample instant in [t, t+h): hold the outputs
        index = indices[0]
        if index <= self.last_sample_index:
            return
        # Samples since the last action: 1 normally; more when the host steps by h > T,
        # so the robust law's first difference stays a rate.
        elapsed = index - self.last_sample_index if self.last_sample_index >= 0 else 1
        self.last_sample_index = index
        self.act(index * period, elapsed)

    def act(self, sample_instant, elapsed_samples=1):
        """One sample of the controller (see the module docstring)."""
        self.robust.observe(self.measurement, elapsed_samples)
        use_robust = self.always_robust or bool(self.safety_net_active)
        command = None
        trim = self.hold_integral.update(self.reference, self.desired, self.state_estimate,
                                         self.law_free and not use_robust)
        self.law_state = self.state_estimate - trim
        if not use_robust:
            command = self.law_control()
            degenerate = command is None
            if degenerate != self.degenerate:
                # Logged on the transitions only, so a long degenerate spell is one message.
                self.degenerate = degenerate
                if degenerate:
                    self.log(f"{self.instance_name}: t = {sample_instant:.3f} s: design "
                             f"degenerate (b1 = {self.b1!r}, a1 = {self.a1!r}, "
                             f"b2 = {self.b2!r}, c = {self.c!r}); the robust law acts",
                             Fmi2Status.warning)
                else:
                    self.log(f"{self.instance_name}: t = {sample_instant:.3f} s: design "
                             f"usable again; the adaptive law acts")
            use_robust = degenerate
        if use_robust:
            bias = self.c if self.robust_bias and abs(self.c) <= self.thrust_limit else 0.0
            command = self.robust_control(bias)
        self.robust_active = use_robust
        self.law_free = not use_robust and abs(command) < self.thrust_limit
        command = thrust_command(command, *self._thrust_map())
        if self.channel == "heading":
            self.control, self.thrust_port, self.thrust_starboard = mix_heading(
                command, self.speed, self.thruster_limit, priority=self.mixing_priority,
                turn_reserve=self.turn_reserve)
        else:
            self.control = command
            self.thrust_port = 0.0
            self.thrust_starboard = 0.0
