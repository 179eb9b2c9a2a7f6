"""What the FMI 3.0 tests share: the twins, an FMU3Slave instance by names, the closed loop.

:class:`ClosedLoop` flies the autonomous scenario's components with fmpy's FMI
3.0 API (``FMU3Slave``) in a Gauss-Seidel loop written here, from the scenario
file read with tomllib: the scenario's order, parameters (a table's text as
``<name>_text``, a choice as its Enumeration item through fmi3SetInt64), seeds
(seasquirt's per-component seed rule) and connections (``a.* -> b.*`` pairing
outputs with inputs of the same name, explicit ones overriding). Nothing of
seasquirt's master runs it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave

import seasquirt
from seasquirt import build
from seasquirt.fmi3_build import build_one_fmi3, fmi3_dir
from seasquirt.scenario import component_seed

__all__ = ["OK", "ERROR", "FATAL", "SCENARIO", "twins", "Fmu3", "ClosedLoop"]

SCENARIO = Path(seasquirt.__file__).resolve().parent / "scenarios" / "autonomous.toml"
OK, ERROR, FATAL = 0, 3, 4  # fmi3Status
SETTERS = {"Float64": "setFloat64", "Int32": "setInt32", "Boolean": "setBoolean",
           "String": "setString", "Enumeration": "setInt64", "UInt64": "setUInt64"}
GETTERS = {"Float64": "getFloat64", "Int32": "getInt32", "Boolean": "getBoolean"}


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
        setter = getattr(self.fmu, SETTERS[variable.type])
        return self.status(setter, [variable.valueReference], [value])

    def errors(self):
        return [text for level, text in self.messages if level >= ERROR]


def connections(scenario: dict, fmus: dict) -> list:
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
        for source, output, target, input_ in connections(self.scenario, self.fmus):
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
                getter = getattr(self.fmus[name].fmu, GETTERS[variable.type])
                self.values[(name, variable.name)] = getter([variable.valueReference])[0]

    def step(self, n: int):
        t = n * self.h  # the master's t0 + n h
        for name in self.order:
            fmu = self.fmus[name].fmu
            for variable, source in self.inputs[name]:
                getattr(fmu, SETTERS[variable.type])([variable.valueReference],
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


def twins(built_fmus) -> dict:
    """{model_name: Path} of the FMI 3.0 twins of ``built_fmus`` (the session's FMI 2.0 FMUs)."""
    specs = {spec.model_name: spec for spec in build.discover()}
    folder = fmi3_dir(next(iter(built_fmus.values())).parent)
    return {name: build_one_fmi3(specs[name], path, folder) for name, path in built_fmus.items()}
