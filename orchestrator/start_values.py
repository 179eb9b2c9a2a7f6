"""A scenario's parameter value as the FMU is set with it, checked against its modelDescription.

Scenarios, ``--set`` and every command write a choice by its item name
(``channel = "heading"``, ``plant.dynamics=reduced``); the FMU is set with a
number. :func:`start_value` turns one value into the FMI setter type and value
for one of fmpy's model variables, and refuses, before any FMU runs, what the
FMU would refuse at the set:

* a choice (an FMI 2.0 Enumeration, its items in the modelDescription's
  TypeDefinitions; or an Integer whose items the FMU's registered slave class
  declares) is set with fmi2SetInteger of the item's value; its name or its
  value is accepted, anything else names the items;
* a Real or Integer outside the variable's ``min``/``max`` names the range;
* a value of the wrong kind names the type expected.

The master (:mod:`seasquirt.master`), the export plan (:mod:`seasquirt.export_plan`)
and ``seasquirt check``'s live test set start values through this one function.

Tables (:func:`numeric_form`): a String parameter that holds a number table
(the mission ``schedule``, the plant's ``coefficient_overrides`` and
``buoyancy_events``) has a numeric form of Real/Integer/Enumeration parameters
the FMU's slave class declares (``Table.text_to_values``); the exports write
that form, so a host that applies no String start value (OMSimulator) still
flies the scenario's table.

Renames (:func:`renamed_to`): a parameter a scenario still writes by a former
name (the plant's ``model``, now ``dynamics``) is reported with the new name.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field

from .scenario_layers import FORMER_NAMES, ScenarioError

__all__ = ["Declarations", "declarations", "choice_items", "start_value", "fmu_start_values",
           "renamed_to", "rename_hint", "numeric_form", "FORMER_NAMES"]

_KINDS = {"Real": "a number", "Integer": "an integer", "Boolean": "true or false",
          "String": "a string"}


@dataclass(frozen=True)
class Declarations:
    """A registered slave class's parameter declarations (empty for a foreign FMU)."""

    parameters: dict = field(default_factory=dict)  # name -> Parameter
    tables: dict = field(default_factory=dict)  # String parameter name -> Table


_DECLARATIONS: dict = {}  # model name -> Declarations, read once per process


def declarations(model_name: str) -> Declarations:
    """The declarations of the slave class registered under ``model_name`` (fmus/*/fmus.toml).

    An FMU that is not one of ours, or a class without declarations, gives
    empty ones: everything then comes from its modelDescription alone.
    """
    if model_name not in _DECLARATIONS:
        from .build import discover

        found = Declarations()
        for spec in discover():
            if spec.model_name != model_name:
                continue
            module = importlib.import_module(f"seasquirt_fmus.{spec.module}")
            slave = getattr(module, spec.class_name)
            tables = tuple(getattr(slave, "tables", ()))
            # a table's cells are parameters too (an Enumeration column is a choice)
            declared = tuple(getattr(slave, "parameters", ())) + tuple(
                p for t in tables for p in t.parameters())
            found = Declarations({p.name: p for p in declared}, {t.name: t for t in tables})
        _DECLARATIONS[model_name] = found
    return _DECLARATIONS[model_name]


def choice_items(variable, declared: Declarations | None = None):
    """``[(name, value)]`` of a choice variable, or None when ``variable`` is no choice.

    An Enumeration's items come from its declaredType in the modelDescription;
    an Integer is a choice when ``declared`` gives it ``choices`` (numbered
    1..n in order, as the FMUs number them).
    """
    if variable.type == "Enumeration" and variable.declaredType is not None:
        return [(item.name, int(item.value)) for item in variable.declaredType.items]
    if variable.type == "Integer" and declared is not None:
        parameter = declared.parameters.get(variable.name)
        choices = getattr(parameter, "choices", None)
        # An FMU built from other sources may number other items: its max must agree.
        high = _bound(variable, "max")
        if choices is not None and high in (None, len(choices.items)):
            return [(name, value) for value, name in enumerate(choices.items, start=1)]
    return None


def _listing(items) -> str:
    return ", ".join(f"{name!r} ({value})" for name, value in items)


def _bound(variable, key: str):
    text = getattr(variable, key, None)
    if text is None and variable.declaredType is not None:
        text = getattr(variable.declaredType, key, None)
    return None if text in (None, "") else float(text)


