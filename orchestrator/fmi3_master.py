"""An FMI 3.0 seasquirt FMU in the master, behind the surface of fmpy's FMU2Slave.

The master, its wiring and its checkpoints speak FMI 2.0: fmpy's ``FMU2Slave``
methods (``setupExperiment``, ``setReal``, ``getFMUstate`` ...), the raw ctypes
functions of ``FMU2Slave._functions`` (``fmi2SetReal(component, vrs, n,
values)`` ...) and a modelDescription of Real, Integer, Boolean and String
variables. :class:`Fmi3AsFmi2` is an ``FMU3Slave`` with that surface, and
:func:`load_fmi3` gives the modelDescription as the master reads an FMI 2.0
one (:func:`fmi2_view`), so a scenario's components may be of either
generation, each running as what it is:

* Float64 -> Real, Int32 and UInt64 (a table's row count) -> Integer; an
  Enumeration stays one (the master sets a choice's item through its
  declaredType, which here goes out as ``fmi3SetInt64``);
* a table's text form ``<name>_text`` is shown as ``<name>``, the String a
  scenario sets (``schedule = "0 5 0 0; ..."``), and the table's arrays are
  left out: a scenario sets a table by its text;
* ``fmi2DoStep(c, t, h, flag)`` is ``fmi3DoStep`` with its extra outputs
  dropped; a Boolean buffer of C ints is copied to and from ``fmi3Boolean``;
* the FMU state and its serialization are fmi3GetFMUState /
  fmi3SerializeFMUState (for the seasquirt twins, the same pickled state as
  FMI 2.0);
* log messages reach the master's FMI 2.0 logger with the instance's name.
"""

from __future__ import annotations

import copy
import functools
import zipfile
from ctypes import byref, c_bool, c_double
from pathlib import Path
from xml.etree.ElementTree import fromstring

from fmpy import read_model_description
from fmpy.fmi3 import FMU3Slave

from .extraction import extracted
from .scenario import ScenarioError

__all__ = ["fmi_version", "load_fmi3", "fmi2_view", "Fmi3AsFmi2"]

_TYPES = {"Float64": "Real", "Int32": "Integer", "UInt64": "Integer"}
_LOADED: dict = {}  # resolved path -> (view, unzip folder in the user cache), as load_fmu's


