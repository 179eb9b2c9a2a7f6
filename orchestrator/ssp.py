"""SSP 1.0 export of a scenario, and runs of it in libcosim and in fmpy's SSP runner.

The archive::

    SystemStructure.ssd        components, typed connectors with units, connections,
                               OpenModelica FixedStepMaster annotation on the System,
                               DefaultExperiment (+ OSP FixedStepAlgorithm annotation)
    resources/<Model>.fmu      each FMU file once (two instances may share one)
    resources/<component>.ssv  the component's parameter values (component-level binding)
    resources/parameters.ssv   all of them, named "component.parameter" (system-level binding)

Why both bindings: libcosim applies only component-level bindings; fmpy's runner
applies no binding from the file at all and takes one system-wide parameter set
(names "component.parameter") as an argument, which ``parameters.ssv`` is. A tool
that applies both sets the same values twice. Ecos ignores the system-level file
and applies the component sets of the name it is given: every component set is
named after the scenario (:func:`parameter_set_name`).

Parameter values carry no String for the built-in scenarios (the plan,
:mod:`seasquirt.export_plan`): a table's text is written as its numeric
variables, and a choice as ``ssv:Integer`` of its item's value, the one form
both hosts apply. Measured with libcosimpy 0.0.6 and ecospy 0.7.2: an
``ssv:Integer`` sets an FMI Integer variable in both; an ``ssv:Enumeration``
stops both (libcosim aborts the process in its SSP parser, Ecos raises "Unknown
XML node in ssv:Parameter"); and neither sets an FMI 2.0 *Enumeration* variable
at all, whatever the element (libcosim drops such variables from its model, "No
such variable"; Ecos registers none, "No variable named ... of type int").

Connectors: every output, and the inputs that are connected. An unconnected input
gets no connector on purpose: fmpy's runner writes every input connector's value
(0.0 until a connection feeds it) into the FMU at every step, which would
overwrite the FMU's own start value of an input nothing drives.

libcosim (:func:`run_libcosim`) needs nothing special: it reads the base step
from the DefaultExperiment's OSP FixedStepAlgorithm annotation (or takes it as an
argument), a per-component StepSizeHint when h != T, and initialises like our
Jacobi master (the first step gets every source's output after initialization).

fmpy 0.3.32's runner (``fmpy.ssp.simulation.simulate_ssp``) has four gaps;
:func:`run_fmpy_ssp` patches three functions of that module for the call and
restores them after:

* It cannot set String parameters (``set_value`` raises "Unsupported type:
  String"). The export writes none for the built-in scenarios (a choice is the
  Integer of its item, a table its numeric form), but a scenario may set a file
  path: the patched ``set_value`` sets them with ``setString``.
* It initialises every connector to 0.0, so at the first step every connected
  input is 0.0 (a 0 ft depth measurement, a 0 command) instead of the source's
  output after initialization. The FMUs accept the zeros (valid values) but the
  estimators' first update is then wrong; the patched ``do_step`` gives each
  component's first step the sources' outputs after initialization.
* It advances time by ``time += step_size`` while ``time < stop_time``, so
  rounding may add a step, and passes the sums to ``doStep``: 19.999999999999996
  for 20. The estimator, controllers and plant accept a time within 1e-6 T of a
  sample instant, but the MissionSchedule FMU reads its table at the raw time and
  issues the 20 s command one step late. :func:`run_fmpy_ssp` asks for
  ``stop_time = (N - 1/2) h`` (exactly N steps) and the patched ``do_step``
  passes t_n = n h.
* Its ``free_fmu`` calls ``freeInstance``, which dlcloses the library; our master
  never does (re-opening a pythonfmu library after that has crashed). Run it in
  a fresh process (the tests do).

With the patches the runner reproduces our master's Jacobi mode exactly; the
tests also run it with only the String patch and measure the difference.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import (Element, ElementTree, SubElement, fromstring, indent,
                                    register_namespace)

import numpy as np
from fmpy import read_model_description

from .export_plan import ExportPlan, format_value
from .fmpy_api import ssp_runner_fixes
from .omsimulator import run_omsimulator

__all__ = ["write_ssp", "run_libcosim", "run_omsimulator", "run_fmpy_ssp", "base_step_size",
           "SSD", "SSC", "SSV", "OSP_SSP", "OMS_SSP"]

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_SSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
# OMSimulator matches its annotation's tags by the literal prefix "oms:" (pugixml, no
# namespace resolution), so the prefix registered here is part of the format.
OMS_SSP = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP_SSP),
                      ("oms", OMS_SSP)):
    register_namespace(_prefix, _uri)


def _q(namespace: str, tag: str) -> str:
    return f"{{{namespace}}}{tag}"


def _xml_bytes(root: Element) -> bytes:
    indent(root)
    buffer = io.BytesIO()
    ElementTree(root).write(buffer, encoding="UTF-8", xml_declaration=True)
    return buffer.getvalue()


def parameter_set_name(plan: ExportPlan) -> str:
    """The name of every component's parameter set in the SSP: the scenario's name.

    Ecos applies the sets of one name (``EcosSimulation.init(parameter_set=NAME)``,
    ``ecos simulate --parameterSet NAME``); libcosim applies every component-level
    binding whatever its name; fmpy's runner takes ``parameters.ssv`` instead.
    """
    return plan.scenario.name


def _parameter_set(name: str, values: dict) -> Element:
    """An ssv:ParameterSet of ``{parameter name: (type, value)}``."""
    root = Element(_q(SSV, "ParameterSet"), version="1.0", name=name)
    parameters = SubElement(root, _q(SSV, "Parameters"))
    for parameter, (type_, value) in values.items():
        node = SubElement(parameters, _q(SSV, "Parameter"), name=parameter)
        SubElement(node, _q(SSV, type_), value=format_value(type_, value))
    return root


def _unit_definitions(plan: ExportPlan) -> dict:
    """{unit name: {base unit attribute: value}} from the FMUs' UnitDefinitions."""
    units = {}
    for path in plan.fmu_files().values():
        for unit in read_model_description(str(path)).unitDefinitions:
            base = unit.baseUnit
            attributes = {}
            if base is not None:
                for key in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                    exponent = getattr(base, key, 0)
                    if exponent:
                        attributes[key] = str(exponent)
                if base.factor != 1.0:
                    attributes["factor"] = repr(base.factor)
                if base.offset != 0.0:
                    attributes["offset"] = repr(base.offset)
            units[unit.name] = attributes
    return units


