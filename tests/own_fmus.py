"""A user's own controller FMUs for the tests: the PD of examples/own-controller, good and flawed.

Two forms of the same PD depth controller (law and ports in the sources'
docstrings), each declaring only the inputs its law reads and no ``channel``:

* :func:`build_python_pd` builds examples/own-controller/python/pd_controller.py
  with the stock pythonfmu 0.7 builder (``FmuBuilder.build_FMU``, in a
  subprocess, as a user would run ``pythonfmu build``), not seasquirt's build;
* :func:`build_c_pd` compiles examples/own-controller/c/pd_controller.c with the
  system C compiler against fmpy's FMI 2.0 headers and zips it with its
  modelDescription.xml, as that folder's README says.

Flawed variants for the error tests, by the ``flaw`` keyword (:data:`FLAWS`):

================== ====== ========================================================
flaw               form   what is wrong
================== ====== ========================================================
continuous_boolean Python ``safety_net_active`` keeps pythonfmu's default variability
                   and C  (continuous; the C form drops ``variability="discrete"``)
no_control         Python the output is called ``thrust``: no ``control``
nan_control        Python ``control`` is NaN from the doStep at t >= 5 s (:data:`NAN_AFTER`)
no_state_estimate  Python ``state_estimate`` is not declared: the law reads 0 ft for it
reversed_sign      Python the law's thrust has the wrong sign (depth and T_v are positive down)
wrong_unit         C      ``c`` is declared in newtons, not lbf
hang               Python the doStep at t >= 1 s (:data:`HANG_AFTER`) never returns
continuous_output  Python ``control`` keeps pythonfmu's default variability (continuous)
================== ====== ========================================================

Each Python variant is the example's source with one exact text edit; an edit
whose anchor is gone fails the build loudly. :class:`OwnFmuCache` builds each
(form, flaw) once per directory; the session fixture ``own_fmus`` of
tests/integration/conftest.py holds one for every integration test.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy

__all__ = ["EXAMPLE", "PYTHON_SOURCE", "C_SOURCE", "C_MODEL_DESCRIPTION", "FLAWS", "NAN_AFTER",
           "HANG_AFTER", "build_python_pd", "build_c_pd", "pythonfmu_build", "OwnFmuCache"]

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "own-controller"
PYTHON_SOURCE = EXAMPLE / "python" / "pd_controller.py"
C_SOURCE = EXAMPLE / "c" / "pd_controller.c"
C_MODEL_DESCRIPTION = EXAMPLE / "c" / "modelDescription.xml"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
C_MODEL_IDENTIFIER = "pd_controller"
NAN_AFTER = 5.0  # [s] nan_control: first doStep time whose control is NaN
HANG_AFTER = 1.0  # [s] hang: first doStep time that never returns

_CLASS = "class PDController(Fmi2Slave):"
_BOOLEAN_DISCRETE = (',\n                                       '
                     'variability=Fmi2Variability.discrete)')
_CONTROL_OUTPUT = 'Real("control", causality=Fmi2Causality.output,'
_CONTROL_DISCRETE = """causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete,"""
_READ_REALS = 'READ_REALS = ("state_estimate", "rate_estimate",'
_INIT = "        super().__init__(**kwargs)\n"
_STEP_RETURN = "        return True\n"
_LAW = "        thrust = (POSITION_GAIN * (self.desired - self.state_estimate)"

# flaw -> {form: [(anchor, replacement), ...]}
FLAWS = {
    "continuous_boolean": {
        "python": [(_BOOLEAN_DISCRETE, ")")],
        "c": [('causality="input"\n      variability="discrete" description="The estimator\'s '
               'safety net', 'causality="input"\n      description="The estimator\'s safety net')],
    },
    "no_control": {
        "python": [(_CONTROL_OUTPUT,
                    'Real("thrust", causality=Fmi2Causality.output, getter=lambda: self.control,')],
    },
    "nan_control": {
        "python": [(_STEP_RETURN, f"        if current_time >= {NAN_AFTER!r} - 1e-9:\n"
                                  "            self.control = float('nan')\n" + _STEP_RETURN)],
    },
    "no_state_estimate": {
        "python": [(_READ_REALS, 'READ_REALS = ("rate_estimate",'),
                   (_INIT, _INIT + "        self.state_estimate = 0.0  # never declared\n")],
    },
    "reversed_sign": {
        "python": [(_LAW, _LAW.replace("thrust = (", "thrust = -("))],
    },
    "wrong_unit": {
        "c": [('<Unit name="lbf">', '<Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>\n'
               '    <Unit name="lbf">'),
              ('description="Estimated thrust bias">\n      <Real unit="lbf"',
               'description="Estimated thrust bias">\n      <Real unit="N"')],
    },
    "continuous_output": {
        "python": [(_CONTROL_DISCRETE, "causality=Fmi2Causality.output,")],
    },
    "hang": {
        "python": [(_STEP_RETURN, f"        while current_time >= {HANG_AFTER!r} - 1e-9:\n"
                                  "            __import__('time').sleep(60.0)\n" + _STEP_RETURN)],
    },
}


def _edited(text: str, edits: list, source: Path) -> str:
    for anchor, replacement in edits:
        if text.count(anchor) != 1:
            raise RuntimeError(f"{source}: the text {anchor!r} this variant edits occurs "
                               f"{text.count(anchor)} times (want once); update tests/own_fmus.py")
        text = text.replace(anchor, replacement)
    return text


def _edits(flaw: str | None, form: str) -> list:
    if flaw is None:
        return []
    forms = FLAWS.get(flaw)
    if forms is None:
        raise ValueError(f"unknown flaw {flaw!r}; use one of {', '.join(FLAWS)}")
    if form not in forms:
        raise ValueError(f"flaw {flaw!r} exists in the {' and '.join(forms)} form only")
    return forms[form]


def _default_model_name(flaw: str | None) -> str:
    suffix = "".join(word.capitalize() for word in (flaw or "").split("_"))
    return f"PDController{suffix}"


def build_python_pd(directory, *, flaw: str | None = None, model_name: str | None = None) -> Path:
    """Build the pythonfmu PD (or a flawed variant) into ``directory``.

    Parameters
    ----------
    directory : path-like
        Where the variant's source and its FMU go (created if missing).
    flaw : str, optional
        A key of :data:`FLAWS` with a "python" form; None: the good PD.
    model_name : str, optional
        Class name, modelName and modelIdentifier (default ``PDController`` plus
        the flaw in CamelCase); the FMU is ``directory/<model_name>.fmu``.

    Returns
    -------
    pathlib.Path
        The .fmu.
    """
    model_name = model_name or _default_model_name(flaw)
    if not model_name.isidentifier():
        raise ValueError(f"model_name {model_name!r} must be a Python identifier")
    directory = Path(directory)
    source_dir = directory / f"{model_name}_source"
    source_dir.mkdir(parents=True, exist_ok=True)
    text = _edited(PYTHON_SOURCE.read_text(), _edits(flaw, "python"), PYTHON_SOURCE)
    text = _edited(text, [(_CLASS, f"class {model_name}(Fmi2Slave):")], PYTHON_SOURCE)
    # the module name is the builder's import name: one per variant, so none shadows another
    script = source_dir / f"{model_name.lower()}_slave.py"
    script.write_text(text)
    return pythonfmu_build(script, directory / f"{model_name}.fmu")


def pythonfmu_build(script, fmu) -> Path:
    """Build ``script`` into ``fmu`` with the stock pythonfmu builder, in a child process.

    The builder imports the script by its module name and keeps it in
    ``sys.modules``; a child process keeps the test process free of that.
    """
    script, fmu = Path(script), Path(fmu)
    build = ("import sys; from pythonfmu.builder import FmuBuilder; "
             "FmuBuilder.build_FMU(sys.argv[1], dest=sys.argv[2])")
    done = subprocess.run([sys.executable, "-c", build, str(script), str(fmu)],
                          capture_output=True, text=True, cwd=script.parent)
    if done.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"pythonfmu could not build {script}:\n{done.stderr}")
    return fmu


def build_c_pd(directory, *, flaw: str | None = None) -> Path:
    """Compile the C PD (or a flawed variant) with the system cc and zip it into ``directory``.

    Returns
    -------
    pathlib.Path
        ``directory/pd_controller.fmu`` (``pd_controller_<flaw>.fmu`` for a variant).
    """
    compiler = shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler: `cc` is not on PATH")
    edits = _edits(flaw, "c")
    directory = Path(directory)
    stem = C_MODEL_IDENTIFIER if flaw is None else f"{C_MODEL_IDENTIFIER}_{flaw}"
    staging = directory / f"{stem}_build"
    library = staging / "binaries" / "linux64" / f"{C_MODEL_IDENTIFIER}.so"
    library.parent.mkdir(parents=True, exist_ok=True)
    done = subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall",
                           f"-I{FMI_HEADERS}", str(C_SOURCE), "-o", str(library), "-lm"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"cc could not compile {C_SOURCE}:\n{done.stderr}")
    xml = _edited(C_MODEL_DESCRIPTION.read_text(), edits, C_MODEL_DESCRIPTION)
    fmu = directory / f"{stem}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/linux64/{C_MODEL_IDENTIFIER}.so")
        archive.write(C_SOURCE, f"sources/{C_SOURCE.name}")
    return fmu


class OwnFmuCache:
    """Each (form, flaw) built once into ``directory``.

    Examples
    --------
    With the session fixture ``own_fmus`` of tests/integration/conftest.py::

        def test_pd(own_fmus):
            fmu = own_fmus.python_pd()              # or .python_pd("hang"), .c_pd()
    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self._built = {}

    def python_pd(self, flaw: str | None = None) -> Path:
        key = ("python", flaw)
        if key not in self._built:
            self._built[key] = build_python_pd(self.directory, flaw=flaw)
        return self._built[key]

    def c_pd(self, flaw: str | None = None) -> Path:
        key = ("c", flaw)
        if key not in self._built:
            self._built[key] = build_c_pd(self.directory, flaw=flaw)
        return self._built[key]
