"""The closed loop as one FMU: fmu-manipulation-toolbox's container, stepped in Gauss-Seidel order.

Why this container: its runtime (a C library, resources/<platform>/container.so)
loads the embedded FMUs, holds the links between them and, in *sequential* mode,
steps the embedded FMUs one after the other in the order they were added, each
with the outputs its predecessors produced in the same step. Added in the
scenario's ``order`` (mission, estimators, controllers, plant), that is exactly
our master's Gauss-Seidel step of the timing contract, so a single-FMU tool
(fmpy's simulate_fmu, a Modelica tool, Simulink) runs the whole vehicle with the
thesis's timing and no extra delay. (A Jacobi container would add the one-step
delay per connection that the SSP hosts have; a hand-written pythonfmu
wrapper FMU could do Gauss-Seidel too, but would need a second Python layer
around five pythonfmu FMUs, which the shared-interpreter rule of docs/design.md makes
fragile.)

What goes in:

* one embedded FMU per component, named ``<component>.fmu`` (two instances of
  one file, the estimators, are two embedded FMUs);
* one link per concrete connection (wildcards expanded by :func:`build_plan`);
* every scenario parameter (plus ``seed`` and ``sample_time``) as a start value,
  so the container needs no parameters: a choice as its item's Integer, a table
  in its numeric form, as the plan gives them (:mod:`seasquirt.export_plan`);
* every output of every component as a container output named
  ``<component>.<output>`` (float64/int/bool as in the embedded FMU).

The container's internal step is the scenario's communication step h; a host
calls it with that step (the DefaultExperiment says so).

Two toolbox limits on the Strings left (a file path, a table's text with more
rows than its numeric form holds), handled here: ``add_start_value`` splits
string values at spaces (a schedule "0 5 0 1.68; ..." is refused as "dimension
4"), so string start values are registered directly in the container's table;
and its container.txt is line-based, so a newline in a string parameter becomes
';' (for the seasquirt FMUs' table texts a newline already means ';').

Post-processing: the container's modelDescription is rewritten so that fmpy's
``validate_fmu`` has nothing to report (see :func:`_clean_model_description`),
and its linux64 binary is seasquirt's logger filter in front of the toolbox's
runtime (see :func:`_install_shim`): that runtime logs "Solver configure...." as
fmi2Error (and its version and mode as fmi2Warning) in every instantiation,
which the filter passes on as fmi2OK. Without a C compiler the toolbox's binary
stays, and the export says so on stderr.
"""

from __future__ import annotations

import logging
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from .export_plan import ExportPlan, format_value

__all__ = ["write_container", "container_output_names", "TOOLBOX_LIBRARY"]

# The toolbox's runtime inside the FMU, loaded by the shim from beside itself.
TOOLBOX_LIBRARY = "fmu_manipulation_toolbox_container.so"


def container_output_names(plan: ExportPlan) -> list:
    """Every container output, ``component.variable``, in the container's order."""
    return [f"{name}.{v.name}" for name in plan.components for v in plan.outputs(name)]


def write_container(plan: ExportPlan, out: Path, debug: bool = False) -> Path:
    """Build the Gauss-Seidel container FMU of ``plan`` at ``out`` and return its path."""
    from fmu_manipulation_toolbox.container import FMUContainer
    from fmu_manipulation_toolbox.container.rules import ContainerPort

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    identifier = out.stem.replace("-", "_").replace(".", "_")
    # The toolbox logs every unconnected port as a warning; ours are deliberate.
    toolbox_logger = logging.getLogger("fmu_manipulation_toolbox")
    level = toolbox_logger.level
    toolbox_logger.setLevel(logging.CRITICAL if not debug else logging.DEBUG)
    try:
        with tempfile.TemporaryDirectory(prefix="seasquirt_container_") as tmp:
            work = Path(tmp)
            for file_name, path in plan.fmu_files().items():
                shutil.copyfile(path, work / file_name)
            container = FMUContainer(identifier, work, fmi_version=2)
            embedded = {}
            for name in plan.components:  # the Gauss-Seidel order
                embedded[name] = f"{name}.fmu"
                container.get_fmu(plan.fmu_paths[name].name, embedded[name])
            for c in plan.connections:
                container.add_link(embedded[c.source_component], c.source_variable,
                                   embedded[c.target_component], c.target_variable)
            for name in plan.components:
                for parameter, (type_, value) in plan.parameters[name].items():
                    if type_ == "String":
                        cport = ContainerPort(container.get_fmu(embedded[name]), parameter)
                        container.mark_ruled(cport, "START")
                        container.start_values[cport] = "\n" + str(value).replace("\n", ";")
                    else:
                        container.add_start_value(embedded[name], parameter,
                                                  format_value(type_, value))
            for name in plan.components:
                for variable in plan.outputs(name):
                    container.add_output(embedded[name], variable.name, f"{name}.{variable.name}")
            built = work / f"{identifier}.fmu"
            container.make_fmu(built.name, step_size=plan.communication_step, sequential=True,
                               debug=debug)
            _clean_model_description(built, plan)
            _install_shim(built, identifier, work)
            shutil.copyfile(built, out)
    finally:
        toolbox_logger.setLevel(level)
    return out