def _add_openmodelica_master(system: Element, step_size: float) -> None:
    """Annotate ``system`` as OMSimulator's fixed-step master (oms-ma) stepping every ``step_size``.

    OMSimulator's command-line tool adds a system only with this annotation ("Unable
    to add System" otherwise). Its schema (oms.xsd) types both numbers xs:decimal, so
    they are written positional (no exponent); ``relativeTolerance`` is required
    there and is OMSimulator's own default, read by it only for variable-step masters.
    """
    annotations = SubElement(system, _q(SSD, "Annotations"))
    annotation = SubElement(annotations, _q(SSC, "Annotation"), type="org.openmodelica")
    information = SubElement(SubElement(annotation, _q(OMS_SSP, "Annotations")),
                             _q(OMS_SSP, "SimulationInformation"))
    SubElement(information, _q(OMS_SSP, "FixedStepMaster"), description="oms-ma",
               stepSize=np.format_float_positional(step_size, trim="-"),
               relativeTolerance="0.0001")


def build_ssd(plan: ExportPlan) -> Element:
    """The SystemStructure.ssd tree of ``plan``."""
    scenario = plan.scenario
    root = Element(_q(SSD, "SystemStructureDescription"), version="1.0", name=scenario.name)
    if scenario.description:
        root.set("description", scenario.description)
    system = SubElement(root, _q(SSD, "System"), name=scenario.name)
    bindings = SubElement(system, _q(SSD, "ParameterBindings"))
    SubElement(bindings, _q(SSD, "ParameterBinding"), source="resources/parameters.ssv")
    elements = SubElement(system, _q(SSD, "Elements"))
    used_units = set()
    for name in plan.components:
        component = SubElement(elements, _q(SSD, "Component"), name=name,
                               type="application/x-fmu-sharedlibrary",
                               source=f"resources/{plan.fmu_paths[name].name}")
        connectors = SubElement(component, _q(SSD, "Connectors"))
        connected = set(plan.connected_inputs(name))
        for variable in plan.variables[name].values():
            if variable.causality == "output" or (variable.causality == "input"
                                                  and variable.name in connected):
                connector = SubElement(connectors, _q(SSD, "Connector"), name=variable.name,
                                       kind=variable.causality)
                if variable.description:
                    connector.set("description", variable.description)
                typed = SubElement(connector, _q(SSC, variable.type))
                if variable.type == "Real" and variable.unit:
                    typed.set("unit", variable.unit)
                    used_units.add(variable.unit)
        if plan.parameters[name]:
            component_bindings = SubElement(component, _q(SSD, "ParameterBindings"))
            SubElement(component_bindings, _q(SSD, "ParameterBinding"),
                       source=f"resources/{name}.ssv")
        if plan.communication_step != plan.step_size:
            # libcosim steps a component at its hint (a multiple of the base step).
            annotations = SubElement(component, _q(SSD, "Annotations"))
            annotation = SubElement(annotations, _q(SSC, "Annotation"),
                                    type="com.opensimulationplatform")
            SubElement(annotation, _q(OSP_SSP, "StepSizeHint"),
                       value=repr(plan.communication_step))
    connections = SubElement(system, _q(SSD, "Connections"))
    for c in plan.connections:
        SubElement(connections, _q(SSD, "Connection"), startElement=c.source_component,
                   startConnector=c.source_variable, endElement=c.target_component,
                   endConnector=c.target_variable)
    _add_openmodelica_master(system, plan.communication_step)
    if used_units:
        definitions = _unit_definitions(plan)
        units = SubElement(root, _q(SSD, "Units"))
        for unit in sorted(used_units):
            node = SubElement(units, _q(SSC, "Unit"), name=unit)
            SubElement(node, _q(SSC, "BaseUnit"), definitions.get(unit, {}))
    experiment = scenario.experiment
    default = SubElement(root, _q(SSD, "DefaultExperiment"),
                         startTime=repr(experiment.start_time), stopTime=repr(experiment.stop_time))
    annotations = SubElement(default, _q(SSD, "Annotations"))
    annotation = SubElement(annotations, _q(SSC, "Annotation"), type="com.opensimulationplatform")
    algorithm = SubElement(annotation, _q(OSP_SSP, "Algorithm"))
    SubElement(algorithm, _q(OSP_SSP, "FixedStepAlgorithm"),
               baseStepSize=repr(plan.communication_step))
    return root


