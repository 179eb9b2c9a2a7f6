"""The FMI 3.0 twins: validation, types, statuses, checkpoints, and the autonomous mission.

The closed loop is flown with fmpy's FMI 3.0 API (``FMU3Slave``) by a
Gauss-Seidel loop written here, from the scenario file read with tomllib: the
scenario's order, parameters (a table's text as ``<name>_text``, a choice as
its Enumeration item through fmi3SetInt64), seeds (seasquirt's per-component
seed rule) and connections (``a.* -> b.*`` pairing outputs with inputs of the
same name, explicit ones overriding). Nothing of seasquirt's master runs it,
yet it must give the FMI 2.0 run of ``seasquirt run autonomous`` bit for bit:
the twins run the same slave code through the same FMI 2.0 runtime, and a
Float64 crosses both interfaces as the same double.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tomllib
import zipfile
from pathlib import Path
from xml.etree.ElementTree import fromstring

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import seasquirt
from seasquirt import build
from seasquirt.fmi3_build import build_one_fmi3, fmi3_dir
from seasquirt.run import run_scenario
from seasquirt.scenario import component_seed, load_scenario

pytestmark = pytest.mark.integration

MODELS = sorted(spec.model_name for spec in build.discover())
SCENARIO = Path(seasquirt.__file__).resolve().parent / "scenarios" / "autonomous.toml"
OK, ERROR, FATAL = 0, 3, 4  # fmi3Status
_SETTERS = {"Float64": "setFloat64", "Int32": "setInt32", "Boolean": "setBoolean",
            "String": "setString", "Enumeration": "setInt64", "UInt64": "setUInt64"}
_GETTERS = {"Float64": "getFloat64", "Int32": "getInt32", "Boolean": "getBoolean"}


@pytest.fixture(scope="module")
def fmi3_fmus(built_fmus):
    """{model_name: Path} of the FMI 3.0 twins of the session's FMI 2.0 FMUs."""
    specs = {spec.model_name: spec for spec in build.discover()}
    folder = fmi3_dir(next(iter(built_fmus.values())).parent)
    return {name: build_one_fmi3(specs[name], path, folder) for name, path in built_fmus.items()}


class Fmu3:
    """One FMU3Slave instance with name lookups and its log, instantiated."""

    def __init__(self, path: Path, name: str, unzipped: str | None = None):
        self.description = read_model_description(str(path))
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.unzipped = unzipped or extract(str(path))
        self.messages = []
        self.fmu = FMU3Slave(guid=self.description.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, environment, status, category, message):
        self.messages.append((status, message.decode()))

    def status(self, function, *args) -> int:
        """The fmi3Status of one call (fmpy raises on Error and Fatal)."""
        try:
            function(*args)
        except FMICallException as error:
            return error.status
        return OK

    def set(self, name, value):
        """Set ``value`` (an item name for an Enumeration) by name; the call's status."""
        variable = self.variables[name]
        if variable.type == "Enumeration" and isinstance(value, str):
            value = next(int(i.value) for i in variable.declaredType.items if i.name == value)
        setter = getattr(self.fmu, _SETTERS[variable.type])
        return self.status(setter, [variable.valueReference], [value])

    def errors(self):
        return [text for level, text in self.messages if level >= ERROR]


def _connections(scenario: dict, fmus: dict) -> list:
    """(source component, output, target component, input) as the scenario wires them."""
    explicit = [(c["from"].split("."), c["to"].split(".")) for c in scenario["connections"]
                if not c["from"].endswith(".*")]
    targets = {tuple(target) for _, target in explicit}
    wired = []
    for c in scenario["connections"]:
        if c["from"].endswith(".*"):
            source, target = c["from"][:-2], c["to"][:-2]
            inputs = {n for n, v in fmus[target].variables.items() if v.causality == "input"}
            wired += [(source, n, target, n) for n, v in fmus[source].variables.items()
                      if v.causality == "output" and n in inputs and (target, n) not in targets]
    return wired + [(s[0], s[1], t[0], t[1]) for s, t in explicit]


