"""The FMI 3.0 face of a slave: its variables as FMI 3.0 types, and its modelDescription.

An FMI 3.0 seasquirt FMU runs the same slave class as the FMI 2.0 one, through
the same Python entry points (``SlaveBase._fmi2_*``): its binary,
``fmus/runtime/fmi3_runtime.c``, forwards every ``fmi3*`` call to the FMI 2.0
runtime inside the same FMU, translating value references, types and the
logger. So the statuses, the checks (a NaN input is fmi3Error from the
fmi3SetFloat64 that carried it, logged naming the variable), the no-unload rule,
the interpreter discovery and the pickled state are those of FMI 2.0 by
construction, and nothing about a variable is declared twice: this module
derives the FMI 3.0 variables from what the slave registered (its
``parameters``, ``tables`` and ports, in ``slave.vars`` and ``slave._meta``).

Types: Real -> Float64, Integer -> Int32, Boolean, String; a choice
(``Parameter.choices``) -> an Enumeration of its ``Choice.type_name``, set and
read with fmi3SetInt64 / fmi3GetInt64 as the standard asks. A table's numeric
form is one array instead of its flattened cells: a table of Real columns is a
Float64 array ``<name>`` of rows x columns (row-major, as FMI 3.0 serializes
arrays, which is the order of the FMI 2.0 cells), a one-row table a vector
``<name>``, a table with a choice column one array per column
(``<name>_<column>``, of rows). The row count (``<name>_rows``, at most
``max_rows``) is a UInt64 structural parameter, the arrays' first dimension
(``<Dimension valueReference=...>``): a host sets it, then the rows. Because
the array takes the table's name, the text form is ``<name>_text`` in FMI 3.0.

Value references: a scalar keeps its FMI 2.0 value reference; an array takes
the one of its first cell, and its cells' references are consecutive in FMI 2.0
(they are registered in that order), so the runtime expands an array's
reference into as many FMI 2.0 references as it has elements (rows x per row,
the row count read from the slave). The independent variable ``time`` takes the
first free reference. :func:`variable_table` writes what the runtime needs for
that (``resources/seasquirt_fmi3.txt``).
"""

from dataclasses import dataclass
from datetime import datetime, timezone
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from .model_description import UNIT_DEFINITIONS

__all__ = ["Fmi3Variable", "fmi3_variables", "model_description", "variable_table",
           "VARIABLE_TABLE", "TIME"]

VARIABLE_TABLE = "seasquirt_fmi3.txt"  # in resources/: read by fmi3_runtime.c
TIME = "time"  # the independent variable FMI 3.0 requires

# FMI 2.0 type -> FMI 3.0 element; a choice is an Enumeration whatever its FMI 2.0 type.
_ELEMENTS = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
# The codes fmi3_runtime.c reads from the variable table (its enum Type).
_CODES = {"Float64": 0, "Int32": 1, "Boolean": 2, "String": 3, "Enumeration": 4, "UInt64": 6}
_TIME_CODE = 5


@dataclass(frozen=True)
class Fmi3Variable:
    """One FMI 3.0 variable and the FMI 2.0 variables it stands for.

    ``fmi2_names`` holds one name for a scalar and the cells in FMI 3.0
    (row-major) order for an array; ``dimensions`` is () for a scalar.
    """

    name: str
    value_reference: int
    element: str  # Float64 | Int32 | Boolean | String | Enumeration
    causality: str
    variability: str
    description: str
    fmi2_names: tuple
    dimensions: tuple = ()  # the largest extents; the first is rows_name's value when set
    unit: str = ""
    bounds: tuple = None
    declared_type: str = None
    rows_name: str = None  # the structural parameter holding the first dimension

    @property
    def size(self) -> int:
        """Elements at the largest extents (the FMI 2.0 variables it stands for)."""
        count = 1
        for extent in self.dimensions:
            count *= extent
        return count

    @property
    def per_row(self) -> int:
        """Elements per unit of the first dimension."""
        return self.size // self.dimensions[0] if self.dimensions else 1


def _arrays_of(tables):
    """{cell name: (array name, dimensions, columns, description, rows name)} of every table."""
    cells = {}
    for table in tables:
        names = [(table.cell_name(i, j), i, j) for i, j, _ in table.cells()]
        if table.max_rows is None:
            arrays = {table.name: ((len(table.columns),), table.columns, table.description)}
            owner = {name: table.name for name, _, _ in names}
        elif table.matrix:
            arrays = {table.name: ((table.max_rows, len(table.columns)), table.columns,
                                   f"{table.description}: {table.rows_name} rows (at most "
                                   f"{table.max_rows}) of {len(table.columns)}, row-major")}
            owner = {name: table.name for name, _, _ in names}
        else:
            arrays = {f"{table.name}_{c.name}": ((table.max_rows,), (c,),
                                                 f"{table.description}: column {c.name}, "
                                                 f"{table.rows_name} rows (at most "
                                                 f"{table.max_rows})")
                      for c in table.columns}
            owner = {name: f"{table.name}_{table.columns[j - 1].name}" for name, _, j in names}
        for name, array in owner.items():
            cells[name] = (array,) + arrays[array] + (table.rows_name,)
    return cells