def write_ssp(plan: ExportPlan, out: Path) -> Path:
    """Write the .ssp archive of ``plan`` to ``out`` (atomically) and return its path."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    try:
        with open(fd, "wb") as stream, \
                zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("SystemStructure.ssd", _xml_bytes(build_ssd(plan)))
            for file_name, path in plan.fmu_files().items():
                archive.write(path, f"resources/{file_name}")
            everything = {}
            for name in plan.components:
                if plan.parameters[name]:
                    # Every component's set carries the scenario's name: Ecos turns
                    # each .ssv into a parameter set of that name and applies one
                    # name at init(parameter_set=...), so per-component names would
                    # leave all but one component on its defaults.
                    archive.writestr(f"resources/{name}.ssv", _xml_bytes(
                        _parameter_set(parameter_set_name(plan), plan.parameters[name])))
                for parameter, typed in plan.parameters[name].items():
                    everything[f"{name}.{parameter}"] = typed
            archive.writestr("resources/parameters.ssv",
                             _xml_bytes(_parameter_set("parameters", everything)))
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide the file from other users
        Path(tmp).replace(out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


# -- running it --------------------------------------------------------------------
def run_libcosim(config: Path, stop_time: float, variables: list, step_size: float | None = None,
                 log_level: str = "ERROR"):
    """Run an .ssp (or an OspSystemStructure.xml / its directory) in libcosim.

    Parameters
    ----------
    config : Path
        ``*.ssp``: loaded with ``CosimExecution.from_ssp_file`` (base step from the
        DefaultExperiment annotation unless ``step_size`` is given); anything else:
        ``from_osp_config_file``.
    stop_time : float
        [s] the run covers [0, stop_time] in whole base steps.
    variables : list of "component.variable"
        What to record (Real, Integer or Boolean).
    step_size : float, optional
        [s] the base step, needed only when loading an SSP without the annotation.
    log_level : str
        libcosim's console log level (TRACE ... FATAL); FMU warnings arrive at WARNING.

    Returns
    -------
    time : ndarray
        [s] t_1 ... t_N: after ``step()`` n the values belong to t_n (a discrete
        FMU's output after ``doStep(t_{n-1})``; the plant's state at t_n).
    values : dict of ndarray
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel[log_level])
    config = Path(config)
    if config.suffix == ".ssp":
        nanoseconds = None if step_size is None else int(round(step_size * 1e9))
        execution = CosimExecution.from_ssp_file(str(config), step_size=nanoseconds)
    else:
        execution = CosimExecution.from_osp_config_file(str(config))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    wanted = []  # (key, slave, reference, type)
    for key in variables:
        component, name = key.split(".", 1)
        index = slaves[component]
        for variable in execution.slave_variables(index):
            if variable.name.decode() == name:
                wanted.append((key, index, variable.reference, variable.type))
                break
        else:
            raise KeyError(f"libcosim: no variable {key!r}")
    readers = {CosimVariableType.REAL.value: observer.last_real_values,
               CosimVariableType.INTEGER.value: observer.last_integer_values,
               CosimVariableType.BOOLEAN.value: observer.last_boolean_values}
    groups = {}  # (slave, type) -> (keys, references): one observer call per group and step
    for key, index, reference, type_ in wanted:
        keys, references = groups.setdefault((index, type_), ([], []))
        keys.append(key)
        references.append(reference)
    base = base_step_size(config, step_size)
    steps = int(round(stop_time / base))
    time = np.arange(1, steps + 1) * base
    values = {key: np.zeros(steps) for key, *_ in wanted}
    for n in range(steps):
        if not execution.step():
            raise RuntimeError(f"libcosim: step {n + 1} failed")
        for (index, type_), (keys, references) in groups.items():
            for key, value in zip(keys, readers[type_](index, references)):
                values[key][n] = value
    return time, values


