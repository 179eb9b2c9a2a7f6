"""The estimator's parameters: one declaration each, and the per-channel defaults.

Each field of :class:`EstimatorConfig` is declared once, by
:func:`.declarations.parameter`, with its default, unit, description, valid
range, FMU bounds and (for Reals left at -1) the entry of CHANNEL_DEFAULTS it
takes: the core's here (:class:`CoreParameters`), each option's in its part's
module (``parts/*.py``), composed in the order of ``parts.PARTS``. Everything
else is derived from those declarations: the slave's FMU variables (``slave.py``), the range
checks of :meth:`EstimatorConfig.validate` and the parameter table of
``readme.md`` (rendered by tests/design_tables.py; regenerate it with
``python -m tests.design_tables``, tests/unit/test_estimator_config.py fails when
it is stale).
"""

from dataclasses import dataclass, field, fields, make_dataclass, replace
import math

from ..common.instruments import DEPTH_GAUGE_RANGE
from ..common.parameters import Choice, Column, Table, range_problem
from ..common.profiles import THESIS_DEPTH_ESTIMATOR
from .declarations import (SCALE_BOUNDS, SENTINEL, TIME_BOUNDS, declaration, declared_fields,
                           fmi_type, fmu_description, parameter)
from .ekf_model import FORWARD_ERROR_BOUNDS, POOR_START, THESIS_R_DEPTH
from .parts import PARTS
from .parts.speed_schedule import SPEED_SCHEDULES

__all__ = ["EstimatorConfig", "CHANNEL_DEFAULTS", "SENTINEL", "RESIDUAL_SOURCES",
           "THESIS_DEPTH_ESTIMATOR", "LEARNING_Q_DEPTH", "METHODS", "parameter",
           "fmu_description", "fmi_type", "channel_default", "declaration",
           "ESTIMATOR_TABLES", "SPEED_SCHEDULES", "THESIS_CORRUPTION", "CoreParameters"]

# Section 6.2.2's corrupted estimates (b1, a1, a2, b2, c) [ft/lbf, -, s/ft, ft/s/lbf, lbf]
THESIS_CORRUPTION = (0.0, 0.5, 0.0, 0.01, -1.0)
# Table 5.1's residual (readme "Residual"): y - desired, but y - parallel model
# while exciting (default); y - desired always; y - parallel model always; the
# EKF innovation.
RESIDUAL_SOURCES = ("tracking_output_error", "tracking", "output_error", "innovation")
METHODS = ("ekf", "rls", "nlms", "oem")

