"""The container FMU logs no false error: the toolbox's informational lines arrive as fmi2OK.

fmu-manipulation-toolbox 2.0's runtime logs "Solver configure...." as fmi2Error
(and its version and mode lines as fmi2Warning) in every instantiation. The
export puts seasquirt's logger filter (fmus/runtime/fmi2_container_shim.c) in
front of it. What is checked, on the autonomous mission through fmpy with a
logger: a clean run logs nothing of status fmi2Error or worse and still equals
our Gauss-Seidel master bit for bit; the filter changes those three statuses and
nothing else (the same FMU with the toolbox's own binary put back logs the same
messages in the same order); a real configuration error still arrives as
fmi2Error; OMSimulator's command-line tool counts no error in a clean run; without
a compiler the export keeps the toolbox's binary and says so.
"""

from __future__ import annotations

import importlib.metadata
import os
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from seasquirt.container import TOOLBOX_LIBRARY, write_container
from seasquirt.export import build_plan
from seasquirt.scenario import load_scenario
from tests.support import fly

pytestmark = pytest.mark.integration

STOP = 60.0  # [s] both the depth step (20 s) and the heading step (50 s)
RECORD = ["plant.depth", "plant.heading", "controller_depth.control",
          "controller_heading.control", "mission.depth_command", "mission.heading_command"]
FMI2_OK, FMI2_WARNING, FMI2_ERROR = 0, 1, 3
# How the toolbox runtime's lines at instantiation begin. 2.0 logs "FMUContainer 'V2.0'" and
# "Container use SEQUENTIAL mode." as fmi2Warning, "Solver configure...." as fmi2Error.
INFORMATIONAL = ("FMUContainer '", "Container use ", "Solver configure")


def _informational(message) -> bool:
    return message.startswith(INFORMATIONAL)


def _need_toolbox():
    pytest.importorskip("fmu_manipulation_toolbox", reason="the container FMU's toolbox "
                        "(fmu_manipulation_toolbox) is in the hosts extra: "
                        "pip install 'seasquirt-fmi[hosts]'")
    if shutil.which(os.environ.get("CC", "cc")) is None:
        pytest.skip("no C compiler: the container keeps the toolbox's binary "
                    "(test_without_a_compiler_the_export_keeps_the_toolbox_binary_and_says_so)")


def _scenario():
    return load_scenario("autonomous").with_experiment(stop_time=STOP)


def _identifier(fmu) -> str:
    from fmpy import read_model_description
    return read_model_description(str(fmu)).coSimulation.modelIdentifier


def _with_the_toolbox_binary(fmu, out):
    """A copy of the container with the toolbox's runtime back as its linux64 binary."""
    binary = f"binaries/linux64/{_identifier(fmu)}.so"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            if info.filename == binary:
                continue
            data = source.read(info.filename)
            target.writestr(binary if info.filename.endswith(TOOLBOX_LIBRARY) else info, data)
    return out


def _fmpy_printing_logger():
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE, printLogMessage
    return fmi2CallbackLoggerTYPE(printLogMessage)


_FMPY_PRINTING_LOGGER = _fmpy_printing_logger()  # alive as long as the process


def _restore_fmpys_logger_proxy():
    """Point fmpy's logger proxy at its printing logger again (see :func:`_simulate`)."""
    from ctypes import byref

    from fmpy.fmi2 import fmi2CallbackFunctions
    from fmpy.logging import addLoggerProxy

    # A fresh structure each time: the proxy ignores one whose logger is already its own.
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _FMPY_PRINTING_LOGGER
    addLoggerProxy(byref(callbacks))


def _simulate(fmu, logging_on, records=None):
    """fmpy's simulate_fmu of ``fmu`` with a logger: (result, [(status, category, message)]).

    ``records``, if given, is the list the messages go to (kept when the run fails).

    fmpy's logger proxy (``addLoggerProxy``, which formats the messages) keeps the last
    logger it was given in one global, which the default callbacks of every later
    ``simulate_fmu`` without a logger call too: left pointing at this run's freed
    logger, the next container run in the process (it logs at instantiation) dies of
    SIGFPE or SIGSEGV inside fmpy's ``logMessage``. So the proxy gets fmpy's printing logger
    back.
    """
    from fmpy import simulate_fmu

    records = [] if records is None else records

    def logger(environment, instance, status, category, message):
        records.append((int(status), category.decode(), message.decode()))

    try:
        result = simulate_fmu(str(fmu), stop_time=STOP, step_size=0.2, output_interval=0.2,
                              output=RECORD, logger=logger, debug_logging=logging_on)
    finally:
        _restore_fmpys_logger_proxy()
    return result, records


@pytest.fixture(scope="module")
def container(built_fmus, tmp_path_factory):
    _need_toolbox()
    return write_container(build_plan(_scenario()),
                           tmp_path_factory.mktemp("container_log") / "autonomous.fmu")


