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

from ..common.fmi import SlaveBase, DEFAULT_STEP_SIZE, sample_indices
from ..common.parameters import Choice, Parameter
from .injector import MODES, FaultInjector, FaultSettings

__all__ = ["SignalFaultInjector", "SIGNAL_BOUND"]

SIGNAL_BOUND = 1e9  # [signal unit] |signal_in| above this is a bad input, not a signal
FAULT_MODE = Choice("FaultMode", MODES)


class SignalFaultInjector(SlaveBase):
    """Dropout, stuck, bias or noise-burst fault on one signal, inside a time window."""

    description = ("Generic signal fault injector for the Sea Squirt co-simulation: "
                   "dropout, stuck, bias or noise burst on one connection between "
                   "start_time and end_time. Needs numpy in the host Python.")

    parameters = (
        Parameter("mode", "none", "Fault: none, dropout, stuck, bias, noise_burst",
                  choices=FAULT_MODE),
        Parameter("sample_time", DEFAULT_STEP_SIZE,
                  "Sampling period T; the injector acts at multiples of it", unit="s",
                  bounds=(1e-6, None), valid="> 0"),
        Parameter("start_time", 0.0, "Fault window start (inclusive)", unit="s",
                  bounds=(0.0, None)),
        Parameter("end_time", 1e9, "Fault window end (exclusive)", unit="s",
                  bounds=(0.0, None)),
        Parameter("dropout_hold", True,
                  "Dropout: hold the last value before the window (false: report "
                  "dropout_value)"),
        Parameter("dropout_value", 0.0, "Dropout: value reported when not holding "
                  "[signal unit]", bounds=(-SIGNAL_BOUND, SIGNAL_BOUND)),
        Parameter("stuck_at_value", False,
                  "Stuck: at stuck_value (false: frozen at the window's first sample)"),
        Parameter("stuck_value", 0.0, "Stuck: the stuck value [signal unit]",
                  bounds=(-SIGNAL_BOUND, SIGNAL_BOUND)),
        Parameter("bias", 0.0, "Bias: added offset [signal unit]",
                  bounds=(-SIGNAL_BOUND, SIGNAL_BOUND)),
        Parameter("noise_std", 0.0, "Noise burst: standard deviation [signal unit]",
                  bounds=(0.0, SIGNAL_BOUND)),
        Parameter("seed", 0, "Seed of numpy.random.default_rng for the noise burst",
                  bounds=(0, None)),
        Parameter("wrap", False, "Wrap the output to (-180, 180] deg (compass signals)"),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_input("signal_in", 0.0, description="Signal before the fault [signal unit]",
                       bounds=(-SIGNAL_BOUND, SIGNAL_BOUND))
        self.add_output("signal_out", 0.0, description="Signal after the fault [signal unit]")
        self.add_output("fault_active", False, description="The fault window covers the last "
                        "sample", type_="Boolean")
        self.injector = None
        self.last_sample_index = None

    def initialize(self):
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