# Heading defaults are the depth ones carried over by a change of units: with
# 1 ft of depth ~ 18 deg of heading (the ratio of the safety-net limits, 1 ft
# and 18 deg, Sections 5.1 and 6.2.2), Q and R entries in position^2 scale by
# 18^2, b1 and b2 (position per lbf) by 18^2 in Q, a2 (1/position) by 18^-2.
_K = 18.0  # [deg/ft] depth-to-heading scale
# Depth Q: the thesis's b1..b2 entries divided by 3 and its c entry by 10.
# With the thesis's values b2 re-learned almost from scratch in every 20 s
# window after a step (P_b2 grows by 0.1 per sample on an estimate of ~0.05)
# and dipped to a third of its value during each transient; c, ten times
# looser than needed for a constant buoyancy, took the share of the
# dead-band deficit that belongs to e_f. Measured on 3 nominal missions and
# 12 Monte Carlo vehicles (late depth steps meeting 5 s / 5 %): thesis Q
# 9/12 and 26/48, b1..b2 / 3: 10/12 and 33/48, / 10: 10/12 and 32/48,
# / 100: 4/12 and 8/48 (learning from the poor start too slow); the thesis
# loop is one parameter set away (THESIS_Q_DEPTH).
LEARNING_Q_DEPTH = (0.003, 0.3, 0.15, 0.03, 0.1, 1.0, 1.0)
CHANNEL_DEFAULTS = {
    "depth": dict(
        q=LEARNING_Q_DEPTH, r=THESIS_R_DEPTH,
        residual_limit=0.05,  # [ft] Section 5.3
        excitation_amplitude=1.0,  # [ft] Section 5.3
        safety_net_limit=1.0,  # [ft] Section 5.1, Fig. 5.1
        fbi_stillness_limit=0.5,  # [ft + ft/s] Section 4.1
        # While frozen no filter follows an FBI correction, so the window
        # must be stiller: at 0.5 the reduced model's +-0.15 ft limit cycle
        # under the corrupted gains let FBI toggle c by +-0.25 lbf every 16 s,
        # and on the six-dof plant windows of 0.2-0.4 ft range gave thrust
        # averages 0.5-0.8 lbf off (fbi.py).
        fbi_frozen_stillness_limit=0.15,  # [ft + ft/s]
        gauge_range=DEPTH_GAUGE_RANGE,  # [ft] the pressure gauge's 0-60 ft (Table 2.1)
        # The vertical thruster's forward set-point error is identified. A
        # loose random walk: e_f must take the forward regime's mismatch
        # before c and b2 do (with 1.0 and the thesis's c entry the split
        # settled at c -0.55, e_f 1.43 on the nominal mission; truth -0.18,
        # 1.8); 10 with c's 0.1 gave c -0.18 to -0.23, e_f 1.75-1.85.
        q_forward_error=10.0,  # [lbf^2]
        # R follows the gauge's noise above 0.01 ft, in the holds (parts/gauge_noise.py).
        # Pole placement's late depth steps in spec on the learning vehicles: 78.6 % ->
        # 83.6 % on the first 200, 76.3 % -> 81.5 % on the other 800 (readme "R from the
        # gauge's noise"). Scaled through the steps too, the same share, but the slower
        # estimate lost 1 ft steps by 0.2 s on the nominal missions (57 of 60 against 59).
        r_noise_reference=0.01,  # [ft]
    ),
    "heading": dict(
        q=(0.01 * _K**2, 1.0, 0.5 / _K**2, 0.1 * _K**2, 1.0, _K**2, _K**2),
        r=THESIS_R_DEPTH * _K**2,  # [deg^2]
        # 5 % of the 18 deg envelope, as .05 ft is of the 1 ft depth envelope.
        residual_limit=0.05 * _K,  # [deg]
        # +-10 deg: a clear turn for identification (hb2 2.4 deg/s/lbf needs
        # only ~1 lbf of dT), but well inside the 18 deg envelope and the
        # compass's useful range at small roll.
        excitation_amplitude=10.0,  # [deg]
        safety_net_limit=18.0,  # [deg] Section 6.2.2
        # FBI error (dr + (1 - ha1) dpsi / T) / (hb2 n) = (dr + .25 dpsi) / 192
        # lbf: 5 deg + deg/s bounds it by ~.03 lbf, far below the .2 lbf step.
        fbi_stillness_limit=5.0,  # [deg + deg/s]
        # kept at 5: the heading loop showed no limit cycle to reject, and the
        # bound gives ~.03 lbf error (above)
        fbi_frozen_stillness_limit=5.0,  # [deg + deg/s]
        gauge_range=0.0,  # the compass has no range to leave
        # Both horizontal thrusters run forward at the cruise offset (1.68 lbf
        # at 2 ft/s, eq. 6.2.3), far past a dead band: a set-point error is a
        # constant differential that hc absorbs, and the data hold nothing
        # that tells it apart (readme "Thrust map").
        q_forward_error=0.0,
        r_noise_reference=0.0,  # [deg] off: R from the gauge's noise is the depth EKF's
    ),
}
# THESIS_DEPTH_ESTIMATOR (the thesis's loop) is declared with the other profiles
# in common/profiles.py and re-exported here, where studies and tests import it.
_FORWARD_ERROR_RANGE = "[{:g}, {:g}]".format(*FORWARD_ERROR_BOUNDS)


def channel_default(spec, channel: str):
    """The CHANNEL_DEFAULTS value a channel-defaulted field takes on ``channel``."""
    key = spec.metadata["channel_default"]
    if isinstance(key, tuple):
        name, index = key
        return CHANNEL_DEFAULTS[channel][name][index]
    return CHANNEL_DEFAULTS[channel][key]


