"""Runs of an exported .ssp in OpenModelica's OMSimulator, through its Python package.

:func:`run_omsimulator` loads the archive with ``OMSimulator.SSP``, instantiates it
(OMSimulator's weakly coupled fixed-step master "oms-ma": every FMU stepped with
the previous step's outputs, i.e. our Jacobi mode; Gauss-Seidel needs the
container FMU of ``seasquirt export container``), runs it with ``simulate()`` and
reads the values back from OMSimulator's .mat result file.

Why this route:

* ``simulate()`` and not a loop of ``stepUntil(k h)``: ``stepUntil`` compares the
  accumulated master time with the target and steps once more when the sum falls
  short by rounding, so it overshoots by one step in most calls.
* The .mat result and not the CSV: the CSV carries 12 significant digits; the
  .mat file holds every recorded value as a double.
* OMSimulator applies Real, Integer and Boolean start values at instantiation; a
  String one does not reach the FMU (its command-line tool logs an error and runs
  on the FMU's default, its Python package's ``setString`` fails inside ctypes).
  A String in the SSP's parameter sets is therefore refused up front
  (:class:`OMSimulatorInputError`), naming the parameter.
* Its path lookup drops a parameter-name segment that also occurs in the
  instance's own path (``model.root.<component>``), so such a name is refused too.

OMSimulator's Python package creates temporary folders (one by ``SSP``, one by
``instantiate``, the latter never removed); the run places both inside one
folder of its own and removes that folder afterwards.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import fromstring

import numpy as np

__all__ = ["run_omsimulator", "check_ssp_for_omsimulator", "read_result_mat",
           "rows_after_each_step", "OMSimulatorInputError", "OMSIMULATOR_INSTALL_HINT"]

OMSIMULATOR_INSTALL_HINT = ("OMSimulator's Python package (import OMSimulator) is not installed: "
                            "build OMSimulator from source and put its lib/<arch> folder on "
                            "this environment's path (docs/hosts.md, OMSimulator)")
_SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
_SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
_OMS = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"
# The names OMSimulator's Python package gives every instance: model.root.<component>.
_OMS_MODEL, _OMS_ROOT = "model", "root"


class OMSimulatorInputError(ValueError):
    """The .ssp holds something OMSimulator would silently get wrong."""


def _parameters(ssp: Path) -> dict:
    """{"component.parameter": type} of every parameter set in the archive's .ssv files."""
    found = {}
    with zipfile.ZipFile(ssp) as archive:
        system = fromstring(archive.read("SystemStructure.ssd")).find(f"{_SSD}System")
        sources = {}  # .ssv resource -> component name ("" for the system's own binding)
        for element in [system, *system.iter(f"{_SSD}Component")]:
            bindings = element.find(f"{_SSD}ParameterBindings")
            for binding in [] if bindings is None else bindings:
                if binding.get("source"):
                    sources[binding.get("source")] = "" if element is system else element.get(
                        "name")
        for source, component in sources.items():
            root = fromstring(archive.read(source))
            for parameter in root.iter(f"{_SSV}Parameter"):
                name = parameter.get("name")
                key = f"{component}.{name}" if component else name
                found[key] = next(iter(parameter)).tag.removeprefix(_SSV)
    return found


def check_ssp_for_omsimulator(ssp: Path) -> None:
    """Raise :class:`OMSimulatorInputError` for what OMSimulator would silently mis-apply."""
    for key, type_ in _parameters(Path(ssp)).items():
        component, _, name = key.partition(".")
        if type_ == "String":
            raise OMSimulatorInputError(
                f"{ssp}: parameter {key} is a String; OMSimulator ignores String start "
                f"values (the FMU would keep its default). Export a scenario that sets it "
                f"through its Integer/Enumeration or numeric form instead")
        reserved = {_OMS_MODEL, _OMS_ROOT, component} & set(name.split("."))
        if reserved:
            raise OMSimulatorInputError(
                f"{ssp}: parameter {key}: OMSimulator drops the path segment "
                f"{sorted(reserved)[0]!r} of a parameter name (it is part of the instance's "
                f"own path {_OMS_MODEL}.{_OMS_ROOT}.{component}); rename the parameter")


def read_result_mat(path: Path) -> dict:
    """{signal name: ndarray over the rows} of a result file in OpenModelica's .mat format.

    The format (MATLAB v4): ``name`` and ``dataInfo`` describe each signal, ``data_1``
    holds the constant ones (two rows: start and stop), ``data_2`` the time-varying
    ones; "binTrans" stores the matrices transposed. ``dataInfo`` column j is
    (data matrix, signed 1-based column, ...): a negative column is the negated value.
    """
    from scipy.io import loadmat

    content = loadmat(str(path), chars_as_strings=False)
    transposed = "".join(content["Aclass"][3]).strip() == "binTrans"
    names = content["name"].T if transposed else content["name"]
    info = content["dataInfo"] if transposed else content["dataInfo"].T
    tables = {k: (content[f"data_{k}"] if transposed else content[f"data_{k}"].T)
              for k in (1, 2) if f"data_{k}" in content}
    count = tables[2].shape[1]
    signals = {}
    for j, characters in enumerate(names):
        name = "".join(characters).rstrip("\x00 ")
        table, column = int(info[0, j]), int(info[1, j])
        if table == 0:  # the time axis in files that give it its own entry
            table, column = 2, 1
        values = np.sign(column) * tables[table][abs(column) - 1].astype(float)
        signals[name] = values if table == 2 else np.full(count, values[0])
    return signals


