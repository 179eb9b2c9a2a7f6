"""SeaSquirtEstimator: the FMI face of :class:`.supervisor.EstimatorSupervisor`.

A thin adapter: parameters -> :class:`.config.EstimatorConfig`, inputs ->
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
from .config import ESTIMATOR_TABLES, EstimatorConfig, declaration, fmi_type
from .supervisor import EstimatorSupervisor

__all__ = ["SeaSquirtEstimator"]

_OUTPUT_NAMES = tuple(port.name for port in ESTIMATOR_OUTPUTS)


def _output_copier(names):
    """A function ``copy(slave, supervisor)`` setting each of ``names`` on the slave.

    Generated once, as dataclasses generate their ``__init__``: plain attribute
    statements take the interpreter's specialised attribute access, about a
    quarter of the instructions of a dict update from an attrgetter over the 21
    outputs (4.7 against 18.5 kIr per call, callgrind).
    """
    if not all(name.isidentifier() for name in names):
        raise ValueError(f"output names must be identifiers: {names}")
    body = "".join(f"    slave.{name} = supervisor.{name}\n" for name in names)
    namespace = {}
    exec(f"def copy_outputs(slave, supervisor):\n{body}", namespace)
    return namespace["copy_outputs"]


_copy_outputs = _output_copier(_OUTPUT_NAMES)


def _same(value):
    return value


class SeaSquirtEstimator(SlaveBase):
    """EKF (or RLS/NLMS/OEM) with its supervisor for one channel of the Sea Squirt."""

    description = ("Sea Squirt estimator: extended Kalman filter (Clauberg 1991, eqs. "
                   "4.1.3-4.1.14) or RLS/NLMS/OEM, with fast buoyancy identification, Table 5.1 "
                   "gating and excitation, reference model and safety-net decision. "
                   "Needs numpy in the host Python.")

    # Every parameter as EstimatorConfig declares it (config.py); a field filled
    # by a table (corruption_estimates) is that table's String and numbers.
    parameters = tuple(declaration(spec) for spec in fields(EstimatorConfig)
                       if not spec.metadata["table"])
    tables = ESTIMATOR_TABLES

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_ports(ESTIMATOR_INPUTS, "input",
                       bounds={"control": (-100.0, 100.0),  # [lbf] 20 x the thrust limit
                               "measurement": (-1e4, 1e4),
                               "command": (-1e4, 1e4),
                               "pitch": (-90.0, 90.0),
                               "rate_measurement": (-1e3, 1e3),
                               "acceleration": (-1e3, 1e3),
                               "speed_command": (-100.0, 100.0)})  # [lbf] 20 x the limit
        self.add_ports(ESTIMATOR_OUTPUTS, "output")
        self.supervisor = None
        self.last_sample_index = None

    def check_parameters(self):
        """Left to EstimatorConfig, which checks the ranges after the channel defaults."""

    def initialize(self):
        # pythonfmu hands Integers and Booleans back as set; the config wants Python's types
        convert = {"Integer": int, "Boolean": bool}
        # (a choice holds its item's name already)
        values = {spec.name: (_same if spec.metadata["choices"] else convert.get(
                      fmi_type(spec), _same))(getattr(self, spec.name))
                  for spec in fields(EstimatorConfig) if not spec.metadata["table"]}
        for table in self.tables:
            values[table.name] = self.table_rows(table)[0]
        self.supervisor = EstimatorSupervisor(EstimatorConfig(**values))
        self.last_sample_index = None
        self._publish()
        self._log_messages()

    def step(self, current_time, step_size):
        sampled = False
        for index in sample_indices(current_time, step_size, self.supervisor.T):
            if self.last_sample_index is None or index > self.last_sample_index:
                self.last_sample_index = index
                # positional (sample's order): cheaper than keywords, every sample
                self.supervisor.sample(self.measurement, self.control, self.command,
                                       self.pitch, self.rate_measurement, self.acceleration,
                                       self.speed_command)
                sampled = True
        # The supervisor changes only in sample(), so between samples the outputs
        # are already what it holds (h < T: most steps have no sample instant).
        if sampled:
            _copy_outputs(self, self.supervisor)  # _publish's, without its call
            if self.supervisor.messages:  # (_log_messages's test, without its call)
                self._log_messages()

    def _publish(self):
        # the outputs are plain instance attributes (no property and no
        # __setattr__ in SlaveBase or pythonfmu): see _output_copier
        _copy_outputs(self, self.supervisor)

    def _log_messages(self):
        if not self.supervisor.messages:
            return  # the common case: nothing to drain
        for level, text in self.supervisor.drain_messages():
            status = Fmi2Status.warning if level == "warning" else Fmi2Status.ok
            self.log(f"{self.instance_name}: {text}", status)

    def finish(self):
        if self.supervisor is not None and self.parameter_file:
            self.supervisor.save()
            self.log(f"{self.instance_name}: learned parameters {self.supervisor.parameters} "
                     f"written to {self.parameter_file!r}")