def test_the_export_wraps_the_toolbox_runtime(container):
    identifier = _identifier(container)
    with zipfile.ZipFile(container) as archive:
        names = set(archive.namelist())
        shim = archive.read(f"binaries/linux64/{identifier}.so")
        toolbox = archive.read(f"binaries/linux64/{TOOLBOX_LIBRARY}")
    assert b"Solver configure" in toolbox and b"Solver configure" in shim  # the filter's prefix
    assert len(shim) < len(toolbox)
    assert f"binaries/linux64/{TOOLBOX_LIBRARY}" in names


@pytest.mark.parametrize("logging_on", [False, True])
def test_a_clean_run_logs_no_error_and_is_our_gauss_seidel_run(container, logging_on):
    result, records = _simulate(container, logging_on)
    errors = [r for r in records if r[0] >= FMI2_ERROR]
    assert errors == []
    informational = [r for r in records if _informational(r[2])]
    assert [r[0] for r in informational] == [FMI2_OK] * 3
    if logging_on:  # the embedded FMUs' own warnings still come through as warnings
        assert any(r[0] == FMI2_WARNING and "design degenerate" in r[2] for r in records)
    gauss_seidel = fly(_scenario())
    # simulate_fmu's row j is t_j: the plant's state at t_j and a discrete output of sample j-1.
    for key in RECORD:
        if key.startswith("plant."):
            container_values, ours = result[key][:-1], gauss_seidel[key]
        else:
            container_values, ours = result[key][1:], gauss_seidel[key][:len(result) - 1]
        assert len(container_values) == round(STOP / 0.2)
        np.testing.assert_array_equal(container_values, ours, err_msg=key)


def test_the_filter_changes_the_informational_statuses_and_nothing_else(container, tmp_path):
    from fmpy import extract

    def run(fmu, folder):
        # The toolbox's info lines name the folder each embedded FMU was loaded from.
        extract(str(fmu), str(folder))
        _, records = _simulate(folder, True)
        return [(s, c, m.replace(str(folder), "<folder>")) for s, c, m in records]

    filtered = run(container, tmp_path / "filtered")
    unfiltered = run(_with_the_toolbox_binary(container, tmp_path / "raw.fmu"),
                     tmp_path / "unfiltered")
    assert len(filtered) == len(unfiltered) > 3
    for mine, toolbox in zip(filtered, unfiltered):
        status, _, message = toolbox
        if _informational(message) and status in (FMI2_WARNING, FMI2_ERROR):
            assert mine == (FMI2_OK, "Info", message)
        else:
            assert mine == toolbox
    if importlib.metadata.version("fmu-manipulation-toolbox") == "2.0":
        assert [r[0] for r in unfiltered if _informational(r[2])] == \
            [FMI2_WARNING, FMI2_ERROR, FMI2_WARNING]


def test_a_configuration_error_still_arrives_as_an_error(container, tmp_path):
    """A container.txt cut short: the toolbox's errors pass the filter as fmi2Error."""
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(container) as source, zipfile.ZipFile(broken, "w") as target:
        for info in source.infolist():
            data = source.read(info.filename)
            if info.filename == "resources/container.txt":
                data = b"\n".join(data.splitlines()[:8]) + b"\n"  # stops in the FMU list
            target.writestr(info, data)
    records = []
    with pytest.raises(Exception, match="instantiate"):  # fmpy's "Failed to instantiate model"
        _simulate(broken, False, records)
    assert (FMI2_ERROR, "Error", "Cannot read container configuration.") in records
    assert [r[0] for r in records if _informational(r[2])] == [FMI2_OK] * 3


def test_without_a_compiler_the_export_keeps_the_toolbox_binary_and_says_so(built_fmus, tmp_path,
                                                                          monkeypatch, capsys):
    pytest.importorskip("fmu_manipulation_toolbox", reason="the container FMU's toolbox "
                        "(fmu_manipulation_toolbox) is in the hosts extra: "
                        "pip install 'seasquirt-fmi[hosts]'")
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    fmu = write_container(build_plan(load_scenario("depth-step")), tmp_path / "d.fmu")
    warning = capsys.readouterr().err
    assert "no C compiler" in warning and "one false fmi2Error" in warning
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
        binary = archive.read(f"binaries/linux64/{_identifier(fmu)}.so")
    assert f"binaries/linux64/{TOOLBOX_LIBRARY}" not in names
    assert b"Solver configure...." in binary and b"FMUContainer" in binary  # the toolbox's own


def test_omsimulator_counts_no_error_in_a_clean_run(container, tmp_path):
    """The summary line OMSimulator's tool prints: "1 errors" with the toolbox's own binary."""
    from .test_omsimulator import _omsimulator_binary

    binary = _omsimulator_binary()
    if binary is None:
        pytest.skip("OMSimulator's command-line tool is not installed (docs/hosts.md, OMSimulator)")
    environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    done = subprocess.run([str(binary), "--stopTime=4", "--stepSize=0.2", "--mode=cs",
                           f"--tempDir={tmp_path}", f"--resultFile={tmp_path / 'r.mat'}",
                           str(container)], capture_output=True, text=True, timeout=300,
                          env=environment, cwd=tmp_path)
    log = done.stdout + done.stderr
    assert done.returncode == 0, log[-3000:]
    assert "info:    0 errors" in log, log[-3000:]
    assert "Solver configure" not in log  # an fmi2OK line: OMSimulator does not print it
