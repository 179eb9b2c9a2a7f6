"""SeaSquirtEstimator: the FMI face of :class:`.supervisor.EstimatorSupervisor`.

A thin adapter: parameters -> :class:`.supervisor.EstimatorConfig`, inputs ->
``EstimatorSupervisor.sample`` at each sample instant, its attributes ->
outputs, its messages -> the FMU log. Ports are ESTIMATOR_INPUTS /
ESTIMATOR_OUTPUTS of ``common/ports.py``.

Timing: the estimator acts when a sample instant k * sample_time lies in
[t, t+h) of doStep(t, h) (one action per instant, with the inputs present at
the doStep) and holds its outputs otherwise; the first action only
initialises from the first measurement (see the supervisor). Outputs never
change outside doStep (no direct feedthrough).
"""

from dataclasses import fields

from pythonfmu.enums import Fmi2Status

from ..common.fmi import SlaveBase, sample_indices
from ..common.ports import ESTIMATOR_INPUTS, ESTIMATOR_OUTPUTS
from .supervisor import EstimatorConfig, EstimatorSupervisor, RESIDUAL_SOURCES, SENTINEL

__all__ = ["SeaSquirtEstimator"]

_CHANNELS = {"depth", "heading"}
_METHODS = {"ekf", "rls", "nlms", "oem"}

