"""Masters over the same scenario: the project's Master, a plain fmpy FMU2Slave master, libcosim.

Each ``time_*`` returns ``{"wall_s", "cpu_s", "steps", ...}`` for the run alone
(instantiation and initialization excluded). ``instrument_calls`` wraps an FMU's
C functions so that every fmi2DoStep, fmi2Get* and fmi2Set* is timed inside the
call (thread CPU time, the wrapper's own overhead measured and subtracted): the
master's own Python is then its uninstrumented CPU time minus the time inside
the FMI calls.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from seasquirt.master import Master, resolve_fmu
from seasquirt.results import Recorder
from seasquirt.scenario import Scenario, component_seed
from seasquirt.start_values import fmu_start_values

KINDS = {"fmi2DoStep": "doStep", "fmi2GetReal": "get", "fmi2GetInteger": "get",
         "fmi2GetBoolean": "get", "fmi2SetReal": "set", "fmi2SetInteger": "set",
         "fmi2SetBoolean": "set"}


class _TimedCall:
    """A C function of an FMU with the time spent inside it accumulated in ``account``."""

    def __init__(self, function, account: list):
        self.function, self.account = function, account
        # fmpy's FMU2Slave._call reads these from the function it calls
        self.restype, self.argtypes = function.restype, function.argtypes
        self.argnames = getattr(function, "argnames", None)

    def __call__(self, *args):
        clock = time.thread_time  # CPU time, as the totals: preemption is not charged
        start = clock()
        result = self.function(*args)
        account = self.account
        account[0] += clock() - start
        account[1] += 1
        return result


def _wrapper_costs(samples: int = 20000) -> tuple:
    """[s] per wrapped call: what it adds to the time measured inside it, and what it
    adds to the caller's total (both with a no-op inside, best of 3)."""
    class _Noop:
        restype = argtypes = None

        def __call__(self, *args):
            return 0

    noop = _Noop()
    inside, total = [], []
    for _ in range(3):
        account = [0.0, 0]
        timed = _TimedCall(noop, account)
        start = time.thread_time()
        for _ in range(samples):
            timed(1, 2, 3, 4)
        wrapped = time.thread_time() - start
        start = time.thread_time()
        for _ in range(samples):
            noop(1, 2, 3, 4)
        bare = time.thread_time() - start
        inside.append(account[0] / samples)
        total.append((wrapped - bare) / samples)
    return min(inside), min(total)


class CallAccounts:
    """Per (component, kind) the seconds inside the FMI calls and their number."""

    def __init__(self, fmus: dict):
        self.accounts = {}
        self.overhead, self.total_overhead = _wrapper_costs()
        for name, fmu in fmus.items():
            for function, kind in KINDS.items():
                account = self.accounts.setdefault((name, kind), [0.0, 0])
                fmu._functions[function] = _TimedCall(fmu._functions[function], account)

    def totals(self) -> dict:
        """{"component.kind": [seconds, calls]} with the wrapper's overhead subtracted, and
        "wrappers": [seconds the wrappers added to the run, calls]."""
        totals = {f"{name}.{kind}": [max(0.0, seconds - calls * self.overhead), calls]
                  for (name, kind), (seconds, calls) in self.accounts.items() if calls}
        calls = sum(count for _, count in totals.values())
        totals["wrappers"] = [calls * self.total_overhead, calls]
        return totals


def instrument_calls(fmus: dict) -> CallAccounts:
    return CallAccounts(fmus)


def time_master(scenario: Scenario, record: bool = False, fmu_dir=None,
                instrument: bool = False) -> dict:
    """The project's Master over the scenario: CPU and wall seconds of run().

    With ``instrument`` every fmi2DoStep / fmi2Get* / fmi2Set* the master calls is
    timed inside (``calls``: per component and kind), and ``final`` holds the last
    values of the connected outputs (to check the plain fmpy master against).
    """
    master = Master(scenario, fmu_dir=fmu_dir)
    try:
        master.initialize()
        calls = instrument_calls({name: i.fmu for name, i in master.instances.items()}) \
            if instrument else None
        recorder = Recorder(master, scenario.record) if record else None
        result = _measured(lambda: master.run(recorder), scenario, calls)
        result["final"] = {name: float(master.values[type_][index])
                           for name, (type_, index) in master.index.items() if type_ == "Real"}
    finally:
        master.close()
    return result