def start_value(variable, value, *, where: str, declared: Declarations | None = None):
    """``(setter type, value)`` that sets ``value`` as the start of ``variable``.

    Parameters
    ----------
    variable : fmpy ModelVariable
        The FMU's variable (its type, declaredType, min and max are read).
    value : object
        What the scenario says: an item name or value for a choice, a number,
        a bool or a string.
    where : str
        ``"<scenario file>: component.parameter"``, the start of every message.
    declared : Declarations, optional
        The slave class's declarations (choices of an Integer).

    Returns
    -------
    tuple
        ``("Real" | "Integer" | "Boolean" | "String", value)``: a choice as
        ``("Integer", item value)``.

    Raises
    ------
    ScenarioError
        A name or number that is not an item, a number outside min/max, a value
        of the wrong kind.
    """
    items = choice_items(variable, declared)
    if items is not None:
        for name, number in items:
            if value == name or (isinstance(value, int) and not isinstance(value, bool)
                                 and value == number):
                return "Integer", number
        return _refuse(where, value, f"is not one of {_listing(items)}")
    kind = "Integer" if variable.type == "Enumeration" else variable.type
    if kind == "Real":
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return _refuse(where, value, f"expected {_KINDS[kind]} (a Real)")
        value = float(value)
        if not math.isfinite(value):
            return _refuse(where, value, "is not finite")
    elif kind == "Integer":
        if not isinstance(value, int) or isinstance(value, bool):
            return _refuse(where, value, f"expected {_KINDS[kind]} (an Integer)")
    elif kind == "Boolean":
        if not isinstance(value, bool):
            return _refuse(where, value, f"expected {_KINDS[kind]} (a Boolean)")
    elif kind == "String":
        if not isinstance(value, str):
            return _refuse(where, value, f"expected {_KINDS[kind]} (a String)")
    else:
        return _refuse(where, value, f"its FMU declares it of type {variable.type}, which "
                                     "seasquirt cannot set")
    if kind in ("Real", "Integer"):
        low, high = _bound(variable, "min"), _bound(variable, "max")
        if (low is not None and value < low) or (high is not None and value > high):
            shown = (f"[{_number(low)}, {_number(high)}]" if low is not None and high is not None
                     else f">= {_number(low)}" if low is not None else f"<= {_number(high)}")
            unit = f" {variable.unit}" if getattr(variable, "unit", None) else ""
            return _refuse(where, value, f"is outside its range {shown}{unit} (the FMU's "
                                         "min/max)")
    return kind, value


def _number(bound: float) -> str:
    return str(int(bound)) if bound == int(bound) else repr(bound)


def _refuse(where: str, value, problem: str):
    raise ScenarioError(f"{where} = {value!r} {problem}")


def renamed_to(name: str, variables, declared: Declarations | None = None):
    """The current name of a parameter ``name`` the FMU no longer has, or None.

    ``variables`` are the FMU's variable names. The slave class's
    ``renamed_from`` says it; for an FMU not registered here,
    :data:`FORMER_NAMES` does when the FMU has the new name and not the old.
    """
    if name in variables:
        return None
    if declared is not None:
        for parameter in declared.parameters.values():
            if name in getattr(parameter, "renamed_from", ()) and parameter.name in variables:
                return parameter.name
    new = FORMER_NAMES.get(name)
    return new if new is not None and new in variables else None


def rename_hint(component: str, name: str, new: str) -> str:
    """``; it was renamed to 'dynamics': write dynamics = ...`` for a message."""
    return (f"; {name!r} was renamed to {new!r}: write {new} = ... in "
            f"[components.{component}.parameters] (or --set {component}.{new}=...)")


def numeric_form(parameters: dict, variables: dict, declared: Declarations, *,
                 where: str) -> dict:
    """``parameters`` with each table's text replaced by its numeric variables.

    Parameters
    ----------
    parameters : dict
        ``{name: value}`` as the scenario gives them.
    variables : dict
        ``{name: fmpy ModelVariable}`` of the FMU.
    declared : Declarations
        Its slave class's tables.
    where : str
        ``"<scenario file>: component"`` for messages.

    Returns
    -------
    dict
        A new dict: a String table parameter whose numeric form the FMU has is
        gone, its rows given by the numeric variables (the row count and each
        cell, Enumeration columns by item name) instead; an empty text (the
        FMU's own numeric form) is dropped. A table with more rows than the
        numeric form holds keeps its text.

    Raises
    ------
    ScenarioError
        A row the table's parser refuses, naming the parameter and the row.
    """
    converted = dict(parameters)
    for name, table in declared.tables.items():
        text = parameters.get(name)
        if not isinstance(text, str):
            continue
        numeric = [table.cell_name(i, j) for i, j, _ in table.cells()]
        if table.rows_name is not None:
            numeric.append(table.rows_name)
        if not all(n in variables for n in numeric):
            continue  # an FMU built before the table had a numeric form
        if not text.strip():
            del converted[name]
            continue
        try:
            rows = table.parse(text, f"parameter {name}")
            if table.max_rows is not None and len(rows) > table.max_rows:
                continue  # only the text holds it
            values = table.text_to_values(text)
        except ValueError as error:
            raise ScenarioError(f"{where}.{name}: {error}") from None
        del converted[name]
        converted.update(values)
    return converted


def fmu_start_values(fmu, values: dict) -> dict:
    """``values`` as fmpy's ``simulate_fmu(start_values=...)`` takes them for our FMU ``fmu``.

    A choice given by its item name becomes the item's value (fmpy sets an
    Integer and would refuse the name), a table given as text becomes its
    numeric variables, and every value is checked against the modelDescription
    as the master checks it::

        from fmpy import simulate_fmu
        from seasquirt.start_values import fmu_start_values
        fmu = "build/fmus/PolePlacementController.fmu"
        simulate_fmu(fmu, start_values=fmu_start_values(fmu, {"channel": "heading"}))

    Parameters
    ----------
    fmu : str or Path
        The .fmu file.
    values : dict
        ``{parameter: value}`` as a scenario writes them.

    Returns
    -------
    dict

    Raises
    ------
    ScenarioError
        Naming the parameter, the value and what the FMU accepts.
    """
    from fmpy import read_model_description

    description = read_model_description(str(fmu))
    variables = {v.name: v for v in description.modelVariables}
    declared = declarations(description.modelName)
    where = f"{fmu}"
    converted = {}
    for name, value in numeric_form(dict(values), variables, declared, where=where).items():
        variable = variables.get(name)
        if variable is None:
            new = renamed_to(name, variables, declared)
            hint = f"; it was renamed to {new!r}" if new else ""
            raise ScenarioError(f"{where}: no parameter {name!r}{hint}")
        converted[name] = start_value(variable, value, where=f"{where}: {name}",
                                      declared=declared)[1]
    return converted