def _install_shim(fmu: Path, identifier: str, work: Path) -> None:
    """Put fmus/runtime/fmi2_container_shim.c, compiled, in front of the toolbox's linux64 runtime.

    ``binaries/linux64/<identifier>.so`` becomes :data:`TOOLBOX_LIBRARY` and the
    shim takes its name. Why a shim and not another toolbox version: 1.9.3.1 and
    1.9.4.2 (whose runtime lacks the line) need glibc 2.38 and the older
    one-FMU-per-file API, and any fix upstream leaves the shim a pass-through.
    Without a compiler the FMU keeps the toolbox's binary; stderr says what that costs.
    """
    from .fmu_runtime import compile_container_shim

    binary = f"binaries/linux64/{identifier}.so"
    with zipfile.ZipFile(fmu) as archive:
        entries = {info.filename: archive.read(info.filename) for info in archive.infolist()}
    if binary not in entries:
        return  # the embedded FMUs have no linux64 binary: nothing to filter
    shim = compile_container_shim(work, toolbox_library=TOOLBOX_LIBRARY)
    if shim.path is None:
        print(f"seasquirt export container: warning: {shim.reason}; the container keeps the "
              "toolbox's runtime, which logs one false fmi2Error ('Solver configure....') in "
              "every instantiation", file=sys.stderr)
        return
    entries[f"binaries/linux64/{TOOLBOX_LIBRARY}"] = entries[binary]
    entries[binary] = shim.path.read_bytes()
    _write_entries(fmu, entries)


def _write_entries(fmu: Path, entries: dict) -> None:
    """Write ``fmu`` afresh from ``{archive name: bytes}``."""
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)


def _clean_model_description(fmu: Path, plan: ExportPlan) -> None:
    """Rewrite the container's modelDescription.xml in place.

    * the toolbox also lists each link as a local variable named
      ``<component>.<output>``, the very name of the container output of that port:
      fmpy rejects the duplicate names, so the locals go (the outputs carry the
      same values) and ModelStructure is re-indexed;
    * units: each output carries its embedded variable's unit, declared in
      UnitDefinitions (copied from the embedded FMUs);
    * descriptions: "<component>: <embedded description>";
    * DefaultExperiment: start 0, stop = the scenario's, step = h.
    """
    from fmpy import read_model_description

    variables = {f"{name}.{v.name}": v for name in plan.components for v in plan.outputs(name)}
    with zipfile.ZipFile(fmu) as archive:
        entries = {info.filename: archive.read(info.filename) for info in archive.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    _drop_link_locals(root, variables)
    used = _describe_outputs(root, variables)
    _declare_units(root, used, _embedded_units(plan))
    _set_default_experiment(root, plan)
    ET.indent(root)
    entries["modelDescription.xml"] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    _write_entries(fmu, entries)
    read_model_description(str(fmu))  # fails loudly if the rewrite broke it


def _embedded_units(plan: ExportPlan) -> dict:
    """{unit name: its <Unit> element}, the first definition of each in the embedded FMUs."""
    units = {}
    for path in plan.fmu_files().values():
        with zipfile.ZipFile(path) as archive:
            root = ET.fromstring(archive.read("modelDescription.xml"))
        definitions = root.find("UnitDefinitions")
        if definitions is not None:
            for unit in definitions:
                units.setdefault(unit.get("name"), unit)
    return units


def _drop_link_locals(root, variables: dict) -> None:
    """Remove the locals that repeat an output's name; index ModelStructure afresh."""
    model_variables = root.find("ModelVariables")
    for scalar in list(model_variables):
        if scalar.get("causality") == "local" and scalar.get("name") in variables:
            model_variables.remove(scalar)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    positions = [index for index, scalar in enumerate(model_variables, start=1)
                 if scalar.get("causality") == "output"]
    for section in ("Outputs", "InitialUnknowns"):
        unknowns = ET.SubElement(structure, section)
        for index in positions:
            # No output depends on an input: the loop is closed inside.
            ET.SubElement(unknowns, "Unknown", index=str(index), dependencies="")


def _describe_outputs(root, variables: dict) -> set:
    """Give each output its component's description and unit; return the units used."""
    used = set()
    for scalar in root.find("ModelVariables"):
        source = variables.get(scalar.get("name"))
        if source is None:
            continue
        component = scalar.get("name").split(".", 1)[0]
        scalar.set("description", f"{component}: {source.description}" if source.description
                   else component)
        real = scalar.find("Real")
        if real is not None and source.unit:
            real.set("unit", source.unit)
            used.add(source.unit)
    return used


def _declare_units(root, used: set, units: dict) -> None:
    """Replace UnitDefinitions by the ``used`` units, where the schema puts it."""
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    if used:
        definitions = ET.Element("UnitDefinitions")
        for name in sorted(used):
            definitions.append(units[name])
        children = list(root)
        anchor = next(i for i, child in enumerate(children)
                      if child.tag not in ("ModelExchange", "CoSimulation"))
        root.insert(anchor, definitions)


def _set_default_experiment(root, plan: ExportPlan) -> None:
    """DefaultExperiment: the scenario's start and stop time, the communication step."""
    experiment = root.find("DefaultExperiment")
    if experiment is None:
        experiment = ET.Element("DefaultExperiment")
        root.insert(list(root).index(root.find("ModelVariables")), experiment)
    experiment.attrib.clear()
    experiment.set("startTime", repr(plan.scenario.experiment.start_time))
    experiment.set("stopTime", repr(plan.scenario.experiment.stop_time))
    experiment.set("stepSize", repr(plan.communication_step))