def _measured(run, scenario: Scenario, calls) -> dict:
    """CPU and wall seconds of ``run()``, with the time inside the FMI calls if instrumented."""
    wall, cpu = time.perf_counter(), time.process_time()
    run()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    result = {"wall_s": wall, "cpu_s": cpu, "steps": scenario.experiment.steps}
    if calls is not None:
        result["calls"] = calls.totals()
    return result


def time_master_startup(scenario: Scenario) -> float:
    start = time.perf_counter()
    master = Master(scenario)
    master.initialize()
    master.close()
    return time.perf_counter() - start


# -- libcosim ----------------------------------------------------------------------
def time_libcosim(scenario: Scenario, fmu_dir=None) -> dict:
    """The scenario as a libcosim execution built in code (fixed step = h)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    h = scenario.experiment.communication_step
    execution = CosimExecution.from_step_size(int(round(h * 1e9)))
    index, variables, paths = {}, {}, {}
    for name in scenario.order:
        component = scenario.components[name]
        path = paths[name] = resolve_fmu(component.fmu, fmu_dir)
        slave = CosimLocalSlave(fmu_path=str(path), instance_name=name)
        index[name] = execution.add_local_slave(local_slave=slave)
        variables[name] = {v.name.decode(): v for v in execution.slave_variables(index[name])}
    kinds = {CosimVariableType.REAL.value: ("real", float),
             CosimVariableType.INTEGER.value: ("integer", int),
             CosimVariableType.BOOLEAN.value: ("boolean", bool),
             CosimVariableType.STRING.value: ("string", str)}
    for name in scenario.order:
        parameters = dict(scenario.components[name].parameters)
        if "seed" in variables[name] and "seed" not in parameters:
            parameters["seed"] = component_seed(scenario.experiment.seed, name)
        if "sample_time" in variables[name] and "sample_time" not in parameters:
            parameters["sample_time"] = scenario.experiment.step_size
        # as the master sets them: a choice's item name as its Integer, a table's text
        # as its numeric variables
        for parameter, value in fmu_start_values(paths[name], parameters).items():
            variable = variables[name][parameter]
            kind, convert = kinds[variable.type]
            getattr(execution, f"{kind}_initial_value")(index[name], variable.reference,
                                                        convert(value))
    # The scenario's connections with wildcards expanded exactly as our master does.
    probe = Master(scenario, fmu_dir=fmu_dir)
    try:
        connections = probe.concrete_connections()
    finally:
        probe.close()
    for c in connections:
        source = variables[c.source_component][c.source_variable]
        target = variables[c.target_component][c.target_variable]
        kind, _ = kinds[source.type]
        status = getattr(execution, f"connect_{kind}_variables")(
            index[c.source_component], source.reference, index[c.target_component],
            target.reference)
        if status != 0:
            raise RuntimeError(f"libcosim: cannot connect {c.source} -> {c.target}")
    steps = scenario.experiment.steps
    if not execution.step(1):  # initialization happens at the first step
        raise RuntimeError("libcosim: first step failed")
    wall, cpu = time.perf_counter(), time.process_time()
    if not execution.step(steps - 1):
        raise RuntimeError("libcosim: step failed")
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    del execution
    return {"wall_s": wall, "cpu_s": cpu, "steps": steps - 1}


def load_component(scenario: Scenario, name: str, scratch: Path, fmu_dir=None) -> tuple:
    """One component of the scenario as an instantiated fmpy FMU2Slave, parameters set.

    Extracted under ``scratch``; its seed and sample time as the project's Master
    sets them. Returns the FMU and its model variables by name.
    """
    experiment = scenario.experiment
    component = scenario.components[name]
    path = resolve_fmu(component.fmu, fmu_dir)
    description = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(scratch / f"{name}-{time.time_ns()}"))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=experiment.start_time, stopTime=experiment.stop_time)
    by_name = {v.name: v for v in description.modelVariables}
    parameters = dict(component.parameters)
    if "seed" in by_name and "seed" not in parameters:
        parameters["seed"] = component_seed(experiment.seed, name)
    if "sample_time" in by_name and "sample_time" not in parameters:
        parameters["sample_time"] = experiment.step_size
    # a choice's item name becomes its Integer value, a table's text its cells
    for parameter, value in fmu_start_values(path, parameters).items():
        variable = by_name[parameter]
        getattr(fmu, f"set{variable.type}")([variable.valueReference], [value])
    return fmu, by_name


class PlainFmpyMaster:
    """The scenario on fmpy's public FMU2Slave API: what a user's own fmpy loop costs.

    Gauss-Seidel in the scenario's order, moving only the contract's variables (the
    scenario's connections, wildcards expanded as the project's Master does): per
    component one setReal / setBoolean of its connected inputs as Python lists, doStep,
    one getReal / getBoolean of its connected outputs. Parameters, seeds and sample
    times as the project's Master sets them.
    """

    def __init__(self, scenario: Scenario, fmu_dir=None, scratch: Path | None = None):
        probe = Master(scenario, fmu_dir=fmu_dir)
        try:
            connections = probe.concrete_connections()
        finally:
            probe.close()
        self.scenario = scenario
        self._scratch = tempfile.TemporaryDirectory() if scratch is None else None
        scratch = Path(self._scratch.name) if scratch is None else scratch
        self.fmus, variables = {}, {}
        for name in scenario.order:
            self.fmus[name], variables[name] = load_component(scenario, name, scratch,
                                                              fmu_dir=fmu_dir)
        # the connected outputs of each component, per type, and where each input reads
        outputs = {}  # (component, type) -> [source variable names]
        for c in connections:
            kind = variables[c.source_component][c.source_variable].type
            names = outputs.setdefault((c.source_component, kind), [])
            if c.source_variable not in names:
                names.append(c.source_variable)
        self.values = {key: [0.0] * len(names) for key, names in outputs.items()}
        inputs = {}  # (target, type) -> ([target vr], [(values list, index)])
        for c in connections:
            kind = variables[c.source_component][c.source_variable].type
            source_key = (c.source_component, kind)
            vrs, sources = inputs.setdefault((c.target_component, kind), ([], []))
            vrs.append(variables[c.target_component][c.target_variable].valueReference)
            sources.append((source_key, outputs[source_key].index(c.source_variable)))
        self.plan = []
        for name in scenario.order:
            fmu = self.fmus[name]
            setters = [(getattr(fmu, f"set{kind}"), vrs, sources)
                       for (target, kind), (vrs, sources) in inputs.items() if target == name]
            getters = [(getattr(fmu, f"get{kind}"),
                        [variables[name][n].valueReference for n in names], (name, kind))
                       for (source, kind), names in outputs.items() if source == name]
            self.plan.append((fmu, setters, getters))
        self.output_names = {key: [f"{key[0]}.{n}" for n in names]
                             for key, names in outputs.items()}

    def initialize(self) -> None:
        for fmu in self.fmus.values():
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
        for _, _, getters in self.plan:
            for get, vrs, key in getters:
                self.values[key] = get(vrs)

    def run(self, first: int = 0, last: int | None = None, capture: str | None = None) -> list:
        """Steps ``first`` ... ``last`` - 1 (default: to the end).

        ``capture`` names a component whose inputs are kept: the returned list
        holds, per step, the values of each of its setters (:class:`PlantAlone`'s
        inputs); otherwise it is empty.
        """
        experiment = self.scenario.experiment
        h, t0, values = experiment.communication_step, experiment.start_time, self.values
        captured = self.fmus.get(capture)
        inputs = []
        for n in range(first, experiment.steps if last is None else last):
            t = t0 + n * h
            for fmu, setters, getters in self.plan:
                for set_values, vrs, sources in setters:
                    step_values = [values[key][index] for key, index in sources]
                    if fmu is captured:
                        inputs.append(step_values)
                    set_values(vrs, step_values)
                fmu.doStep(t, h)
                for get, vrs, key in getters:
                    values[key] = get(vrs)
        return inputs

    def final(self) -> dict:
        return {name: float(value) for key, names in self.output_names.items()
                if key[1] == "Real" for name, value in zip(names, self.values[key])}

    def close(self) -> None:
        for fmu in self.fmus.values():
            fmu.terminate()
            fmu.freeInstance()
        if self._scratch is not None:
            self._scratch.cleanup()


def time_plain_fmpy(scenario: Scenario, fmu_dir=None, instrument: bool = False) -> dict:
    master = PlainFmpyMaster(scenario, fmu_dir=fmu_dir)
    try:
        master.initialize()
        calls = instrument_calls(master.fmus) if instrument else None
        result = _measured(master.run, scenario, calls)
        result["final"] = master.final()
    finally:
        master.close()
    return result
