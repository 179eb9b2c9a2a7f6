"""A non-Python host: the C program of docs/hosts.md runs the FMUs with a clean environment.

The C source is taken from docs/hosts.md itself, so the documented host and
commands are the ones proven here. The host is started with neither
LD_PRELOAD nor PYTHONPATH (nor any SEASQUIRT_PYTHON_* variable unless a test
sets one): the FMU's binary finds the interpreter it was built with from
resources/seasquirt_python.txt. Skipped where there is no C compiler, where the
FMUs carry pythonfmu's binary, or where this Python has no shared libpython.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from seasquirt.master import Master
from seasquirt.results import Recorder
from seasquirt.scenario import Component, Experiment, Scenario

pytestmark = pytest.mark.integration

DOCS = Path(__file__).resolve().parents[2] / "docs" / "hosts.md"
STOP, STEP = 6.0, 0.2  # [s]
# What a host would have needed before the runtime found Python itself, and the runtime's own.
FORBIDDEN = ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "SEASQUIRT_PYTHON_LIBRARY",
             "SEASQUIRT_PYTHON_HOME", "SEASQUIRT_PYTHON_PATH")


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler")
    source = re.search(r"```c\n(.*?)```", DOCS.read_text(), re.S).group(1)
    folder = tmp_path_factory.mktemp("native")
    (folder / "fmi2host.c").write_text(source)
    subprocess.run([compiler, "-O2", "-Wall", "-Werror", "-o", str(folder / "fmi2host"),
                    str(folder / "fmi2host.c"), "-ldl"], check=True, capture_output=True)
    return folder / "fmi2host"


def _record(fmu: Path) -> dict:
    """resources/seasquirt_python.txt of ``fmu`` as {key: [values]}; skips without one."""
    with zipfile.ZipFile(fmu) as archive:
        if "binaries/linux64/seasquirt_runtime.so" not in archive.namelist():
            pytest.skip("the FMUs carry pythonfmu's binary (no seasquirt runtime)")
        text = archive.read("resources/seasquirt_python.txt").decode()
    record = {}
    for line in text.splitlines():
        if line and not line.startswith("#"):
            key, _, value = line.partition("=")
            record.setdefault(key, []).append(value)
    if not record.get("library", [""])[0]:
        pytest.skip("this Python has no shared libpython to record")
    return record


def _environment(**variables) -> dict:
    """This process's environment without FORBIDDEN, plus ``variables``."""
    environment = {k: v for k, v in os.environ.items() if k not in FORBIDDEN}
    environment.update(variables)
    return environment


