"""A loaded system's ports and buffers, and the connections between them.

Data movement per step and component is one batched ``fmi2Set<Type>`` per
input type and one ``fmi2Get<Type>`` per output type, on preallocated
buffers: every instance's outputs are a slice of one value array per type, so
connecting an instance's inputs is one ``numpy.take`` from that array.
"""

from __future__ import annotations

import difflib
from ctypes import POINTER, c_double, c_int, c_uint
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy.fmi2 import FMU2Slave

from .scenario import ScenarioError, expand_connections

__all__ = ["TYPES", "Port", "Instance", "concrete_connections", "wire"]

TYPES = ("Real", "Integer", "Boolean")
_CTYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int}
_NUMPY = {"Real": np.float64, "Integer": np.int32, "Boolean": np.int32}


@dataclass
class Port:
    name: str
    type: str
    value_reference: int
    unit: str
    causality: str
    variability: str
    start: object


@dataclass
class Instance:
    """One FMU instance with its batched input and output buffers."""

    name: str
    path: Path
    fmu: FMU2Slave
    ports: dict  # name -> Port
    continuous: bool
    inputs: dict = field(default_factory=dict)  # type -> (vr array, buffer, pointer, src idx)
    outputs: dict = field(default_factory=dict)  # type -> (vr array, slice of global, pointer)
    # type -> the connection feeding each entry of that input buffer, "a.x -> b.y", for
    # a failure's message (never read while stepping)
    input_connections: dict = field(default_factory=dict)


def concrete_connections(scenario, instances: dict) -> list:
    """The scenario's connections, wildcards expanded over ``instances``' ports.

    :func:`seasquirt.scenario.expand_connections` with ``{component name:
    Instance}``: expanded wildcards, then the explicit connections.
    """
    return expand_connections(scenario, {name: i.ports for name, i in instances.items()})


def wire(scenario, instances: dict):
    """Lay out every output in one array per type and connect every input to it.

    Fills each instance's ``outputs`` (views into the value arrays) and
    ``inputs`` (buffers with the indices they are taken from).

    An explicit connection a base scenario wrote (``extends``) to an input the
    component's FMU lacks is left out and returned, not an error: a foreign FMU
    that does not declare an input the built-in one had (a controller without
    ``measurement``) flies, and the master says what it does not see. A
    connection the scenario file itself wrote must fit.

    Parameters
    ----------
    scenario : Scenario
        The connections, and the source named in error messages.
    instances : dict
        ``{component name: Instance}`` in the scenario's order.

    Returns
    -------
    tuple
        ``(values, snapshot, index, unfed)``: ``{type: array}`` of every
        output's current value, an array of the same shape per type for
        Jacobi's start-of-step copy, ``{"component.variable": (type, global
        index)}``, and the inherited connections left out (Connection list).

    Raises
    ------
    ScenarioError
        When a connection names no such output or input, or joins two types.
    """
    values, snapshot, index = _lay_out_outputs(instances)
    unfed = _connect_inputs(scenario, instances, index)
    return values, snapshot, index, unfed


def _lay_out_outputs(instances: dict):
    # One global value array per type; each instance's outputs are a slice.
    offsets = {t: 0 for t in TYPES}
    layout = {}
    for instance in instances.values():
        for type_ in TYPES:
            names = [p.name for p in instance.ports.values()
                     if p.causality == "output" and p.type == type_]
            start = offsets[type_]
            offsets[type_] += len(names)
            layout[(instance.name, type_)] = (start, names)
    values = {t: np.zeros(offsets[t], dtype=_NUMPY[t]) for t in TYPES}
    snapshot = {t: np.zeros(offsets[t], dtype=_NUMPY[t]) for t in TYPES}
    index = {}  # "component.variable" -> (type, global index)
    for instance in instances.values():
        for type_ in TYPES:
            start, names = layout[(instance.name, type_)]
            if not names:
                continue
            vrs = (c_uint * len(names))(*[instance.ports[n].value_reference for n in names])
            view = values[type_][start:start + len(names)]
            pointer = view.ctypes.data_as(POINTER(_CTYPES[type_]))
            instance.outputs[type_] = (vrs, view, pointer)
            for k, n in enumerate(names):
                index[f"{instance.name}.{n}"] = (type_, start + k)
    return values, snapshot, index


def _inherited(scenario, connection) -> str:
    """`` (a connection of FILE)`` for a connection a base scenario wrote, else ""."""
    inherited = connection.origin and connection.origin != scenario.source
    return f" (a connection of {connection.origin})" if inherited else ""


def _connect_inputs(scenario, instances: dict, index: dict) -> list:
    by_target = {}
    unfed = []
    for connection in concrete_connections(scenario, instances):
        source = instances[connection.source_component]
        target = instances[connection.target_component]
        if connection.source not in index:
            outputs = [p.name for p in source.ports.values() if p.causality == "output"]
            close = difflib.get_close_matches(connection.source_variable, outputs, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(f"{scenario.source}: {connection.source!r} is not an "
                                f"output of {source.path.name}{hint}"
                                f"{_inherited(scenario, connection)}")
        port = target.ports.get(connection.target_variable)
        if port is None and _inherited(scenario, connection):
            unfed.append(connection)
            continue
        if port is None or port.causality != "input":
            inputs = [p.name for p in target.ports.values() if p.causality == "input"]
            close = difflib.get_close_matches(connection.target_variable, inputs, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(f"{scenario.source}: {connection.target!r} is not an "
                                f"input of {target.path.name}{hint}")
        source_type, source_index = index[connection.source]
        if source_type != port.type:
            raise ScenarioError(f"{scenario.source}: cannot connect {source_type} "
                                f"{connection.source!r} to {port.type} {connection.target!r}")
        by_target.setdefault((target.name, port.type), []).append(
            (port.value_reference, source_index, f"{connection.source} -> {connection.target}"))
    for (name, type_), pairs in by_target.items():
        vrs = (c_uint * len(pairs))(*[vr for vr, _, _ in pairs])
        buffer = np.zeros(len(pairs), dtype=_NUMPY[type_])
        sources = np.array([source_index for _, source_index, _ in pairs], dtype=np.intp)
        pointer = buffer.ctypes.data_as(POINTER(_CTYPES[type_]))
        instances[name].inputs[type_] = (vrs, buffer, pointer, sources)
        instances[name].input_connections[type_] = tuple(text for _, _, text in pairs)
    return unfed