_S = f" ({SENTINEL:g} = channel default)"
# name -> (unit, description); the types and defaults come from EstimatorConfig.
_PARAMETERS = {
    "channel": ("", "Channel: depth or heading"),
    "method": ("", "Identification method: ekf (4.1), rls (3.1.1), nlms (3.1.2), oem (3.1.3)"),
    "sample_time": ("s", "Sampling period T; the estimator acts at multiples of it"),
    "q_b1": ("", "EKF Q diagonal for b1 (depth .01)" + _S),
    "q_a1": ("", "EKF Q diagonal for a1 (depth 1)" + _S),
    "q_a2": ("", "EKF Q diagonal for a2 (depth .5)" + _S),
    "q_b2": ("", "EKF Q diagonal for b2 (depth .1)" + _S),
    "q_c": ("", "EKF Q diagonal for c (depth 1)" + _S),
    "q_d": ("", "EKF Q diagonal for the position d (depth 1)" + _S),
    "q_w": ("", "EKF Q diagonal for the rate w (depth 1)" + _S),
    "r": ("", "EKF measurement weight R (depth 10 ft^2, heading 3240 deg^2)" + _S),
    "p0_scale": ("", "EKF initial covariance P0 = p0_scale * diag(Q)"),
    "divergence_threshold": ("", "EKF divergence guard: 20-sample NIS mean above this resets P"),
    "b1_initial": ("", "Initial b1 (used unless parameter_file exists)"),
    "a1_initial": ("", "Initial a1 (used unless parameter_file exists)"),
    "a2_initial": ("", "Initial a2 (used unless parameter_file exists)"),
    "b2_initial": ("", "Initial b2 (used unless parameter_file exists; projected to >= its bound)"),
    "c_initial": ("lbf", "Initial c (used unless parameter_file exists)"),
    "rls_forgetting": ("", "RLS forgetting factor lambda in (0, 1]"),
    "rls_p0": ("", "RLS initial covariance P(0) = rls_p0 * I"),
    "nlms_mu": ("", "NLMS step size mu in (0, 2)"),
    "nlms_epsilon": ("", "NLMS denominator constant epsilon > 0"),
    "oem_mu": ("", "OEM step size mu > 0"),
    "fbi_enable": ("", "Fast buoyancy identification on (Section 4.1)"),
    "fbi_window": ("s", "FBI thrust averaging window (16 s = 80 samples)"),
    "fbi_stillness_limit": ("", "FBI quiet-window bound on depth range + |w2 - w1| "
                                "(depth .5 ft, heading 5 deg)" + _S),
    "fbi_min_change": ("lbf", "FBI applies only corrections larger than this"),
    "gating_enable": ("", "Table 5.1 adaptation gating on (off: always adapt, never excite)"),
    "hold_time": ("s", "Table 5.1 t: adapt while the command changed within this time"),
    "average_time": ("s", "Table 5.1 p: residual averaging time"),
    "residual_limit": ("", "Table 5.1 residual-average limit (depth .05 ft, heading .9 deg)" + _S),
    "excitation_enable": ("", "Add excitation when Table 5.1 asks for it (Section 5.3)"),
    "excitation_amplitude": ("", "Excitation square-wave amplitude (depth 1 ft, heading 10 deg)" + _S),
    "excitation_period_min": ("s", "Shortest excitation period"),
    "excitation_period_max": ("s", "Longest excitation period"),
    "seed": ("", "Seed of numpy.random.default_rng for the excitation periods"),
    "reference_pole1": ("", "Reference-model pole 1"),
    "reference_pole2": ("", "Reference-model pole 2"),
    "safety_net_limit": ("", "Safety-net envelope |measurement - desired| (depth 1 ft, heading 18 deg)" + _S),
    "safety_net_release_fraction": ("", "Safety net releases below this fraction of the limit"),
    "safety_net_min_hold": ("s", "Safety net stays active at least this long once engaged"),
    "corruption_restarts_fbi": ("", "The corruption also restarts the FBI window (the pre-change "
                                    "thrust history is treated as stale)"),
    "fbi_frozen_stillness_limit": ("", "FBI quiet-window bound while the parameters are frozen "
                                       "(depth .15 ft, heading 5 deg)" + _S),
    "fbi_when_frozen": ("", "FBI may correct c while the parameters are frozen (Table 5.1 'do "
                            "not adapt'), see fbi.py"),
    "fbi_restarts_adaptation": ("", "An FBI correction (re)starts adaptation for hold_time so "
                                    "the filter optimises c (Section 4.1)"),
    "residual_source": ("", "Table 5.1 residual: tracking_output_error (measurement - "
                            "desired, but measurement - parallel model while exciting), tracking, "
                            "output_error or innovation (readme)"),
    "residual_settle_time": ("s", "Residual average counts only samples this long after a "
                                  "command change and needs a full p of them (-1 = hold_time; "
                                  "innovation: 0)"),
    "corruption_time": ("s", "Section 6.2.2 test: overwrite the estimates with "
                             "corruption_estimates and reset P to P0 at this time (-1 = never)"),
    "corruption_estimates": ("", "Estimates 'b1 a1 a2 b2 c' written at corruption_time "
                                 "(Section 6.2.2: 0 0.5 0 0.01 -1)"),
    "gauge_range": ("", "Commands are limited to [0, gauge_range - 1] (depth 60 ft, the "
                        "gauge of Table 2.1; 0 = no limit, heading)" + _S),
    "parameter_file": ("", "JSON file of learned parameters: read at initialization if it "
                           "exists, written at terminate; empty = none"),
    "q_forward_error": ("", "EKF Q entry of the thruster's forward set-point error e_f [lbf^2]; "
                            "0 = e_f fixed at its initial value (depth 1, heading 0)" + _S),
    "forward_setpoint_error_initial": ("lbf", "Initial forward set-point error e_f of the "
                                              "thrust map (identified when q_forward_error > 0)"),
    "known_reverse_setpoint_error": ("lbf", "Reverse set-point error e_r of the thrust map, known "
                                      "(not identified: see readme 'Thrust map')"),
    "fbi_thrust_spread_limit": ("lbf", "FBI rejects windows whose delivered-thrust estimates "
                                       "span more than this"),
    "bias_when_frozen": ("", "EKF: c keeps being filtered while the other parameters are "
                             "frozen (Table 5.1 'do not adapt')"),
    "b2_floor_fraction": ("", "b2 is kept >= this fraction of its value when the adaptation "
                              "window opened (0 = off; readme 'Protected b2')"),
}


