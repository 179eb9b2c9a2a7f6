"""One declaration per FMU parameter: name, type, default, unit, bounds or choices, text.

Every slave declares its parameters as a tuple of :class:`Parameter` (and its
number tables as :class:`Table`); from those declarations come the FMI
variables and their modelDescription entries (``fmi.SlaveBase``), the checks
at the set and at initialization, the readme tables (``tests/design_tables.py``)
and the orchestrator's ``--set`` checking (which reads the modelDescription they
write). Nothing about a parameter is written twice.

Choices are not Strings: some hosts (OMSimulator) apply only Real, Integer and
Boolean start values, so a String choice would be dropped silently. Nor FMI 2.0
Enumerations: libcosim drops Enumeration variables from the model, so there a
choice could not be set at all. A choice is an Integer 1..n (its min and max)
whose description lists the items in declaration order (``1 = depth, 2 =
heading``); the slave keeps the item's *name* in its attribute, so the
algorithms compare names. ``Choice.type_name`` is the Enumeration type an FMI
3.0 build declares.

Free-form Strings that hold numbers (the mission schedule, the buoyancy
events, the coefficient overrides) have a numeric form, a :class:`Table` of
Real (and choice) parameters with its row count, the way Modelica tools
export arrays (``schedule[2,3]``). The String stays as a convenience: empty
(its default) means the numeric form; text replaces the numeric form whole.
"""

from dataclasses import dataclass
import math
import re

__all__ = ["Choice", "Parameter", "Column", "Table", "range_problem", "declared_type"]

# Ranges checked at initialization: "> 0" / ">= 0" or an interval "(0, 1]", "[0, 1)".
_COMPARISON = re.compile(r"^(>=|>|<=|<) (\S+)$")
_INTERVAL = re.compile(r"^([\[(])(\S+), (\S+)([\])])$")


@dataclass(frozen=True)
class Choice:
    """A choice among named items, numbered 1..n in order (an FMI 3.0 Enumeration).

    Parameters
    ----------
    type_name : str
        The SimpleType's name in the modelDescription, e.g. ``"Channel"``.
    items : tuple of str
        The names a host sees and a scenario writes.
    descriptions : tuple of str, optional
        One text per item for the modelDescription.
    """

    type_name: str
    items: tuple
    descriptions: tuple = ()

    def value(self, name: str) -> int:
        """The value (1..n) of the item ``name``."""
        return self.items.index(name) + 1

    def name(self, value: int) -> str:
        """The item whose value is ``value``; KeyError when none is."""
        if not isinstance(value, int) or isinstance(value, bool) or not (
                1 <= value <= len(self.items)):
            raise KeyError(value)
        return self.items[value - 1]

    def listing(self) -> str:
        """``1 (depth), 2 (heading)``: the items as a message shows them."""
        return ", ".join(f"{i} ({n})" for i, n in enumerate(self.items, start=1))

    def legend(self) -> str:
        """``1 = depth, 2 = heading``: the items as the modelDescription describes them."""
        return ", ".join(f"{i} = {n}" for i, n in enumerate(self.items, start=1))


@dataclass(frozen=True)
class Parameter:
    """One FMU parameter.

    Parameters
    ----------
    name : str
        The FMI variable name.
    default : float, int, bool or str
        The start value. Its Python type gives the FMI type (Real, Integer,
        Boolean, String); with ``choices`` it is an item name and the type is
        Integer.
    description : str
        The modelDescription's text (the unit is appended there).
    unit : str
        FMI unit of a Real (one of ``model_description.UNIT_DEFINITIONS``; "" when none).
    bounds : tuple of (float or None), optional
        Inclusive (low, high): a value outside is refused at the set
        (fmi2Error, logged) and written as min/max into the modelDescription.
    valid : str, optional
        The range checked at initialization: ``"> 0"``, ``">= 0"`` or an
        interval such as ``"(0, 1]"``.
    choices : Choice, optional
        Makes the parameter a choice of these items (an Integer 1..n in FMI 2.0).
    tunable : bool
        Variability tunable instead of fixed.
    renamed_from : tuple of str
        Former names, so a host or scenario using one is told the new name.
    """

    name: str
    default: object
    description: str
    unit: str = ""
    bounds: tuple = None
    valid: str = None
    choices: Choice = None
    tunable: bool = False
    renamed_from: tuple = ()

    @property
    def fmi_type(self) -> str:
        """Real, Integer, Boolean or String: a choice is an Integer (its item's value)."""
        if self.choices is not None:
            return "Integer"
        return declared_type(self.default)

    def problem(self, value):
        """Why ``value`` is not acceptable at initialization, or None."""
        if self.fmi_type == "Real" and not math.isfinite(value):
            return "is not finite"
        if self.choices is not None and value not in self.choices.items:
            return f"is not one of {', '.join(map(repr, self.choices.items))}"
        if self.valid is not None:
            return range_problem(value, self.valid, self.unit)
        return None


_PYTHON_TYPES = ((bool, "Boolean"), (int, "Integer"), (float, "Real"), (str, "String"))


def declared_type(default) -> str:
    """FMI type name of a default value (bool before int, since bool is an int)."""
    for kind, name in _PYTHON_TYPES:
        if isinstance(default, kind):
            return name
    raise TypeError(f"no FMI type for a default of type {type(default).__name__}")


