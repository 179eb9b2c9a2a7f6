"""Every FMU readme's parameter table, rendered from its slave class's declarations.

A slave class declares its parameters once (``parameters``, a tuple of
:class:`seasquirt_fmus.common.parameters.Parameter`, and ``tables``, a tuple of
``Table``); this module renders them as the Markdown block between
``<!-- generated:parameters ... -->`` and ``<!-- /generated:parameters -->`` of
the readme the FMU registry (``fmus/*/fmus.toml``) names. FMUs that share a
readme (the four controllers) get one table of the declarations all of them
share, then one table per FMU of its own. The estimator's readme has its own
renderer (``tests.design_tables.parameter_table``: channel defaults) and is left
out here. tests/unit/test_readme_tables.py checks that every block is current.
"""

from __future__ import annotations

import importlib
import re
import textwrap
from pathlib import Path

from seasquirt.build import discover

ROOT = Path(__file__).resolve().parents[1]
# readmes whose parameter block another renderer writes
OWN_RENDERER = (ROOT / "fmus" / "estimator" / "readme.md",)

HEADER = ("| parameter | type | default | unit | valid | meaning |", "|---|---|---|---|---|---|")
KEY = textwrap.fill(
    "\"valid\" is checked at initialization (a failure names the parameter and its value); "
    "\"set:\" is the variable's min/max in the modelDescription: a value outside is refused by "
    "its fmi2Set (fmi2Error, logged, the last good value kept). A choice is an Integer 1..n "
    "whose items its description lists; scenarios and `--set` name the item. A table is "
    "numbers a host sets as Real and Integer parameters, or one String of text.", width=96)


def block_pattern(name: str):
    """The text between ``<!-- generated:NAME ... -->`` and ``<!-- /generated:NAME -->``."""
    return re.compile(rf"(<!-- generated:{name}\b[^>]*-->\n)(.*?)(<!-- /generated:{name} -->)",
                      re.S)


def _value(value) -> str:
    """A default as a reader types it: six significant digits, true/false, quoted text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _interval(bounds) -> str:
    low, high = bounds
    return (f"[{'...' if low is None else _value(low)}, "
            f"{'...' if high is None else _value(high)}]")


def default_cell(parameter) -> str:
    """``depth (1)`` for a choice; the value otherwise."""
    if parameter.choices is not None:
        return f"{parameter.default} ({parameter.choices.value(parameter.default)})"
    return _value(parameter.default)


def valid_cell(parameter) -> str:
    """The choice's legend, the range checked at initialization, the set's min/max."""
    parts = []
    if parameter.choices is not None:
        parts.append(parameter.choices.legend())
    if parameter.valid:
        parts.append(parameter.valid)
    if parameter.bounds is not None:
        parts.append(f"set: {_interval(parameter.bounds)}")
    return "; ".join(parts) or "-"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def parameter_row(parameter) -> str:
    """One Markdown row: name, FMI type, default, unit, valid, description."""
    return (f"| `{parameter.name}` | {parameter.fmi_type} | {default_cell(parameter)} | "
            f"{parameter.unit or '-'} | {valid_cell(parameter)} | "
            f"{_cell(parameter.description)} |")


def _column_type(column) -> str:
    return "Integer" if column.choices is not None else "Real"


def _vector(table, column) -> str:
    """The stem of a column's vector in a table whose columns are not all Real."""
    return f"{table.name}_{column.name}"


def numeric_form(table) -> str:
    """The numeric variables of ``table``, e.g. ``schedule_rows`` and ``schedule[i,j]``."""
    names = ", ".join(column.name for column in table.columns)
    width = len(table.columns)
    if table.max_rows is None:
        return f"`{table.name}[j]` (Real, j = 1..{width}: {names})"
    count = f"`{table.rows_name}` (Integer, the rows used)"
    if table.matrix:
        return (f"{count} and `{table.name}[i,j]` (Real, i = 1..{table.max_rows}, "
                f"j = 1..{width}: {names})")
    vectors = " and ".join(f"`{_vector(table, column)}[i]` ({_column_type(column)})"
                           for column in table.columns)
    return f"{count} and {vectors}, i = 1..{table.max_rows}"