def base_step_size(config: Path, step_size: float | None = None) -> float:
    """``step_size``, or the base step an .ssp or OSP-IS configuration declares [s]."""
    if step_size is not None:
        return step_size
    if config.suffix == ".ssp":
        with zipfile.ZipFile(config) as archive:
            root = fromstring(archive.read("SystemStructure.ssd"))
        node = root.find(f".//{_q(OSP_SSP, 'FixedStepAlgorithm')}")
        return float(node.get("baseStepSize"))
    path = config / "OspSystemStructure.xml" if config.is_dir() else config
    root = fromstring(path.read_bytes())
    node = root.find("{http://opensimulationplatform.com/MSMI/OSPSystemStructure}BaseStepSize")
    return float(node.text)


def _ssd_sources(ssp: Path) -> dict:
    """{(component, input): (component, output)} of the connections in an .ssp."""
    from xml.etree.ElementTree import fromstring

    with zipfile.ZipFile(ssp) as archive:
        root = fromstring(archive.read("SystemStructure.ssd"))
    return {(c.get("endElement"), c.get("endConnector")):
            (c.get("startElement"), c.get("startConnector"))
            for c in root.iter(_q(SSD, "Connection"))}


def run_fmpy_ssp(ssp: Path, stop_time: float, step_size: float, initial_inputs: bool = True,
                 exact_time: bool = True):
    """Run an .ssp in fmpy's SSP runner for exactly round(stop_time / step_size) steps.

    Parameters
    ----------
    initial_inputs : bool
        True: the first step's inputs are the sources' outputs after initialization
        (what libcosim and our Jacobi master use). False: fmpy as it is, 0.0 on every
        connected input at the first step.
    exact_time : bool
        True: each ``doStep`` gets t_n = n h. False: fmpy's accumulated float time,
        which the MissionSchedule FMU reads without tolerance (a command due at
        20 s is issued one step late when the sum gives 19.999999999999996).

    Returns fmpy's structured array: row n (``time`` = t_n) holds every connector's
    value after the step from t_n, i.e. a discrete FMU's sample-n output and the
    plant's state at t_{n+1}. Run it in a fresh process (see the module docstring).
    """
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    steps = int(round(stop_time / step_size))
    parameter_set = read_ssv(str(ssp), resource="resources/parameters.ssv")
    with ssp_runner_fixes(_ssd_sources(ssp) if initial_inputs else None, exact_time):
        return simulate_ssp(str(ssp), stop_time=(steps - 0.5) * step_size, step_size=step_size,
                            parameter_set=parameter_set)


def extract_ssp(ssp: Path, directory: Path) -> Path:
    """Unzip an .ssp (for hosts that want the .ssd on disk); return the directory."""
    directory = Path(directory)
    if directory.exists():
        shutil.rmtree(directory)
    with zipfile.ZipFile(ssp) as archive:
        archive.extractall(directory)
    return directory
