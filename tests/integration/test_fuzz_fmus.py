"""Fuzz every input and parameter of every built FMU through fmpy (hypothesis).

Each FMU is fuzzed in its own child process (this file run as a script), so a
crash of the host (a segfault in a pythonfmu library, an abort) fails the test
with the child's exit status instead of taking pytest down. The variables are
read from each FMU's modelDescription, so a new port or parameter is covered
without touching this file.

A case is one variable set to one bad value:

- parameters: a fresh instance with the value set before initialization, then
  5 steps of 0.2 s; inputs: one long-lived instance per FMU, the value set
  before a doStep, then the input restored to a good value and 2 more steps;
- values: NaN, +-inf, +-1e300, +-DBL_MAX, +-1e20 and out-of-range magnitudes,
  then hypothesis draws (any float; Integer extremes; String garbage). Every
  variable gets the fixed values (``SPECIAL_REALS``) whatever hypothesis draws.

Outcome of a case:

``rejected`` fmi2Error from the call that received the value (its fmi2Set<Type>)
             or, for a parameter that fails only in combination, from
             fmi2ExitInitializationMode, with a log message naming the variable
             (and, for numbers, the value); a rejected parameter's instance then
             answers every doStep with fmi2Error, a rejected input's instance kept
             its last good value and steps on normally once the input is good;
``accepted`` every doStep OK and every Real/Integer output finite: a value the
             FMU handles (thrusts saturate, angles wrap, ...);
``failure``  anything else: fmi2Fatal or fmi2Discard, an exception in the host, a
             non-finite output, an error whose message does not name the variable.

No NaN reaches an output in either good outcome: outputs are read and checked
after every case.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.integration

SPECIAL_REALS = (math.nan, math.inf, -math.inf, 1e300, -1e300, sys.float_info.max,
                 -sys.float_info.max, 1e20, -1e20)
SPECIAL_INTEGERS = (-1, -(2**31), 2**31 - 1)
SPECIAL_STRINGS = ("", "nan", "inf", "-1", "0 nan 0 0", "1e309 1 1 1", "x:y", "Z_ww=nan",
                   "M_uw=1e300", "100:nan", "1e300:2", "0 5 0 0; 0 5 0 0", "\u00e9\u4e2d",
                   "a" * 2000, "NOT_A_CHOICE", ";;;", "0 1e300 0 0")
# parameter_file names a file the estimator writes at terminate: fuzz it only
# with paths inside the worker's scratch directory (see _string_values).
FILE_PARAMETERS = {"parameter_file"}

EXAMPLES_PER_FMU = {"inputs": 300, "parameters": 150}  # hypothesis draws on top of the fixed values
WORKER_TIMEOUT = 240  # [s]


# -- worker (child process) ----------------------------------------------------
def _worker(fmu_path: str, out_json: str, scratch: str) -> None:
    sys.path.insert(0, str(ROOT))
    from ctypes import byref, c_double, c_int, c_uint

    import numpy as np
    from fmpy import read_model_description
    from hypothesis import HealthCheck, given, settings, strategies as st

    from seasquirt.fmpy_api import raw_functions
    from seasquirt.master import Master, SimulationError
    from seasquirt.scenario import Component, Experiment, Scenario

    os.chdir(scratch)
    description = read_model_description(fmu_path)
    variables = {v.name: v for v in description.modelVariables}
    parameters = [v for v in description.modelVariables if v.causality == "parameter"
                  and v.type in ("Real", "Integer", "String")]
    inputs = [v for v in description.modelVariables if v.causality == "input"
              and v.type in ("Real", "Integer")]
    outputs = [v for v in description.modelVariables if v.causality == "output"
               and v.type in ("Real", "Integer")]
    real_out = [v.valueReference for v in outputs if v.type == "Real"]
    int_out = [v.valueReference for v in outputs if v.type == "Integer"]
    cases = []

    def scenario(parameter_values):
        return Scenario("fuzz", "", Experiment(stop_time=100.0),
                        {"x": Component("x", fmu_path, parameter_values)}, (), ("x",), None,
                        "fuzz")

    def finite_outputs(fmu):
        values = list(fmu.getReal(real_out)) if real_out else []
        values += list(fmu.getInteger(int_out)) if int_out else []
        bad = [(o.name, v) for o, v in zip([o for o in outputs if o.type == "Real"]
                                           + [o for o in outputs if o.type == "Integer"],
                                           values) if not math.isfinite(v)]
        return bad

    def names_it(messages, name, value):
        text = "\n".join(messages)
        if name not in text:
            return False
        if isinstance(value, float):
            return repr(value) in text or (math.isnan(value) and "nan" in text)
        if isinstance(value, int):
            return str(value) in text
        return True

    def do_step(master, t):
        instance = master.instances["x"]
        return raw_functions(instance.fmu)["fmi2DoStep"](instance.fmu.component, t, 0.2, 1)

    def record(kind, name, value, outcome, detail=""):
        cases.append({"kind": kind, "variable": name, "value": repr(value),
                      "outcome": outcome, "detail": detail[:300]})

    def rejected(kind, name, value, error, calls):
        """Record a SimulationError: fmi2Error from one of ``calls`` naming the variable."""
        if error.status != 3 or not error.call.startswith(calls):
            record(kind, name, value, "failure", f"{error.call} returned {error.status}")
        elif not names_it(error.reasons, name, value):
            record(kind, name, value, "failure", "error without naming it: "
                   + " | ".join(error.reasons)[:200])
        else:
            return True
        return False

    def parameter_case(variable, value):
        name = variable.name
        try:
            master = Master(scenario({name: value}))
        except SimulationError as error:  # the setter rejected it (and freed the instance)
            if rejected("parameter", name, value, error, "fmi2Set"):
                record("parameter", name, value, "rejected")
            return
        except Exception as error:  # noqa: BLE001 - the host must survive: record it
            record("parameter", name, value, "failure", f"instantiate raised {error!r}")
            return
        try:
            try:
                master.initialize()
            except SimulationError as error:
                if rejected("parameter", name, value, error, "fmi2ExitInitializationMode"):
                    statuses = [do_step(master, 0.2 * n) for n in range(2)]
                    if statuses == [3, 3]:
                        record("parameter", name, value, "rejected")
                    else:
                        record("parameter", name, value, "failure",
                               f"steps after a failed initialization: {statuses}")
                return
            statuses = [do_step(master, 0.2 * n) for n in range(5)]
            bad = finite_outputs(master.instances["x"].fmu)
            if bad:
                record("parameter", name, value, "failure", f"non-finite outputs {bad[:3]}")
            elif all(s <= 1 for s in statuses):
                record("parameter", name, value, "accepted")
            else:
                record("parameter", name, value, "failure", f"statuses {statuses}")
        except Exception as error:  # noqa: BLE001
            record("parameter", name, value, "failure", f"raised {error!r}")
        finally:
            master.close()

    input_master = Master(scenario({}))
    input_master.initialize()
    input_fmu = input_master.instances["x"].fmu
    clock = [0]
    for _ in range(3):
        do_step(input_master, 0.2 * clock[0])
        clock[0] += 1

    def good_value(variable):
        start = variable.start
        return float(start or 0.0) if variable.type == "Real" else int(start or 0)

    def input_case(variable, value):
        name = variable.name
        vr = [variable.valueReference]
        mark = len(input_master.log)
        functions = raw_functions(input_fmu)
        try:
            setter = input_fmu.setReal if variable.type == "Real" else input_fmu.setInteger
            raw = functions["fmi2SetReal" if variable.type == "Real" else "fmi2SetInteger"]
            array = (c_double if variable.type == "Real" else c_int)(value)
            status = raw(input_fmu.component, (c_uint * 1)(*vr), 1, byref(array))
            if status <= 1:
                status = do_step(input_master, 0.2 * clock[0])
                clock[0] += 1
            bad = finite_outputs(input_fmu)
            setter(vr, [good_value(variable)])
            after = [do_step(input_master, 0.2 * (clock[0] + k)) for k in range(2)]
            clock[0] += 2
            bad += finite_outputs(input_fmu)
            log = input_master.log[mark:]
            if bad:
                record("input", name, value, "failure", f"non-finite outputs {bad[:3]}")
            elif any(s > 1 for s in after):
                record("input", name, value, "failure", f"no recovery: statuses {after}")
            elif status <= 1:
                record("input", name, value, "accepted")
            elif status == 3 and names_it([r.message for r in log], name, value):
                record("input", name, value, "rejected")
            else:
                record("input", name, value, "failure",
                       f"status {status}: " + " | ".join(r.message for r in log)[:200])
        except Exception as error:  # noqa: BLE001
            record("input", name, value, "failure", f"raised {error!r}")

    def string_values(variable):
        if variable.name in FILE_PARAMETERS:
            corrupt = Path(scratch) / "corrupt.json"
            corrupt.write_text("{not json")
            return (str(corrupt), scratch, str(Path(scratch) / "missing" / "p.json"))
        return SPECIAL_STRINGS

    # Fixed values for every variable.
    for variable in parameters:
        values = {"Real": SPECIAL_REALS, "Integer": SPECIAL_INTEGERS}.get(variable.type) \
            or string_values(variable)
        for value in values:
            parameter_case(variable, value)
    for variable in inputs:
        for value in (SPECIAL_REALS if variable.type == "Real" else SPECIAL_INTEGERS):
            input_case(variable, value)

    # Hypothesis draws on top.
    fuzz_settings = settings(max_examples=EXAMPLES_PER_FMU["parameters"], deadline=None,
                             database=None, derandomize=True,
                             suppress_health_check=list(HealthCheck))
    real_values = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
        [s * 10.0 ** e for s in (1, -1) for e in (4, 6, 9, 12, 50, 200, 308)])
    integer_values = st.integers(-(2**31), 2**31 - 1)
    text_values = st.text(alphabet=st.characters(blacklist_categories=("Cs",),
                                                 blacklist_characters="\x00"), max_size=60)

    fuzzable = [v for v in parameters if v.name not in FILE_PARAMETERS]
    if fuzzable:
        @fuzz_settings
        @given(st.data())
        def fuzz_parameters(data):
            variable = data.draw(st.sampled_from(fuzzable))
            value = data.draw({"Real": real_values, "Integer": integer_values}
                              .get(variable.type, text_values))
            parameter_case(variable, value)
        fuzz_parameters()

    if inputs:
        @settings(fuzz_settings, max_examples=EXAMPLES_PER_FMU["inputs"])
        @given(st.data())
        def fuzz_inputs(data):
            variable = data.draw(st.sampled_from(inputs))
            value = data.draw(real_values if variable.type == "Real" else integer_values)
            input_case(variable, value)
        fuzz_inputs()
    input_master.close()
    with open(out_json, "w") as stream:
        json.dump({"fmu": description.modelName, "parameters": [v.name for v in parameters],
                   "inputs": [v.name for v in inputs], "cases": cases}, stream)
    del variables, np


# -- tests (parent process) ----------------------------------------------------
# Defects found in others' FMUs: (model, kind, variable) -> reason. A test whose
# only failures are listed here is an xfail naming the owner.
# Every defect the first fuzz run found (plant parameters overflowing the six-dof
# state or failing unnamed, estimator and controller time parameters overflowing
# sample counts) is fixed by range checks at the set; none is expected now.
KNOWN_DEFECTS: dict = {}


@pytest.fixture(scope="module")
def fuzz_results(built_fmus, tmp_path_factory):
    """Run one worker per FMU, two at a time; {model: (returncode, result|None, stderr)}."""
    scratch_root = tmp_path_factory.mktemp("fuzz")
    pending = sorted(built_fmus.items())
    running, results = [], {}
    started = time.perf_counter()
    while pending or running:
        while pending and len(running) < 2:
            model, path = pending.pop(0)
            scratch = scratch_root / model
            scratch.mkdir()
            out = scratch / "result.json"
            process = subprocess.Popen(
                [sys.executable, __file__, str(path), str(out), str(scratch)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=scratch)
            running.append((model, process, out))
        model, process, out = running.pop(0)
        try:
            _, stderr = process.communicate(timeout=WORKER_TIMEOUT)
        except subprocess.TimeoutExpired:
            process.kill()
            _, stderr = process.communicate()
        result = json.loads(out.read_text()) if out.exists() else None
        results[model] = (process.returncode, result, stderr[-3000:])
    results["_wall"] = time.perf_counter() - started
    return results


def _models():
    sys.path.insert(0, str(ROOT))
    import build_fmus
    return sorted(spec.model_name for spec in build_fmus.discover())


@pytest.mark.parametrize("model", _models())
def test_fuzz_every_variable(fuzz_results, model):
    returncode, result, stderr = fuzz_results[model]
    assert returncode == 0 and result is not None, \
        f"the fuzz host of {model} died (exit status {returncode}):\n{stderr}"
    cases = result["cases"]
    counts = {}
    for case in cases:
        counts[case["outcome"]] = counts.get(case["outcome"], 0) + 1
    print(f"{model}: {len(cases)} cases {counts}")
    covered = {(c["kind"], c["variable"]) for c in cases}
    for name in result["parameters"]:
        assert ("parameter", name) in covered
    for name in result["inputs"]:
        assert ("input", name) in covered
    # Every non-finite Real must be rejected, never accepted silently.
    for case in cases:
        if case["value"] in ("nan", "inf", "-inf") and case["outcome"] == "accepted":
            case["outcome"] = "failure"
            case["detail"] = "non-finite value accepted without an error"
    failures = [c for c in cases if c["outcome"] == "failure"]
    unknown = [c for c in failures
               if (model, c["kind"], c["variable"]) not in KNOWN_DEFECTS]
    assert not unknown, f"{model}: {len(unknown)} failing case(s), e.g.\n" + "\n".join(
        f"  {c['kind']} {c['variable']} = {c['value']}: {c['detail']}" for c in unknown[:15])
    if failures:
        reasons = sorted({KNOWN_DEFECTS[(model, c["kind"], c["variable"])] for c in failures})
        pytest.xfail(f"{model}: {len(failures)} known failing case(s): " + "; ".join(reasons))


if __name__ == "__main__":
    _worker(sys.argv[1], sys.argv[2], sys.argv[3])
