"""Scenario files as layers: each file found, its ``extends`` linearized, the layers applied.

A scenario file and the files it ``extends`` (a name or a list of names) are
read as layers: the extends graph is walked depth first, each file once, after
its bases, its bases in the order its list gives them; then the files' own
tables are applied in that order, each on what the ones before it built. A
file reached twice (two bases that extend one scenario) is one layer, at its
first place, so a later layer cannot restore a key an earlier one replaced.

Applying one layer: ``name`` and ``description`` are the file's own (never
inherited); a component's ``unset`` list drops parameters the layers before set
(each must have been set, or it is an error naming it); a ``profile`` (a named
loop of ``seasquirt_fmus.common.profiles``: ``thesis``, ``default``,
``accelerometer``) sets its parameters on every component whose FMU it names,
over what the layers before set and under what the file itself sets; then the
file's table is merged in (tables deep, ``order`` and ``record`` replaced, a connection to an
input already fed replaces the old one). A relative FMU path is made absolute
against the folder of the file that wrote it, and every parameter remembers the
file that set it (:attr:`seasquirt.scenario.Component.origins`), so a rejected
parameter can say where it came from.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
from importlib import resources
from pathlib import Path

__all__ = ["ScenarioError", "suggest", "check_keys", "builtin_scenarios", "read_layers",
           "TOP_LEVEL_KEYS", "EXPERIMENT_KEYS", "COMPONENT_KEYS", "SCENARIO_SUFFIX",
           "FMU_SUFFIX", "FORMER_NAMES"]

TOP_LEVEL_KEYS = {"name", "description", "extends", "profile", "experiment", "components",
                  "connections", "order", "record"}
EXPERIMENT_KEYS = {"stop_time", "step_size", "communication_step", "mode", "seed",
                   "start_time"}
COMPONENT_KEYS = {"fmu", "parameters", "unset"}
SCENARIO_SUFFIX = ".toml"  # a reference ending so is a file; any other is a built-in name
FMU_SUFFIX = ".fmu"  # an `fmu` ending so is a file; any other is a built model's name
_RELATIVE_RULE = "a relative path is resolved against the folder of the file that names it"
# Former parameter name -> current one (the plant's `model` is `dynamics`), for messages
# here and for an FMU whose slave class is not registered (seasquirt.start_values).
FORMER_NAMES = {"model": "dynamics"}


class ScenarioError(ValueError):
    """A scenario file is wrong; the message names the file and the key."""


def suggest(key: str, allowed) -> str:
    """``; did you mean 'x'?`` for the closest of ``allowed``, else the allowed names."""
    close = difflib.get_close_matches(key, sorted(allowed), n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; allowed: {sorted(allowed)}"


def check_keys(table: dict, allowed: set, where: str, source: str) -> None:
    """Fail on the first key of ``table`` not in ``allowed``, naming it and the closest."""
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{source}: unknown key {key!r} in {where}{suggest(key, allowed)}")


def builtin_scenarios() -> dict:
    """{name: Path} of the scenarios shipped in the package."""
    folder = resources.files("seasquirt") / "scenarios"
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir()
            if str(p).endswith(SCENARIO_SUFFIX)}


def _locate(reference: str, named_by: Path | None) -> Path:
    """The file of a scenario reference: a built-in name, or a path.

    From the command line or :func:`seasquirt.scenario.load_scenario`
    (``named_by`` None) an existing file wins, then a built-in name. In an
    ``extends`` a reference ending in ``.toml`` is a file, relative to the folder
    of the file ``named_by`` that names it; any other is a built-in name.
    """
    builtins = builtin_scenarios()
    if named_by is None:
        path = Path(reference)
        if path.is_file():
            return path
        if reference in builtins:
            return builtins[reference]
        if reference.endswith(SCENARIO_SUFFIX):
            raise ScenarioError(f"scenario file {reference!r} does not exist (looked for "
                                f"{path.absolute()})")
        raise ScenarioError(f"unknown scenario {reference!r}: not a file and not a built-in "
                            f"scenario{suggest(reference, builtins)}")
    if reference.endswith(SCENARIO_SUFFIX):
        path = Path(reference)
        if not path.is_absolute():
            path = (named_by.absolute().parent / path).resolve()
        if not path.is_file():
            raise ScenarioError(f"{named_by}: extends {reference!r}: no such file {path} "
                                f"({_RELATIVE_RULE})")
        return path
    if reference not in builtins:
        raise ScenarioError(f"{named_by}: extends {reference!r} is not a built-in scenario"
                            f"{suggest(reference, builtins)} (a file is named with its "
                            f"{SCENARIO_SUFFIX})")
    return builtins[reference]


def _load(path: Path) -> dict:
    source = str(path)
    try:
        with path.open("rb") as stream:
            data = tomllib.load(stream)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{source}: not valid TOML: {error}") from None
    check_keys(data, TOP_LEVEL_KEYS, "the top level", source)
    if isinstance(data.get("experiment"), dict):
        check_keys(data["experiment"], EXPERIMENT_KEYS, "[experiment]", source)
    for name, table in data.get("components", {}).items():
        if not isinstance(table, dict):
            raise ScenarioError(f"{source}: components.{name} must be a table")
        check_keys(table, COMPONENT_KEYS, f"[components.{name}]", source)
        if not isinstance(table.get("parameters", {}), dict):
            raise ScenarioError(f"{source}: components.{name}.parameters must be a table")
    return data


def _bases(data: dict, source: str) -> list:
    """The file's ``extends`` as a list of references (popped from ``data``)."""
    bases = data.pop("extends", [])
    if isinstance(bases, str):
        bases = [bases]
    if not isinstance(bases, list) or not all(isinstance(b, str) and b for b in bases):
        raise ScenarioError(f"{source}: extends = {bases!r} must be a scenario name or file, "
                            "or a list of them")
    return bases


