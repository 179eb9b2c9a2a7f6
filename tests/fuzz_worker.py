"""The fuzz worker of tests/integration/test_fuzz_fmus.py: one FMU's fuzz run, in a child process.

    python tests/fuzz_worker.py FMU OUT_JSON SCRATCH

fuzzes every input and parameter of the FMU through fmpy (hypothesis) and
writes every case and its outcome to OUT_JSON; test_fuzz_fmus.py starts one
such process per FMU, so a crash of the host fails that FMU's test instead of
taking pytest down, and judges the cases. The cases, their values and their
outcomes are described there.
"""

from __future__ import annotations

import json
import math
import os
import sys
from ctypes import byref, c_double, c_int, c_uint
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SPECIAL_REALS = (math.nan, math.inf, -math.inf, 1e300, -1e300, sys.float_info.max,
                 -sys.float_info.max, 1e20, -1e20)
SPECIAL_INTEGERS = (-1, -(2**31), 2**31 - 1)
SPECIAL_STRINGS = ("", "nan", "inf", "-1", "0 nan 0 0", "1e309 1 1 1", "x:y", "Z_ww=nan",
                   "M_uw=1e300", "100:nan", "1e300:2", "0 5 0 0; 0 5 0 0", "\u00e9\u4e2d",
                   "a" * 2000, "NOT_A_CHOICE", ";;;", "0 1e300 0 0")
# parameter_file names a file the estimator writes at terminate: fuzz it only
# with paths inside the worker's scratch directory (see _Fuzz.string_values).
FILE_PARAMETERS = {"parameter_file"}

EXAMPLES_PER_FMU = {"inputs": 300, "parameters": 150}  # hypothesis draws on top of the fixed values


def _worker(fmu_path: str, out_json: str, scratch: str) -> None:
    """Fuzz one FMU and write its cases: the whole run of the child process.

    Parameters
    ----------
    fmu_path : str
        The FMU.
    out_json : str
        Where the report goes (see :meth:`_Fuzz.report`).
    scratch : str
        A directory of the worker's own: its working directory and the home of
        the file parameters' values.
    """
    sys.path.insert(0, str(ROOT))
    os.chdir(scratch)
    fuzz = _Fuzz(fmu_path, scratch)
    # The cases share one interpreter (pythonfmu runs the slaves in this process),
    # so their order is part of what is exercised: the input instance is up before
    # the first parameter case, then fixed values, then hypothesis's draws.
    fuzz.open_input_instance()
    fuzz.fixed_values()
    fuzz.draw_parameters()
    fuzz.draw_inputs()
    fuzz.input_master.close()
    fuzz.report(out_json)


def _names_it(messages, name, value) -> bool:
    """Whether the log ``messages`` name the variable and, for a number, its value.

    Parameters
    ----------
    messages : list of str
        The FMU's log messages of the call that failed.
    name : str
        The variable.
    value : float, int or str
        The bad value (NaN matches a message saying "nan").

    Returns
    -------
    bool
    """
    text = "\n".join(messages)
    if name not in text:
        return False
    if isinstance(value, float):
        return repr(value) in text or (math.isnan(value) and "nan" in text)
    if isinstance(value, int):
        return str(value) in text
    return True


def _do_step(master, t: float) -> int:
    """One raw fmi2DoStep of 0.2 s of the component ``x`` at ``t``.

    Parameters
    ----------
    master : seasquirt.master.Master
        The one-component master of a case.
    t : float
        [s] the step's start.

    Returns
    -------
    int
        The fmi2Status: raw, since the master's own doStep raises on an error
        and a case must see the status of every step.
    """
    from seasquirt.fmpy_api import raw_functions

    instance = master.instances["x"]
    return raw_functions(instance.fmu)["fmi2DoStep"](instance.fmu.component, t, 0.2, 1)