@dataclass
class CoreParameters:
    """The thesis's estimator and what every channel and method shares: the core's fields.

    :class:`EstimatorConfig` is these fields followed by each part's
    (``parts.PARTS``), in that order: the FMU's variable order.
    """

    channel: str = parameter("depth", "Channel: depth or heading",
                             choices=Choice("Channel", tuple(CHANNEL_DEFAULTS)))
    method: str = parameter("ekf", "Identification method: ekf (4.1), rls (3.1.1), "
                            "nlms (3.1.2), oem (3.1.3)", choices=Choice("Method", METHODS))
    sample_time: float = parameter(0.2, "Sampling period T; the estimator acts at multiples "
                                   "of it", "s", valid="> 0", bounds=(1e-3, 10.0))
    # EKF weights, eq. 4.1.9 (Q) and 4.1.8 (R)
    q_b1: float = parameter(SENTINEL, "EKF Q diagonal for b1 (depth .003)", valid=">= 0",
                            channel_default=("q", 0))
    q_a1: float = parameter(SENTINEL, "EKF Q diagonal for a1 (depth .3)", valid=">= 0",
                            channel_default=("q", 1))
    q_a2: float = parameter(SENTINEL, "EKF Q diagonal for a2 (depth .15)", valid=">= 0",
                            channel_default=("q", 2))
    q_b2: float = parameter(SENTINEL, "EKF Q diagonal for b2 (depth .03)", valid=">= 0",
                            channel_default=("q", 3))
    q_c: float = parameter(SENTINEL, "EKF Q diagonal for c (depth .1)", valid=">= 0",
                           channel_default=("q", 4))
    # the states' entries must be positive: they keep P's d and w block invertible
    q_d: float = parameter(SENTINEL, "EKF Q diagonal for the position d (depth 1)",
                           valid="> 0", channel_default=("q", 5))
    q_w: float = parameter(SENTINEL, "EKF Q diagonal for the rate w (depth 1)", valid="> 0",
                           channel_default=("q", 6))
    r: float = parameter(SENTINEL, "EKF measurement weight R (depth 10 ft^2, heading 3240 "
                         "deg^2)", valid="> 0", channel_default="r",
                         channel_units=("ft^2", "deg^2"))
    p0_scale: float = parameter(1.0, "EKF initial covariance P0 = p0_scale * diag(Q)",
                                valid="> 0", bounds=SCALE_BOUNDS)
    divergence_threshold: float = parameter(3.0, "EKF divergence guard: 20-sample NIS mean "
                                            "above this resets P", valid="> 0")
    # initial estimates: the "poor" start of Section 4.2.3
    b1_initial: float = parameter(POOR_START[0], "Initial b1 (used unless parameter_file "
                                  "exists)")
    a1_initial: float = parameter(POOR_START[1], "Initial a1 (used unless parameter_file "
                                  "exists)")
    a2_initial: float = parameter(POOR_START[2], "Initial a2 (used unless parameter_file "
                                  "exists)")
    b2_initial: float = parameter(POOR_START[3], "Initial b2 (used unless parameter_file "
                                  "exists; projected to >= its bound)")
    c_initial: float = parameter(POOR_START[4], "Initial c (used unless parameter_file "
                                 "exists)", "lbf")
    # alternatives (Section 3.1)
    rls_forgetting: float = parameter(1.0, "RLS forgetting factor lambda in (0, 1]",
                                      valid="(0, 1]")
    rls_p0: float = parameter(1000.0, "RLS initial covariance P(0) = rls_p0 * I", valid="> 0",
                              bounds=SCALE_BOUNDS)
    nlms_mu: float = parameter(0.1, "NLMS step size mu in (0, 2)", valid="(0, 2)")
    nlms_epsilon: float = parameter(1e-6, "NLMS denominator constant epsilon > 0", valid="> 0")
    oem_mu: float = parameter(0.01, "OEM step size mu > 0", valid="> 0")
    # fast buoyancy identification (Section 4.1)
    fbi_enable: bool = parameter(True, "Fast buoyancy identification on (Section 4.1)")
    fbi_window: float = parameter(16.0, "FBI thrust averaging window (16 s = 80 samples)", "s",
                                  valid="> 0", bounds=TIME_BOUNDS)
    fbi_stillness_limit: float = parameter(
        SENTINEL, "FBI quiet-window bound on depth range + |w2 - w1| (depth .5 ft, heading "
        "5 deg)", valid="> 0", channel_default="fbi_stillness_limit",
        channel_units=("ft+ft/s", "deg+deg/s"))
    fbi_min_change: float = parameter(0.2, "FBI applies only corrections larger than this",
                                      "lbf", valid=">= 0")
    fbi_when_frozen: bool = parameter(True, "FBI may correct c while the parameters are frozen "
                                      "(Table 5.1 'do not adapt'), see fbi.py")
    fbi_frozen_stillness_limit: float = parameter(
        SENTINEL, "FBI quiet-window bound while the parameters are frozen (depth .15 ft, "
        "heading 5 deg)", valid="> 0", channel_default="fbi_frozen_stillness_limit",
        channel_units=("ft+ft/s", "deg+deg/s"))
    fbi_restarts_adaptation: bool = parameter(False, "An FBI correction (re)starts adaptation "
                                              "for hold_time so the filter optimises c "
                                              "(Section 4.1)")
    # Table 5.1
    gating_enable: bool = parameter(True, "Table 5.1 adaptation gating on (off: always adapt, "
                                    "never excite)")
    hold_time: float = parameter(20.0, "Table 5.1 t: adapt while the command changed within "
                                 "this time", "s", valid="> 0", bounds=TIME_BOUNDS)
    average_time: float = parameter(20.0, "Table 5.1 p: residual averaging time", "s",
                                    valid="> 0", bounds=TIME_BOUNDS)
    residual_limit: float = parameter(SENTINEL, "Table 5.1 residual-average limit (depth .05 "
                                      "ft, heading .9 deg)", valid="> 0",
                                      channel_default="residual_limit",
                                      channel_units=("ft", "deg"))
    residual_rms_limit: float = parameter(
        0.0, "Beyond Table 5.1: also adapt and excite when the residual's RMS over p exceeds "
        "this (an oscillation the signed average cancels; 0 = off, the thesis's table)",
        valid=">= 0", channel_units=("ft", "deg"))
    excitation_enable: bool = parameter(True, "Add excitation when Table 5.1 asks for it "
                                        "(Section 5.3)")
    excitation_amplitude: float = parameter(SENTINEL, "Excitation square-wave amplitude "
                                            "(depth 1 ft, heading 10 deg)", valid="> 0",
                                            channel_default="excitation_amplitude",
                                            channel_units=("ft", "deg"))
    excitation_period_min: float = parameter(1.0, "Shortest excitation period", "s",
                                             valid="> 0", bounds=TIME_BOUNDS)
    excitation_period_max: float = parameter(10.0, "Longest excitation period", "s",
                                             bounds=TIME_BOUNDS)
    seed: int = parameter(0, "Seed of numpy.random.default_rng for the excitation periods",
                          valid=">= 0", bounds=(0, None))
    # reference model and safety net
    reference_pole1: float = parameter(0.7, "Reference-model pole 1", valid="[0, 1)")
    reference_pole2: float = parameter(0.8, "Reference-model pole 2", valid="[0, 1)")
    safety_net_limit: float = parameter(SENTINEL, "Safety-net envelope |measurement - "
                                        "desired| (depth 1 ft, heading 18 deg)", valid="> 0",
                                        channel_default="safety_net_limit",
                                        channel_units=("ft", "deg"))
    safety_net_release_fraction: float = parameter(0.5, "Safety net releases below this "
                                                   "fraction of the limit", valid="(0, 1]")
    safety_net_min_hold: float = parameter(1.0, "Safety net stays active at least this long "
                                           "once engaged", "s", valid=">= 0",
                                           bounds=TIME_BOUNDS)
    parameter_file: str = parameter("", "JSON file of learned parameters: read at "
                                    "initialization if it exists, written at terminate; "
                                    "empty = none")
    # Table 5.1's residual (Section 5.3; see readme "Residual")
    residual_source: str = parameter("tracking_output_error", "Table 5.1 residual: "
                                     "tracking_output_error (measurement - desired, but "
                                     "measurement - parallel model while exciting), tracking, "
                                     "output_error or innovation (readme)",
                                     choices=Choice("ResidualSource", RESIDUAL_SOURCES))
    # -1 is resolved by a rule (hold_time, innovation 0), not by CHANNEL_DEFAULTS
    residual_settle_time: float = parameter(SENTINEL, "Residual average counts only samples "
                                            "this long after a command change and needs a "
                                            "full p of them (-1 = hold_time; innovation: 0)",
                                            "s", valid=">= 0", bounds=(-1.0, 3600.0))
    # Section 6.2.2's corruption test: overwrite the estimates at this time
    corruption_time: float = parameter(-1.0, "Section 6.2.2 test: overwrite the estimates "
                                       "with corruption_estimates and reset P to P0 at this "
                                       "time (-1 = never)", "s", valid=">= 0",
                                       bounds=(-1.0, 1e7), also=(-1.0, "never"))
    # a table (vector) of the FMU: the String and corruption_estimates[1..5]
    corruption_estimates: tuple = parameter(THESIS_CORRUPTION, "Estimates (b1, a1, a2, b2, c) "
                                            "written at corruption_time (Section 6.2.2: "
                                            "0 0.5 0 0.01 -1)", table=True)
    corruption_restarts_fbi: bool = parameter(True, "The corruption also restarts the FBI "
                                              "window (the pre-change thrust history is "
                                              "treated as stale)")
    # Commands are limited to what the sensor can measure (0 = no limit)
    gauge_range: float = parameter(SENTINEL, "Commands are limited to [0, gauge_range - 1] "
                                   "(depth 60 ft, the gauge of Table 2.1; 0 = no limit, "
                                   "heading)", channel_default="gauge_range",
                                   channel_units=("ft", "deg"))
    # Thrust map (common/thrust_map.py): the thruster's set-point errors
    q_forward_error: float = parameter(SENTINEL, "EKF Q entry of the thruster's forward "
                                       "set-point error e_f [lbf^2]; 0 = e_f fixed at its "
                                       "initial value (depth 10, heading 0)", valid=">= 0",
                                       bounds=(-1.0, 1e6), channel_default="q_forward_error",
                                       channel_units=("lbf^2", "lbf^2"))
    forward_setpoint_error_initial: float = parameter(
        0.0, "Initial forward set-point error e_f of the thrust map (identified when "
        "q_forward_error > 0)", "lbf", valid=_FORWARD_ERROR_RANGE)
    known_reverse_setpoint_error: float = parameter(
        0.0, "Reverse set-point error e_r of the thrust map, known (not identified: see "
        "readme 'Thrust map')", "lbf", valid=_FORWARD_ERROR_RANGE)
    fbi_thrust_spread_limit: float = parameter(2.0, "FBI rejects windows whose "
                                               "delivered-thrust estimates span more than "
                                               "this", "lbf", valid="> 0", bounds=(0.0, 1e3))
    # see EstimatorSupervisor._protect_b2 and readme "Protected b2"
    b2_floor_fraction: float = parameter(0.0, "b2 is kept >= this fraction of its value when "
                                         "the adaptation window opened (0 = off; readme "
                                         "'Protected b2')", valid="[0, 1)")
    # c keeps being filtered while the other parameters are frozen (ekf.py)
    bias_when_frozen: bool = parameter(False, "EKF: c keeps being filtered while the other "
                                       "parameters are frozen (Table 5.1 'do not adapt')")

    def resolved(self):
        """A copy with every sentinel replaced by its channel default; validated.

        Returns
        -------
        EstimatorConfig

        Raises
        ------
        ValueError
            Naming the first parameter out of its range, and its value.
        """
        # the channel must be known before its defaults are looked up
        self._check_choices()
        changes = {}
        for spec in fields(self):
            if spec.metadata["channel_default"] and getattr(self, spec.name) == SENTINEL:
                changes[spec.name] = channel_default(spec, self.channel)
        for part in PARTS:  # an option's defaults that hang on more than the channel
            rule = getattr(part.config_class, "resolved_defaults", None)
            if rule is not None:
                changes.update(rule(self))
        if self.residual_settle_time == SENTINEL:
            changes["residual_settle_time"] = (0.0 if self.residual_source == "innovation"
                                               else self.hold_time)
        config = replace(self, **changes)
        config.validate()
        return config

    def _check_choices(self):
        for spec in fields(self):
            choices = spec.metadata["choices"]
            value = getattr(self, spec.name)
            if choices is not None and value not in choices.items:
                raise ValueError(f"parameter {spec.name} = {value!r} is not one of "
                                 f"{', '.join(map(repr, choices.items))}")

    def validate(self):
        """Check every value against its declared range (after :meth:`resolved`).

        Raises
        ------
        ValueError
            Naming the first parameter out of its range, and its value.
        """
        for spec in fields(self):
            value = getattr(self, spec.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"parameter {spec.name} = {value!r} is not finite")
        self._check_choices()
        for spec in fields(self):
            value, valid, also = getattr(self, spec.name), spec.metadata["valid"], \
                spec.metadata["also"]
            if valid is None or (also is not None and value == also[0]):
                continue
            problem = range_problem(value, valid, spec.metadata["unit"])
            if problem is not None:
                if also is not None:
                    problem += f" or {also[0]:g} ({also[1]})"
                raise ValueError(f"parameter {spec.name} = {value!r} {problem}")
        # the checks that relate two parameters
        for part in PARTS:  # each option's own checks (parts/*.py)
            part.config_class.check(self)
        if self.excitation_period_max < self.excitation_period_min:
            raise ValueError(f"parameter excitation_period_max = {self.excitation_period_max!r} "
                             f"is below excitation_period_min = {self.excitation_period_min!r}")
        self.corruption_parameters  # raises ValueError naming the parameter

    @property
    def corruption_parameters(self):
        """(b1, a1, a2, b2, c) of ``corruption_estimates``, checked."""
        values = tuple(self.corruption_estimates)
        if len(values) != 5 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                       for v in values):
            raise ValueError(f"parameter corruption_estimates = {values!r} must be five "
                             "finite numbers (b1, a1, a2, b2, c)")
        return tuple(float(v) for v in values)

    @property
    def initial_parameters(self):
        """(b1, a1, a2, b2, c) to start from when no parameter file is read."""
        return (self.b1_initial, self.a1_initial, self.a2_initial, self.b2_initial,
                self.c_initial)