class ClosedLoop:
    """The autonomous scenario's components as FMI 3.0 instances, stepped Gauss-Seidel."""

    def __init__(self, fmi3_fmus: dict, unzipped: dict | None = None):
        self.scenario = tomllib.loads(SCENARIO.read_text())
        experiment = self.scenario["experiment"]
        self.h, self.order = experiment["step_size"], self.scenario["order"]
        self.fmus = {}
        for name in self.order:
            component = self.scenario["components"][name]
            fmu = Fmu3(fmi3_fmus[component["fmu"]], name,
                       (unzipped or {}).get(component["fmu"]))
            parameters = dict(component.get("parameters", {}))
            if "seed" in fmu.variables:
                parameters.setdefault("seed", component_seed(experiment["seed"], name))
            if "sample_time" in fmu.variables:
                parameters.setdefault("sample_time", self.h)
            for key, value in parameters.items():
                if isinstance(value, str) and f"{key}_text" in fmu.variables:
                    key = f"{key}_text"  # a table's text form; its name is the array's
                assert fmu.set(key, value) == OK, (name, key, fmu.errors())
            self.fmus[name] = fmu
        self.values = {}  # (component, output) -> value
        self.inputs = {name: [] for name in self.order}
        for source, output, target, input_ in _connections(self.scenario, self.fmus):
            self.inputs[target].append((self.fmus[target].variables[input_], (source, output)))

    def initialize(self, stop_time: float):
        for fmu in self.fmus.values():
            fmu.fmu.enterInitializationMode(startTime=0.0, stopTime=stop_time)
            fmu.fmu.exitInitializationMode()
        for name in self.order:
            self._read(name)

    def _read(self, name):
        for variable in self.fmus[name].description.modelVariables:
            if variable.causality == "output":
                getter = getattr(self.fmus[name].fmu, _GETTERS[variable.type])
                self.values[(name, variable.name)] = getter([variable.valueReference])[0]

    def step(self, n: int):
        t = n * self.h  # the master's t0 + n h
        for name in self.order:
            fmu = self.fmus[name].fmu
            for variable, source in self.inputs[name]:
                getattr(fmu, _SETTERS[variable.type])([variable.valueReference],
                                                      [self.values[source]])
            fmu.doStep(t, self.h)
            self._read(name)

    def fly(self, first: int, last: int) -> dict:
        """Steps first ... last - 1; rows as the master records them (plant before, rest after)."""
        rows = {}
        for n in range(first, last):
            before = {k: v for k, v in self.values.items() if k[0] == "plant"}
            self.step(n)
            rows[n] = {**{k: v for k, v in self.values.items() if k[0] != "plant"}, **before}
        return rows

    def close(self):
        for fmu in self.fmus.values():
            fmu.fmu.terminate()
            fmu.fmu.freeInstance()


def test_every_fmi3_fmu_validates_clean(fmi3_fmus):
    assert sorted(fmi3_fmus) == MODELS
    problems = {name: validate_fmu(str(path)) for name, path in fmi3_fmus.items()}
    assert problems == {name: [] for name in MODELS}


