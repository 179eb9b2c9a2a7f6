"""The co-simulation master: Gauss-Seidel at T = 0.2 s, or Jacobi as third-party hosts run.

Timing contract (docs/design.md). At each communication point
``t_n = t0 + n h`` (from the integer counter, never accumulated) the master, in
the scenario's ``order``, for each component: sets its inputs from the current
values of the outputs they are connected to, calls ``doStep(t_n, h)``, reads its
outputs. In Gauss-Seidel mode a component therefore sees the outputs its
predecessors produced in this same step; in Jacobi mode every component reads a
snapshot taken at the start of the step, so every connection is one
communication step late (what libcosim and fmpy's SSP runner do).

Data movement per step and component: one batched ``fmi2Set<Type>`` per input
type and one ``fmi2Get<Type>`` per output type, on preallocated buffers that are
slices of one array per type, so connecting inputs is one ``numpy.take``
(:mod:`seasquirt.wiring` lays them out).

Recording: row n holds every recorded output valid at ``t_n``. A discrete FMU's
outputs after ``doStep(t_n)`` are its sample-n values; a continuous FMU's (the
plant's) outputs after ``doStep(t_n)`` belong to ``t_n + h``, so they are
recorded before its step.

One step loop, :meth:`Master.run`, serves every kind of run: it starts at any
step ``first`` (a resumed run) and calls an ``on_step(done, time)`` hook after
each step, which may stop the run between two steps; progress lines,
checkpoints (:mod:`seasquirt.checkpoint`) and Ctrl-C (:mod:`seasquirt.run`) are
such hooks (:mod:`seasquirt.step_hooks`).

The parts of a master live beside it: :mod:`seasquirt.fmu_lookup` finds and
reads the FMU files, :mod:`seasquirt.fmu_log` routes the FMUs' messages and
defines :class:`SimulationError`, :mod:`seasquirt.wiring` connects the ports,
:mod:`seasquirt.master_checks` checks them against the port contract at wiring
and names the connection that carried a non-finite value at a failure (nothing
of it runs per step).
This module re-exports their public names, so ``from seasquirt.master import
...`` keeps working.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path

import numpy as np
from fmpy.fmi2 import FMU2Slave, fmi2True
from fmpy.fmi1 import FMICallException

from .build import default_fmu_dir
from .fmpy_api import raw_functions
from .fmu_log import STATUS_NAMES, LogRecord, SimulationError, drop_sink, make_callbacks, \
    message_text
from .fmi3_master import Fmi3AsFmi2, fmi_version, load_fmi3
from .fmu_lookup import load_fmu, resolve_fmu
from .master_checks import contract_warnings, non_finite_inputs, unrecorded_non_finite
from .scenario import Scenario, ScenarioError, component_seed
from .start_values import declarations, rename_hint, renamed_to, start_value
from .step_hooks import chain_hooks, progress_hook
from .wiring import TYPES, Instance, Port, concrete_connections, wire

__all__ = ["Master", "SimulationError", "LogRecord", "chain_hooks", "progress_hook",
           "default_fmu_dir", "resolve_fmu", "message_text", "STATUS_NAMES"]

LOG_CAPACITY = 100_000  # FMU log messages kept in memory (all are counted)
_ARRAY_INDEX = re.compile(r"\[(\d+(?:,\d+)*)\]$")


def _index_letters(match) -> str:
    """``[3,2]`` -> ``[i,j]``: the shape of an array element's index."""
    return "[" + ",".join("ijk"[:match.group(1).count(",") + 1]) + "]"