# Ranges, inclusive, of the Real parameters whose extreme values would overflow
# a sample count or a covariance (the fuzz found "cannot convert float infinity
# to integer"): refused at the set with the name and value, then fmi2Discard.
_BOUNDS = {
    "sample_time": (1e-3, 10.0),  # [s]
    "p0_scale": (1e-12, 1e12),
    "rls_p0": (1e-12, 1e12),
    "fbi_window": (0.0, 3600.0),  # [s]
    "hold_time": (0.0, 3600.0),  # [s]
    "average_time": (0.0, 3600.0),  # [s]
    "residual_settle_time": (-1.0, 3600.0),  # [s] -1 = hold_time
    "safety_net_min_hold": (0.0, 3600.0),  # [s]
    "excitation_period_min": (0.0, 3600.0),  # [s]
    "excitation_period_max": (0.0, 3600.0),  # [s]
    "corruption_time": (-1.0, 1e7),  # [s] -1 = never
    "q_forward_error": (-1.0, 1e6),  # [lbf^2] -1 = channel default
    "fbi_thrust_spread_limit": (0.0, 1e3),  # [lbf]
}


class SeaSquirtEstimator(SlaveBase):
    """EKF (or RLS/NLMS/OEM) with its supervisor for one channel of the Sea Squirt."""

    description = ("Sea Squirt estimator: extended Kalman filter (Clauberg 1991, eqs. "
                   "4.1.3-4.1.14) or RLS/NLMS/OEM, with fast buoyancy identification, Table 5.1 "
                   "gating and excitation, reference model and safety-net decision. "
                   "Needs numpy in the host Python.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for field in fields(EstimatorConfig):
            unit, text = _PARAMETERS[field.name]
            default = field.default
            if isinstance(default, bool):
                self.add_parameter(field.name, default, description=text, type_="Boolean")
            elif isinstance(default, int):
                self.add_parameter(field.name, default, description=text, type_="Integer",
                                   bounds=(0, None))
            elif isinstance(default, str):
                choices = {"channel": _CHANNELS, "method": _METHODS,
                           "residual_source": set(RESIDUAL_SOURCES)}.get(field.name)
                self.add_parameter(field.name, default, description=text, type_="String",
                                   choices=choices)
            else:
                self.add_parameter(field.name, float(default), unit, text,
                                   bounds=_BOUNDS.get(field.name))
        self.add_ports(ESTIMATOR_INPUTS, "input",
                       bounds={"control": (-100.0, 100.0),  # [lbf] 20 x the thrust limit
                               "measurement": (-1e4, 1e4),
                               "command": (-1e4, 1e4)})
        self.add_ports(ESTIMATOR_OUTPUTS, "output")
        self.supervisor = None
        self.last_sample_index = None

    def initialize(self):
        values = {field.name: getattr(self, field.name) for field in fields(EstimatorConfig)}
        values["seed"] = int(values["seed"])
        for name in ("fbi_enable", "gating_enable", "excitation_enable", "fbi_when_frozen",
                     "fbi_restarts_adaptation", "corruption_restarts_fbi", "bias_when_frozen"):
            values[name] = bool(values[name])
        self.supervisor = EstimatorSupervisor(EstimatorConfig(**values))
        self.last_sample_index = None
        self._publish()
        self._log_messages()

    def step(self, current_time, step_size):
        for index in sample_indices(current_time, step_size, self.supervisor.T):
            if self.last_sample_index is None or index > self.last_sample_index:
                self.last_sample_index = index
                self.supervisor.sample(self.measurement, self.control, self.command)
        self._publish()
        self._log_messages()

    def _publish(self):
        supervisor = self.supervisor
        for port in ESTIMATOR_OUTPUTS:
            setattr(self, port.name, getattr(supervisor, port.name))

    def _log_messages(self):
        for level, text in self.supervisor.drain_messages():
            status = Fmi2Status.warning if level == "warning" else Fmi2Status.ok
            self.log(f"{self.instance_name}: {text}", status)

    def finish(self):
        if self.supervisor is not None and self.parameter_file:
            self.supervisor.save()
            self.log(f"{self.instance_name}: learned parameters {self.supervisor.parameters} "
                     f"written to {self.parameter_file!r}")