def test_each_fmi2_variable_has_its_fmi3_counterpart(built_fmus, fmi3_fmus):
    """Same names, descriptions, units, causalities and starts; a table's cells in its array."""
    for name in MODELS:
        fmi2 = read_model_description(str(built_fmus[name])).modelVariables
        fmi3 = {v.name: v for v in read_model_description(str(fmi3_fmus[name])).modelVariables}
        assert fmi3["time"].causality == "independent"
        arrays = {n: v for n, v in fmi3.items() if v.dimensions}
        cells = {}
        for array in arrays.values():  # a row count's start gives the first dimension
            starts = array.start.split() if isinstance(array.start, str) else list(array.start)
            assert len(starts) == math.prod(array.shape), array.name
        for variable in fmi2:
            if "[" in variable.name:
                stem = variable.name.split("[")[0]
                cells.setdefault(stem, []).append(variable)
                continue
            twin = fmi3.get(f"{variable.name}_text") or fmi3[variable.name]  # a table's text
            assert twin.description == variable.description, variable.name
            counts = {d.valueReference for a in arrays.values() for d in a.dimensions}
            structural = twin.valueReference in counts  # a table's row count
            assert (twin.causality, twin.variability) == (
                "structuralParameter" if structural else variable.causality,
                variable.variability)
            expected = ("UInt64",) if structural else {
                "Real": "Float64", "Integer": ("Int32", "Enumeration"), "Boolean": "Boolean",
                "String": "String"}[variable.type]
            assert twin.type in expected, variable.name
            assert (twin.unit or "") == (variable.unit or ""), variable.name
            if twin.type == "Enumeration":  # the FMI 2.0 Integer 1..n names the items
                legend = ", ".join(f"{i.value} = {i.name}" for i in twin.declaredType.items)
                assert f"({legend})" in variable.description, variable.name
            if variable.causality in ("parameter", "input") and variable.type == "Boolean":
                assert str(twin.start).lower() == str(variable.start).lower(), variable.name
            elif variable.causality in ("parameter", "input") and variable.type != "String":
                # pythonfmu writes an FMI 2.0 Real start with 16 digits, not always the
                # double's shortest round-trip text (yaw_rate_quantization); FMI 3.0's is that
                assert float(twin.start) == pytest.approx(float(variable.start), rel=1e-15,
                                                          abs=0), variable.name
        for stem, members in cells.items():  # the FMI 2.0 cells in use, in order
            array = arrays[stem]
            starts = array.start.split() if isinstance(array.start, str) else list(array.start)
            assert [float(s) for s in starts] == [float(m.start)
                                                  for m in members[:len(starts)]], stem
    schedule = {v.name: v for v in
                read_model_description(str(fmi3_fmus["MissionSchedule"])).modelVariables}
    rows, columns = schedule["schedule"].dimensions
    assert rows.valueReference == schedule["schedule_rows"].valueReference
    assert int(columns.start) == 4 and schedule["schedule"].shape == (4, 4)  # 4 default rows
    assert schedule["schedule_rows"].type == "UInt64"
    with zipfile.ZipFile(fmi3_fmus["MissionSchedule"]) as archive:  # fmpy reads no UInt64 max
        count = fromstring(archive.read("modelDescription.xml")).find(
            "ModelVariables/UInt64[@name='schedule_rows']")
    assert (count.get("min"), count.get("max")) == ("0", "64")


def test_closed_loop_under_fmu3slave_matches_the_fmi2_run_bit_for_bit(built_fmus, fmi3_fmus):
    scenario = load_scenario("autonomous")
    stop = scenario.experiment.stop_time
    reference = run_scenario(scenario, fmu_dir=next(iter(built_fmus.values())).parent,
                             plot=False)
    assert reference.error is None
    result = reference.result
    loop = ClosedLoop(fmi3_fmus)
    try:
        loop.initialize(stop)
        steps = len(result.time)
        rows = loop.fly(0, steps)
    finally:
        loop.close()
    assert steps == round(stop / loop.h) == 2400
    compared = 0
    for column in result.names:
        component, output = column.split(".", 1)
        ours = np.array([float(rows[n][(component, output)]) for n in range(steps)])
        theirs = result[column]
        assert np.array_equal(ours, theirs, equal_nan=True), (
            column, float(np.nanmax(np.abs(ours - theirs))))
        compared += 1
    # the master records every output of every component (Float64, Boolean and Int32 ones)
    assert compared == len(rows[0]) == 77


def test_a_nan_input_is_fmi3_error_naming_the_variable(fmi3_fmus):
    for model, name in (("PolePlacementController", "measurement"),
                        ("SeaSquirtEstimator", "measurement"),
                        ("SeaSquirtPlant", "thrust_vertical")):
        fmu = Fmu3(fmi3_fmus[model], "nan")
        fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        assert fmu.set(name, math.nan) == ERROR
        assert f"input {name} = nan is not finite; keeping 0.0" in fmu.errors()
        assert fmu.status(fmu.fmu.doStep, 0.0, 0.2) == OK  # the last good value was kept
        fmu.fmu.terminate()
        fmu.fmu.freeInstance()