def _linearize(path: Path, chain: tuple, done: set, layers: list) -> None:
    """Append ``path``'s bases (depth first, in list order, each once), then ``path``."""
    key = path.resolve()
    if key in chain:
        loop = " -> ".join(str(p) for p in chain[chain.index(key):] + (key,))
        raise ScenarioError(f"{path}: 'extends' loops back on itself: {loop}")
    if key in done:
        return
    data = _load(path)
    for reference in _bases(data, str(path)):
        _linearize(_locate(reference, path), chain + (key,), done, layers)
    done.add(key)
    layers.append((path, data))


def read_layers(reference: str) -> tuple[dict, str, dict]:
    """A scenario's merged TOML, its source and where each parameter came from.

    Parameters
    ----------
    reference : str
        A built-in scenario's name or a scenario file's path.

    Returns
    -------
    tuple
        ``(data, source, origins)``: the tables of every layer applied in order
        (``extends`` gone, FMU paths absolute), the file named (as given), and
        ``{"parameters": {component: {parameter: file that set it}},
        "connections": {"to" endpoint: file whose connection feeds it}}``.

    Raises
    ------
    ScenarioError
        A file that is missing (with the path tried and the file that named
        it), invalid TOML, a misspelt key, a loop in ``extends``, or an
        ``unset`` of a parameter no base sets.
    """
    path = _locate(reference, None)
    layers: list = []
    _linearize(path, (), set(), layers)
    merged: dict = {}
    parameters: dict = {}
    connections: dict = {}
    for layer_path, data in layers:
        merged.pop("name", None)
        merged.pop("description", None)
        _apply_unset(merged, data, parameters, str(layer_path))
        if "profile" in data:
            _apply_profile(merged, data, parameters, str(layer_path))
        _absolute_fmu_paths(data, layer_path)
        for name, table in data.get("components", {}).items():
            for parameter in table.get("parameters", {}):
                parameters.setdefault(name, {})[parameter] = str(layer_path)
        for table in data.get("connections", []):
            if isinstance(table, dict):
                connections[table.get("to")] = str(layer_path)
        merged = _merge(merged, data)
    return merged, str(path), {"parameters": parameters, "connections": connections}


def _apply_unset(merged: dict, data: dict, origins: dict, source: str) -> None:
    """Drop each component's ``unset`` parameters from what the earlier layers built."""
    for name, table in data.get("components", {}).items():
        if "unset" not in table:
            continue
        unset = table.pop("unset")
        if not isinstance(unset, list) or not all(isinstance(p, str) for p in unset):
            raise ScenarioError(f"{source}: components.{name}.unset = {unset!r} must be a list "
                                "of parameter names")
        inherited = merged.get("components", {}).get(name, {}).get("parameters", {})
        for parameter in unset:
            if parameter not in inherited:
                where = (f"its bases set {sorted(inherited)}" if inherited
                         else "its bases set no parameter of it")
                if FORMER_NAMES.get(parameter) in inherited:
                    where += (f"; {parameter!r} was renamed to {FORMER_NAMES[parameter]!r}: "
                              f"unset {FORMER_NAMES[parameter]!r}")
                raise ScenarioError(f"{source}: components.{name}.unset names {parameter!r}, "
                                    f"which no base scenario sets ({where})")
            del inherited[parameter]
            origins.get(name, {}).pop(parameter, None)


def _apply_profile(merged: dict, data: dict, origins: dict, source: str) -> None:
    """Set the parameters of the file's ``profile`` on the components it names (by FMU).

    The estimator's entry is its depth channel's (the heading estimator keeps its
    defaults in every profile).
    """
    from seasquirt_fmus.common.profiles import PROFILES, profile

    name = data.pop("profile")
    if not isinstance(name, str) or name not in PROFILES:
        close = difflib.get_close_matches(str(name), list(PROFILES), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(f"{source}: profile = {name!r} is not one of "
                            f"{', '.join(map(repr, PROFILES))}{hint}")
    chosen = profile(name)
    components = merged.setdefault("components", {})
    for component in sorted(set(components) | set(data.get("components", {}))):
        own = data.get("components", {}).get(component, {})
        table = components.setdefault(component, {})
        fmu = Path(str(own.get("fmu", table.get("fmu", "")))).stem
        values = chosen.get(fmu, {})
        channel = {**table.get("parameters", {}), **own.get("parameters", {})}.get(
            "channel", "depth")
        if fmu == "SeaSquirtEstimator" and channel != "depth":
            values = {}
        for parameter, value in values.items():
            table.setdefault("parameters", {})[parameter] = value
            origins.setdefault(component, {})[parameter] = f"{source} (profile {name!r})"


def _absolute_fmu_paths(data: dict, path: Path) -> None:
    """Each relative ``fmu`` path of the file at ``path`` made absolute beside it; all checked."""
    for name, table in data.get("components", {}).items():
        fmu = table.get("fmu")
        if not isinstance(fmu, str) or not fmu.endswith(FMU_SUFFIX):
            continue
        resolved = (path.absolute().parent / fmu).resolve()  # an absolute fmu stays itself
        if not resolved.is_file():
            raise ScenarioError(f"{path}: components.{name}.fmu = {fmu!r}: no such file "
                                f"{resolved} ({_RELATIVE_RULE})")
        table["fmu"] = str(resolved)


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
