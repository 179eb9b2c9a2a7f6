"""OSP-IS export: OspSystemStructure.xml with the FMUs beside it, for libcosim.

The file follows the schema libcosim embeds (version 0.1): StartTime, EndTime,
BaseStepSize = h, ``<Algorithm>fixedStep</Algorithm>``, one Simulator per
component with ``stepSize`` = h and its parameters as InitialValues (a choice
as the Integer of its item, a table in its numeric form: libcosim sets no FMI 2.0
Enumeration variable and the built-in scenarios need no String), one
VariableConnection per concrete connection (wildcards expanded). libcosim's
fixed-step algorithm steps every simulator with the previous step's outputs
(Jacobi); run it with :func:`seasquirt.ssp.run_libcosim`.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path
from xml.etree.ElementTree import Element, ElementTree, SubElement, indent

from .export_plan import ExportPlan, format_value
from .results import atomic_write_bytes

__all__ = ["write_osp", "OSP_NAMESPACE"]

OSP_NAMESPACE = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"


def build_osp(plan: ExportPlan) -> Element:
    experiment = plan.scenario.experiment
    root = Element("OspSystemStructure", xmlns=OSP_NAMESPACE, version="0.1")
    SubElement(root, "StartTime").text = repr(experiment.start_time)
    SubElement(root, "EndTime").text = repr(experiment.stop_time)
    SubElement(root, "BaseStepSize").text = repr(plan.communication_step)
    SubElement(root, "Algorithm").text = "fixedStep"
    simulators = SubElement(root, "Simulators")
    for name in plan.components:
        simulator = SubElement(simulators, "Simulator", name=name,
                               source=plan.fmu_paths[name].name,
                               stepSize=repr(plan.communication_step))
        if plan.parameters[name]:
            initial = SubElement(simulator, "InitialValues")
            for parameter, (type_, value) in plan.parameters[name].items():
                node = SubElement(initial, "InitialValue", variable=parameter)
                SubElement(node, type_, value=format_value(type_, value))
    connections = SubElement(root, "Connections")
    for c in plan.connections:
        connection = SubElement(connections, "VariableConnection")
        SubElement(connection, "Variable", simulator=c.source_component, name=c.source_variable)
        SubElement(connection, "Variable", simulator=c.target_component, name=c.target_variable)
    return root


def write_osp(plan: ExportPlan, out_dir: Path) -> Path:
    """Write ``out_dir/OspSystemStructure.xml`` and copy the FMUs beside it; return the XML path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for file_name, path in plan.fmu_files().items():
        target = out_dir / file_name
        if not target.exists() or target.read_bytes() != path.read_bytes():
            shutil.copyfile(path, target)
    root = build_osp(plan)
    indent(root)
    buffer = io.BytesIO()
    ElementTree(root).write(buffer, encoding="UTF-8", xml_declaration=True)
    xml_path = out_dir / "OspSystemStructure.xml"
    atomic_write_bytes(xml_path, buffer.getvalue())
    os.chmod(xml_path, 0o644)  # atomic_write_bytes goes through mkstemp (0600)
    return xml_path