def test_enumerations_go_through_int64_and_a_wrong_call_is_error_never_fatal(fmi3_fmus):
    fmu = Fmu3(fmi3_fmus["PolePlacementController"], "enum")
    channel = fmu.variables["channel"]
    assert channel.type == "Enumeration" and channel.declaredType.name == "Channel"
    assert [i.name for i in channel.declaredType.items] == ["depth", "heading"]
    assert fmu.set("channel", "heading") == OK
    assert fmu.fmu.getInt64([channel.valueReference]) == [2]
    assert fmu.set("channel", 7) == ERROR
    assert ("parameter channel = 7 is not one of 1 (depth), 2 (heading); keeping 'heading'"
            in fmu.errors())
    calls = [(fmu.fmu.setInt32, [channel.valueReference], [1]),  # an Enumeration is Int64
             (fmu.fmu.setFloat64, [fmu.variables["robust_active"].valueReference], [1.0]),
             (fmu.fmu.setFloat64, [99999], [1.0]),
             (fmu.fmu.setFloat32, [channel.valueReference], [1.0])]
    assert [fmu.status(f, vr, v) for f, vr, v in calls] == [ERROR] * 4
    errors = fmu.errors()
    assert any("fmi3SetInt32: channel" in e and "fmi3SetInt64" in e for e in errors)
    assert any(e.startswith("fmi3SetFloat64: robust_active") for e in errors)
    assert any("no variable has value reference 99999" in e for e in errors)
    assert not [level for level, _ in fmu.messages if level == FATAL]
    fmu.fmu.freeInstance()


def test_the_schedule_is_a_float64_array_of_its_structural_row_count(fmi3_fmus):
    fmu = Fmu3(fmi3_fmus["MissionSchedule"], "array")
    vr = {name: v.valueReference for name, v in fmu.variables.items()}
    rows = [0.0, 5.0, 0.0, 0.0, 10.0, 7.0, 30.0, 1.5]  # [s, ft, deg, lbf] two rows
    assert fmu.fmu.getFloat64([vr["schedule"]], nValues=16)[4:8] == [20.0, 6.0, 0.0, 0.0]
    fmu.fmu.enterConfigurationMode()
    assert fmu.set("schedule_rows", 2) == OK
    fmu.fmu.exitConfigurationMode()
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], rows) == OK
    assert fmu.fmu.getFloat64([vr["schedule"]], nValues=8) == rows
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], rows + [0.0] * 8) == ERROR
    assert "fmi3SetFloat64: nValues = 16, but the 1 variables have 8 elements" in fmu.errors()
    fmu.fmu.enterInitializationMode(startTime=0.0)
    fmu.fmu.exitInitializationMode()
    fmu.fmu.doStep(10.0, 0.2)
    outputs = [vr["depth_command"], vr["heading_command"], vr["speed_command"]]
    assert fmu.fmu.getFloat64(outputs) == [7.0, 30.0, 1.5]  # the second row
    assert fmu.fmu.getFloat64([vr["time"], vr["depth_command"]]) == [10.2, 7.0]
    bad = rows[:4] + [-1.0] + rows[5:]  # row 2 at t = -1 s: the cell is named
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], bad) == ERROR
    assert any(e.startswith("parameter schedule[2,1] = -1.0 is outside") for e in fmu.errors())
    assert fmu.set("schedule_rows", 65) == ERROR  # the FMI 2.0 form holds 64 rows
    assert any(e.startswith("parameter schedule_rows = 65 is outside") for e in fmu.errors())
    fmu.fmu.terminate()
    fmu.fmu.freeInstance()


def test_a_checkpoint_through_fmi3_resumes_bit_identically(fmi3_fmus):
    stop, cut = 120.0, 250  # [s], the step after which the state is saved
    steps = round(stop / 0.2)
    loop = ClosedLoop(fmi3_fmus)
    loop.initialize(stop)
    first = loop.fly(0, cut)
    saved = {}
    for name, fmu in loop.fmus.items():
        state = fmu.fmu.getFMUState()
        saved[name] = fmu.fmu.serializeFMUState(state)
        fmu.fmu.freeFMUState(state)
    values = dict(loop.values)
    uninterrupted = loop.fly(cut, steps)
    unzipped = {name: fmu.unzipped for name, fmu in loop.fmus.items()}
    loop.close()
    resumed = ClosedLoop(fmi3_fmus, {loop.scenario["components"][n]["fmu"]: d
                                     for n, d in unzipped.items()})
    resumed.initialize(stop)
    for name, fmu in resumed.fmus.items():
        fmu.fmu.setFMUState(fmu.fmu.deserializeFMUState(saved[name]))
    resumed.values = values  # the master's checkpoint holds the connection values too
    again = resumed.fly(cut, steps)
    resumed.close()
    assert len(first) == cut and sorted(again) == list(range(cut, steps))
    assert again == uninterrupted