def range_problem(value, valid: str, unit: str = ""):
    """Why ``value`` is outside ``valid`` ("> 0", "[0, 1)", ...), or None when inside."""
    comparison = _COMPARISON.match(valid)
    if comparison:
        operator, bound = comparison.group(1), float(comparison.group(2))
        inside = {">": value > bound, ">=": value >= bound,
                  "<": value < bound, "<=": value <= bound}[operator]
        return None if inside else f"must be {valid}"
    interval = _INTERVAL.match(valid)
    if interval is None:
        raise ValueError(f"range {valid!r} is neither '> x', '>= x' nor an interval")
    opening, low, high, closing = interval.groups()
    low, high = float(low), float(high)
    above = value >= low if opening == "[" else value > low
    below = value <= high if closing == "]" else value < high
    if above and below:
        return None
    return f"is not in {valid}" + (f" {unit}" if unit else "")


@dataclass(frozen=True)
class Column:
    """One column of a :class:`Table`: its name, unit and (for a choice) its items."""

    name: str
    unit: str = ""
    choices: Choice = None
    bounds: tuple = None


@dataclass(frozen=True)
class Table:
    """Numbers a host sets as Real (and choice) parameters, beside their text form.

    Variables, for ``name = "schedule"`` with four Real columns and
    ``max_rows = 64``: ``schedule_rows`` (Integer, how many rows are used) and
    ``schedule[i,j]`` (Real, i = 1..64, j = 1..4), the Modelica tools' flattened
    array. A table whose columns are not all Real has one vector per column,
    ``<name>_<column>[i]`` (a choice column holds the items' values 1..n). With ``max_rows = None`` it is one row, a vector
    ``<name>[j]`` with no count. The String parameter ``name`` (default "")
    stays as a convenience: non-empty, its text replaces the numeric form.

    Parameters
    ----------
    name : str
        The String parameter's name and the stem of the numeric variables.
    description : str
        What the rows are (the text form is described by ``text_form``).
    columns : tuple of Column
    parse : callable
        ``parse(text, parameter_name) -> list of row tuples``; ValueError names the bad row.
    max_rows : int or None
    default_rows : tuple of tuple
        The rows the numeric form starts with.
    text_form : str
        How the String writes the rows, for its description.
    """

    name: str
    description: str
    columns: tuple
    parse: object
    max_rows: int = None
    default_rows: tuple = ()
    text_form: str = ""

    @property
    def rows_name(self):
        return None if self.max_rows is None else f"{self.name}_rows"

    @property
    def matrix(self) -> bool:
        return self.max_rows is not None and all(c.choices is None for c in self.columns)

    def cell_name(self, row: int, column: int) -> str:
        """The variable of row ``row`` (1-based) and column ``column`` (1-based)."""
        if self.max_rows is None:
            return f"{self.name}[{column}]"
        if self.matrix:
            return f"{self.name}[{row},{column}]"
        return f"{self.name}_{self.columns[column - 1].name}[{row}]"

    def cells(self):
        """(row, column, Column) of every numeric cell, in variable order."""
        rows = 1 if self.max_rows is None else self.max_rows
        if self.matrix or self.max_rows is None:
            return [(i, j, c) for i in range(1, rows + 1)
                    for j, c in enumerate(self.columns, start=1)]
        return [(i, j, c) for j, c in enumerate(self.columns, start=1)
                for i in range(1, rows + 1)]

    def parameters(self) -> tuple:
        """The String, the row count and every cell as :class:`Parameter` declarations."""
        shape = ("one row" if self.max_rows is None else
                 f"up to {self.max_rows} rows, {self.rows_name} of them used")
        declared = [Parameter(self.name, "", f"{self.description}, as text {self.text_form}; "
                              f"empty: the numeric form ({shape}); text replaces it")]
        if self.rows_name is not None:
            declared.append(Parameter(self.rows_name, len(self.default_rows),
                                      f"{self.description}: rows used of the numeric form",
                                      bounds=(0, self.max_rows)))
        for row, column, spec in self.cells():
            start = self._default_cell(row, column)
            where = f" row {row}" if self.max_rows is not None else ""
            declared.append(Parameter(self.cell_name(row, column), start,
                                      f"{self.name}{where}: {spec.name}",
                                      unit=spec.unit, choices=spec.choices,
                                      bounds=spec.bounds))
        return tuple(declared)

    def _default_cell(self, row, column):
        spec = self.columns[column - 1]
        if row <= len(self.default_rows):
            return self.default_rows[row - 1][column - 1]
        return spec.choices.items[0] if spec.choices is not None else 0.0

    def rows_of(self, values) -> list:
        """The rows in use: ``values`` maps variable names to values (the slave's attributes).

        The text wins when it is not empty; ValueError names the parameter.
        """
        text = values[self.name]
        if text.strip():
            return [tuple(row) for row in self.parse(text, f"parameter {self.name}")]
        count = 1 if self.max_rows is None else values[self.rows_name]
        return [tuple(values[self.cell_name(i, j)] for j in range(1, len(self.columns) + 1))
                for i in range(1, count + 1)]

    def text_to_values(self, text: str) -> dict:
        """The numeric variables that say what ``text`` says (choices as item names).

        Raises
        ------
        ValueError
            Naming the parameter and the bad row, or the row limit.
        """
        rows = [tuple(row) for row in self.parse(text, f"parameter {self.name}")]
        if self.max_rows is None:
            if len(rows) != 1:
                raise ValueError(f"parameter {self.name}: expected one row, got {len(rows)}")
        elif len(rows) > self.max_rows:
            raise ValueError(f"parameter {self.name}: {len(rows)} rows, the numeric form holds "
                             f"{self.max_rows}; set the text form instead")
        values = {} if self.rows_name is None else {self.rows_name: len(rows)}
        for i, row in enumerate(rows, start=1):
            for j, value in enumerate(row, start=1):
                values[self.cell_name(i, j)] = value
        return values