def _raw_master_class():
    """A Master that hands each start value to the FMU unchecked, as a foreign host would.

    The project's master refuses a value outside the modelDescription's min/max or
    items before the FMU sees it; the fuzz is of the FMU's own guards.
    """
    from seasquirt.master import Master

    class RawMaster(Master):
        def _set_start(self, instance, name, value, *, variables, model_name):
            variable = variables[name]
            setter = {"Real": instance.fmu.setReal, "Integer": instance.fmu.setInteger,
                      "Boolean": instance.fmu.setBoolean,
                      "String": instance.fmu.setString}[variable.type]
            self._guarded(instance, f"fmi2Set{variable.type}({name})", self.experiment.start_time,
                          setter, [variable.valueReference], [value])

    return RawMaster


def _good_value(variable):
    """The input's start value (0 without one): what an input case restores.

    Parameters
    ----------
    variable : fmpy.model_description.ScalarVariable
        A Real or Integer input.

    Returns
    -------
    float or int
    """
    start = variable.start
    return float(start or 0.0) if variable.type == "Real" else int(start or 0)


def _strategies():
    """Hypothesis's settings and the values it draws, per type.

    Returns
    -------
    tuple
        The settings (``EXAMPLES_PER_FMU["parameters"]`` examples, derandomized,
        no database, every health check off) and the Real, Integer and String
        strategies: any float and huge magnitudes, any 32-bit integer, text
        without surrogates or NUL (which no C string carries).
    """
    from hypothesis import HealthCheck, settings, strategies as st

    fuzz_settings = settings(max_examples=EXAMPLES_PER_FMU["parameters"], deadline=None,
                             database=None, derandomize=True,
                             suppress_health_check=list(HealthCheck))
    real_values = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
        [s * 10.0 ** e for s in (1, -1) for e in (4, 6, 9, 12, 50, 200, 308)])
    integer_values = st.integers(-(2**31), 2**31 - 1)
    text_values = st.text(alphabet=st.characters(blacklist_categories=("Cs",),
                                                 blacklist_characters="\x00"), max_size=60)
    return fuzz_settings, real_values, integer_values, text_values