def test_freeing_the_library_unloads_nothing_and_a_new_instance_steps(fmi3_fmus):
    path = fmi3_fmus["MissionSchedule"]
    unzipped = extract(str(path))
    for _ in range(2):
        fmu = Fmu3(path, "unload", unzipped)
        fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        fmu.fmu.doStep(20.0, 0.2)
        vr = fmu.variables["depth_command"].valueReference
        assert fmu.fmu.getFloat64([vr]) == [6.0]  # the default schedule's row at 20 s
        fmu.fmu.terminate()
        fmu.fmu.freeInstance()
        fmu.fmu.freeLibrary()  # dlclose: the runtime and the interpreter stay


C_HOST = r"""
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
typedef void *(*Instantiate)(const char *, const char *, const char *, bool, bool, bool, bool,
                             const uint32_t *, size_t, void *,
                             void (*)(void *, int, const char *, const char *), void *);
static void logger(void *e, int s, const char *c, const char *m) {
    (void)e; (void)c; fprintf(stderr, "[%d] %s\n", s, m);
}
int main(int argc, char **argv) {  /* library resources vr */
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    Instantiate instantiate = (Instantiate)dlsym(library, "fmi3InstantiateCoSimulation");
    int (*enter)(void *, bool, double, double, bool, double) =
        (int (*)(void *, bool, double, double, bool, double))dlsym(library,
                                                                  "fmi3EnterInitializationMode");
    int (*leave)(void *) = (int (*)(void *))dlsym(library, "fmi3ExitInitializationMode");
    int (*step)(void *, double, double, bool, bool *, bool *, bool *, double *) =
        (int (*)(void *, double, double, bool, bool *, bool *, bool *, double *))dlsym(
            library, "fmi3DoStep");
    int (*get)(void *, const uint32_t *, size_t, double *, size_t) =
        (int (*)(void *, const uint32_t *, size_t, double *, size_t))dlsym(library,
                                                                          "fmi3GetFloat64");
    void *c = instantiate("host", "", argv[2], false, true, false, false, NULL, 0, NULL,
                          logger, NULL);
    if (!c) return 3;
    uint32_t vr = 0;
    sscanf(argv[3], "%u", &vr);
    bool a, b, d;
    double last, value = 0;
    if (enter(c, false, 0, 0, false, 0) || leave(c)) return 4;
    for (int n = 0; n < 101; n++) step(c, n * 0.2, 0.2, true, &a, &b, &d, &last);
    if (get(c, &vr, 1, &value, 1)) return 5;
    printf("%.17g %.17g\n", last, value);
    return 0;
}
"""


def test_a_c_host_without_python_runs_the_fmi3_mission(fmi3_fmus, tmp_path):
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler")
    (tmp_path / "host.c").write_text(C_HOST)
    subprocess.run([compiler, "-O2", "-Wall", "-o", str(tmp_path / "host"),
                    str(tmp_path / "host.c"), "-ldl"], check=True, capture_output=True)
    path = fmi3_fmus["MissionSchedule"]
    unzipped = Path(extract(str(path), unzipdir=str(tmp_path / "fmu")))
    vr = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    environment = {k: v for k, v in os.environ.items()
                   if not k.startswith(("PYTHON", "SEASQUIRT_PYTHON", "LD_PRELOAD", "VIRTUAL"))}
    completed = subprocess.run(
        [str(tmp_path / "host"), str(unzipped / "binaries" / "x86_64-linux" /
                                     "MissionSchedule.so"),
         str(unzipped / "resources") + "/", str(vr["depth_command"])],
        capture_output=True, text=True, env=environment, timeout=120)
    assert completed.returncode == 0, completed.stderr
    last, depth = map(float, completed.stdout.split())
    assert last == pytest.approx(20.2, abs=1e-9) and depth == 6.0  # the row at 20 s
