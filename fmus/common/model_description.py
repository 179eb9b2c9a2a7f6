"""What pythonfmu leaves out of a modelDescription.xml, added for third-party tools.

:func:`complete_model_description` gives every Real its unit and every Real
and Integer its min/max (a choice 1..n), declares each unit used in
``UnitDefinitions`` with its SI base-unit exponents and factor, writes the
DefaultExperiment (start 0, the slave's step) and lists every output under
``Outputs`` and ``InitialUnknowns`` with no dependencies (design.md section 5).
"""

import math
from xml.etree.ElementTree import Element, SubElement

from pythonfmu.enums import Fmi2Causality

__all__ = ["UNIT_DEFINITIONS", "complete_model_description"]

# name -> (SI exponents, factor to SI); FMI 2.0 BaseUnit attributes.
UNIT_DEFINITIONS = {
    "ft": ({"m": 1}, 0.3048),
    "ft/s": ({"m": 1, "s": -1}, 0.3048),
    "lbf": ({"kg": 1, "m": 1, "s": -2}, 4.4482216152605),
    "deg": ({"rad": 1}, math.pi / 180.0),
    "deg/s": ({"rad": 1, "s": -1}, math.pi / 180.0),
    "ft/s2": ({"m": 1, "s": -2}, 0.3048),
    "s": ({"s": 1}, 1.0),
    "1/s": ({"s": -1}, 1.0),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    "slug": ({"kg": 1}, 14.593902937),
    "slug.ft2": ({"kg": 1, "m": 2}, 1.3558179483),
    "ft.lbf": ({"kg": 1, "m": 2, "s": -2}, 1.3558179483),
}


def complete_model_description(root, meta, variables, default_step_size):
    """Complete pythonfmu's modelDescription ``root`` in place and return it.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        ``fmiModelDescription`` as pythonfmu writes it.
    meta : dict
        ``{variable name: metadata}`` of the slave (type, unit, bounds, choices).
    variables : list
        The slave's pythonfmu variables, in value-reference order.
    default_step_size : float
        [s] the DefaultExperiment's stepSize.
    """
    units_used = sorted({m["unit"] for m in meta.values() if m["unit"]})
    if units_used:
        unit_defs = Element("UnitDefinitions")
        for unit in units_used:
            exponents, factor = UNIT_DEFINITIONS[unit]
            node = SubElement(unit_defs, "Unit", name=unit)
            attrib = {k: str(v) for k, v in exponents.items()}
            if factor != 1.0:
                attrib["factor"] = repr(factor)
            SubElement(node, "BaseUnit", attrib)
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, unit_defs)
    for variable in root.find("ModelVariables"):
        variable_meta = meta.get(variable.get("name"))
        if variable_meta is not None:
            _complete_variable(variable, variable_meta)
    old_experiment = root.find("DefaultExperiment")
    if old_experiment is not None:
        root.remove(old_experiment)
    experiment = Element("DefaultExperiment", startTime="0.0",
                         stepSize=repr(default_step_size))
    root.insert(list(root).index(root.find("ModelVariables")), experiment)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    indices = [i + 1 for i, v in enumerate(variables)
               if v.causality == Fmi2Causality.output]
    if indices:
        outputs = SubElement(structure, "Outputs")
        initial = SubElement(structure, "InitialUnknowns")
        for index in indices:
            SubElement(outputs, "Unknown", index=str(index), dependencies="")
            SubElement(initial, "Unknown", index=str(index), dependencies="")
    return root


def _complete_variable(variable, meta):
    """Unit and min/max of one ScalarVariable, from its metadata (a choice: 1..n)."""
    element = variable.find(meta["type"])
    if element is None:
        return
    if meta["type"] == "Real" and meta["unit"]:
        element.set("unit", meta["unit"])
    bounds = meta["bounds"]
    if meta["choices"] is not None:
        bounds = (1, len(meta["choices"].items))
    if meta["type"] in ("Real", "Integer") and bounds is not None:
        low, high = bounds
        text = repr if meta["type"] == "Real" else str
        if low is not None:
            element.set("min", text(float(low) if meta["type"] == "Real" else int(low)))
        if high is not None:
            element.set("max", text(float(high) if meta["type"] == "Real" else int(high)))
