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
slices of one array per type, so connecting inputs is one ``numpy.take``.

Recording: row n holds every recorded output valid at ``t_n``. A discrete FMU's
outputs after ``doStep(t_n)`` are its sample-n values; a continuous FMU's (the
plant's) outputs after ``doStep(t_n)`` belong to ``t_n + h``, so they are
recorded before its step.

One step loop, :meth:`Master.run`, serves every kind of run: it starts at any
step ``first`` (a resumed run) and calls an ``on_step(done, time)`` hook after
each step, which may stop the run between two steps; progress lines,
checkpoints (:mod:`seasquirt.checkpoint`) and Ctrl-C (:mod:`seasquirt.run`) are
such hooks.
"""

from __future__ import annotations

import difflib
import itertools
from ctypes import POINTER, c_double, c_int, c_uint
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2True)
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException

from .build import default_fmu_dir, discover, ensure_built
from .extraction import extracted
from .fmpy_api import raw_functions
from .scenario import Connection, Scenario, ScenarioError, component_seed

__all__ = ["Master", "SimulationError", "LogRecord", "chain_hooks", "progress_hook",
           "default_fmu_dir", "resolve_fmu"]

STATUS_NAMES = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
LOG_CAPACITY = 100_000  # FMU log messages kept in memory (all are counted)
_TYPES = ("Real", "Integer", "Boolean")
_CTYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int}
_NUMPY = {"Real": np.float64, "Integer": np.int32, "Boolean": np.int32}


class SimulationError(RuntimeError):
    """An FMU returned an error status; the message carries its logged reasons.

    ``instance``, ``call``, ``time``, ``status`` (the fmi2Status) and ``reasons``
    (the instance's logged messages of status Discard or worse, oldest first)
    say what failed; :attr:`brief` is one line of it for a terminal.
    """

    def __init__(self, message, instance="", call="", time=None, reasons=(), status=None):
        super().__init__(message)
        self.instance = instance
        self.call = call
        self.time = time
        self.reasons = tuple(reasons)
        self.status = status

    @property
    def brief(self) -> str:
        first = f": {self.reasons[0]}" if self.reasons else ""
        return f"{self.args[0].splitlines()[0]}{first}"


@dataclass
class LogRecord:
    instance: str
    status: int
    category: str
    message: str

    def __str__(self):
        return f"[{STATUS_NAMES[self.status]}] {self.instance}: {self.message}"


def chain_hooks(*hooks):
    """One ``on_step`` hook of several (None entries left out), called in the given order.

    Every hook is called after every step, even after one of them asked to stop,
    so a progress line still shows the step the run stopped at; the chain asks
    to stop (returns False) when any of them did.

    Parameters
    ----------
    *hooks : callable or None
        ``hook(done, time)`` as :meth:`Master.run` calls ``on_step``.

    Returns
    -------
    callable or None
        None when no hook is left, so the loop skips the call altogether.
    """
    active = tuple(hook for hook in hooks if hook is not None)
    if not active:
        return None
    if len(active) == 1:
        return active[0]

    def on_step(done, time):
        stop = False
        for hook in active:
            stop |= hook(done, time) is False
        return False if stop else None
    return on_step


def progress_hook(progress, total: int):
    """``progress(done, total)``, the terminal's progress callback, as an ``on_step`` hook.

    Returns None without ``progress``; the hook never asks to stop.
    """
    if progress is None:
        return None

    def on_step(done, time):
        progress(done, total)
    return on_step


def resolve_fmu(reference: str, fmu_dir: Path | None = None) -> Path:
    """A model name in the FMU directory, or a path to an .fmu file.

    Without ``fmu_dir`` the name is looked up in :func:`default_fmu_dir`, where
    the FMUs are built on first use (:func:`seasquirt.build.ensure_built`).
    """
    path = Path(reference)
    if path.suffix == ".fmu":
        if not path.exists():
            raise ScenarioError(f"FMU file {reference!r} does not exist")
        return path
    if fmu_dir is None and not (default_fmu_dir() / f"{reference}.fmu").exists() \
            and reference in {spec.model_name for spec in discover()}:
        ensure_built()
    fmu_dir = Path(fmu_dir or default_fmu_dir())
    candidate = fmu_dir / f"{reference}.fmu"
    if not candidate.exists():
        known = sorted(p.stem for p in fmu_dir.glob("*.fmu") if not p.name.startswith("."))
        close = difflib.get_close_matches(reference, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; built: {known}"
        raise ScenarioError(f"unknown FMU {reference!r} in {fmu_dir}{hint} "
                            "(run `seasquirt build` to build the FMUs)")
    return candidate


@dataclass
class _Port:
    name: str
    type: str
    value_reference: int
    unit: str
    causality: str
    variability: str
    start: object


@dataclass
class _Instance:
    """One FMU instance with its batched input and output buffers."""

    name: str
    path: Path
    fmu: FMU2Slave
    ports: dict  # name -> _Port
    continuous: bool
    inputs: dict = field(default_factory=dict)  # type -> (vr array, value ndarray, src idx)
    outputs: dict = field(default_factory=dict)  # type -> (vr array, slice of global)


_EXTRACTED: dict = {}  # fmu path -> (model description, unzip dir in the per-user cache)

_SINKS: dict = {}  # componentEnvironment key -> the Master method receiving its log records
_SINK_KEYS = itertools.count(1)
_KEEP_ALIVE: list = []  # every fmi2CallbackFunctions handed to an FMU, never freed


def message_text(message: bytes | None) -> str:
    """An FMI logger's message argument as text: a format string, so "%%" is "%"."""
    return message.decode("utf-8", "replace").replace("%%", "%") if message else ""


def _log_dispatch(environment, instance_name, status, category, message):
    record = LogRecord(instance_name.decode("utf-8", "replace") if instance_name else "?",
                       int(status), category.decode("utf-8", "replace") if category else "",
                       message_text(message))
    sink = _SINKS.get(environment)
    if sink is not None:
        sink(record)


_LOGGER = fmi2CallbackLoggerTYPE(_log_dispatch)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def _load(path: Path):
    key = str(path.resolve())
    if key not in _EXTRACTED:
        description = read_model_description(key)
        _EXTRACTED[key] = (description, str(extracted(key)))
    return _EXTRACTED[key]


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
    """

    def __init__(self, scenario: Scenario, fmu_dir: Path | None = None, echo_log: bool = False):
        self.scenario = scenario
        self.experiment = scenario.experiment
        # The most recent messages, bounded so a day-long run does not grow
        # without limit (the oldest half goes when full); log_counts counts
        # every message ever received.
        self.log: list = []
        self.log_counts: dict = {}
        self._echo_log = echo_log
        self._callbacks = self._make_callbacks()
        self.instances: dict = {}
        self._terminated = False
        try:
            for name in scenario.order:
                component = scenario.components[name]
                self.instances[name] = self._instantiate(component, fmu_dir)
            self._wire()
        except BaseException:
            self.close()
            raise

    # -- set-up --------------------------------------------------------------
    def _make_callbacks(self):
        # The callback structure and the logger thunk are kept alive for the
        # life of the process: a pythonfmu library may call the logger after
        # its instance is freed, and a freed ctypes thunk corrupts the heap
        # (seen here as "corrupted double-linked list" at interpreter exit).
        key = next(_SINK_KEYS)
        _SINKS[key] = self._receive_log
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOGGER
        callbacks.allocateMemory = _ALLOCATE
        callbacks.freeMemory = _FREE
        callbacks.componentEnvironment = key
        _KEEP_ALIVE.append(callbacks)
        self._sink_key = key
        return callbacks

    def _receive_log(self, record):
        self.log.append(record)
        if len(self.log) > LOG_CAPACITY:
            del self.log[:LOG_CAPACITY // 2]
        key = STATUS_NAMES[record.status]
        self.log_counts[key] = self.log_counts.get(key, 0) + 1
        if self._echo_log and record.status >= 1:
            print(record, flush=True)

    def _instantiate(self, component, fmu_dir) -> _Instance:
        path = resolve_fmu(component.fmu, fmu_dir)
        description, unzip_dir = _load(path)
        ports = {}
        for v in description.modelVariables:
            ports[v.name] = _Port(v.name, v.type, v.valueReference, v.unit or "",
                                  v.causality, v.variability, v.start)
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip_dir,
                        modelIdentifier=description.coSimulation.modelIdentifier,
                        instanceName=component.name)
        fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        continuous = any(p.causality == "output" and p.variability == "continuous"
                         for p in ports.values())
        instance = _Instance(component.name, path, fmu, ports, continuous)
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
                self._set_start(instance, name, value)
        except BaseException:
            fmu.fmi2FreeInstance(fmu.component)  # not yet in self.instances
            raise
        return instance

    def _set_start(self, instance: _Instance, name: str, value) -> None:
        port = instance.ports.get(name)
        if port is None or port.causality not in ("parameter", "input"):
            settable = [p.name for p in instance.ports.values()
                        if p.causality in ("parameter", "input")]
            close = difflib.get_close_matches(name, settable, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(f"{self.scenario.source}: component {instance.name!r} "
                                f"({instance.path.name}) has no parameter {name!r}{hint}")
        vr = [port.value_reference]
        accepted = {"Real": (int, float), "Integer": int, "Boolean": bool, "String": str}[port.type]
        if not isinstance(value, accepted) or (isinstance(value, bool) and port.type != "Boolean"):
            raise ScenarioError(f"{self.scenario.source}: {instance.name}.{name} = {value!r}: "
                                f"expected a {port.type}")
        if port.type == "Real":
            value = float(value)
        setter = {"Real": instance.fmu.setReal, "Integer": instance.fmu.setInteger,
                  "Boolean": instance.fmu.setBoolean, "String": instance.fmu.setString}[port.type]
        self._guarded(instance, f"fmi2Set{port.type}({name})", self.experiment.start_time,
                      setter, vr, [value])

    def _wire(self) -> None:
        # One global value array per type; each instance's outputs are a slice.
        offsets = {t: 0 for t in _TYPES}
        layout = {}
        for instance in self.instances.values():
            for type_ in _TYPES:
                names = [p.name for p in instance.ports.values()
                         if p.causality == "output" and p.type == type_]
                start = offsets[type_]
                offsets[type_] += len(names)
                layout[(instance.name, type_)] = (start, names)
        self.values = {t: np.zeros(offsets[t], dtype=_NUMPY[t]) for t in _TYPES}
        self._snapshot = {t: np.zeros(offsets[t], dtype=_NUMPY[t]) for t in _TYPES}
        self.index = {}  # "component.variable" -> (type, global index)
        for instance in self.instances.values():
            for type_ in _TYPES:
                start, names = layout[(instance.name, type_)]
                if not names:
                    continue
                vrs = (c_uint * len(names))(*[instance.ports[n].value_reference for n in names])
                view = self.values[type_][start:start + len(names)]
                pointer = view.ctypes.data_as(POINTER(_CTYPES[type_]))
                instance.outputs[type_] = (vrs, view, pointer)
                for k, n in enumerate(names):
                    self.index[f"{instance.name}.{n}"] = (type_, start + k)
        by_target = {}
        for connection in self.concrete_connections():
            source = self.instances[connection.source_component]
            target = self.instances[connection.target_component]
            if connection.source not in self.index:
                outputs = [p.name for p in source.ports.values() if p.causality == "output"]
                close = difflib.get_close_matches(connection.source_variable, outputs, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ScenarioError(f"{self.scenario.source}: {connection.source!r} is not an "
                                    f"output of {source.path.name}{hint}")
            port = target.ports.get(connection.target_variable)
            if port is None or port.causality != "input":
                inputs = [p.name for p in target.ports.values() if p.causality == "input"]
                close = difflib.get_close_matches(connection.target_variable, inputs, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ScenarioError(f"{self.scenario.source}: {connection.target!r} is not an "
                                    f"input of {target.path.name}{hint}")
            source_type, source_index = self.index[connection.source]
            if source_type != port.type:
                raise ScenarioError(f"{self.scenario.source}: cannot connect {source_type} "
                                    f"{connection.source!r} to {port.type} {connection.target!r}")
            by_target.setdefault((target.name, port.type), []).append(
                (port.value_reference, source_index))
        for (name, type_), pairs in by_target.items():
            vrs = (c_uint * len(pairs))(*[vr for vr, _ in pairs])
            buffer = np.zeros(len(pairs), dtype=_NUMPY[type_])
            sources = np.array([index for _, index in pairs], dtype=np.intp)
            pointer = buffer.ctypes.data_as(POINTER(_CTYPES[type_]))
            self.instances[name].inputs[type_] = (vrs, buffer, pointer, sources)

    def concrete_connections(self):
        """Expand 'a.*' -> 'b.*' to every output of a that b has as an input.

        Explicit connections to an input override a wildcard's.
        """
        explicit = [c for c in self.scenario.connections if not c.source.endswith(".*")]
        explicit_targets = {c.target for c in explicit}
        expanded = []
        for c in self.scenario.connections:
            if not c.source.endswith(".*"):
                continue
            source = self.instances[c.source_component]
            target = self.instances[c.target_component]
            matched = 0
            for port in source.ports.values():
                peer = target.ports.get(port.name)
                if port.causality == "output" and peer is not None and peer.causality == "input":
                    name = f"{target.name}.{port.name}"
                    if name not in explicit_targets:
                        expanded.append(Connection(f"{source.name}.{port.name}", name))
                    matched += 1
            if matched == 0:
                raise ScenarioError(f"{self.scenario.source}: {c.source!r} -> {c.target!r} "
                                    "matches no output/input pair of the same name")
        return expanded + explicit

    # -- running ---------------------------------------------------------------
    def _check(self, instance: _Instance, call: str, status: int, t: float) -> None:
        if status > 1:
            reasons = [r.message for r in self.log[-20:] if r.instance == instance.name
                       and r.status >= 2]
            detail = ("\n  " + "\n  ".join(reasons)) if reasons else ""
            raise SimulationError(f"{instance.name} ({instance.path.name}): {call} at "
                                  f"t = {t:g} s returned {STATUS_NAMES[status]}{detail}",
                                  instance.name, call, t, reasons, status)

    def _guarded(self, instance: _Instance, call: str, t: float, function, *args):
        """An fmpy call whose failure (FMICallException) becomes a SimulationError."""
        try:
            return function(*args)
        except FMICallException as failure:
            self._check(instance, call, int(failure.status), t)
            raise

    def _functions(self, instance: _Instance):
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
        experiment = self.experiment
        steps = experiment.steps
        if not 0 <= first <= steps:
            raise ValueError(f"first = {first!r}: the experiment has steps 0 ... {steps - 1}")
        h = experiment.communication_step
        t0 = experiment.start_time
        jacobi = experiment.mode == "jacobi"
        sources = self._snapshot if jacobi else self.values
        # Everything the loop touches is resolved here, once: per instance the
        # input copies (source array, indices, buffer) with their fmi2Set<Type>,
        # the doStep and the fmi2Get<Type> calls with their arguments. The source
        # arrays keep their identity for the whole run (the Jacobi snapshot is
        # refreshed in place), so the loop does no lookups and no allocation.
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
        record_before = [p[0].name for p in plan if p[0].continuous]
        record_after = [p[0].name for p in plan if not p[0].continuous]
        snapshot_pairs = [(self._snapshot[t], self.values[t]) for t in _TYPES]
        copyto = np.copyto
        for n in range(first, steps):
            t = t0 + n * h
            if jacobi:
                for snapshot, values in snapshot_pairs:
                    copyto(snapshot, values)
            if recorder is not None:
                recorder.record_components(n, record_before, self.values)
            for instance, component, setters, do_step, getters in plan:
                for source, indices, buffer, set_values, vrs, count, pointer, call in setters:
                    source.take(indices, out=buffer)
                    status = set_values(component, vrs, count, pointer)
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
        return steps

    def close(self) -> None:
        """Terminate and free every instance (safe to call twice)."""
        if self._terminated:
            return
        self._terminated = True
        try:
            self._close_instances()
        finally:
            _SINKS.pop(self._sink_key, None)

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
