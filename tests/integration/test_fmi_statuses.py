"""FMI 2.0 statuses of every FMU under fmpy: fmi2Error from the call that went wrong.

FMI 2.0 (section 2.1.3) reserves fmi2Fatal for "the model computations are
irreparably corrupted for all FMU instances"; a wrong call or a rejected value on
one instance is fmi2Error, from that call. seasquirt's runtime
(fmus/runtime/fmi2_runtime.c) reports them so; pythonfmu 0.7's binary, the
fallback where no compiler exists, answered fmi2OK to a rejected parameter,
fmi2OK to the failed fmi2ExitInitializationMode, fmi2Discard from the first
doStep, and fmi2Fatal to a call of the wrong type (test_fallback_binary below).
"""

import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from seasquirt import build
from tests.fmu_harness import DISCARD, ERROR, FATAL, OK, LogCapture
from tests.fmu_harness import fmi_status as status

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
MODELS = sorted(spec.model_name for spec in build.discover())
# A Real parameter outside its bounds: every FMU has a positive sample_time; the
# plant's net_buoyancy = 1e308 is the fuzz's example.
OUT_OF_RANGE = {"SeaSquirtPlant": ("net_buoyancy", 1e308, "1e+308")}


class Instance:
    """One fmpy instance of an FMU with name -> variable lookups and its log."""

    def __init__(self, path, unzipped, name):
        self.description = read_model_description(str(path))
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.log = LogCapture()
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=unzipped,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=True)
        assert status(self.fmu.setupExperiment, None, 0.0) == OK
        assert status(self.fmu.enterInitializationMode) == OK

    def vr(self, name):
        return [self.variables[name].valueReference]

    def first(self, types, causality):
        return next(v.name for v in self.variables.values()
                    if v.type in types and v.causality == causality)

    def errors(self):
        return [text for level, text in self.log.messages if level >= ERROR]

    def free(self):
        self.fmu.fmi2FreeInstance(self.fmu.component)  # the library stays loaded


@pytest.fixture(scope="module")
def unzipped(built_fmus, tmp_path_factory):
    root = tmp_path_factory.mktemp("statuses")
    return {name: extract(str(built_fmus[name]), unzipdir=str(root / name)) for name in MODELS}


@pytest.mark.parametrize("model", MODELS)
def test_rejected_parameter_is_an_error_from_its_setter_and_from_initialization(
        built_fmus, unzipped, model):
    name, value, shown = OUT_OF_RANGE.get(model, ("sample_time", -0.2, "-0.2"))
    bad = Instance(built_fmus[model], unzipped[model], "bad")
    good = Instance(built_fmus[model], unzipped[model], "good")
    try:
        assert status(bad.fmu.setReal, bad.vr(name), [value]) == ERROR
        assert any(name in text and shown in text for text in bad.errors()), bad.errors()
        assert status(bad.fmu.exitInitializationMode) == ERROR
        assert any("initialization failed" in text and name in text for text in bad.errors())
        assert status(bad.fmu.doStep, 0.0, 0.2) == ERROR
        assert not any("Traceback" in text for _, text in bad.log.messages)
        # The other instance of the same FMU in the process is untouched.
        assert status(good.fmu.exitInitializationMode) == OK
        for n in range(3):
            assert status(good.fmu.doStep, 0.2 * n, 0.2) == OK
        assert good.errors() == []
        outputs = [v.valueReference for v in good.variables.values()
                   if v.causality == "output" and v.type == "Real"]
        assert all(math.isfinite(x) for x in good.fmu.getReal(outputs))
    finally:
        bad.free()
        good.free()


@pytest.mark.parametrize("model", MODELS)
def test_calls_of_the_wrong_type_are_errors_and_leave_the_instance_usable(
        built_fmus, unzipped, model):
    fmu = Instance(built_fmus[model], unzipped[model], "typed")
    try:
        text_parameter = fmu.first(("String", "Integer"), "parameter")
        assert status(fmu.fmu.setReal, fmu.vr(text_parameter), [1.0]) == ERROR
        assert status(fmu.fmu.getReal, fmu.vr(text_parameter)) == ERROR
        assert status(fmu.fmu.setInteger, fmu.vr("sample_time"), [1]) == ERROR
        vr = fmu.variables[text_parameter].valueReference
        assert sum(f"valueReference={vr}" in text and "not of type Real" in text
                   for text in fmu.errors()) == 2, fmu.errors()
        assert all("Fatal" not in text and "Traceback" not in text for text in fmu.errors())
        # Nothing was changed: initialization and steps go on normally.
        assert status(fmu.fmu.exitInitializationMode) == OK
        assert status(fmu.fmu.doStep, 0.0, 0.2) == OK
        assert status(fmu.fmu.getReal, [10 ** 6]) == ERROR  # no such value reference
        assert status(fmu.fmu.doStep, 0.2, 0.2) == OK
    finally:
        fmu.free()