def _shared(columns, attribute):
    """The columns' common unit or bounds, or the empty value when they differ."""
    values = {getattr(c, attribute) for c in columns}
    return values.pop() if len(values) == 1 else ("" if attribute == "unit" else None)


def fmi3_variables(slave) -> list:
    """The slave's FMI 3.0 variables, ``time`` first, from what it registered.

    Raises
    ------
    ValueError
        When an array's cells do not have consecutive FMI 2.0 value references
        (the runtime expands an array's reference by counting up).
    """
    tables = tuple(type(slave).tables)
    texts = {t.name for t in tables}
    counts = {t.rows_name for t in tables if t.rows_name is not None}
    cells = _arrays_of(tables)
    variables = [Fmi3Variable(TIME, len(slave.vars), "Float64", "independent", "continuous",
                              "Simulation time", ())]
    arrays = {}
    for vr, var in slave.vars.items():
        meta = slave._meta[var.name]
        causality, variability = meta["causality"].name, var.variability.name
        if var.name in cells:
            array, dimensions, columns, description, rows_name = cells[var.name]
            if array not in arrays:
                arrays[array] = dict(vr=vr, names=[], dimensions=dimensions, meta=meta,
                                     columns=columns, description=description,
                                     causality=causality, variability=variability,
                                     rows_name=rows_name)
                variables.append(array)
            entry = arrays[array]
            if vr != entry["vr"] + len(entry["names"]):
                raise ValueError(f"cell {var.name} of the array {array} has value reference "
                                 f"{vr}, not {entry['vr'] + len(entry['names'])}")
            entry["names"].append(var.name)
            continue
        choices = meta["choices"]
        element = "Enumeration" if choices is not None else _ELEMENTS[meta["type"]]
        if var.name in counts:  # a table's row count: the first dimension of its arrays
            element, causality = "UInt64", "structuralParameter"
        variables.append(Fmi3Variable(
            f"{var.name}_text" if var.name in texts else var.name, vr, element,
            causality, variability, var.description, (var.name,), unit=meta["unit"],
            bounds=meta["bounds"], declared_type=choices.type_name if choices else None))
    for position, item in enumerate(variables):
        if isinstance(item, str):
            entry = arrays[item]
            choices = entry["meta"]["choices"]
            variables[position] = Fmi3Variable(
                item, entry["vr"], "Enumeration" if choices else _ELEMENTS[entry["meta"]["type"]],
                entry["causality"], entry["variability"], entry["description"],
                tuple(entry["names"]), dimensions=entry["dimensions"],
                unit=_shared(entry["columns"], "unit"),
                bounds=_shared(entry["columns"], "bounds"),
                declared_type=choices.type_name if choices else None,
                rows_name=entry["rows_name"])
    return variables


def _text(element, value) -> str:
    if element == "Float64":
        return repr(float(value))
    if element == "Boolean":
        return "true" if value else "false"
    return str(int(value)) if element in ("Int32", "UInt64", "Enumeration") else str(value)


def _used(slave, variable) -> tuple:
    """The FMI 2.0 variables of the elements in use: the first rows_name rows of an array."""
    if variable.rows_name is None:
        return variable.fmi2_names
    return variable.fmi2_names[:getattr(slave, variable.rows_name) * variable.per_row]


def _reference(slave, name: str) -> int:
    return next(vr for vr, var in slave.vars.items() if var.name == name)


def _start(slave, variable) -> str:
    """The start attribute: the slave's current values, a choice as its item's value."""
    values = []
    for name in _used(slave, variable):
        value = getattr(slave, name)
        choices = slave._meta[name]["choices"]
        values.append(choices.value(value) if choices is not None else value)
    return " ".join(_text(variable.element, v) for v in values)


def _variable_element(parent, slave, variable):
    attributes = dict(name=variable.name, valueReference=str(variable.value_reference))
    if variable.declared_type:
        attributes["declaredType"] = variable.declared_type
    attributes.update(description=variable.description, causality=variable.causality,
                      variability=variable.variability)
    if variable.element == "Float64" and variable.unit:
        attributes["unit"] = variable.unit
    bounds = variable.bounds
    if variable.element in ("Float64", "Int32", "UInt64") and bounds is not None:
        for key, bound in zip(("min", "max"), bounds):
            if bound is not None:
                attributes[key] = _text(variable.element, bound)
    starts = variable.causality in ("parameter", "structuralParameter", "input")
    if starts and variable.element != "String":
        attributes["start"] = _start(slave, variable)
    node = SubElement(parent, variable.element, attributes)
    if starts and variable.element == "String":  # FMI 3.0 writes a String's start as elements
        for name in variable.fmi2_names:
            SubElement(node, "Start", value=getattr(slave, name))
    for position, extent in enumerate(variable.dimensions):
        if position == 0 and variable.rows_name is not None:
            SubElement(node, "Dimension",
                       valueReference=str(_reference(slave, variable.rows_name)))
        else:
            SubElement(node, "Dimension", start=str(extent))
    return node