def fmi_version(path: Path) -> str:
    """The fmiVersion attribute of the FMU at ``path`` ("" when it has none to read)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return fromstring(archive.read("modelDescription.xml")).get("fmiVersion", "")
    except (OSError, KeyError, zipfile.BadZipFile, SyntaxError):
        return ""  # load_fmu says what is wrong with it


def load_fmi3(path: Path):
    """(:func:`fmi2_view` of the FMI 3.0 FMU's modelDescription, its unzip folder)."""
    key = str(Path(path).resolve())
    if key not in _LOADED:
        try:
            description = read_model_description(key)
        except Exception as error:  # noqa: BLE001 - fmpy raises many kinds; one message
            raise ScenarioError(f"{path}: cannot read its FMI 3.0 modelDescription: {error}")
        if description.coSimulation is None:
            raise ScenarioError(f"{path}: no co-simulation interface (the master steps FMUs)")
        _LOADED[key] = (fmi2_view(description), str(extracted(key)))
    return _LOADED[key]


def fmi2_view(description):
    """A copy of an FMI 3.0 ModelDescription whose variables the master reads as FMI 2.0.

    Raises
    ------
    ScenarioError
        An input or output the master cannot carry: an array, or a type other
        than Float64, Int32, UInt64, Boolean, String and Enumeration (a foreign
        FMU's Float32 port, say), named with its type. A parameter of such a
        type is left out of the view: a scenario cannot set it.
    """
    variables = {v.name: v for v in description.modelVariables}
    tables = {name[:-len("_text")] for name, v in variables.items()
              if name.endswith("_text") and v.type == "String"}
    carried = set(_TYPES) | {"Boolean", "String", "Enumeration"}
    refused = [f"{v.causality} {v.name!r} is {v.type}{' array' if v.dimensions else ''}"
               for v in description.modelVariables if v.causality in ("input", "output")
               and (v.dimensions or v.type not in carried)]
    if refused:
        raise ScenarioError(f"FMI 3.0 FMU {description.modelName!r}: " + "; ".join(refused)
                            + ": the master connects scalar Float64, Int32, UInt64, Boolean, "
                            "String and Enumeration variables")
    shown = []
    for variable in description.modelVariables:
        if variable.causality == "independent" or variable.dimensions \
                or variable.type not in carried:
            continue  # time; a table's arrays (set by its text); a type no scenario sets
        view = copy.copy(variable)
        view.type = _TYPES.get(variable.type, variable.type)
        if variable.causality == "structuralParameter":
            view.causality = "parameter"
        if variable.name.endswith("_text") and variable.name[:-len("_text")] in tables:
            view.name = variable.name[:-len("_text")]
        shown.append(view)
    view = copy.copy(description)
    view.modelVariables = shown
    return view


@functools.lru_cache(maxsize=None)
def _fmi3_types(unzip_dir: str) -> dict:
    """{value reference: FMI 3.0 type} of the unzipped FMU, read once per folder."""
    description = read_model_description(str(Path(unzip_dir) / "modelDescription.xml"))
    return {v.valueReference: v.type for v in description.modelVariables}


class Fmi3AsFmi2:
    """An FMU3Slave driven through the FMU2Slave calls the master makes (module docstring).

    Constructed as FMU2Slave is (``guid``, ``unzipDirectory``,
    ``modelIdentifier``, ``instanceName``); the value references' FMI 3.0
    types are read from the unzipped modelDescription.
    """

    def __init__(self, *, guid, unzipDirectory, modelIdentifier, instanceName):
        self.instance_name = instanceName
        self.fmu = FMU3Slave(guid=guid, unzipDirectory=unzipDirectory,
                             modelIdentifier=modelIdentifier, instanceName=instanceName)
        self.types = _fmi3_types(unzipDirectory)
        self._experiment = (None, 0.0, None)
        self._functions = {}

    @property
    def component(self):
        return self.fmu.component

    # -- life cycle ------------------------------------------------------------
    def instantiate(self, callbacks=None, loggingOn=False):
        """Create the instance; its messages go to ``callbacks.logger`` (an FMI 2.0 one)."""
        name = self.instance_name.encode()

        def relay(environment, status, category, message):
            if callbacks is not None and callbacks.logger:
                # the FMI 2.0 logger's message is a format: a literal '%' goes as "%%"
                text = (message or b"").replace(b"%", b"%%")
                callbacks.logger(callbacks.componentEnvironment, name, status, category, text)

        self.fmu.instantiate(loggingOn=loggingOn, logMessage=relay)  # fmpy keeps the thunk
        self._functions = self._raw_functions()

    def setupExperiment(self, tolerance=None, startTime=0.0, stopTime=None):
        self._experiment = (tolerance, startTime, stopTime)

    def enterInitializationMode(self):
        tolerance, start, stop = self._experiment
        return self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start,
                                                stopTime=stop)

    def exitInitializationMode(self):
        return self.fmu.exitInitializationMode()

    def terminate(self):
        return self.fmu.terminate()

    def fmi2FreeInstance(self, component):
        self.fmu.fmi3FreeInstance(component)

    def freeInstance(self):
        self.fmu.fmi3FreeInstance(self.fmu.component)

    # -- variables ---------------------------------------------------------------
    def _set(self, vrs, values):
        fmu = self.fmu
        setters = {"Float64": fmu.setFloat64, "Int32": fmu.setInt32, "UInt64": fmu.setUInt64,
                   "Enumeration": fmu.setInt64, "Boolean": fmu.setBoolean,
                   "String": fmu.setString}
        for vr, value in zip(vrs, values):
            setter = setters.get(self.types.get(vr))
            if setter is None:
                raise ScenarioError(f"{self.instance_name}: no settable FMI 3.0 variable has "
                                    f"value reference {vr}")
            setter([vr], [value])

    setReal = setInteger = setBoolean = setString = _set

    def _raw_functions(self) -> dict:
        """fmi2* ctypes-style functions over the fmi3 ones (the master's step loop calls)."""
        f = self.fmu._functions
        set_float, get_float = f["fmi3SetFloat64"], f["fmi3GetFloat64"]
        set_int, get_int = f["fmi3SetInt32"], f["fmi3GetInt32"]
        set_bool, get_bool, do_step = f["fmi3SetBoolean"], f["fmi3GetBoolean"], f["fmi3DoStep"]
        # doStep's four outputs, unread: one set of references made once
        outputs = tuple(byref(x) for x in (c_bool(), c_bool(), c_bool(), c_double()))
        booleans = {}  # n -> an fmi3Boolean buffer, reused (a master moves fixed lists)

        def buffer(n):
            if n not in booleans:
                booleans[n] = (c_bool * n)()
            return booleans[n]

        def set_boolean(component, vrs, n, values):
            converted = buffer(n)
            for i in range(n):
                converted[i] = values[i] != 0
            return set_bool(component, vrs, n, converted, n)

        def get_boolean(component, vrs, n, values):
            converted = buffer(n)
            status = get_bool(component, vrs, n, converted, n)
            for i in range(n):
                values[i] = converted[i]
            return status

        return {
            "fmi2SetReal": lambda c, vrs, n, v: set_float(c, vrs, n, v, n),
            "fmi2GetReal": lambda c, vrs, n, v: get_float(c, vrs, n, v, n),
            "fmi2SetInteger": lambda c, vrs, n, v: set_int(c, vrs, n, v, n),
            "fmi2GetInteger": lambda c, vrs, n, v: get_int(c, vrs, n, v, n),
            "fmi2SetBoolean": set_boolean, "fmi2GetBoolean": get_boolean,
            "fmi2DoStep": lambda c, t, h, no_set: do_step(c, t, h, no_set != 0, *outputs),
        }

    # -- FMU state ---------------------------------------------------------------
    def getFMUstate(self):
        return self.fmu.getFMUState()

    def setFMUstate(self, state):
        self.fmu.setFMUState(state)

    def freeFMUstate(self, state):
        self.fmu.freeFMUState(state)

    def serializeFMUstate(self, state):
        return self.fmu.serializeFMUState(state)

    def deSerializeFMUstate(self, data):
        return self.fmu.deserializeFMUState(bytes(data))

