"""SeaSquirtEstimator through fmpy: clean description, Error on NaN, FMU run = in-process
run (also with a communication step of T/2), state save/restore, parameter persistence."""

import json
import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from seasquirt_fmus.common.ports import ESTIMATOR_INPUTS, ESTIMATOR_OUTPUTS
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from tests.fmu_harness import LogCapture, fmi_status, set_value
from tests.support import T

pytestmark = pytest.mark.integration

NAME = "SeaSquirtEstimator"
FMI2_ERROR = 3  # fmi2Status
REALS = [p.name for p in ESTIMATOR_OUTPUTS if p.type == "Real"]
BOOLEANS = [p.name for p in ESTIMATOR_OUTPUTS if p.type == "Boolean"]


class _Estimator:
    """One fmpy instance with name -> value-reference helpers."""

    def __init__(self, path, tmp_path, parameters=None, instance="estimator"):
        self.logged = LogCapture()
        self.description = read_model_description(str(path))
        unzipped = extract(str(path), unzipdir=str(tmp_path / instance))
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=unzipped,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance)
        self.refs = {v.name: v.valueReference for v in self.description.modelVariables}
        self.fmu.instantiate(callbacks=self.logged.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        statuses = []  # a rejected parameter is fmi2Error from its setter or initialization
        for name, value in (parameters or {}).items():
            statuses.append(set_value(self.fmu, self.description, name, value))
        statuses.append(fmi_status(self.fmu.exitInitializationMode))
        self.initialization_status = max(statuses)
        self._out_reals = [self.refs[n] for n in REALS]
        self._out_bools = [self.refs[n] for n in BOOLEANS]
        self._inputs = [self.refs[n] for n in ("measurement", "control", "command")]

    def step(self, time, step, measurement, control, command):
        status = fmi_status(self.fmu.setReal, self._inputs, [measurement, control, command])
        if status > 1:
            return status
        try:
            self.fmu.doStep(time, step)
        except FMICallException as failure:
            return failure.status
        return 0

    def outputs(self):
        values = dict(zip(REALS, self.fmu.getReal(self._out_reals)))
        values.update(zip(BOOLEANS, self.fmu.getBoolean(self._out_bools)))
        values["buoyancy_identifications"] = self.fmu.getInteger(
            [self.refs["buoyancy_identifications"]])[0]
        return values

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _record(samples=800, seed=0):
    """(measurement, control, command) per sample from an in-process closed loop."""
    rng = np.random.default_rng(seed)
    commands = np.repeat(rng.choice([-1.0, 1.0], size=samples // 60 + 1), 60)[:samples] + 3.0
    sup = EstimatorSupervisor(EstimatorConfig())
    d, w, u_held = 3.0, 0.0, 0.0
    rows = []
    for n in range(samples):
        y = 0.05 * round(d / 0.05)
        rows.append((y, u_held, commands[n]))
        sup.sample(y, u_held, commands[n])
        u = min(5.0, max(-5.0, 14.29 * (sup.reference - sup.state_estimate)
                         - 18.57 * sup.rate_estimate - sup.c))
        d, w = reduced_step(d, w, u, DEPTH_IDENTIFIED, T)
        u_held = u
    return rows


def _in_process(rows, **config):
    sup = EstimatorSupervisor(EstimatorConfig(**config))
    out = []
    for row in rows:
        sup.sample(*row)
        out.append({p.name: getattr(sup, p.name) for p in ESTIMATOR_OUTPUTS})
    return out


def test_validates_clean_with_the_contract_ports(built_fmus):
    path = built_fmus[NAME]
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    ports = [(v.name, v.causality) for v in description.modelVariables
             if v.causality in ("input", "output")]
    assert ports == ([(p.name, "input") for p in ESTIMATOR_INPUTS]
                     + [(p.name, "output") for p in ESTIMATOR_OUTPUTS])
    for variable in description.modelVariables:
        assert variable.description and variable.variability
    parameters = {v.name: v for v in description.modelVariables if v.causality == "parameter"}
    for name in ("channel", "method", "q_b1", "r", "fbi_enable", "residual_limit",
                 "excitation_amplitude", "seed", "safety_net_limit", "reference_pole1",
                 "sample_time", "parameter_file"):
        assert name in parameters, name
    assert parameters["sample_time"].unit == "s" and parameters["fbi_min_change"].unit == "lbf"
    assert description.defaultExperiment.stepSize == "0.2" or \
        float(description.defaultExperiment.stepSize) == 0.2


def test_fmu_run_equals_in_process_run_also_at_half_the_step(built_fmus, tmp_path):
    rows = _record()
    expected = _in_process(rows)
    for substeps, instance in ((1, "full"), (2, "half")):
        est = _Estimator(built_fmus[NAME], tmp_path, instance=instance)
        try:
            h = T / substeps
            for n, row in enumerate(rows):
                for k in range(substeps):
                    assert est.step(n * T + k * h, h, *row) == 0
                    if k == 0:
                        got = est.outputs()
                want = expected[n]
                assert est.outputs() == got  # held between sample instants
                for name in REALS:
                    assert got[name] == want[name], (instance, n, name)
                for name in BOOLEANS + ["buoyancy_identifications"]:
                    assert got[name] == want[name], (instance, n, name)
        finally:
            est.close()
    print(f"FMU outputs identical to the in-process run over {len(rows)} samples "
          "(h = T and h = T/2)")


def test_nan_input_is_an_error_with_a_message_naming_it(built_fmus, tmp_path):
    est = _Estimator(built_fmus[NAME], tmp_path)
    try:
        assert est.step(0.0, T, 3.0, 0.0, 3.0) == 0
        assert est.step(T, T, 3.0, 0.5, 3.0) == 0
        held = est.outputs()
        assert est.step(2 * T, T, math.nan, 0.5, 3.0) == FMI2_ERROR  # from fmi2SetReal
        assert any("measurement" in text and "nan" in text for _, text in est.logged.messages)
        assert est.outputs() == held
        assert est.step(3 * T, T, 3.0, 0.5, 3.0) == 0  # the last good value was kept
        assert all(math.isfinite(v) for k, v in est.outputs().items() if k in REALS)
    finally:
        est.close()


def test_bad_parameter_fails_initialization_naming_it(built_fmus, tmp_path):
    est = _Estimator(built_fmus[NAME], tmp_path, {"nlms_mu": 2.5, "method": "nlms"})
    try:
        assert est.initialization_status == FMI2_ERROR
        assert est.step(0.0, T, 3.0, 0.0, 3.0) == FMI2_ERROR
        assert any("nlms_mu = 2.5" in text for _, text in est.logged.messages)
    finally:
        est.close()


def test_state_restore_continues_bit_identically(built_fmus, tmp_path):
    rows = _record(300)
    # The innovation residual has no settle time, so excitation starts within
    # this short record and the RNG is exercised.
    est = _Estimator(built_fmus[NAME], tmp_path, {"residual_limit": 0.001, "seed": 5,
                                                  "residual_source": "innovation"})
    try:
        for n, row in enumerate(rows[:150]):
            est.step(n * T, T, *row)
        state = est.fmu.serializeFMUstate(est.fmu.getFMUstate())
        first = []
        for n, row in enumerate(rows[150:], start=150):
            est.step(n * T, T, *row)
            first.append(est.outputs())
        est.fmu.setFMUstate(est.fmu.deSerializeFMUstate(state))
        for n, row in enumerate(rows[150:], start=150):
            est.step(n * T, T, *row)
            assert est.outputs() == first[n - 150]
        assert any(o["exciting"] for o in first)  # the RNG-driven excitation was exercised
    finally:
        est.close()


def test_parameter_file_written_at_terminate_and_read_back(built_fmus, tmp_path):
    path = tmp_path / "learned.json"
    rows = _record(400)
    est = _Estimator(built_fmus[NAME], tmp_path, {"parameter_file": str(path)}, "first")
    for n, row in enumerate(rows):
        est.step(n * T, T, *row)
    final = est.outputs()
    est.close()
    stored = json.loads(path.read_text())["parameters"]
    assert [stored[k] for k in ("b1", "a1", "a2", "b2", "c")] == \
        [final[k] for k in ("b1", "a1", "a2", "b2", "c")]
    est = _Estimator(built_fmus[NAME], tmp_path, {"parameter_file": str(path)}, "second")
    try:
        assert est.step(0.0, T, 3.0, 0.0, 3.0) == 0
        got = est.outputs()
        assert [got[k] for k in ("b1", "a1", "a2", "b2", "c")] == \
            [final[k] for k in ("b1", "a1", "a2", "b2", "c")]
        assert any("loaded from" in text for _, text in est.logged.messages)
    finally:
        est.close()
    path.write_text("{ corrupt")
    est = _Estimator(built_fmus[NAME], tmp_path, {"parameter_file": str(path)}, "third")
    try:
        assert est.initialization_status == FMI2_ERROR
        assert est.step(0.0, T, 3.0, 0.0, 3.0) == FMI2_ERROR
        assert any(str(path) in text and "cannot be read" in text
                   for _, text in est.logged.messages)
    finally:
        est.close()
