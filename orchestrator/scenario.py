"""Scenario files: the system (components, connections, step order) and the experiment.

A scenario is TOML::

    name = "depth-step"
    description = "Robust depth control of the reduced model"
    extends = "other-scenario"        # optional: a built-in name or a .toml file, or a list

    [experiment]
    stop_time = 120.0                 # [s]
    step_size = 0.2                   # [s] sample period T of the discrete FMUs
    communication_step = 0.2          # [s] master step h; T/k with k integer (default T)
    mode = "gauss-seidel"             # or "jacobi": every connection one step late
    seed = 1                          # scenario seed, spread to each component's `seed`

    [components.plant]
    fmu = "SeaSquirtPlant"            # a built model's name, or a path to an .fmu file
    parameters = { dynamics = "reduced" }
    unset = ["channel"]               # with extends: drop parameters the bases set

    [[connections]]
    from = "plant.depth_measured"
    to = "controller.measurement"

    [[connections]]                   # every output of the estimator to the
    from = "estimator.*"              # controller input of the same name;
    to = "controller.*"               # explicit connections to an input win

    order = ["mission", "controller", "plant"]   # Gauss-Seidel order (top level)
    record = ["plant.depth", "controller.control"]   # optional; default: every output

Names and paths. A reference ending in ``.toml`` (``extends``) or ``.fmu``
(``fmu``) is a file; a relative one is resolved against the folder of the
scenario file that writes it, also when that file is a base reached through
``extends``, never against the current folder. Any other reference is a
built-in: a scenario of ``orchestrator/scenarios/`` or a model built into the
FMU directory. (The scenario given to :func:`load_scenario` or ``seasquirt
run`` is the one exception: an existing file of that name, else a built-in.) A
missing file is an error that gives the absolute path tried and the file that
named it. A campaign spec's ``scenario`` follows the same rule against the
spec's folder (:mod:`seasquirt.campaign.spec`).

``extends`` and layers. ``extends = ["autonomous-lqg", "autonomous-accelerometer"]``
composes: the files are linearized depth first (each file once, after its
bases, the bases in list order: here autonomous, autonomous-lqg,
autonomous-accelerometer, this file) and each file's own table is applied in
that order, so where two layers set one key the later wins, and the second
base, which extends autonomous too, does not restore the PP controller the
first replaced. A file's tables merge deeply into what the layers before it
built (a component's parameters key by key), ``order`` and ``record`` are
replaced, a connection to an input already fed replaces the old one; ``name``
and ``description`` are never inherited (the name defaults to the file's
stem). A loop in ``extends`` is an error that shows the chain.

``unset`` drops inherited parameters, so an FMU that lacks one (a controller of
your own without ``channel``) keeps its own defaults: it applies after the
bases are merged and before this file's own parameters, and naming a parameter
no base sets is an error. Every parameter remembers the file that set it, so a
parameter the FMU does not have is reported with the base that set it and the
``unset`` that drops it (:mod:`seasquirt.master`).

Every key is checked: a misspelt key fails with a message that names it, its
file and the closest valid key. Parameters and variables are checked against
each FMU's modelDescription when the system is loaded (see :mod:`seasquirt.master`).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from .scenario_layers import (COMPONENT_KEYS, EXPERIMENT_KEYS, ScenarioError, builtin_scenarios,
                              read_layers)
from .scenario_layers import check_keys as _check_keys
from .scenario_layers import suggest as _suggest

__all__ = ["ScenarioError", "Scenario", "Component", "Connection", "Experiment",
           "load_scenario", "builtin_scenarios", "format_builtin_scenarios", "component_seed",
           "apply_overrides", "expand_connections"]

CONNECTION_KEYS = {"from", "to"}
MODES = ("gauss-seidel", "jacobi")


@dataclass(frozen=True)
class Experiment:
    stop_time: float = 60.0  # [s]
    step_size: float = 0.2  # [s] T
    communication_step: float = 0.2  # [s] h
    mode: str = "gauss-seidel"
    seed: int = 0
    start_time: float = 0.0  # [s]

    @property
    def steps(self) -> int:
        """Number of communication steps from start to stop."""
        return int(round((self.stop_time - self.start_time) / self.communication_step))


@dataclass(frozen=True)
class Component:
    name: str
    fmu: str  # a built model's name, or an absolute .fmu path once loaded from a file
    parameters: dict = field(default_factory=dict)
    # parameter -> the scenario file that set it, for messages (not part of equality)
    origins: dict = field(default_factory=dict, compare=False, repr=False)


@dataclass(frozen=True)
class Connection:
    source: str  # "component.variable"
    target: str
    # the scenario file that wrote it, for messages (not part of equality)
    origin: str = field(default="", compare=False, repr=False)

    @property
    def source_component(self) -> str:
        return self.source.split(".", 1)[0]

    @property
    def source_variable(self) -> str:
        return self.source.split(".", 1)[1]

    @property
    def target_component(self) -> str:
        return self.target.split(".", 1)[0]

    @property
    def target_variable(self) -> str:
        return self.target.split(".", 1)[1]



def expand_connections(scenario, ports: dict) -> list:
    """The scenario's connections with each wildcard 'a.*' -> 'b.*' expanded.

    A wildcard pairs every output of a with b's input of the same name;
    explicit connections to an input override a wildcard's. The master (its
    loaded instances' ports) and the export plan (the model descriptions'
    variables) expand through this one function.

    Parameters
    ----------
    scenario : Scenario
        Its ``connections``, wildcards and explicit ones, and its ``source``.
    ports : dict
        ``{component name: {port name: object with a causality attribute}}``.

    Returns
    -------
    list of Connection
        The expanded wildcards, then the explicit connections (unchecked).

    Raises
    ------
    ScenarioError
        A wildcard that matches no output/input pair.
    """
    explicit = [c for c in scenario.connections if not c.source.endswith(".*")]
    explicit_targets = {c.target for c in explicit}
    expanded = []
    for c in scenario.connections:
        if not c.source.endswith(".*"):
            continue
        source, target = ports[c.source_component], ports[c.target_component]
        matched = 0
        for name, port in source.items():
            peer = target.get(name)
            if port.causality == "output" and peer is not None and peer.causality == "input":
                matched += 1
                if f"{c.target_component}.{name}" not in explicit_targets:
                    expanded.append(Connection(f"{c.source_component}.{name}",
                                               f"{c.target_component}.{name}"))
        if matched == 0:
            raise ScenarioError(f"{scenario.source}: {c.source!r} -> {c.target!r} "
                                "matches no output/input pair of the same name")
    return expanded + explicit

@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    experiment: Experiment
    components: dict  # name -> Component, in file order
    connections: tuple
    order: tuple
    record: tuple | None
    source: str  # where it came from, for messages

    def with_experiment(self, **changes) -> "Scenario":
        data = {**self.experiment.__dict__, **changes}
        return dataclasses.replace(self, experiment=_experiment_from(data, self.source))


def format_builtin_scenarios() -> str:
    """The ``seasquirt scenarios`` listing: each built-in scenario and its description.

    A scenario that does not load is listed with its error, so one broken file
    does not hide the others.
    """
    lines = []
    for name in sorted(builtin_scenarios()):
        try:
            description = load_scenario(name).description
        except ScenarioError as error:
            description = f"(invalid: {error})"
        lines.append(f"{name:28s} {description}")
    return "\n".join(lines)


def _experiment_from(table: dict, source: str) -> Experiment:
    _check_keys(table, EXPERIMENT_KEYS, "[experiment]", source)
    defaults = Experiment()
    values = {}
    for key in ("stop_time", "step_size", "start_time"):
        value = table.get(key, getattr(defaults, key))
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScenarioError(f"{source}: experiment.{key} = {value!r} must be a finite number")
        values[key] = float(value)
    if values["step_size"] <= 0:
        raise ScenarioError(f"{source}: experiment.step_size = {values['step_size']} must be > 0")
    if values["stop_time"] <= values["start_time"]:
        raise ScenarioError(f"{source}: experiment.stop_time = {values['stop_time']} must "
                            f"exceed start_time = {values['start_time']}")
    h = float(table.get("communication_step", values["step_size"]))
    ratio = values["step_size"] / h if h > 0 else math.nan
    if not (h > 0 and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
        raise ScenarioError(f"{source}: experiment.communication_step = {h!r} must be "
                            f"step_size / k for an integer k >= 1")
    mode = table.get("mode", defaults.mode)
    if mode not in MODES:
        raise ScenarioError(f"{source}: experiment.mode = {mode!r}{_suggest(str(mode), MODES)}")
    seed = table.get("seed", defaults.seed)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ScenarioError(f"{source}: experiment.seed = {seed!r} must be an integer >= 0")
    return Experiment(communication_step=h, mode=mode, seed=seed, **values)


def _parse(data: dict, source: str, origins: dict) -> Scenario:
    experiment = _experiment_from(data.get("experiment", {}), source)
    components = {}
    for name, table in data.get("components", {}).items():
        if not isinstance(table, dict):
            raise ScenarioError(f"{source}: components.{name} must be a table")
        _check_keys(table, COMPONENT_KEYS, f"[components.{name}]", source)
        if "fmu" not in table:
            raise ScenarioError(f"{source}: components.{name} has no 'fmu' key")
        if "." in name:
            raise ScenarioError(f"{source}: component name {name!r} must not contain '.'")
        parameters = dict(table.get("parameters", {}))
        set_by = origins["parameters"].get(name, {})
        components[name] = Component(name, str(table["fmu"]), parameters,
                                     {p: f for p, f in set_by.items() if p in parameters})
    if not components:
        raise ScenarioError(f"{source}: no [components]")
    connections = []
    fed = {}
    for number, table in enumerate(data.get("connections", []), start=1):
        _check_keys(table, CONNECTION_KEYS, f"connection {number}", source)
        for key in ("from", "to"):
            endpoint = table.get(key)
            if not isinstance(endpoint, str) or "." not in endpoint:
                raise ScenarioError(f"{source}: connection {number}: {key} = {endpoint!r} must "
                                    "be 'component.variable'")
            component = endpoint.split(".", 1)[0]
            if component not in components:
                raise ScenarioError(f"{source}: connection {number}: unknown component "
                                    f"{component!r} in {endpoint!r}"
                                    f"{_suggest(component, components)}")
        wildcards = [table[k].endswith(".*") for k in ("from", "to")]
        if any(wildcards) and not all(wildcards):
            raise ScenarioError(f"{source}: connection {number}: 'from' and 'to' must both end "
                                f"in '.*' or neither ({table['from']!r} -> {table['to']!r})")
        if table["to"] in fed:
            raise ScenarioError(f"{source}: input {table['to']!r} is fed twice (connections "
                                f"{fed[table['to']]} and {number})")
        fed[table["to"]] = number
        connections.append(Connection(table["from"], table["to"],
                                      origins["connections"].get(table["to"], source)))
    order = tuple(data.get("order", components))
    for name in order:
        if name not in components:
            raise ScenarioError(f"{source}: order names unknown component {name!r}"
                                f"{_suggest(name, components)}")
    missing = set(components) - set(order)
    if missing or len(set(order)) != len(order):
        raise ScenarioError(f"{source}: order must list every component once; missing "
                            f"{sorted(missing)}, given {list(order)}")
    record = data.get("record")
    if record is not None:
        for item in record:
            if not isinstance(item, str) or item.split(".", 1)[0] not in components:
                raise ScenarioError(f"{source}: record entry {item!r} must be "
                                    "'component.variable' of a known component")
        record = tuple(record)
    return Scenario(str(data.get("name", Path(source).stem)), str(data.get("description", "")),
                    experiment, components, tuple(connections), order, record, source)


def load_scenario(reference: str) -> Scenario:
    """Load a built-in scenario by name or a scenario file by path."""
    data, source, origins = read_layers(reference)
    return _parse(data, source, origins)


def apply_overrides(scenario: Scenario, assignments) -> Scenario:
    """Apply ``component.parameter=value`` strings (value parsed as TOML, else string)."""
    components = {n: dataclasses.replace(c, parameters=dict(c.parameters),
                                         origins=dict(c.origins))
                  for n, c in scenario.components.items()}
    for assignment in assignments:
        target, sep, text = assignment.partition("=")
        if not sep or "." not in target:
            raise ScenarioError(f"override {assignment!r} must be component.parameter=value")
        component, parameter = target.split(".", 1)
        if component not in components:
            raise ScenarioError(f"override {assignment!r}: unknown component {component!r}"
                                f"{_suggest(component, components)}")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        components[component].parameters[parameter] = value
        components[component].origins.pop(parameter, None)  # set here, not by a file
    return dataclasses.replace(scenario, components=components)


def component_seed(scenario_seed: int, component_name: str) -> int:
    """A component's seed derived from the scenario seed and its name.

    Deterministic across processes and platforms (CRC-32 of the name, not
    Python's salted ``hash``), different for each component, so two estimators
    never share a random stream.
    """
    return (scenario_seed * 1_000_003 + zlib.crc32(component_name.encode())) % (2**31 - 1)