def _fixed_step(root, ssp: Path, step_size: float | None) -> float:
    """[s] ``step_size``, else the stepSize of the SSD's OpenModelica FixedStepMaster annotation."""
    if step_size is not None:
        return step_size
    master = root.find(f".//{_OMS}FixedStepMaster")
    if master is None or not master.get("stepSize"):
        raise OMSimulatorInputError(
            f"{ssp}: no OpenModelica FixedStepMaster annotation (oms:FixedStepMaster) gives the "
            f"step: export it with `seasquirt export ssp` or pass step_size")
    return float(master.get("stepSize"))


def run_omsimulator(ssp: Path, stop_time: float, variables: list, *,
                    step_size: float | None = None):
    """Run an .ssp in OMSimulator in this process for round(stop_time / h) steps.

    Parameters
    ----------
    ssp : Path
        An archive of ``seasquirt export ssp``.
    stop_time : float
        [s] the run covers [0, stop_time] in whole steps.
    variables : list of "component.variable"
        What to record (Real, Integer or Boolean).
    step_size : float, optional
        [s] the master's step; default: the SSP's OpenModelica FixedStepMaster annotation.

    Returns
    -------
    time : ndarray
        [s] t_1 ... t_N, as :func:`seasquirt.ssp.run_libcosim`'s: the values of row
        n belong to t_n (a discrete FMU's output after ``doStep(t_{n-1})``, the
        plant's state at t_n).
    values : dict of ndarray

    Raises
    ------
    OMSimulatorInputError
        The SSP sets a String parameter (OMSimulator ignores String starts) or a
        parameter name OMSimulator's path lookup cannot address.
    ImportError
        OMSimulator's Python package is not installed (:data:`OMSIMULATOR_INSTALL_HINT`).
    """
    ssp = Path(ssp)
    check_ssp_for_omsimulator(ssp)
    try:
        import OMSimulator
    except ImportError as error:
        raise ImportError(OMSIMULATOR_INSTALL_HINT) from error
    with zipfile.ZipFile(ssp) as archive:
        root = fromstring(archive.read("SystemStructure.ssd"))
    base = _fixed_step(root, ssp, step_size)
    system = root.find(f"{_SSD}System").get("name")
    steps = int(round(stop_time / base))
    folder = Path(tempfile.mkdtemp(prefix="seasquirt-omsimulator-"))
    default_tempdir = tempfile.tempdir
    try:
        # instantiate() makes a folder with tempfile.mkdtemp() and never removes it:
        # point the default inside ours for the call.
        tempfile.tempdir = str(folder)
        model = OMSimulator.SSP(str(ssp), temp_dir=str(folder))
        try:
            instance = model.instantiate()
        except Exception:
            # The half-built model keeps its name in OMSimulator's process-wide
            # scope, where the next run would collide with it.
            OMSimulator.Capi.delete(_OMS_MODEL)
            raise
        tempfile.tempdir = default_tempdir
        result = folder / "result.mat"
        try:
            instance.setResultFile(str(result))
            instance.setFixedStepSize(base)
            instance.setStopTime(steps * base)
            instance.initialize()
            instance.simulate()
            instance.terminate()
        finally:
            instance.delete()
        signals = read_result_mat(result)
    finally:
        tempfile.tempdir = default_tempdir
        shutil.rmtree(folder, ignore_errors=True)
    return rows_after_each_step(signals, variables, prefix=system, step_size=base,
                                steps=steps)


def rows_after_each_step(signals: dict, variables: list, *, prefix: str, step_size: float,
                         steps: int):
    """Rows t_1 ... t_N of ``variables`` from OMSimulator's result signals.

    OMSimulator stamps the values after the step from t_{n-1} with t_n (its time a
    float sum of h, hence the rounding to n), and writes each instant twice: once
    after the step, once after the connections carried the new outputs to the
    inputs (outputs equal in both), and the stop instant a few times more at
    terminate. The last row of an instant is kept.

    Parameters
    ----------
    signals : dict
        :func:`read_result_mat`'s answer.
    variables : list of "component.variable"
    prefix : str
        What OMSimulator puts before "component.variable": the system's name from the
        Python package, "<model>.<system>" from its command-line tool.
    step_size : float
        [s] h.
    steps : int
        N.

    Returns
    -------
    time, values : as :func:`run_omsimulator`'s.
    """
    missing = [key for key in variables if f"{prefix}.{key}" not in signals]
    if missing:
        raise KeyError(f"OMSimulator: no result signal {prefix}.{missing[0]} (variables are "
                       f"'component.variable' of the SSP's components)")
    index = np.rint(signals["time"] / step_size).astype(int)
    last = {n: row for row, n in enumerate(index)}
    absent = [n for n in range(1, steps + 1) if n not in last]
    if absent:
        raise RuntimeError(f"OMSimulator's result has no row at t = {absent[0] * step_size!r} s "
                           f"(step {absent[0]} of {steps})")
    rows = [last[n] for n in range(1, steps + 1)]
    values = {key: signals[f"{prefix}.{key}"][rows] for key in variables}
    return np.arange(1, steps + 1) * step_size, values
