"""A non-Python host: the C program of docs/hosts.md runs the plant FMU, given libpython preloaded.

The C source is taken from docs/hosts.md itself, so the documented host and
commands are the ones proven here. Skipped where there is no C compiler or no
shared libpython.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from seasquirt.master import Master
from seasquirt.results import Recorder
from seasquirt.scenario import Component, Experiment, Scenario

pytestmark = pytest.mark.integration

DOCS = Path(__file__).resolve().parents[2] / "docs" / "hosts.md"
STOP, STEP = 6.0, 0.2  # [s]


def _libpython() -> Path | None:
    library = sysconfig.get_config_var("INSTSONAME")
    directory = sysconfig.get_config_var("LIBDIR")
    if not library or not directory or not (Path(directory) / library).exists():
        return None
    return Path(directory) / library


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


def _environment(preload: bool) -> dict:
    environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    if preload:
        libpython = _libpython()
        if libpython is None:
            pytest.skip("this Python has no shared libpython")
        environment["LD_PRELOAD"] = str(libpython)
        # numpy and scipy as this interpreter sees them (a venv's site-packages).
        environment["PYTHONPATH"] = os.pathsep.join(
            p for p in (sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]) if p)
    return environment


def _run(host, fmu: Path, tmp_path, names, preload=True):
    unzip = tmp_path / fmu.stem
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unzip)
    description = read_model_description(str(fmu))
    references = {v.name: v.valueReference for v in description.modelVariables}
    command = [str(host), str(unzip), description.coSimulation.modelIdentifier,
               description.guid, repr(STOP), repr(STEP)] + [str(references[n]) for n in names]
    return subprocess.run(command, capture_output=True, text=True, timeout=120,
                          env=_environment(preload))


def test_without_libpython_the_binary_does_not_load(host, built_fmus, tmp_path):
    completed = _run(host, built_fmus["MissionSchedule"], tmp_path, ["depth_command"],
                     preload=False)
    assert completed.returncode != 0
    assert "undefined symbol: " in completed.stderr and "Py" in completed.stderr


def test_c_host_runs_the_plant_bit_identically_to_fmpy(host, built_fmus, tmp_path):
    fmu = Path(built_fmus["SeaSquirtPlant"])
    names = ["depth", "depth_measured", "heading"]
    completed = _run(host, fmu, tmp_path, names)
    assert completed.returncode == 0, completed.stderr[-2000:]
    rows = np.array([[float(x) for x in line.split()] for line in completed.stdout.splitlines()])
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
    completed = _run(host, built_fmus["MissionSchedule"], tmp_path, ["depth_command"])
    assert completed.returncode == 0, completed.stderr[-2000:]
    rows = np.array([[float(x) for x in line.split()] for line in completed.stdout.splitlines()])
    assert rows[0, 1] == 5.0  # the default schedule's first row: 5 ft
