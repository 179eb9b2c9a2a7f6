"""The estimator's sample: identification, FBI, Table 5.1, reference model, safety net.

:class:`EstimatorSupervisor` is plain Python: the FMU's slave only moves FMI
variables in and out of it, and studies and tests call it directly.
"""

import math

import numpy as np

from ..common.angles import wrap_period
from ..common.reduced_model import reduced_model_step
from .b2_floor import protect_b2
# The configuration lives in config.py; its names are re-exported here, where
# studies, tests and benchmarks have always imported them from.
from .config import (CHANNEL_DEFAULTS, LEARNING_Q_DEPTH, RESIDUAL_SOURCES, SENTINEL,
                     THESIS_DEPTH_ESTIMATOR, EstimatorConfig)
from .corrections import apply_buoyancy_correction, corrupt_estimates
from .ekf import ExtendedKalmanFilter
from .ekf_model import FORWARD_ERROR_BOUNDS
from .excitation import SquareWaveExcitation
from .fbi import FastBuoyancyIdentification, thrust_regime
from .gating import AdaptationGate
from .guards import bounds_for
from .parts import PARTS, PartHooks, SampleInputs
from .persistence import load_estimates, save_parameters
from .reference_model import ReferenceModel
from .regression import make_regression_identifier
from .safety_net import SafetyNet

# Largest rate estimate the EKF keeps: four times the top speeds (about 5 ft/s
# forward and 1.2 ft/s vertical; turns up to 50 deg/s, Section 6.2.2) rounded up.
RATE_LIMITS = {"depth": 20.0, "heading": 720.0}  # [ft/s], [deg/s]
# Depth commands stay this far inside the gauge's full scale, so a steady hold
# never reads the pinned full scale (a 4 ft step may overshoot to it briefly).
GAUGE_MARGIN = 1.0  # [ft]
__all__ = ["EstimatorConfig", "EstimatorSupervisor", "CHANNEL_DEFAULTS", "SENTINEL",
           "RESIDUAL_SOURCES", "THESIS_DEPTH_ESTIMATOR", "LEARNING_Q_DEPTH"]

_WRAP = {"depth": 0.0, "heading": 360.0}
_PARALLEL_RATE_BOUND = 1e4  # [ft/s | deg/s] the parallel model has diverged beyond this


def _within(value: float, top: float) -> float:
    """min(max(value, 0.0), top), written out: the builtins' calls cost several times this."""
    low = 0.0 if 0.0 > value else value
    return top if top < low else low