def _table_default(table) -> str:
    if not table.default_rows:
        return "no rows"
    rows = "; ".join(" ".join(_value(v) if not isinstance(v, str) else v for v in row)
                     for row in table.default_rows)
    return f"{len(table.default_rows)} rows: {rows}"


def _table_valid(table) -> str:
    parts = [] if table.rows_name is None else [f"rows: set: [0, {table.max_rows}]"]
    for column in table.columns:
        if column.choices is not None:
            parts.append(f"{column.name}: 1..{len(column.choices.items)}, listed below")
        elif column.bounds is not None:
            parts.append(f"{column.name}: set: {_interval(column.bounds)}")
    return "; ".join(parts) or "-"


def table_row(table) -> str:
    """One Markdown row for a table: its numeric variables and its String text form."""
    units = [column.unit for column in table.columns if column.unit]
    meaning = (f"{table.description}. Numbers: {numeric_form(table)}. Text: the String "
               f"`{table.name}` (default \"\"), {table.text_form}, which replaces the "
               "numbers when it is not empty")
    return (f"| `{table.name}` | table | {_table_default(table)} | "
            f"{' / '.join(units) or '-'} | {_table_valid(table)} | {_cell(meaning)} |")


def choice_legends(tables) -> list:
    """The items of every choice column, too many for a table cell."""
    lines = []
    for table in tables:
        for column in table.columns:
            if column.choices is not None:
                lines += ["", f"`{_vector(table, column)}[i]` ({column.choices.type_name}): "
                          f"{column.choices.legend()}."]
    return lines


def parameter_table(parameters, tables=()) -> list:
    """The lines of one Markdown table of ``parameters`` and ``tables``."""
    return (list(HEADER) + [parameter_row(p) for p in parameters]
            + [table_row(t) for t in tables] + choice_legends(tables))


def slave_classes(readme: Path) -> list:
    """(model name, slave class) of every registered FMU whose readme is ``readme``."""
    found = []
    for spec in discover():
        if spec.readme and (spec.source_dir / spec.readme).resolve() == readme.resolve():
            module = importlib.import_module(f"seasquirt_fmus.{spec.module}")
            found.append((spec.model_name, getattr(module, spec.class_name)))
    if not found:
        raise KeyError(f"no FMU in fmus/*/fmus.toml names {readme} as its readme")
    return found


def readme_parameters(readme: Path) -> str:
    """The generated block of ``readme``: one table, or the shared one and one per FMU."""
    classes = slave_classes(readme)
    lines = [KEY, ""]
    if len(classes) == 1:
        _, slave = classes[0]
        return "\n".join(lines + parameter_table(slave.parameters, slave.tables))
    shared = [p for p in classes[0][1].parameters
              if all(p in slave.parameters for _, slave in classes)]
    shared_tables = [t for t in classes[0][1].tables if all(t in s.tables for _, s in classes)]
    lines += [f"**Common to all {len(classes)}**", ""] + parameter_table(shared, shared_tables)
    for model_name, slave in classes:
        own = [p for p in slave.parameters if p not in shared]
        own_tables = [t for t in slave.tables if t not in shared_tables]
        lines += ["", f"**{model_name}**", ""]
        lines += (parameter_table(own, own_tables) if own or own_tables
                  else ["None of its own."])
    return "\n".join(lines)


def readmes() -> list:
    """Every registered FMU readme this module renders (the estimator's is not)."""
    paths = {(spec.source_dir / spec.readme).resolve() for spec in discover() if spec.readme}
    return sorted(p for p in paths if p not in {o.resolve() for o in OWN_RENDERER})
