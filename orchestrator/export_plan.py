"""The export plan: a scenario resolved against the built FMUs, for the three exports.

The SSP (:mod:`seasquirt.ssp`), OSP-IS (:mod:`seasquirt.osp`) and container
(:mod:`seasquirt.container`) writers all start from one :class:`ExportPlan`:
the scenario resolved against the built FMUs' modelDescriptions, so every
wildcard connection (``a.*`` -> ``b.*``) is expanded to concrete, typed
connections, exactly as :class:`seasquirt.master.Master` expands them (an
explicit connection to an input wins over a wildcard), and every parameter
carries the FMI type a host sets it with, checked as the master checks it
(:mod:`seasquirt.start_values`): a choice as the Integer of its item (the one
form libcosim and Ecos both apply), a table's text as its numeric variables,
so the exports of the built-in scenarios carry no String. The parameters a host
must set are those of the scenario plus what our master adds: each component's
``seed`` (derived from the scenario seed and the component name) and
``sample_time`` (the scenario's T).

This module imports none of the writers, and the command (:mod:`seasquirt.export`)
imports them all, so the writers and the command depend on the plan and never
on each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .fmi3_master import fmi_version, load_fmi3
from .master import resolve_fmu
from .scenario import Scenario, ScenarioError, component_seed, expand_connections
from .start_values import declarations, numeric_form, rename_hint, renamed_to, start_value

__all__ = ["ExportPlan", "PlannedConnection", "Variable", "build_plan", "format_value"]


@dataclass(frozen=True)
class Variable:
    """One FMU variable as the exports need it."""

    name: str
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    variability: str
    unit: str
    description: str
    value_reference: int


@dataclass(frozen=True)
class PlannedConnection:
    source_component: str
    source_variable: str
    target_component: str
    target_variable: str
    type: str


@dataclass
class ExportPlan:
    """A scenario resolved against the FMUs: concrete connections, typed parameters.

    ``components`` keeps the scenario's Gauss-Seidel ``order``.
    """

    scenario: Scenario
    fmu_paths: dict  # component -> Path of its .fmu
    variables: dict  # component -> {name: Variable}
    connections: list  # PlannedConnection, explicit ones after the wildcard ones
    parameters: dict  # component -> {name: (setter type, value)}, a choice ("Integer", n)
    model_names: dict = field(default_factory=dict)  # component -> modelName
    # Connections a base scenario wrote to an input the component's FMU lacks: left
    # out, as the master leaves them out (seasquirt.wiring.wire), and reported.
    left_out: list = field(default_factory=list)

    @property
    def components(self) -> tuple:
        return tuple(self.scenario.order)

    @property
    def step_size(self) -> float:
        """T [s], the sample period of the discrete FMUs."""
        return self.scenario.experiment.step_size

    @property
    def communication_step(self) -> float:
        """h [s], the host's step (T/k)."""
        return self.scenario.experiment.communication_step

    def connected_inputs(self, component: str) -> list:
        return [c.target_variable for c in self.connections if c.target_component == component]

    def outputs(self, component: str) -> list:
        return [v for v in self.variables[component].values() if v.causality == "output"]

    def fmu_files(self) -> dict:
        """{file name: Path} of the distinct FMU files (two instances may share one)."""
        files = {}
        for component in self.components:
            path = self.fmu_paths[component]
            name = path.name
            if name in files and files[name].resolve() != path.resolve():
                raise ScenarioError(f"two different FMU files are both named {name!r}: "
                                    f"{files[name]} and {path}")
            files[name] = path
        return files


def _variables(description) -> dict:
    return {v.name: Variable(v.name, v.type, v.causality, v.variability or "", v.unit or "",
                             v.description or "", v.valueReference)
            for v in description.modelVariables}