def model_description(slave, *, model_name: str, instantiation_token: str,
                      step_size: float, generated: datetime = None) -> bytes:
    """The FMI 3.0 modelDescription.xml of ``slave`` (a slave instance), as UTF-8 bytes.

    Parameters
    ----------
    slave : SlaveBase
        An instance of the FMU's slave class, freshly created (its attributes
        are the start values).
    model_name : str
        The model name and modelIdentifier (the FMI 2.0 FMU's).
    instantiation_token : str
        Checked by nobody but written for hosts that compare it.
    step_size : float
        The default experiment's step [s].
    generated : datetime, optional
        generationDateAndTime; now (UTC) when not given.
    """
    variables = fmi3_variables(slave)
    generated = generated or datetime.now(timezone.utc).replace(microsecond=0)
    root = Element("fmiModelDescription", fmiVersion="3.0", modelName=model_name,
                   instantiationToken=instantiation_token,
                   description=type(slave).description or model_name,
                   author=slave.author or "", license=slave.license or "",
                   generationTool="seasquirt build",
                   generationDateAndTime=generated.isoformat().replace("+00:00", "Z"))
    SubElement(root, "CoSimulation", modelIdentifier=model_name, needsExecutionTool="true",
               canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
               canSerializeFMUState="true", canHandleVariableCommunicationStepSize="true",
               providesIntermediateUpdate="false", canReturnEarlyAfterIntermediateUpdate="false",
               hasEventMode="false")
    units = sorted({v.unit for v in variables if v.unit and v.element == "Float64"})
    if units:
        definitions = SubElement(root, "UnitDefinitions")
        for unit in units:
            exponents, factor = UNIT_DEFINITIONS[unit]
            base = {k: str(v) for k, v in exponents.items()}
            if factor != 1.0:
                base["factor"] = repr(factor)
            SubElement(SubElement(definitions, "Unit", name=unit), "BaseUnit", base)
    choices = {}
    for meta in slave._meta.values():
        if meta["choices"] is not None:
            choices.setdefault(meta["choices"].type_name, meta["choices"])
    if choices:
        types = SubElement(root, "TypeDefinitions")
        for type_name, choice in sorted(choices.items()):
            node = SubElement(types, "EnumerationType", name=type_name)
            texts = choice.descriptions or ("",) * len(choice.items)
            for value, (item, text) in enumerate(zip(choice.items, texts), start=1):
                attributes = dict(name=item, value=str(value))
                if text:
                    attributes["description"] = text
                SubElement(node, "Item", attributes)
    categories = SubElement(root, "LogCategories")
    for name, text in slave.log_categories.items():
        SubElement(categories, "Category", name=name,
                   description=text.replace("fmi2", "fmi3"))
    SubElement(root, "DefaultExperiment", startTime="0.0", stepSize=repr(float(step_size)))
    model_variables = SubElement(root, "ModelVariables")
    for variable in variables:
        _variable_element(model_variables, slave, variable)
    structure = SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    for tag in ("Output", "InitialUnknown"):
        for variable in outputs:  # no direct feedthrough: outputs hold between samples
            SubElement(structure, tag, valueReference=str(variable.value_reference),
                       dependencies="")
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def variable_table(slave) -> str:
    """The text of ``resources/seasquirt_fmi3.txt``: what the runtime needs of each variable.

    One line per FMI 3.0 variable, ``<value reference> <type code> <size>
    <name> <rows reference> <per row>``: the codes are ``fmi3_runtime.c``'s (0
    Float64, 1 Int32, 2 Boolean, 3 String, 4 Enumeration, 5 the independent
    variable, 6 UInt64); an array whose first dimension is a structural
    parameter has that parameter's value reference and the elements per row
    (it has rows x per row elements, at most size), any other variable -1 and 0.
    """
    lines = ["# FMI 3.0 variables: value reference, type (0 Float64, 1 Int32, 2 Boolean,",
             "# 3 String, 4 Enumeration, 5 time, 6 UInt64), largest size (FMI 2.0 references",
             "# from it), name, value reference of the row count (-1: none), elements per row"]
    for variable in fmi3_variables(slave):
        code = _TIME_CODE if variable.causality == "independent" else _CODES[variable.element]
        rows = (-1, 0) if variable.rows_name is None else (
            _reference(slave, variable.rows_name), variable.per_row)
        lines.append(f"{variable.value_reference} {code} {variable.size} {variable.name} "
                     f"{rows[0]} {rows[1]}")
    return "\n".join(lines) + "\n"