class _Fuzz:
    """One FMU's fuzz run in the worker: its variables, the cases so far, the input instance.

    Parameters
    ----------
    fmu_path : str
        The FMU.
    scratch : str
        The worker's scratch directory.
    """

    def __init__(self, fmu_path: str, scratch: str):
        from fmpy import read_model_description

        self.fmu_path = fmu_path
        self.scratch = scratch
        self.description = read_model_description(fmu_path)
        variables = self.description.modelVariables
        self.parameters = [v for v in variables if v.causality == "parameter"
                           and v.type in ("Real", "Integer", "String")]
        self.inputs = [v for v in variables if v.causality == "input"
                       and v.type in ("Real", "Integer")]
        self.outputs = [v for v in variables if v.causality == "output"
                        and v.type in ("Real", "Integer")]
        self.real_out = [v.valueReference for v in self.outputs if v.type == "Real"]
        self.int_out = [v.valueReference for v in self.outputs if v.type == "Integer"]
        self.cases = []
        self.input_master = None  # the long-lived instance of the input cases
        self.clock = 0  # steps the input instance has taken

    # -- the report ------------------------------------------------------------
    def record(self, kind, name, value, outcome, detail=""):
        """Add one case: ``kind`` "parameter" or "input", its outcome and why."""
        self.cases.append({"kind": kind, "variable": name, "value": repr(value),
                           "outcome": outcome, "detail": detail[:300]})

    def rejected(self, kind, name, value, error, calls) -> bool:
        """Whether a SimulationError is a rejection: fmi2Error from one of ``calls``
        naming the variable; records the failure when it is not."""
        if error.status != 3 or not error.call.startswith(calls):
            self.record(kind, name, value, "failure", f"{error.call} returned {error.status}")
        elif not _names_it(error.reasons, name, value):
            self.record(kind, name, value, "failure", "error without naming it: "
                        + " | ".join(error.reasons)[:200])
        else:
            return True
        return False

    def report(self, out_json: str) -> None:
        """Write the FMU's name, the variables fuzzed and every case to ``out_json``."""
        with open(out_json, "w") as stream:
            json.dump({"fmu": self.description.modelName,
                       "parameters": [v.name for v in self.parameters],
                       "inputs": [v.name for v in self.inputs], "cases": self.cases}, stream)

    # -- helpers -----------------------------------------------------------------
    def scenario(self, parameter_values):
        """A one-component scenario of this FMU, as ``x``, with ``parameter_values``."""
        from seasquirt.scenario import Component, Experiment, Scenario

        return Scenario("fuzz", "", Experiment(stop_time=100.0),
                        {"x": Component("x", self.fmu_path, parameter_values)}, (), ("x",),
                        None, "fuzz")

    def finite_outputs(self, fmu) -> list:
        """The (name, value) of every Real or Integer output of ``fmu`` that is not finite."""
        values = list(fmu.getReal(self.real_out)) if self.real_out else []
        values += list(fmu.getInteger(self.int_out)) if self.int_out else []
        ordered = ([o for o in self.outputs if o.type == "Real"]
                   + [o for o in self.outputs if o.type == "Integer"])
        return [(o.name, v) for o, v in zip(ordered, values) if not math.isfinite(v)]

    def string_values(self, variable):
        """The fixed String values: garbage, or for a file parameter paths in the scratch
        directory (a corrupt file, a directory, a missing folder), never elsewhere."""
        if variable.name in FILE_PARAMETERS:
            corrupt = Path(self.scratch) / "corrupt.json"
            corrupt.write_text("{not json")
            return (str(corrupt), self.scratch, str(Path(self.scratch) / "missing" / "p.json"))
        return SPECIAL_STRINGS

    # -- parameters: a fresh instance per case -----------------------------------
    def parameter_case(self, variable, value) -> None:
        """Instantiate with ``variable`` = ``value``, initialize, step 5 times; record it."""
        from seasquirt.master import SimulationError

        name = variable.name
        try:
            master = _raw_master_class()(self.scenario({name: value}))
        except SimulationError as error:  # the setter rejected it (and freed the instance)
            if self.rejected("parameter", name, value, error, "fmi2Set"):
                self.record("parameter", name, value, "rejected")
            return
        except Exception as error:  # noqa: BLE001 - the host must survive: record it
            self.record("parameter", name, value, "failure", f"instantiate raised {error!r}")
            return
        try:
            self._initialize_and_step(master, name, value)
        except Exception as error:  # noqa: BLE001
            self.record("parameter", name, value, "failure", f"raised {error!r}")
        finally:
            master.close()

    def _initialize_and_step(self, master, name, value) -> None:
        """The rest of a parameter case once the value is set: a rejection at
        fmi2ExitInitializationMode must leave every doStep an fmi2Error."""
        from seasquirt.master import SimulationError

        try:
            master.initialize()
        except SimulationError as error:
            if self.rejected("parameter", name, value, error, "fmi2ExitInitializationMode"):
                statuses = [_do_step(master, 0.2 * n) for n in range(2)]
                if statuses == [3, 3]:
                    self.record("parameter", name, value, "rejected")
                else:
                    self.record("parameter", name, value, "failure",
                                f"steps after a failed initialization: {statuses}")
            return
        statuses = [_do_step(master, 0.2 * n) for n in range(5)]
        bad = self.finite_outputs(master.instances["x"].fmu)
        if bad:
            self.record("parameter", name, value, "failure", f"non-finite outputs {bad[:3]}")
        elif all(s <= 1 for s in statuses):
            self.record("parameter", name, value, "accepted")
        else:
            self.record("parameter", name, value, "failure", f"statuses {statuses}")

    # -- inputs: one long-lived instance ---------------------------------------
    def open_input_instance(self) -> None:
        """Instantiate with the defaults, initialize and take 3 steps: the input cases'
        instance, so a case also checks it steps on after a bad input."""
        from seasquirt.master import Master

        self.input_master = Master(self.scenario({}))
        self.input_master.initialize()
        for _ in range(3):
            _do_step(self.input_master, 0.2 * self.clock)
            self.clock += 1

    def input_case(self, variable, value) -> None:
        """Set ``variable`` = ``value`` raw, step, restore a good value, step twice; record it."""
        from seasquirt.fmpy_api import raw_functions

        name = variable.name
        vr = [variable.valueReference]
        mark = len(self.input_master.log)
        fmu = self.input_master.instances["x"].fmu
        functions = raw_functions(fmu)
        try:
            setter = fmu.setReal if variable.type == "Real" else fmu.setInteger
            # Raw, so the status comes back instead of an exception from fmpy.
            raw = functions["fmi2SetReal" if variable.type == "Real" else "fmi2SetInteger"]
            array = (c_double if variable.type == "Real" else c_int)(value)
            status = raw(fmu.component, (c_uint * 1)(*vr), 1, byref(array))
            if status <= 1:
                status = _do_step(self.input_master, 0.2 * self.clock)
                self.clock += 1
            bad = self.finite_outputs(fmu)
            setter(vr, [_good_value(variable)])
            after = [_do_step(self.input_master, 0.2 * (self.clock + k)) for k in range(2)]
            self.clock += 2
            bad += self.finite_outputs(fmu)
            self._record_input(name, value, status, after, bad, self.input_master.log[mark:])
        except Exception as error:  # noqa: BLE001
            self.record("input", name, value, "failure", f"raised {error!r}")

    def _record_input(self, name, value, status, after, bad, log) -> None:
        """The outcome of an input case from the set-and-step ``status``, the statuses
        ``after`` the restore, the non-finite outputs ``bad`` and the case's ``log``."""
        if bad:
            self.record("input", name, value, "failure", f"non-finite outputs {bad[:3]}")
        elif any(s > 1 for s in after):
            self.record("input", name, value, "failure", f"no recovery: statuses {after}")
        elif status <= 1:
            self.record("input", name, value, "accepted")
        elif status == 3 and _names_it([r.message for r in log], name, value):
            self.record("input", name, value, "rejected")
        else:
            self.record("input", name, value, "failure",
                        f"status {status}: " + " | ".join(r.message for r in log)[:200])

    # -- the values ----------------------------------------------------------------
    def fixed_values(self) -> None:
        """Every parameter, then every input, with every fixed value of its type."""
        for variable in self.parameters:
            values = {"Real": SPECIAL_REALS, "Integer": SPECIAL_INTEGERS}.get(variable.type) \
                or self.string_values(variable)
            for value in values:
                self.parameter_case(variable, value)
        for variable in self.inputs:
            for value in (SPECIAL_REALS if variable.type == "Real" else SPECIAL_INTEGERS):
                self.input_case(variable, value)

    # With derandomize=True hypothesis seeds each test from the text of its source,
    # decorators included: the two tests below keep the names, the decorators and
    # the indentation they were first written with, so they draw the same values.
    def draw_parameters(self) -> None:
        """Hypothesis draws of a parameter (not a file parameter) and a value of its type."""
        from hypothesis import given, strategies as st

        fuzz_settings, real_values, integer_values, text_values = _strategies()
        fuzzable = [v for v in self.parameters if v.name not in FILE_PARAMETERS]
        parameter_case = self.parameter_case
        if not fuzzable:
            return

        @fuzz_settings
        @given(st.data())
        def fuzz_parameters(data):
            variable = data.draw(st.sampled_from(fuzzable))
            value = data.draw({"Real": real_values, "Integer": integer_values}
                              .get(variable.type, text_values))
            parameter_case(variable, value)
        fuzz_parameters()

    def draw_inputs(self) -> None:
        """Hypothesis draws of an input and a value of its type."""
        from hypothesis import given, settings, strategies as st

        fuzz_settings, real_values, integer_values, _ = _strategies()
        inputs, input_case = self.inputs, self.input_case
        if not inputs:
            return

        @settings(fuzz_settings, max_examples=EXAMPLES_PER_FMU["inputs"])
        @given(st.data())
        def fuzz_inputs(data):
            variable = data.draw(st.sampled_from(inputs))
            value = data.draw(real_values if variable.type == "Real" else integer_values)
            input_case(variable, value)
        fuzz_inputs()


if __name__ == "__main__":
    _worker(sys.argv[1], sys.argv[2], sys.argv[3])