class Master:
    """Load a scenario's FMUs, connect them and step them.

    Parameters
    ----------
    scenario : Scenario
        The system and experiment.
    fmu_dir : Path, optional
        Where model names are looked up (default: build/fmus of the source tree).
    echo_log : bool
        Print FMU log messages of status WARNING or worse as they arrive.
    strict : bool
        A contract input a wildcard connection would feed but the target's FMU
        lacks, or an inherited connection's input it lacks, is a
        :class:`ScenarioError` here, before the first step, instead of a warning.

    Attributes
    ----------
    warnings : list of str
        What the master found wrong with the system but can fly: the inputs a
        component's FMU lacks (:func:`seasquirt.master_checks.contract_warnings`),
        also in ``log`` as WARNING records of category "master".
    """

    def __init__(self, scenario: Scenario, fmu_dir: Path | None = None, echo_log: bool = False,
                 *, strict: bool = False):
        self.scenario = scenario
        self.experiment = scenario.experiment
        # The most recent messages, bounded so a day-long run does not grow
        # without limit (the oldest half goes when full); log_counts counts
        # every message ever received.
        self.log: list = []
        self.log_counts: dict = {}
        self._echo_log = echo_log
        self._sink_key, self._callbacks = make_callbacks(self._receive_log)
        self.instances: dict = {}
        self.warnings: list = []
        self._terminated = False
        try:
            for name in scenario.order:
                component = scenario.components[name]
                self.instances[name] = self._instantiate(component, fmu_dir)
            self._wire()
            self._check_contract(strict)
        except BaseException:
            self.close()
            raise

    # -- set-up --------------------------------------------------------------
    def _receive_log(self, record):
        self.log.append(record)
        if len(self.log) > LOG_CAPACITY:
            del self.log[:LOG_CAPACITY // 2]
        key = STATUS_NAMES[record.status]
        self.log_counts[key] = self.log_counts.get(key, 0) + 1
        if self._echo_log and record.status >= 1:
            print(record, flush=True)

    def _instantiate(self, component, fmu_dir) -> Instance:
        path = resolve_fmu(component.fmu, fmu_dir)
        # An FMI 3.0 FMU runs as one, behind the FMU2Slave calls this master makes.
        generation3 = fmi_version(path) == "3.0"
        description, unzip_dir = load_fmi3(path) if generation3 else load_fmu(path)
        variables = {v.name: v for v in description.modelVariables}
        ports = {v.name: Port(v.name, v.type, v.valueReference, v.unit or "", v.causality,
                              v.variability, v.start) for v in variables.values()}
        slave_class = Fmi3AsFmi2 if generation3 else FMU2Slave
        fmu = slave_class(guid=description.guid, unzipDirectory=unzip_dir,
                          modelIdentifier=description.coSimulation.modelIdentifier,
                          instanceName=component.name)
        fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        continuous = any(p.causality == "output" and p.variability == "continuous"
                         for p in ports.values())
        instance = Instance(component.name, path, fmu, ports, continuous)
        parameters = dict(component.parameters)
        if "seed" in ports and "seed" not in parameters:
            parameters["seed"] = component_seed(self.experiment.seed, component.name)
        if "sample_time" in ports and "sample_time" not in parameters:
            parameters["sample_time"] = self.experiment.step_size
        try:
            self._guarded(instance, "fmi2SetupExperiment", self.experiment.start_time,
                          fmu.setupExperiment, None, self.experiment.start_time,
                          self.experiment.stop_time)
            for name, value in parameters.items():
                self._set_start(instance, name, value, variables=variables,
                                model_name=description.modelName)
        except BaseException:
            fmu.fmi2FreeInstance(fmu.component)  # not yet in self.instances
            raise
        return instance

    def _set_start(self, instance: Instance, name: str, value, *, variables: dict,
                   model_name: str) -> None:
        """Set one start value, checked against the modelDescription first (a choice by name)."""
        variable = variables.get(name)
        if variable is None or variable.causality not in ("parameter", "input"):
            raise ScenarioError(self._unknown_parameter(instance, name, model_name))
        # An Integer may be a choice its slave class declares (read once per model).
        declared = declarations(model_name) if variable.type == "Integer" else None
        type_, value = start_value(variable, value, declared=declared,
                                   where=f"{self.scenario.source}: {instance.name}.{name}")
        setter = {"Real": instance.fmu.setReal, "Integer": instance.fmu.setInteger,
                  "Boolean": instance.fmu.setBoolean, "String": instance.fmu.setString}[type_]
        self._guarded(instance, f"fmi2Set{type_}({name})", self.experiment.start_time,
                      setter, [variable.valueReference], [value])

    def _unknown_parameter(self, instance: Instance, name: str, model_name: str) -> str:
        """The message for a parameter ``instance``'s FMU lacks: its new name, the base.

        A parameter a base scenario set (``extends``) is named with that file
        and the ``unset`` that drops it, so a foreign FMU can fly in a scenario
        whose bases were written for another.
        """
        settable = sorted(p.name for p in instance.ports.values()
                          if p.causality in ("parameter", "input"))
        close = difflib.get_close_matches(name, settable, n=1)
        # a table's cells are shown once, as the array they flatten (schedule[i,j])
        settable = sorted({_ARRAY_INDEX.sub(_index_letters, n) for n in settable})
        new = renamed_to(name, instance.ports, declarations(model_name))
        shown = ", ".join(settable[:12]) + (f", ... ({len(settable)} in all)"
                                           if len(settable) > 12 else "")
        hint = (rename_hint(instance.name, name, new) if new is not None
                else f"; did you mean {close[0]!r}?" if close
                else f"; its parameters and inputs: {shown}" if settable
                else "; it has no parameters or inputs")
        message = (f"{self.scenario.source}: component {instance.name!r} "
                   f"({instance.path.name}) has no parameter {name!r}{hint}")
        component = self.scenario.components.get(instance.name)
        origin = component.origins.get(name) if component is not None else None
        if origin is not None and origin != self.scenario.source:
            message += (f"; {name!r} is inherited from {origin}: drop it with "
                        f'unset = ["{name}"] in [components.{instance.name}]')
        return message

    def _wire(self) -> None:
        self.values, self._snapshot, self.index, self._unfed = wire(self.scenario,
                                                                    self.instances)

    def _check_contract(self, strict: bool) -> None:
        """Warn (or with ``strict`` fail) where a connection would feed inputs the FMU lacks."""
        found = contract_warnings(self.scenario, self.instances, self._unfed)
        if strict and found:
            raise ScenarioError(f"{self.scenario.source}: " + "; ".join(t for _, t in found)
                                + " (strict: every input a connection feeds must be an input "
                                  "of its FMU)")
        for component, text in found:
            self.warnings.append(text)
            self._receive_log(LogRecord(component, 1, "master", text))

    def concrete_connections(self):
        """Expand 'a.*' -> 'b.*' to every output of a that b has as an input.

        Explicit connections to an input override a wildcard's
        (:func:`seasquirt.wiring.concrete_connections`); an inherited one to an
        input the FMU lacks, which the master left out, is not listed.
        """
        return [c for c in concrete_connections(self.scenario, self.instances)
                if c not in self._unfed]

    # -- running ---------------------------------------------------------------
    def _check(self, instance: Instance, call: str, status: int, t: float) -> None:
        if status > 1:
            reasons = [r.message for r in self.log[-20:] if r.instance == instance.name
                       and r.status >= 2]
            detail = ("\n  " + "\n  ".join(reasons)) if reasons else ""
            carried = non_finite_inputs(instance, call, t)
            lead = "".join(f"{text}; " for text in carried)
            raise SimulationError(f"{lead}{instance.name} ({instance.path.name}): {call} at "
                                  f"t = {t:g} s returned {STATUS_NAMES[status]}{detail}",
                                  instance.name, call, t, reasons, status, carried=carried)

    def _guarded(self, instance: Instance, call: str, t: float, function, *args):
        """An fmpy call whose failure (FMICallException) becomes a SimulationError."""
        try:
            return function(*args)
        except FMICallException as failure:
            self._check(instance, call, int(failure.status), t)
            raise

    def _functions(self, instance: Instance):
        f = raw_functions(instance.fmu)
        return {"Real": (f["fmi2SetReal"], f["fmi2GetReal"]),
                "Integer": (f["fmi2SetInteger"], f["fmi2GetInteger"]),
                "Boolean": (f["fmi2SetBoolean"], f["fmi2GetBoolean"]),
                "doStep": f["fmi2DoStep"]}

    def initialize(self) -> None:
        """Enter and exit initialization mode for every instance, read initial outputs."""
        t = self.experiment.start_time
        for instance in self.instances.values():
            self._guarded(instance, "fmi2EnterInitializationMode", t,
                          instance.fmu.enterInitializationMode)
            self._guarded(instance, "fmi2ExitInitializationMode", t,
                          instance.fmu.exitInitializationMode)
        for instance in self.instances.values():
            self._read_outputs(instance, self._functions(instance), self.experiment.start_time)

    def _read_outputs(self, instance, functions, t):
        for type_, (vrs, view, pointer) in instance.outputs.items():
            status = functions[type_][1](instance.fmu.component, vrs, len(vrs), pointer)
            self._check(instance, f"fmi2Get{type_}", status, t)

    def run(self, recorder=None, *, first: int = 0, on_step=None) -> int:
        """The step loop: steps ``first`` ... N - 1 of the experiment, N = ``experiment.steps``.

        This is the master's only step loop: a plain run, a checkpointed run
        (:func:`seasquirt.checkpoint.checkpoint_hook`), a resumed run and
        Ctrl-C between steps all go through it, so they cannot drift apart.

        Parameters
        ----------
        recorder : Recorder, optional
            Gets row n of every step n (``record_components``) and ``rows_done``.
        first : int
            Index of the first step to run: 0 after :meth:`initialize`, a
            checkpoint's step after :meth:`set_state`. Step n is at the
            communication point ``t0 + n h`` whatever ``first`` is, so a resumed
            run is bit-identical to the uninterrupted one.
        on_step : callable, optional
            ``on_step(done, time)``, called after each complete communication
            step, as fmpy's ``simulate_fmu(step_finished=...)``: ``done`` steps
            are finished (also the index of the next step, and the rows recorded),
            ``time = t0 + done h`` is the communication point reached. Returning
            ``False`` stops the run there, between two steps, with every FMU
            intact; any other return value (None) goes on. :func:`chain_hooks`
            makes one hook of several.

        Returns
        -------
        int
            The number of steps finished, counted from step 0: N, or ``done`` of
            the step after which ``on_step`` stopped the run.

        Raises
        ------
        SimulationError
            When an FMU returns fmi2Error or worse; the rows finished before it
            have been recorded.
        """
        steps = self.experiment.steps
        if not 0 <= first <= steps:
            raise ValueError(f"first = {first!r}: the experiment has steps 0 ... {steps - 1}")
        jacobi = self.experiment.mode == "jacobi"
        # Jacobi reads every input from the snapshot taken at the start of the
        # step, Gauss-Seidel from the outputs as its predecessors just left them.
        plan = self._step_plan(self._snapshot if jacobi else self.values)
        return self._step_loop(plan, recorder, first, on_step, jacobi)

    def _step_plan(self, sources: dict) -> list:
        """Per instance in the scenario's order, everything one step calls on it.

        Each entry is ``(instance, component, setters, doStep, getters)``: the
        input copies (source array, indices, buffer) with their fmi2Set<Type>,
        the doStep and the fmi2Get<Type> calls with their arguments. The source
        arrays keep their identity for the whole run (the Jacobi snapshot is
        refreshed in place), so the loop does no lookups and no allocation.
        """
        plan = []
        for name in self.scenario.order:
            instance = self.instances[name]
            functions = self._functions(instance)
            setters = [(sources[type_], indices, buffer, functions[type_][0], vrs, len(vrs),
                        pointer, f"fmi2Set{type_}")
                       for type_, (vrs, buffer, pointer, indices) in instance.inputs.items()]
            getters = [(functions[type_][1], vrs, len(vrs), pointer, f"fmi2Get{type_}")
                       for type_, (vrs, view, pointer) in instance.outputs.items()]
            plan.append((instance, instance.fmu.component, setters, functions["doStep"],
                         getters))
        return plan

    def _step_loop(self, plan: list, recorder, first: int, on_step, jacobi: bool) -> int:
        """Steps ``first`` ... N - 1 through ``plan``; returns what :meth:`run` returns."""
        experiment = self.experiment
        steps = experiment.steps
        h = experiment.communication_step
        t0 = experiment.start_time
        record_before = [p[0].name for p in plan if p[0].continuous]
        record_after = [p[0].name for p in plan if not p[0].continuous]
        snapshot_pairs = [(self._snapshot[t], self.values[t]) for t in TYPES]
        copyto = np.copyto
        # A try block costs nothing per step until an FMU fails in one.
        try:
            for n in range(first, steps):
                t = t0 + n * h
                if jacobi:
                    for snapshot, values in snapshot_pairs:
                        copyto(snapshot, values)
                if recorder is not None:
                    recorder.record_components(n, record_before, self.values)
                for instance, component, setters, do_step, getters in plan:
                    for source, indices, buffer, set_in, vrs, count, pointer, call in setters:
                        source.take(indices, out=buffer)
                        status = set_in(component, vrs, count, pointer)
                        if status > 1:
                            self._check(instance, call, status, t)
                    status = do_step(component, t, h, fmi2True)
                    if status > 1:
                        self._check(instance, "fmi2DoStep", status, t)
                    if not jacobi:
                        for get_values, vrs, count, pointer, call in getters:
                            status = get_values(component, vrs, count, pointer)
                            if status > 1:
                                self._check(instance, call, status, t)
                if jacobi:
                    for instance, component, _, _, getters in plan:
                        for get_values, vrs, count, pointer, call in getters:
                            status = get_values(component, vrs, count, pointer)
                            if status > 1:
                                self._check(instance, call, status, t)
                if recorder is not None:
                    recorder.record_components(n, record_after, self.values)
                    recorder.rows_done = n + 1
                # The time handed to the hook comes from the counter too, never from t + h.
                if on_step is not None and on_step(n + 1, t0 + (n + 1) * h) is False:
                    return n + 1
        except SimulationError as failure:
            failure.unrecorded_non_finite = unrecorded_non_finite(failure, plan, jacobi)
            raise
        return steps

    def close(self) -> None:
        """Terminate and free every instance (safe to call twice)."""
        if self._terminated:
            return
        self._terminated = True
        try:
            self._close_instances()
        finally:
            drop_sink(self._sink_key)

    def _close_instances(self) -> None:
        for instance in self.instances.values():
            try:
                instance.fmu.terminate()
            except Exception as error:  # noqa: BLE001 - keep freeing the others
                self._receive_log(LogRecord(instance.name, 3, "master", f"terminate: {error}"))
            try:
                # fmi2FreeInstance only: fmpy's freeInstance() also dlcloses the
                # library, and re-opening a pythonfmu library after dlclose in the
                # same process segfaults. The library stays loaded for reuse.
                instance.fmu.fmi2FreeInstance(instance.fmu.component)
            except Exception as error:  # noqa: BLE001
                self._receive_log(LogRecord(instance.name, 3, "master", f"freeInstance: {error}"))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- introspection ---------------------------------------------------------
    def output_names(self) -> list:
        """Every output as 'component.variable', in global order."""
        return list(self.index)

    def unit(self, qualified: str) -> str:
        component, variable = qualified.split(".", 1)
        return self.instances[component].ports[variable].unit

    def get_state(self) -> dict:
        """Serialized fmi2FMUstate of every instance: {name: bytes}."""
        states = {}
        for name, instance in self.instances.items():
            state = instance.fmu.getFMUstate()
            try:
                states[name] = bytes(instance.fmu.serializeFMUstate(state))
            finally:
                instance.fmu.freeFMUstate(state)
        return states

    def set_state(self, states: dict) -> None:
        for name, data in states.items():
            instance = self.instances[name]
            state = instance.fmu.deSerializeFMUstate(data)
            instance.fmu.setFMUstate(state)
            instance.fmu.freeFMUstate(state)
            self._read_outputs(instance, self._functions(instance), 0.0)
