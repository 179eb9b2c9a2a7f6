"""Scenario files: the system (components, connections, step order) and the experiment.

A scenario is TOML::

    name = "depth-step"
    description = "Robust depth control of the reduced model"
    extends = "other-scenario"        # optional: start from a built-in scenario or a file

    [experiment]
    stop_time = 120.0                 # [s]
    step_size = 0.2                   # [s] sample period T of the discrete FMUs
    communication_step = 0.2          # [s] master step h; T/k with k integer (default T)
    mode = "gauss-seidel"             # or "jacobi": every connection one step late
    seed = 1                          # scenario seed, spread to each component's `seed`

    [components.plant]
    fmu = "SeaSquirtPlant"            # a built model name, or a path to an .fmu
    parameters = { model = "reduced" }

    [[connections]]
    from = "plant.depth_measured"
    to = "controller.measurement"

    [[connections]]                   # every output of the estimator to the
    from = "estimator.*"              # controller input of the same name;
    to = "controller.*"               # explicit connections to an input win

    order = ["mission", "controller", "plant"]   # Gauss-Seidel order (top level)
    record = ["plant.depth", "controller.control"]   # optional; default: every output

Every key is checked: a misspelt key fails with a message that names it and the
closest valid key. Parameters and variables are checked against each FMU's
modelDescription when the system is loaded (see :mod:`seasquirt.master`).
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
import zlib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

__all__ = ["ScenarioError", "Scenario", "Component", "Connection", "Experiment",
           "load_scenario", "builtin_scenarios", "format_builtin_scenarios", "component_seed",
           "apply_overrides", "expand_connections"]

TOP_LEVEL_KEYS = {"name", "description", "extends", "experiment", "components",
                  "connections", "order", "record"}
EXPERIMENT_KEYS = {"stop_time", "step_size", "communication_step", "mode", "seed",
                   "start_time"}
COMPONENT_KEYS = {"fmu", "parameters"}
CONNECTION_KEYS = {"from", "to"}
MODES = ("gauss-seidel", "jacobi")


class ScenarioError(ValueError):
    """A scenario file is wrong; the message names the file and the key."""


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
    fmu: str
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    source: str  # "component.variable"
    target: str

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
        experiment = _experiment_from(data, self.source)
        return Scenario(self.name, self.description, experiment, self.components,
                        self.connections, self.order, self.record, self.source)


def _suggest(key: str, allowed) -> str:
    close = difflib.get_close_matches(key, sorted(allowed), n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; allowed: {sorted(allowed)}"


def _check_keys(table: dict, allowed: set, where: str, source: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{source}: unknown key {key!r} in {where}{_suggest(key, allowed)}")


def builtin_scenarios() -> dict:
    """{name: Path} of the scenarios shipped in the package."""
    folder = resources.files("seasquirt") / "scenarios"
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir()
            if str(p).endswith(".toml")}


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


def _read(reference: str, seen: tuple = ()) -> tuple[dict, str]:
    """Raw TOML of a scenario name or path, with `extends` merged in."""
    builtins = builtin_scenarios()
    path = Path(reference)
    if reference in builtins and not path.exists():
        path = builtins[reference]
    elif not path.exists():
        raise ScenarioError(f"unknown scenario {reference!r}: not a file and not a built-in "
                            f"scenario{_suggest(reference, builtins)}")
    source = str(path)
    if source in seen:
        raise ScenarioError(f"{source}: 'extends' loops back on itself via {list(seen)}")
    try:
        with path.open("rb") as stream:
            data = tomllib.load(stream)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{source}: not valid TOML: {error}") from None
    _check_keys(data, TOP_LEVEL_KEYS, "the top level", source)
    if "extends" in data:
        base, _ = _read(str(data.pop("extends")), seen + (source,))
        data = _merge(base, data)
    return data, source


def _merge(base: dict, override: dict) -> dict:
    """Deep merge for tables; connections of the override are appended, lists replaced."""
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if key == "connections":
            merged["connections"] = _merge_connections(merged.get("connections", []), value)
        elif isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _merge_connections(base: list, extra: list) -> list:
    # A connection to an input already fed replaces the old one, so a derived
    # scenario can re-wire an input without restating the whole list.
    targets = {c.get("to") for c in extra}
    return [c for c in base if c.get("to") not in targets] + list(extra)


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


def _parse(data: dict, source: str) -> Scenario:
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
        components[name] = Component(name, str(table["fmu"]), dict(table.get("parameters", {})))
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
                                    f"{component!r} in {endpoint!r}{_suggest(component, components)}")
        wildcards = [table[k].endswith(".*") for k in ("from", "to")]
        if any(wildcards) and not all(wildcards):
            raise ScenarioError(f"{source}: connection {number}: 'from' and 'to' must both end "
                                f"in '.*' or neither ({table['from']!r} -> {table['to']!r})")
        if table["to"] in fed:
            raise ScenarioError(f"{source}: input {table['to']!r} is fed twice (connections "
                                f"{fed[table['to']]} and {number})")
        fed[table["to"]] = number
        connections.append(Connection(table["from"], table["to"]))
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
    data, source = _read(reference)
    return _parse(data, source)


def apply_overrides(scenario: Scenario, assignments) -> Scenario:
    """Apply ``component.parameter=value`` strings (value parsed as TOML, else string)."""
    components = {n: Component(c.name, c.fmu, dict(c.parameters))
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
    return Scenario(scenario.name, scenario.description, scenario.experiment, components,
                    scenario.connections, scenario.order, scenario.record, scenario.source)


def component_seed(scenario_seed: int, component_name: str) -> int:
    """A component's seed derived from the scenario seed and its name.

    Deterministic across processes and platforms (CRC-32 of the name, not
    Python's salted ``hash``), different for each component, so two estimators
    never share a random stream.
    """
    return (scenario_seed * 1_000_003 + zlib.crc32(component_name.encode())) % (2**31 - 1)