def test_nan_input_is_an_error_from_set_real_and_the_last_good_value_is_kept(
        built_fmus, unzipped):
    model = "SeaSquirtEstimator"
    est = Instance(built_fmus[model], unzipped[model], "estimator")
    try:
        assert status(est.fmu.exitInitializationMode) == OK
        inputs = est.vr("measurement") + est.vr("control") + est.vr("command")
        for n in range(3):
            assert status(est.fmu.setReal, inputs, [3.0, 0.0, 3.0]) == OK
            assert status(est.fmu.doStep, 0.2 * n, 0.2) == OK
        held = est.fmu.getReal(est.vr("state_estimate"))
        assert status(est.fmu.setReal, inputs, [math.nan, 0.0, 3.0]) == ERROR
        assert any("measurement" in text and "nan" in text for text in est.errors())
        assert est.fmu.getReal(est.vr("measurement")) == [3.0]
        assert est.fmu.getReal(est.vr("state_estimate")) == held
    finally:
        est.free()


def test_fallback_binary_where_no_compiler_exists(tmp_path):
    """CC naming no compiler: pythonfmu's binary goes in, and its statuses are the old ones."""
    source = tmp_path / "fmus"
    for sub in ("common", "mission"):
        shutil.copytree(build.SOURCE_DIR / sub, source / sub)
    (source / "__init__.py").write_text("")
    environment = {**os.environ, "CC": str(tmp_path / "no-such-compiler")}
    code = ("import sys; from seasquirt.build import build_all; from pathlib import Path; "
            "build_all(dest_dir=Path(sys.argv[2]), source_dir=Path(sys.argv[3]))")
    completed = subprocess.run([sys.executable, "-c", code, str(ROOT),
                                str(tmp_path / "out"), str(source)],
                               capture_output=True, text=True, env=environment, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "pythonfmu's binary instead of seasquirt's FMI runtime" in completed.stderr
    assert "no-such-compiler" in completed.stderr
    path = tmp_path / "out" / "MissionSchedule.fmu"
    assert validate_fmu(str(path)) == []
    import pythonfmu
    shipped = (Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64"
               / "libpythonfmu-export.so").read_bytes()
    with zipfile.ZipFile(path) as archive:
        assert archive.read("binaries/linux64/MissionSchedule.so") == shipped
    # In a child: pythonfmu's binary is loaded at the same path as no other FMU here.
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); from fmpy import extract; "
             "from tests.integration.test_fmi_statuses import Instance, status; "
             "fmu = Instance(sys.argv[2], extract(sys.argv[2]), 'fallback'); "
             "print(status(fmu.fmu.setReal, fmu.vr('schedule'), [1.0]), "
             "status(fmu.fmu.setReal, fmu.vr('sample_time'), [-0.2]), "
             "status(fmu.fmu.exitInitializationMode), status(fmu.fmu.doStep, 0.0, 0.2)); "
             # A second instance: pythonfmu's loader re-executes the entry module, whose
             # reference-count workaround (seasquirt.build.ENTRY_TEMPLATE) keeps it alive.
             "second = Instance(sys.argv[2], fmu.fmu.unzipDirectory, 'second'); "
             "print(status(second.fmu.exitInitializationMode), "
             "status(second.fmu.doStep, 0.0, 0.2)); "
             "sys.stdout.flush(); import os; os._exit(0)")
    completed = subprocess.run([sys.executable, "-c", probe, str(ROOT), str(path)],
                               capture_output=True, text=True, timeout=120)
    assert completed.stdout.split() == [str(FATAL), str(OK), str(OK), str(DISCARD),
                                        str(OK), str(OK)], completed.stderr


REOPEN = """
import sys
from fmpy import extract
sys.path.insert(0, sys.argv[1])
from tests.integration.test_fmi_statuses import Instance, status
path = sys.argv[2]
unzipped = extract(path, unzipdir=sys.argv[3])
library = f"{unzipped}/binaries/linux64/SeaSquirtPlant.so"
for attempt in range(3):
    fmu = Instance(path, unzipped, f"plant{attempt}")
    assert status(fmu.fmu.exitInitializationMode) == 0
    assert all(status(fmu.fmu.doStep, 0.2 * n, 0.2) == 0 for n in range(5))
    fmu.fmu.terminate()
    fmu.fmu.freeInstance()  # fmi2FreeInstance, then fmpy dlcloses the library
    with open("/proc/self/maps") as maps:
        print("mapped" if library in maps.read() else "unloaded")
"""


def test_dlclose_never_unloads_the_runtime_and_a_reopen_works(built_fmus, tmp_path):
    """fmpy's freeInstance dlcloses; the runtime stays mapped, re-opens and exits normally."""
    completed = subprocess.run([sys.executable, "-c", REOPEN, str(ROOT),
                                str(built_fmus["SeaSquirtPlant"]), str(tmp_path / "plant")],
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr[-2000:]  # a normal interpreter exit
    assert completed.stdout.split() == ["mapped"] * 3