def _typed(scenario: Scenario, component: str, description, values: dict) -> dict:
    """``{name: (type, value)}`` a host sets: choices as Integers, tables in numeric form.

    Every value is checked as the master checks it (:func:`.start_values.start_value`):
    a choice's name becomes its item value, so an Enumeration is written as the
    Integer both libcosim and Ecos set; a table's text becomes its numeric
    variables (:func:`.start_values.numeric_form`), so no host needs a String
    for it.
    """
    where = f"{scenario.source}: {component}"
    variables = {v.name: v for v in description.modelVariables}
    declared = declarations(description.modelName)
    for name in values:
        variable = variables.get(name)
        if variable is None or variable.causality not in ("parameter", "input"):
            new = renamed_to(name, variables, declared)
            hint = rename_hint(component, name, new) if new is not None else ""
            raise ScenarioError(f"{scenario.source}: component {component!r} has no parameter "
                                f"{name!r}{hint}")
    numeric = numeric_form(values, variables, declared, where=where)
    return {name: start_value(variables[name], value, declared=declared,
                              where=f"{where}.{name}")
            for name, value in numeric.items()}


def build_plan(scenario: Scenario, fmu_dir: Path | None = None) -> ExportPlan:
    """Resolve ``scenario`` against the built FMUs (no FMU is instantiated)."""
    fmu_paths, variables, model_names, descriptions = {}, {}, {}, {}
    generation3 = set()
    for name in scenario.order:
        path = resolve_fmu(scenario.components[name].fmu, fmu_dir)
        if fmi_version(path) == "3.0":  # read as the master reads it (FMI 2.0 types)
            generation3.add(name)
            description = load_fmi3(path)[0]
        else:
            description = read_model_description(str(path))
        fmu_paths[name] = path
        variables[name] = _variables(description)
        model_names[name] = description.modelName
        descriptions[name] = description
    parameters = {}
    for name in scenario.order:
        component = scenario.components[name]
        values = dict(component.parameters)
        # What our master adds, so every host runs the same random streams and T.
        if "seed" in variables[name] and "seed" not in values:
            values["seed"] = component_seed(scenario.experiment.seed, name)
        if "sample_time" in variables[name] and "sample_time" not in values:
            values["sample_time"] = scenario.experiment.step_size
        parameters[name] = _typed(scenario, name, descriptions[name], values)
        if name in generation3:
            parameters[name] = _fmi3_names(parameters[name], descriptions[name])
    connections, left_out = _expand(scenario, variables)
    return ExportPlan(scenario, fmu_paths, variables, connections, parameters, model_names,
                      left_out)


def _fmi3_names(typed: dict, view) -> dict:
    """``typed`` with a table's text under its FMI 3.0 name, ``<table>_text``.

    An SSP 1.0 parameter set holds no array, so an FMI 3.0 table (a Float64
    array whose row count is a structural parameter) is set by its text; the
    master's view of the FMU shows that String under the table's own name.
    """
    texts = set(declarations(view.modelName).tables)
    return {f"{name}_text" if name in texts and type_ == "String" else name: (type_, value)
            for name, (type_, value) in typed.items()}


def _expand(scenario: Scenario, variables: dict) -> tuple:
    """Concrete, checked connections (wildcards by :func:`.scenario.expand_connections`).

    Returns the connections and the inherited ones left out because the
    target's FMU lacks their input (the master's rule, so an export of a
    foreign controller's scenario is the system the master runs).
    """
    connections, left_out = [], []
    for c in expand_connections(scenario, variables):
        sc, sv, tc, tv = (c.source_component, c.source_variable, c.target_component,
                          c.target_variable)
        source = variables[sc].get(sv)
        target = variables[tc].get(tv)
        if source is None or source.causality != "output":
            raise ScenarioError(f"{scenario.source}: {sc}.{sv} is not an output")
        if target is None and c.origin and c.origin != scenario.source:
            left_out.append(c)
            continue
        if target is None or target.causality != "input":
            raise ScenarioError(f"{scenario.source}: {tc}.{tv} is not an input")
        if source.type != target.type:
            raise ScenarioError(f"{scenario.source}: cannot connect {source.type} {sc}.{sv} "
                                f"to {target.type} {tc}.{tv}")
        connections.append(PlannedConnection(sc, sv, tc, tv, source.type))
    return connections, left_out


def format_value(type_: str, value) -> str:
    """An XML attribute value: repr for reals (round-trips), lower-case booleans."""
    if type_ == "Real":
        return repr(float(value))
    if type_ == "Boolean":
        return "true" if value else "false"
    return str(value)
