"""SignalFaultInjector: the FMI face of :class:`.injector.FaultInjector`.

A thin adapter placed on one connection: ``signal_in`` is sampled at each
sample instant k * sample_time in [t, t+h) of doStep(t, h) and
``signal_out`` holds the faulted value until the next instant (no direct
feedthrough). ``fault_active`` says whether the fault window covers the last
sample. Parameters are checked at exitInitializationMode (ValueError naming
the parameter -> logged error, every doStep Discard); a non-finite or
out-of-range ``signal_in`` is a logged error naming it and that doStep is
discarded, the last good value kept.
"""

import math

from ..common.fmi import SlaveBase, DEFAULT_STEP_SIZE, sample_indices
from .injector import MODES, FaultInjector, FaultSettings

__all__ = ["SignalFaultInjector", "SIGNAL_BOUND"]

SIGNAL_BOUND = 1e9  # [signal unit] |signal_in| above this is a bad input, not a signal


class SignalFaultInjector(SlaveBase):
    """Dropout, stuck, bias or noise-burst fault on one signal, inside a time window."""

    description = ("Generic signal fault injector for the Sea Squirt co-simulation: "
                   "dropout, stuck, bias or noise burst on one connection between "
                   "start_time and end_time. Needs numpy in the host Python.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("mode", "none", description="Fault: none, dropout, stuck, bias, "
                           "noise_burst", type_="String", choices=set(MODES))
        self.add_parameter("sample_time", DEFAULT_STEP_SIZE, "s",
                           "Sampling period T; the injector acts at multiples of it",
                           bounds=(1e-6, None))
        self.add_parameter("start_time", 0.0, "s", "Fault window start (inclusive)",
                           bounds=(0.0, None))
        self.add_parameter("end_time", 1e9, "s", "Fault window end (exclusive)",
                           bounds=(0.0, None))
        self.add_parameter("dropout_hold", True, description="Dropout: hold the last value "
                           "before the window (false: report dropout_value)", type_="Boolean")
        self.add_parameter("dropout_value", 0.0, description="Dropout: value reported when "
                           "not holding [signal unit]", bounds=(-SIGNAL_BOUND, SIGNAL_BOUND))
        self.add_parameter("stuck_at_value", False, description="Stuck: at stuck_value "
                           "(false: frozen at the window's first sample)", type_="Boolean")
        self.add_parameter("stuck_value", 0.0, description="Stuck: the stuck value "
                           "[signal unit]", bounds=(-SIGNAL_BOUND, SIGNAL_BOUND))
        self.add_parameter("bias", 0.0, description="Bias: added offset [signal unit]",
                           bounds=(-SIGNAL_BOUND, SIGNAL_BOUND))
        self.add_parameter("noise_std", 0.0, description="Noise burst: standard deviation "
                           "[signal unit]", bounds=(0.0, SIGNAL_BOUND))
        self.add_parameter("seed", 0, description="Seed of numpy.random.default_rng for the "
                           "noise burst", type_="Integer", bounds=(0, None))
        self.add_parameter("wrap", False, description="Wrap the output to (-180, 180] deg "
                           "(compass signals)", type_="Boolean")
        self.add_input("signal_in", 0.0, description="Signal before the fault [signal unit]",
                       bounds=(-SIGNAL_BOUND, SIGNAL_BOUND))
        self.add_output("signal_out", 0.0, description="Signal after the fault [signal unit]")
        self.add_output("fault_active", False, description="The fault window covers the last "
                        "sample", type_="Boolean")
        self.injector = None
        self.last_sample_index = None

    def initialize(self):
        if not (math.isfinite(self.sample_time) and self.sample_time > 0.0):
            raise ValueError(f"parameter sample_time = {self.sample_time!r} must be finite "
                             "and > 0")
        settings = FaultSettings(
            mode=self.mode, start_time=self.start_time, end_time=self.end_time,
            dropout_hold=bool(self.dropout_hold), dropout_value=self.dropout_value,
            stuck_at_value=bool(self.stuck_at_value), stuck_value=self.stuck_value,
            bias=self.bias, noise_std=self.noise_std, seed=int(self.seed),
            wrap=bool(self.wrap))
        self.injector = FaultInjector(settings)
        self.last_sample_index = None

    def step(self, current_time, step_size):
        period = self.sample_time
        for index in sample_indices(current_time, step_size, period):
            if self.last_sample_index is None or index > self.last_sample_index:
                self.last_sample_index = index
                instant = index * period  # [s] from the integer counter, never accumulated
                self.signal_out = self.injector.apply(instant, self.signal_in)
                self.fault_active = self.injector.active(instant)