# The core's fields, then each part's in PARTS order: the FMU's variable order.
EstimatorConfig = make_dataclass(
    "EstimatorConfig",
    [(spec.name, spec.type, field(default=spec.default, metadata=spec.metadata))
     for part in PARTS for spec in declared_fields(part.config_class)],
    bases=(CoreParameters,),
    namespace={"__module__": __name__})
EstimatorConfig.__doc__ = """Every parameter of the estimator, named as the FMU parameters.

The core's (:class:`CoreParameters`) and each part's (``parts.PARTS``). Reals
left at -1 (SENTINEL) take the channel default of CHANNEL_DEFAULTS named by
their declaration. The field order is the FMU's variable order.
"""


def _corruption_row(text, parameter_name):
    values = text.replace(",", " ").replace(";", " ").split()
    try:
        row = tuple(float(v) for v in values)
    except ValueError:
        row = ()
    if len(row) != 5 or not all(math.isfinite(v) for v in row):
        raise ValueError(f"{parameter_name} = {text!r} must be five finite numbers "
                         "'b1 a1 a2 b2 c'")
    return [row]


CORRUPTION_ESTIMATES = Table(
    "corruption_estimates", "Estimates (b1, a1, a2, b2, c) written at corruption_time "
    "(Section 6.2.2: 0 0.5 0 0.01 -1)",
    columns=tuple(Column(name) for name in ("b1", "a1", "a2", "b2", "c")),
    parse=_corruption_row, default_rows=(THESIS_CORRUPTION,), text_form="'b1 a1 a2 b2 c'")
# The tables of the estimator FMU: each fills the field of the same name.
ESTIMATOR_TABLES = (CORRUPTION_ESTIMATES,)