class EstimatorSupervisor:
    """One channel's estimator: call :meth:`sample` once per sample instant.

    Output attributes carry the port names of ESTIMATOR_OUTPUTS.

    Timing (docs/design.md): ``sample(measurement=y(N), control=u(N-1),
    command=cmd(N))`` predicts with u(N-1), updates with y(N) and makes the
    sample-N decisions. The first call (N = 0) only initialises: position
    y(0), rate 0, no update, residual 0; the reference model starts at rest at
    y(0), so the desired trajectory leaves from where the vehicle is and the
    safety net does not fire at start-up.

    Heading: the estimated heading and the reference model run unwrapped
    (continuous across +-180 deg); ``state_estimate``, ``desired``,
    ``desired_next`` and ``reference`` are output wrapped to (-180, 180];
    innovation, residuals, the command-change test and the safety-net error
    are wrapped differences.

    Parameters
    ----------
    config : EstimatorConfig
        Resolved (channel defaults filled in) and validated here.
    filter_class : type, optional
        The EKF of method 'ekf' (default :class:`.ekf.ExtendedKalmanFilter`);
        the tests hand in their numpy oracle to compare the two.
    """

    def __init__(self, config: EstimatorConfig, *, filter_class=ExtendedKalmanFilter):
        # filter_class: the EKF of method 'ekf'; the tests pass their numpy oracle here
        self.config = config = config.resolved()
        self.channel = config.channel
        self.method = config.method
        self.T = config.sample_time
        wrap = _WRAP[config.channel]
        self.wrap = bool(wrap)  # heading: differences and outputs wrapped to (-180, 180]
        bounds = bounds_for(config.channel)
        initial = config.initial_parameters
        forward_error = config.forward_setpoint_error_initial
        self.loaded_from_file = False
        if config.parameter_file:
            stored = load_estimates(config.parameter_file, config.channel)
            if stored is not None:
                initial, stored_forward_error = stored
                if stored_forward_error is not None:
                    low, high = FORWARD_ERROR_BOUNDS
                    forward_error = min(max(stored_forward_error, low), high)
                self.loaded_from_file = True
        q = (config.q_b1, config.q_a1, config.q_a2, config.q_b2, config.q_c, config.q_d,
             config.q_w)
        thrust_map = (forward_error, config.known_reverse_setpoint_error)
        # the options that are on (parts/*.py), in PARTS order
        self.parts = tuple(part for part in (kind.create(config) for kind in PARTS)
                           if part is not None)
        model_options = {}
        for part in self.parts:
            model_options.update(part.filter_options())
        if config.method == "ekf":
            self.identifier = filter_class(
                initial, q_diagonal=q, r=config.r, sample_time=self.T,
                p0_diagonal=[max(config.p0_scale * v, 1e-12) for v in q], bounds=bounds,
                wrap_period=wrap, divergence_threshold=config.divergence_threshold,
                rate_limit=RATE_LIMITS[config.channel], thrust_map=thrust_map,
                q_forward_error=config.q_forward_error, bias_when_frozen=config.bias_when_frozen,
                p0_forward_error=max(config.p0_scale * config.q_forward_error, 1e-12),
                **model_options)
        else:
            mu = config.nlms_mu if config.method == "nlms" else config.oem_mu
            self.identifier = make_regression_identifier(
                config.method, initial, config.channel, self.T, bounds,
                forgetting=config.rls_forgetting, p0=config.rls_p0, mu=mu,
                epsilon=config.nlms_epsilon, wrap_period=wrap, thrust_map=thrust_map)
        self.rng = np.random.default_rng(config.seed)
        excitation = SquareWaveExcitation(config.excitation_amplitude,
                                          config.excitation_period_min,
                                          config.excitation_period_max, self.T)
        self.gate = AdaptationGate(self.T, config.hold_time, config.average_time,
                                   config.residual_limit, excitation,
                                   enabled=config.gating_enable,
                                   excitation_enabled=config.excitation_enable,
                                   wrap_period=wrap,
                                   settle_time=config.residual_settle_time,
                                   rms_limit=config.residual_rms_limit)
        self.fbi = FastBuoyancyIdentification(max(2, int(round(config.fbi_window / self.T))),
                                              config.fbi_stillness_limit, config.fbi_min_change,
                                              config.fbi_thrust_spread_limit)
        self.reference_model = ReferenceModel(config.reference_pole1, config.reference_pole2,
                                              self.T, wrap_period=wrap)
        self.safety_net = SafetyNet(config.safety_net_limit, config.safety_net_release_fraction,
                                    int(round(config.safety_net_min_hold / self.T)))
        self.samples = 0
        self._command_limited = False
        self._corruption_sample = (int(round(config.corruption_time / self.T))
                                   if config.corruption_time >= 0 else -1)
        if self._corruption_sample == 0:
            self._corruption_sample = 1  # sample 0 only initialises
        self.corruptions = 0
        self.fbi_times = []  # [s] times of the FBI corrections (diagnostics)
        # parallel model of the "output_error" residual, re-synchronised to the
        # filter's state at every reference change and at least every p seconds
        self._resync_samples = max(1, int(round(config.average_time / self.T)))
        self._uses_parallel_model = config.residual_source in ("output_error",
                                                               "tracking_output_error")
        self._parallel_position = 0.0
        self._parallel_rate = 0.0
        self._since_resynchronisation = 0
        self.innovation = 0.0
        movers = [part for part in self.parts if part.moves_position]
        if len(movers) > 1:
            raise ValueError(f"options {[part.name for part in movers]} each move the position "
                             "in the EKF's prediction; at most one may")
        # the known move of the position (the pitch term), or None
        self._motion = movers[0] if movers else None
        self._hooks = PartHooks(self.parts)
        self._inputs = SampleInputs() if self.parts else None  # only parts read them
        # the settings a sample reads, looked up once (the config does not change)
        self._gauge_range = config.gauge_range
        self._fbi_enable, self._fbi_when_frozen = config.fbi_enable, config.fbi_when_frozen
        self._b2_floor_on = not config.b2_floor_fraction <= 0.0  # protect_b2's own test
        self._fbi_limits = (config.fbi_stillness_limit, config.fbi_frozen_stillness_limit)
        self._residual_source = config.residual_source
        self._reverse_error = config.known_reverse_setpoint_error
        self.messages = []  # (level, text) for the slave to log; drained each sample
        self.previous_measurement = 0.0
        self._previous_reference = 0.0
        # outputs (port names)
        self.state_estimate = 0.0
        self.rate_estimate = 0.0
        self.publish_parameters()
        self.reference = 0.0
        self.desired = 0.0
        self.desired_rate = 0.0
        self.desired_next = 0.0
        self.desired_rate_next = 0.0
        self.measurement_rate = 0.0
        self.safety_net_active = False
        self.adapting = True
        self.exciting = False
        self.residual = 0.0
        self.residual_average = 0.0
        self.buoyancy_identifications = 0
        self.forward_setpoint_error = self.identifier.forward_error
        self.reverse_setpoint_error = config.known_reverse_setpoint_error
        self.thrust_time_constant = 0.0  # [s] the lag model's outputs (parts/thrust_lag.py)
        self.thrust_lagged = 0.0  # [lbf]
        self._b2_window_start = self.b2  # b2 when the current adaptation window opened
        self.b2_floor_hits = 0  # samples at which the floor held b2 (diagnostics)
        if self.loaded_from_file:
            self.messages.append(("info", f"initial parameters loaded from "
                                          f"{config.parameter_file!r}: {self.parameters}"))
        for name, given, used in zip(("b1", "a1", "a2", "b2", "c"), initial, self.parameters):
            if given != used:
                self.messages.append(("info", f"initial {name} = {given!r} is outside its "
                                                 f"bounds: projected to {used!r}"))
        for part in self.parts:
            part.attach(self)

    def part(self, name: str):
        """The option ``name`` (a :class:`.parts.Part`) if it is on, else None."""
        return next((part for part in self.parts if part.name == name), None)

    # -- helpers ---------------------------------------------------------------
    @property
    def parameters(self):
        """Current (b1, a1, a2, b2, c) as a tuple of floats."""
        return tuple(map(float, self.identifier.theta))

    def set_parameters(self, params) -> None:
        """Overwrite the estimates (e.g. the corruption test of Section 6.2.2)."""
        self.identifier.set_parameters(np.asarray(params, dtype=float), self.samples)
        self.publish_parameters()

    def publish_parameters(self) -> None:
        """The outputs b1 ... c from the identifier's estimates."""
        self.b1, self.a1, self.a2, self.b2, self.c = map(float, self.identifier.theta)

    # -- the sample ------------------------------------------------------------
    def _limit_command(self, command: float, n: int) -> float:
        """Keep a depth command inside the gauge's measurable range.

        A reading pinned at the full scale says only "at least 60 ft": a loop
        asked for 65 ft would push on at full thrust (a fault test saw 126 ft).
        The estimator cannot track what the sensor cannot measure, so the
        command, and with it the reference and the desired trajectory, is
        limited to [0, gauge_range - GAUGE_MARGIN]; the first sample of each
        limited stretch is logged.
        """
        gauge = self._gauge_range
        if gauge <= 0.0:
            return command
        limited = _within(command, gauge - GAUGE_MARGIN)
        if limited != command and not self._command_limited:
            self.messages.append(("warning", f"t = {n * self.T:.1f} s: command {command:g} is "
                                  f"outside the gauge's measurable 0-{gauge:g}; limited to "
                                  f"{limited:g}"))
        self._command_limited = limited != command
        return limited

    def sample(self, measurement: float, control: float, command: float,
               pitch: float = 0.0, rate_measurement: float = 0.0,
               acceleration: float = 0.0, speed_command: float = 0.0) -> None:
        n = self.samples
        hooks = self._hooks
        inputs = self._inputs
        if inputs is not None:  # one object refilled per sample (no part keeps it)
            inputs.pitch, inputs.rate_measurement = pitch, rate_measurement
            inputs.acceleration, inputs.speed_command = acceleration, speed_command
            inputs.told_speed = None
        for part in hooks.begin:
            part.begin(self, inputs, n)
        motion = self._motion
        position_input = motion.advance(inputs, n) if motion is not None else 0.0
        command = self._limit_command(command, n)
        identifier = self.identifier
        gate = self.gate
        if n == 0:
            identifier.initialize_state(measurement, 0.0)
            for part in hooks.initialize:
                part.initialize(self, measurement, inputs)
            self._resynchronise()
            position, rate = identifier.position, identifier.rate
            innovation = residual = 0.0
            self.measurement_rate = 0.0
            adapt, exciting, excitation = gate.decide(n, command, residual, self.rng)
            decision_average = gate.average.mean
        else:
            if n == self._corruption_sample:
                corrupt_estimates(self, n)
            start_position, start_rate = identifier.position, identifier.rate
            thrust = identifier.delivered_thrust(control)  # with the map of the interval
            for part in hooks.before_predict:
                part.before_predict(self, measurement, inputs)
            if self._uses_parallel_model:
                self._advance_parallel_model(thrust)
                self._parallel_position += position_input
            if position_input:  # the pitch term: EKF only (its check)
                identifier.predict(control, position_input)
            else:
                identifier.predict(control)
            for part in hooks.filter_measurement:
                measurement = part.filter_measurement(self, measurement, inputs)
            # (wrap_deg's wrap_period written out here and below: no call on depth)
            innovation = measurement - identifier.predicted_measurement
            innovation = wrap_period(innovation, 360.0) if self.wrap else innovation
            residual = self._residual(measurement, innovation)
            adapt, exciting, excitation = gate.decide(n, command, residual, self.rng)
            if adapt and hooks.vetoing:
                adapt = not any(part.vetoes_adaptation for part in hooks.vetoing)
            decision_average = gate.average.mean  # before an FBI restarts it
            if adapt and not self.adapting:
                self._b2_window_start = self.b2
            for part in hooks.before_update:
                part.before_update(self, measurement)
            identifier.update(measurement, adapt, n)
            if adapt and self._b2_floor_on:
                self._protect_b2()
            for part in hooks.after_update:
                part.after_update(self, thrust=thrust, position_input=position_input,
                                  measurement=measurement)
            previous_motion_rate = motion.previous_rate if motion is not None else 0.0
            self.fbi.push(thrust, start_position, start_rate + previous_motion_rate,
                          thrust_regime(control, identifier.forward_error, self._reverse_error))
            # the outputs' too: an FBI correction moves only c (and e_f)
            position, rate = identifier.position, identifier.rate
            if self._fbi_enable and (adapt or self._fbi_when_frozen):
                self._fast_buoyancy_identification(n, adapt, position, rate)
            change = measurement - self.previous_measurement
            self.measurement_rate = (wrap_period(change, 360.0) if self.wrap else change) / self.T
        self.previous_measurement = measurement
        if identifier.events.pending:
            for sample, kind, text in identifier.events.drain():
                self.messages.append(("warning", f"t = {sample * self.T:.1f} s: {kind}: {text}"))
        if exciting and not self.exciting:
            self.messages.append(("info", f"t = {n * self.T:.1f} s: |residual average| "
                                          f"{abs(decision_average):.4g} > "
                                          f"{self.gate.residual_limit:g}: excitation on"))
        elif self.exciting and not exciting:
            self.messages.append(("info", f"t = {n * self.T:.1f} s: excitation off"))
        reference = command + excitation
        if self._gauge_range > 0.0:
            # Excitation on a limited command must not leave the range either.
            reference = _within(reference, self._gauge_range - GAUGE_MARGIN)
        reference_changed = n > 0 and reference != self._previous_reference
        if reference_changed:
            self.fbi.clear()  # an FBI window has a constant reference (fbi.py)
        self._previous_reference = reference
        if n == 0:
            self.reference_model.reset(measurement, reference)
        else:
            self.reference_model.advance(reference)
        model = self.reference_model
        sensed = measurement
        for part in hooks.envelope_measurement:
            sensed = part.envelope_measurement(sensed)
        error = sensed - model.position
        self.safety_net_active = self.safety_net.update(
            wrap_period(error, 360.0) if self.wrap else error)
        self._since_resynchronisation += 1
        if self._uses_parallel_model and (
                reference_changed or self._since_resynchronisation >= self._resync_samples
                or not math.isfinite(self._parallel_position + self._parallel_rate)):
            self._resynchronise()
        # outputs for sample N (an aiding filter's estimates replace these in publish)
        if self.wrap:
            # wrap_deg's wrap_period(x, 360.0), one call fewer per output
            self.state_estimate = wrap_period(position, 360.0)
            self.reference = wrap_period(reference, 360.0)
            self.desired = wrap_period(model.position, 360.0)
            self.desired_next = wrap_period(model.next_position, 360.0)
        else:  # (no call of an identity: this runs every sample)
            self.state_estimate = position
            self.reference = reference
            self.desired = model.position
            self.desired_next = model.next_position
        self.rate_estimate = float(rate)
        self.publish_parameters()
        self.desired_rate = model.rate
        self.desired_rate_next = model.next_rate
        self.adapting = bool(adapt)
        self.exciting = bool(exciting)
        self.innovation = innovation
        self.residual = residual
        self.residual_average = gate.average.mean
        self.buoyancy_identifications = self.fbi.count
        self.forward_setpoint_error = identifier.forward_error
        for part in hooks.publish:
            part.publish(self)
        self.samples = n + 1

    # -- the parts of a sample -------------------------------------------------
    def _residual(self, measurement: float, innovation: float) -> float:
        """Table 5.1's residual for sample N (the reference model is still at N-1's look-ahead)."""
        source = self._residual_source
        if source == "tracking_output_error":
            source = "output_error" if self.exciting else "tracking"
        if source == "tracking":
            difference = measurement - self.reference_model.next_position
        elif source == "output_error":
            difference = measurement - self._parallel_position
        else:
            return innovation
        # (wrap_deg's wrap_period written out, as in the sample: no call on depth)
        return wrap_period(difference, 360.0) if self.wrap else difference

    def _protect_b2(self) -> None:
        """Keep b2 >= ``b2_floor_fraction`` of its value when this adaptation window opened."""
        if protect_b2(self.identifier, self.config.b2_floor_fraction, self._b2_window_start,
                      self.samples):
            self.b2_floor_hits += 1

    def _advance_parallel_model(self, thrust: float) -> None:
        """One step of the identified model, open loop, driven by the delivered thrust."""
        if not abs(self._parallel_rate) < _PARALLEL_RATE_BOUND:
            self._resynchronise()  # a diverging model (poor estimates): start again
        b1, a1, a2, b2, c = self.identifier.theta
        self._parallel_position, self._parallel_rate, _ = reduced_model_step(
            self._parallel_position, self._parallel_rate, thrust + c, b1=b1, a1=a1, a2=a2,
            b2=b2, sample_time=self.T)

    def _resynchronise(self) -> None:
        self._parallel_position = float(self.identifier.position)
        self._parallel_rate = float(self.identifier.rate)
        self._since_resynchronisation = 0

    def _fast_buoyancy_identification(self, n: int, adapting: bool, position: float,
                                      rate: float) -> None:
        """The FBI check at the identifier's ``position`` and ``rate`` after the update."""
        limit = self._fbi_limits[0] if adapting else self._fbi_limits[1]
        motion_rate = self._motion.rate if self._motion is not None else 0.0
        c_new = self.fbi.check(position, rate + motion_rate,
                               float(self.identifier.theta[4]), limit)
        if c_new is not None:
            apply_buoyancy_correction(self, n, adapting, c_new)

    def drain_messages(self):
        drained, self.messages = self.messages, []
        return drained

    def save(self) -> None:
        """Write the learned parameters to ``parameter_file`` (if set), atomically."""
        if self.config.parameter_file:
            # c is the buoyancy only together with the map it was learned with
            save_parameters(self.config.parameter_file, self.channel, self.method,
                            self.parameters, self.identifier.forward_error
                            if self.identifier.forward_error != 0.0 else None)