def _unzip(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    return folder


def _run(host, fmu: Path, unzip: Path, names, **variables):
    """The C host on ``fmu`` unzipped at ``unzip``, printing ``names``; its environment is
    clean of FORBIDDEN except what ``variables`` set."""
    _record(fmu)
    if not (unzip / "modelDescription.xml").exists():
        _unzip(fmu, unzip)
    description = read_model_description(str(fmu))
    references = {v.name: v.valueReference for v in description.modelVariables}
    command = [str(host), str(unzip), description.coSimulation.modelIdentifier,
               description.guid, repr(STOP), repr(STEP)] + [str(references[n]) for n in names]
    environment = _environment(**variables)
    assert not {"LD_PRELOAD", "PYTHONPATH"} & set(environment)
    return subprocess.run(command, capture_output=True, text=True, timeout=120, env=environment)


def _rows(completed) -> np.ndarray:
    return np.array([[float(x) for x in line.split()] for line in completed.stdout.splitlines()])


def test_the_build_records_this_interpreter_and_its_site_packages(built_fmus):
    record = _record(Path(built_fmus["SeaSquirtPlant"]))
    library = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    assert record["library"] == [str(library)]
    assert record["home"][0].split(":")[0] == sys.base_prefix
    # numpy and pythonfmu import from a recorded directory, as in this interpreter.
    import pythonfmu

    for module in (np, pythonfmu):
        assert str(Path(module.__file__).parents[1]) in record["path"], module.__name__


def test_c_host_runs_the_plant_bit_identically_to_fmpy(host, built_fmus, tmp_path):
    fmu = Path(built_fmus["SeaSquirtPlant"])
    names = ["depth", "depth_measured", "heading"]
    completed = _run(host, fmu, tmp_path / "plant", names)
    assert completed.returncode == 0, completed.stderr[-2000:]
    rows = _rows(completed)
    assert rows.shape == (int(round(STOP / STEP)) + 1, 1 + len(names))
    # The same FMU with its defaults in our master (through fmpy): the C host sets no
    # parameter, so the master is given the FMU's own default seed and T.
    defaults = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    scenario = Scenario(
        name="plant-alone", description="", source="test",
        experiment=Experiment(stop_time=STOP, step_size=STEP),
        components={"plant": Component("plant", str(fmu),
                                       {"seed": int(defaults["seed"]),
                                        "sample_time": float(defaults["sample_time"])})},
        connections=(), order=("plant",), record=None)
    with Master(scenario) as master:
        recorder = Recorder(master, None)
        master.initialize()
        master.run(recorder)
    result = recorder.result()
    for column, name in enumerate(names, start=1):
        # master row n is the plant at t_n (n < N); the C host prints t_0 ... t_N.
        np.testing.assert_array_equal(rows[:-1, column], result[f"plant.{name}"], err_msg=name)
    assert rows[0, 1] == float(defaults["initial_depth"])
    assert np.ptp(rows[:, 1]) > 0.01  # the vehicle moves (net buoyancy, zero thrust)


def test_c_host_runs_the_mission(host, built_fmus, tmp_path):
    completed = _run(host, built_fmus["MissionSchedule"], tmp_path / "mission", ["depth_command"])
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert _rows(completed)[0, 1] == 5.0  # the default schedule's first row: 5 ft


def test_a_missing_python_library_fails_instantiate_naming_the_file_and_the_variable(
        host, built_fmus, tmp_path):
    missing = tmp_path / "libpython3-missing.so"
    completed = _run(host, built_fmus["MissionSchedule"], tmp_path / "mission", ["depth_command"],
                     SEASQUIRT_PYTHON_LIBRARY=str(missing))
    # fmi2Instantiate returned NULL after an fmi2Error message (the host exits 1: no signal).
    assert completed.returncode == 1, completed.stderr
    assert "fmi2Instantiate failed" in completed.stderr
    message = next(line for line in completed.stderr.splitlines() if line.startswith("[3]"))
    assert str(missing) in message and "SEASQUIRT_PYTHON_LIBRARY" in message
    assert completed.stdout == ""


def test_a_wrong_python_home_fails_instantiate_before_starting_python(host, built_fmus, tmp_path):
    completed = _run(host, built_fmus["MissionSchedule"], tmp_path / "mission", ["depth_command"],
                     SEASQUIRT_PYTHON_HOME=str(tmp_path))
    assert completed.returncode == 1, completed.stderr
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    message = next(line for line in completed.stderr.splitlines() if line.startswith("[3]"))
    assert f"{tmp_path}/lib/python{version}/os.py" in message
    assert "SEASQUIRT_PYTHON_HOME" in message


def test_the_variables_replace_a_lost_record(host, built_fmus, tmp_path):
    fmu = Path(built_fmus["MissionSchedule"])
    record = _record(fmu)
    unzip = _unzip(fmu, tmp_path / "mission")
    (unzip / "resources" / "seasquirt_python.txt").unlink()
    lost = _run(host, fmu, unzip, ["depth_command"])
    assert lost.returncode == 1
    assert "seasquirt_python.txt" in lost.stderr and "SEASQUIRT_PYTHON_LIBRARY" in lost.stderr
    given = {"SEASQUIRT_PYTHON_LIBRARY": record["library"][0],
             "SEASQUIRT_PYTHON_HOME": record["home"][0],
             "SEASQUIRT_PYTHON_PATH": os.pathsep.join(record["path"])}
    completed = _run(host, fmu, unzip, ["depth_command"], **given)
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert _rows(completed)[0, 1] == 5.0
    # The path variable replaces the recorded site directories: the plant finds no numpy.
    bare = _run(host, Path(built_fmus["SeaSquirtPlant"]), tmp_path / "plant", ["depth"],
                SEASQUIRT_PYTHON_PATH=str(tmp_path))
    assert bare.returncode == 1 and "'numpy'" in bare.stderr, bare.stderr[-2000:]


def test_a_python_host_keeps_its_own_interpreter(built_fmus, monkeypatch):
    # In a process that runs Python the record and the variables are not read.
    monkeypatch.setenv("SEASQUIRT_PYTHON_LIBRARY", "/nonexistent/libpython.so")
    monkeypatch.setenv("SEASQUIRT_PYTHON_PATH", "/nonexistent")
    result = simulate_fmu(str(built_fmus["MissionSchedule"]), stop_time=1.0, output_interval=0.2,
                          output=["depth_command"])
    assert result["depth_command"][0] == 5.0


def test_runs_leave_no_temporary_folder(host, built_fmus, tmp_path, monkeypatch):
    # The C host and our runtime, then fmpy in this process, each with a temporary
    # folder of their own: nothing is left in it.
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    completed = _run(host, built_fmus["SeaSquirtPlant"], tmp_path / "plant", ["depth"],
                     TMPDIR=str(scratch))
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert sorted(scratch.iterdir()) == []
    monkeypatch.setattr("tempfile.tempdir", str(scratch))
    simulate_fmu(str(built_fmus["SeaSquirtPlant"]), stop_time=1.0, output_interval=0.2)
    assert sorted(scratch.iterdir()) == []
